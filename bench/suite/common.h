// The benchmark suite's shared pieces (bench/suite/*.cpp, one file per
// item of the suite): the machine, CSV tables, timing, the progress steps,
// the Cornell fixture, child processes, and each item's entry point.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <sstream>
#include <thread>

#include "bench/forward_error.h"
#include "calib/grey_image.h"
#include "calib/tag_detector.h"
#include "cli/build_info.h"
#include "cli/output.h"
#include "core/base/format.h"
#include "core/base/json_field.h"
#include "core/base/seconds.h"
#include "core/base/test_loops.h"
#include "core/base/text_file.h"
#include "core/geometry/raycaster.h"
#include "core/io/bundle.h"
#include "core/io/image_io.h"
#include "core/render/form_factor.h"
#include "core/render/form_factor_rows.h"
#include "core/render/forward.h"
#include "core/render/hemicube.h"
#include "core/render/hierarchical.h"
#include "core/render/mesh.h"
#include "core/render/radiosity.h"
#include "core/render/synthetic.h"
#include "report/chart.h"

namespace lumiere {

// `lumiere`, beside this executable (the build tree's app/, or the install's bin/).
std::filesystem::path LumiereExecutable();

using Clock = SteadyClock;

// A number for the tables: printf's format, "%.6g" unless given.
inline std::string Fmt(double v, const char* format = "%.6g") { return Printf(v, format); }

// The machine and the run, noted at the top of every CSV.
struct Machine {
  unsigned cores = 0;
  std::string cpu = "unknown";
  std::string date;  // UTC, ISO 8601
  std::string load;  // the 1-minute load average (other work on the machine)

  static Machine This() {
    Machine m;
    m.cores = std::thread::hardware_concurrency();
    std::ifstream info("/proc/cpuinfo");
    for (std::string line; std::getline(info, line);)
      if (line.rfind("model name", 0) == 0) {
        const size_t colon = line.find(':');
        if (colon != std::string::npos) m.cpu = line.substr(line.find_first_not_of(" \t", colon + 1));
        break;
      }
    std::ifstream("/proc/loadavg") >> m.load;
    m.date = UtcNow();
    return m;
  }
  std::string Line() const { return std::to_string(cores) + " cores, " + cpu + ", " + date; }
};

// A CSV table: '#' comment lines (the machine first), a header, rows.
struct Table {
  std::vector<std::string> notes;
  std::vector<std::string> columns;
  std::vector<std::vector<std::string>> rows;

  std::string Text(const Machine& machine, bool quick) const {
    std::string text =
        "# lumiere bench" + std::string(quick ? " --quick" : "") + ", lumiere " + Version() + "\n";
    text += "# machine: " + machine.Line() + ", load average " + machine.load +
            " at the start; seconds: wall time, cpu_seconds: this process's CPU time (all threads)\n";
    for (const std::string& n : notes) text += "# " + n + "\n";
    auto line = [&](const std::vector<std::string>& cells) {
      for (size_t i = 0; i < cells.size(); ++i) text += (i ? "," : "") + cells[i];
      text += "\n";
    };
    line(columns);
    for (const auto& r : rows) line(r);
    return text;
  }
};

// Ctrl-C between measurements: the progress line asks; a stop throws, and
// main reports "interrupted" with exit code 130 (nothing has been written).
class Steps {
 public:
  Steps(bool quiet, std::function<bool()> interrupted, bool json = false)
      : line_(quiet, std::move(interrupted), json) {}
  void Step(const std::string& stage, size_t done, size_t total) {
    if (!line_.Count(stage, done, total)) throw Cancelled();
  }
  // For long calls (form factors, pixel geometry): a percentage line, and a
  // cancel ("cancelled" thrown by the callee) on Ctrl-C.
  Progress Stage(const std::string& stage) { return line_.Stage(stage); }
  void Done() { line_.Done(); }

 private:
  ProgressLine line_;
};

// This process's CPU time, all threads, seconds.
double CpuSeconds();

// Wall time (what the charts show) and CPU time of one run. On a machine
// shared with other work the wall time of single-threaded code is inflated
// and its CPU time is not.
struct Timing {
  double wall = 0, cpu = 0;
  operator double() const { return wall; }
};

// Mean times of fn() over repetitions until `min_seconds` of wall time have
// passed, one run at least, after one untimed warm-up (a first run pays for
// its fresh pages: 4x on 1280x960 tag detection here). Runs of a second or
// more are timed once, warm-up included.
template <class F>
Timing TimeIt(F&& fn, double min_seconds) {
  auto start = Clock::now();
  double cpu = CpuSeconds();
  fn();
  const Timing first{SecondsSince(start), CpuSeconds() - cpu};
  if (first.wall >= std::max(min_seconds, 1.0)) return first;
  int runs = 0;
  start = Clock::now();
  cpu = CpuSeconds();
  do {
    fn();
    ++runs;
  } while (SecondsSince(start) < min_seconds);
  return {SecondsSince(start) / runs, (CpuSeconds() - cpu) / runs};
}

struct Section {
  std::vector<std::pair<std::string, std::string>> files;  // name, contents
  nlohmann::json summary;
  std::vector<std::string> lines;  // for people
};

struct BenchSettings {
  bool quick = false;
  std::filesystem::path fixtures;
  double min_seconds = 0.1;  // per timed measurement
};

// ---------------------------------------------------------------- items 2, 5
// The Cornell fixture: scene, known pose, true reflectances.
struct Cornell {
  Bundle bundle;
  std::vector<Eigen::Vector3d> rho;
  double extent = 0;
  double exposure_scale = 1;  // the frames' stored value per unit radiance (truth.json render.exposure_scale)

