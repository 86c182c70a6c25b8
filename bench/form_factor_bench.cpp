// Form-factor methods (docs/form_factors.md): the time of one row of the
// form-factor matrix by each method on the same scene and row (Google
// Benchmark, in lumiere_bench), and, built as lumiere_form_factor_chart
// (LUMIERE_FORM_FACTOR_CHART), a program that writes into a folder
//   aliasing.csv / aliasing.svg  the aliasing goal's error (0.1 x 0.1 square at
//                                distance 1, 100 placements in one top cell)
//                                of the Z-buffer and the A-buffer at 16 to
//                                256 cells;
//   cornell.csv                  each method's relative mean absolute
//                                radiance error against the Cycles reference
//                                on the Cornell fixture (as
//                                tests/forward_vs_cycles_test.cpp measures it)
//                                and its form-factor time.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>
#ifndef LUMIERE_FORM_FACTOR_CHART
#include <benchmark/benchmark.h>
#endif

#ifdef LUMIERE_FORM_FACTOR_CHART
#include "report/chart.h"
#endif
#include "bench/forward_error.h"
#include "core/geometry/raycaster.h"
#include "core/io/bundle.h"
#include "core/io/image_io.h"
#include "core/render/form_factor.h"
#include "core/render/form_factor_rows.h"
#include "core/render/forward.h"
#include "core/render/hemicube.h"
#include "core/render/mesh.h"
#include "core/render/radiosity.h"

namespace {

using lumiere::FormFactorMethod;

struct AliasingError {
  double mean = 0, max = 0;
};

[[maybe_unused]] AliasingError Aliasing(int cells, lumiere::HemicubeBuffer buffer) {
  std::mt19937 random(5);  // the seed of hemicube_test.cpp
  std::uniform_real_distribution<double> within(0.0, 2.0 / cells);
  lumiere::Hemicube hemicube(cells, buffer);
  AliasingError e;
  for (int k = 0; k < 100; ++k) {
    const double cx = within(random), cy = within(random), h = 0.05;
    const std::vector<Eigen::Vector3d> square = {
        {cx - h, cy - h, 1}, {cx - h, cy + h, 1}, {cx + h, cy + h, 1}, {cx + h, cy - h, 1}};
    const double exact = lumiere::PointToPolygonFormFactor({0, 0, 0}, {0, 0, 1}, square);
    double f = 0;
    hemicube.Accumulate({0, 0, 0}, {0, 0, 1}, {{square.data(), 4, 0}}, 1.0, &f);
    const double error = std::abs(f - exact) / exact;
    e.mean += error / 100;
    e.max = std::max(e.max, error);
  }
  return e;
}

std::string Source(const std::string& path) { return std::string(LUMIERE_SOURCE_DIR) + "/" + path; }

// The Cornell fixture's scene and true pose.
struct Cornell {
  lumiere::Bundle bundle = lumiere::LoadBundle(Source("fixtures/cornell/bundle"));
  nlohmann::json truth;
  lumiere::Rigid3d pose;
  Cornell() {
    std::ifstream in(Source("fixtures/cornell/truth.json"));
    truth = nlohmann::json::parse(in);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) pose.R(r, c) = truth["cam_from_world"]["R"][r][c];
      pose.t[r] = truth["cam_from_world"]["t"][r];
    }
  }
  double ElementSize() const { return bundle.scene.Bounds().sizes().maxCoeff() / 16; }  // recover's default
};

const Cornell& TheCornell() {
  static const Cornell cornell;
  return cornell;
}

#ifndef LUMIERE_FORM_FACTOR_CHART
// One row (the middle element's) of the Cornell box's matrix at the default
// element size, per method (0 ray cast, 1 Z-buffer, 2 A-buffer) and hemicube
// resolution (range 1).
void BM_FormFactorRow(benchmark::State& state) {
  const Cornell& cornell = TheCornell();
  lumiere::RadiosityOptions options;
  options.mesh.element_size = cornell.ElementSize();
  options.method = FormFactorMethod(state.range(0));
  options.hemicube_cells = int(state.range(1));
  const lumiere::Mesh mesh = lumiere::BuildMesh(cornell.bundle.scene, options.mesh);
  const lumiere::RayCaster caster(cornell.bundle.scene);
  const auto rows = lumiere::MakeFormFactorRows(cornell.bundle.scene, mesh, options, &caster);
  std::vector<float> row(mesh.elements.size());
  const int i = int(mesh.elements.size() / 2);
  for (auto _ : state) {
    rows->Row(i, row.data());
    benchmark::DoNotOptimize(row.data());
  }
  state.SetLabel(lumiere::MethodName(options.method));
  state.counters["elements"] = double(mesh.elements.size());
}

BENCHMARK(BM_FormFactorRow)
    ->Args({0, 64})
    ->Args({1, 32})
    ->Args({1, 64})
    ->Args({1, 128})
    ->Args({2, 32})
    ->Args({2, 64})
    ->Args({2, 128})
    ->Unit(benchmark::kMillisecond);
