// The report from a small materials.json: its tables, charts and verdicts,
// written atomically as one self-contained HTML page.
#include "report/report.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "core/base/text_file.h"

namespace lumiere {
namespace {

namespace fs = std::filesystem;

ReportInput SmallReport() {
  ReportInput in;
  in.bundle = "fixtures/x/bundle";
  in.materials = nlohmann::json::parse(R"({
    "lumiere": {"version": "0.1.0"},
    "objects": {
      "floor": {"model": "diffuse", "rd": [0.5, 0.4, 0.3], "rd_stderr": [0.001, 0.001, 0.001],
                "pixels": 1200, "reliable": true, "error": 0.02, "threshold": 0.05,
                "rungs": [{"model": "diffuse", "error": 0.02}]},
      "panel <A>": {"model": "isotropic", "rd": [0.2, 0.2, 0.2], "rs": [0.1, 0.1, 0.1], "alpha": 0.1,
                    "pixels": 800, "reliable": false, "why": "a reason & more", "error": 0.03,
                    "threshold": 0.05, "rungs": [{"model": "diffuse", "error": 0.3},
                                                 {"model": "isotropic", "error": 0.03, "threshold": 0.05}]}
    }})");
  in.registration = nlohmann::json::parse(R"({"rms_px": 0.21, "reliable": true, "tags": [
    {"id": 0, "used": true, "rms_px": 0.1}, {"id": 3, "used": false, "why": "too small in the photo"}]})");
  in.stages = {{"register", "register (detect, pose)", 0.5, 0}, {"recovery", "recovery", 1.5, 1000}};
  in.error_per_iteration = {0.3, 0.1, 0.05};
  in.round_start = {0};
  in.final_error = 0.05;
  in.difference_range = 0.1;
  return in;
}

TEST(Report, ShowsEveryObjectItsVerdictAndTheCharts) {
  const fs::path path =
      fs::temp_directory_path() / ("lumiere-report-test-" + std::to_string(getpid()) + ".html");
  WriteReport(path, SmallReport());
  const std::string html = ReadTextFile(path, path.string());
  fs::remove(path);
  EXPECT_NE(html.find("<html"), std::string::npos);
  EXPECT_NE(html.find("floor"), std::string::npos);
  // Names and reasons are escaped.
  EXPECT_NE(html.find("panel &lt;A&gt;"), std::string::npos);
  EXPECT_EQ(html.find("panel <A>"), std::string::npos);
  EXPECT_NE(html.find("a reason &amp; more"), std::string::npos);
  // The ladder chart of the object that climbed, and the convergence chart.
  EXPECT_NE(html.find("The ladder"), std::string::npos);
  EXPECT_NE(html.find("<svg"), std::string::npos);
  EXPECT_NE(html.find("register (detect, pose)"), std::string::npos);
  // The registration and every tag, used or not, with the reason.
  EXPECT_NE(html.find("RMS 0.210 px"), std::string::npos);
  EXPECT_NE(html.find("too small in the photo"), std::string::npos);
}

// A Ward fit Ceres could not finish has no error (materials.json writes
// null): the report is still written, that rung's bar marked "-".
TEST(Report, ARungWithoutAnErrorIsDrawnNotFatal) {
  ReportInput in = SmallReport();
  in.materials["objects"]["panel <A>"]["rungs"].push_back(
      {{"model", "anisotropic"}, {"error", nullptr}, {"threshold", nullptr}});
  const fs::path path =
      fs::temp_directory_path() / ("lumiere-report-null-" + std::to_string(getpid()) + ".html");
  WriteReport(path, in);
  const std::string html = ReadTextFile(path, path.string());
  fs::remove(path);
  EXPECT_NE(html.find("anisotropic"), std::string::npos);
  EXPECT_NE(html.find(">-</text>"), std::string::npos);
}

}  // namespace
}  // namespace lumiere