  explicit Cornell(const std::filesystem::path& fixtures) {
    const std::filesystem::path root = fixtures / "cornell";
    bundle = LoadBundle(root / "bundle");
    if (!bundle.KnownPose() || !bundle.camera)
      throw InputError((root / "bundle/camera.json").string(), "field 'cam_from_world'",
                       "the bench needs the Cornell box's known pose");
    const std::string truth_path = (root / "truth.json").string();
    const nlohmann::json truth = ReadJsonFile(truth_path, truth_path);
    rho.assign(bundle.scene.objects.size(), Eigen::Vector3d::Zero());
    for (size_t o = 0; o < rho.size(); ++o) {
      const auto& m = truth.at("materials").at(bundle.scene.objects[o].name);
      if (m.contains("rd"))
        rho[o] = {m["rd"][0].get<double>(), m["rd"][1].get<double>(), m["rd"][2].get<double>()};
    }
    extent = bundle.scene.Bounds().sizes().maxCoeff();
    exposure_scale = truth.at("render").at("exposure_scale").get<double>();
  }
};

// Area-weighted relative RMS difference of B (all channels) from `reference`.
double RelativeRms(const Mesh& mesh, const std::vector<Eigen::Vector3d>& B,
                   const std::vector<Eigen::Vector3d>& reference);

// A temporary folder, removed with everything in it.
class TempDir {
 public:
  TempDir() {
    std::string pattern = (std::filesystem::temp_directory_path() / "lumiere-bench-XXXXXX").string();
    if (!::mkdtemp(pattern.data())) throw std::runtime_error("cannot make a temporary folder " + pattern);
    path_ = pattern;
  }
  ~TempDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

std::optional<std::filesystem::path> FindOnPath(const std::string& name);

// What a failed child said last: the last non-empty line of its log, and
// the last line before it that names an error (a Python exception under
// Blender's "script failed").
std::string LastLine(const std::filesystem::path& log);

// One child process: its exit, wall time from spawn to exit, and CPU time
// (user + system, all its threads, from wait4).
struct ChildRun {
  bool ok = false;
  std::string failure;  // why not ok
  Timing seconds;
  double peak_mib = 0;  // its largest resident set (ru_maxrss)
};

// This process's environment ("NAME=value" entries).
std::vector<std::string> Environment();

// The environment without the caller's Python: Blender runs its own (as
// fixtures/generate: no PYTHONPATH, PYTHONHOME, PYENV_VERSION), and also no
// virtualenv and no PATH folder of pyenv or a virtualenv, from which the
// Python embedded in Debian's Blender takes its prefix (a test run by
// pyenv's python3 put pyenv's 3.11 first on PATH, and Blender lost numpy).
std::vector<std::string> EnvironmentWithoutPython();

// Runs `program` with `args` in `environment`, stdout and stderr into `log`. Waits in steps of 2 ms (the
// wall time's resolution) and asks `progress` every 50 ms: Ctrl-C kills the
// child and throws "cancelled".
ChildRun RunChild(const std::filesystem::path& program, const std::vector<std::string>& args,
                  std::vector<std::string> environment, const std::filesystem::path& log,
                  const Progress& progress);

// The items, one file each (bench/suite/ITEM.cpp).
// `lumiere serve` under load: preview rates, the overlay, capture to materials, memory.
Section Serve(const BenchSettings& s, const Machine& machine, Steps& steps);
// recover on one photo with its model cut into more triangles.
Section Tessellation(const BenchSettings& s, const Machine& machine, Steps& steps);
// The randomised room family (fixtures/random/): rungs, errors, reliability.
Section Family(const BenchSettings& s, const Machine& machine, Steps& steps);
// Item 1: form-factor error vs time per method on Howell's closed forms.
Section FormFactors(const BenchSettings& s, const Machine& machine, Steps& steps);
// Item 1 on the Cornell box: one form-factor row per method against ray casting's.
Section FormFactorRowsOnCornell(const BenchSettings& s, const Machine& machine, const Cornell& cornell,
                                Steps& steps);
// Item 2: progressive and hierarchical radiosity's error vs time against a converged solve.
Section Radiosity(const BenchSettings& s, const Machine& machine, const Cornell& cornell, Steps& steps);
// Item 5: time vs elements and vs pixels, with the fitted log-log slopes.
Section Scaling(const BenchSettings& s, const Machine& machine, const Cornell& cornell, Steps& steps);
// Item 6: tag detection time vs resolution and decimation.
Section Detection(const BenchSettings& s, const Machine& machine, Steps& steps);
// Item 3: the forward render against Blender Cycles on the same view.
Section ForwardVsCycles(const BenchSettings& s, const Machine& machine, const Cornell& cornell, Steps& steps);
// Item 4: recovery per rung against `recover --budget`.
Section RecoveryBudget(const BenchSettings& s, const Machine& machine, Steps& steps);

}  // namespace lumiere