#else
// The Cornell comparison of tests/forward_vs_cycles_test.cpp for one method.
struct CornellRun {
  double error = 0, seconds = 0;
  int elements = 0;
};
CornellRun CornellError(FormFactorMethod method, int cells) {
  const Cornell& cornell = TheCornell();
  const lumiere::Bundle& bundle = cornell.bundle;
  const lumiere::Camera& camera = bundle.camera->camera;
  lumiere::ForwardOptions options;
  options.radiosity.mesh.element_size = cornell.ElementSize();
  options.radiosity.method = method;
  options.radiosity.hemicube_cells = cells;
  const lumiere::TagSet* tags = bundle.tags ? &*bundle.tags : nullptr;
  const auto start = std::chrono::steady_clock::now();
  const lumiere::ForwardModel forward(bundle.scene, tags, camera, cornell.pose, options);
  CornellRun run;
  run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  run.elements = forward.system().size();
  std::vector<Eigen::Vector3d> rho(bundle.scene.objects.size(), Eigen::Vector3d::Zero());
  for (size_t o = 0; o < rho.size(); ++o) {
    const auto& m = cornell.truth["materials"][bundle.scene.objects[o].name];
    if (m.contains("rd"))
      rho[o] = {m["rd"][0].get<double>(), m["rd"][1].get<double>(), m["rd"][2].get<double>()};
  }
  const lumiere::ForwardResult result = forward.Render(rho, forward.SceneKe());
  const lumiere::Image reference =
      lumiere::ReadImageRgb(Source("fixtures/cornell/bundle/frames/frame0.exr"), "frame0.exr");
  const double scale = cornell.truth["render"]["exposure_scale"];
  run.error = lumiere::RelativeRadianceError(lumiere::PixelsCounted(bundle.scene, tags, camera, cornell.pose),
                                             result.image, reference, scale);
  return run;
}

// A log-log chart of the mean error against the resolution, both buffers.
void WriteSvg(const std::string& path, const std::vector<int>& cells, const std::vector<AliasingError>& z,
              const std::vector<AliasingError>& a) {
  lumiere::Chart chart;
  chart.title = "Hemicube aliasing: mean |relative error|, 0.1 x 0.1 square at distance 1";
  chart.x_label = "cells across the top face";
  chart.y_label = "mean relative error";
  lumiere::ChartSeries zbuffer, abuffer;
  zbuffer.name = "Z-buffer";
  abuffer.name = "A-buffer (8 x 8)";
  for (size_t k = 0; k < cells.size(); ++k) {
    zbuffer.x.push_back(cells[k]), zbuffer.y.push_back(z[k].mean);
    abuffer.x.push_back(cells[k]), abuffer.y.push_back(a[k].mean);
  }
  chart.series = {zbuffer, abuffer};
  std::ofstream(path) << lumiere::LogLogSvg(chart);
}
#endif

}  // namespace

#ifdef LUMIERE_FORM_FACTOR_CHART
// usage: lumiere_form_factor_chart OUT_DIR [--no-cornell]
int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s OUT_DIR [--no-cornell]\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[1];
  const std::vector<int> cells = {16, 32, 64, 128, 256};
  std::vector<AliasingError> z, a;
  std::ofstream csv(dir + "/aliasing.csv");
  if (!csv) {
    std::fprintf(stderr, "cannot write %s/aliasing.csv (is the folder there?)\n", dir.c_str());
    return 1;
  }
  csv << "cells,zbuffer_mean,zbuffer_max,abuffer_mean,abuffer_max\n";
  for (int c : cells) {
    z.push_back(Aliasing(c, lumiere::HemicubeBuffer::kZBuffer));
    a.push_back(Aliasing(c, lumiere::HemicubeBuffer::kABuffer));
    csv << c << "," << z.back().mean << "," << z.back().max << "," << a.back().mean << "," << a.back().max
        << "\n";
    std::printf("%d cells: Z-buffer %.2f%% mean / %.2f%% max, A-buffer %.2f%% / %.2f%%\n", c,
                100 * z.back().mean, 100 * z.back().max, 100 * a.back().mean, 100 * a.back().max);
  }
  WriteSvg(dir + "/aliasing.svg", cells, z, a);
  if (argc > 2 && std::string(argv[2]) == "--no-cornell") return 0;
  std::ofstream cornell(dir + "/cornell.csv");
  cornell << "method,cells,elements,relative_error,forward_build_s\n";
  const std::vector<std::pair<FormFactorMethod, int>> runs = {{FormFactorMethod::kRayCast, 64},
                                                              {FormFactorMethod::kHemicube, 64},
                                                              {FormFactorMethod::kHemicube, 128},
                                                              {FormFactorMethod::kABuffer, 32},
                                                              {FormFactorMethod::kABuffer, 64}};
  for (const auto& [method, c] : runs) {
    const CornellRun run = CornellError(method, c);
    cornell << lumiere::MethodName(method) << "," << c << "," << run.elements << "," << run.error << ","
            << run.seconds << "\n";
    std::printf("Cornell %s (%d cells): %.2f%% in %.2f s (form factors + pixel geometry, %d elements)\n",
                lumiere::MethodName(method).c_str(), c, 100 * run.error, run.seconds, run.elements);
  }
  return 0;
}
#endif
