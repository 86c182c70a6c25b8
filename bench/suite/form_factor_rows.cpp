#include "bench/suite/common.h"

namespace lumiere {
namespace {

// Item 1 on a real scene: one row of the Cornell box's form-factor matrix
// per method (rays and occluders included), at recover's element size. No
// closed form there: each row is compared with ray casting's at its default
// setting (the L1 difference over the row, and the row sums).
}  // namespace

Section FormFactorRowsOnCornell(const BenchSettings& s, const Machine& machine, const Cornell& cornell,
                                Steps& steps) {
  const Scene& scene = cornell.bundle.scene;
  RadiosityOptions base;
  base.mesh.element_size = cornell.extent / 16;
  const Mesh mesh = BuildMesh(scene, base.mesh);
  const RayCaster occluders(scene);
  const int n = int(mesh.elements.size());
  std::vector<int> receivers;  // 8 rows spread over the mesh (every object's share alike)
  for (int k = 0; k < 8; ++k) receivers.push_back(int((k + 0.5) * n / 8));
  struct Setting {
    std::string method;
    int value;  // visibility samples v (v^2 rays per pair) or hemicube cells
  };
  std::vector<Setting> settings = {{"raycast", 2},  {"raycast", 1},  {"raycast", 4},
                                   {"zbuffer", 32}, {"zbuffer", 64}, {"zbuffer", 128},
                                   {"abuffer", 32}, {"abuffer", 64}, {"abuffer", 128}};
  Table table;
  table.notes = {
      "Cornell box, " + std::to_string(n) + " elements of " + Fmt(1e3 * base.mesh.element_size, "%.1f") +
          " mm; rows of 8 receivers spread over the mesh, one thread (FormFactorRows::Row)",
      "raycast: closed form x the visibility of v^2 Embree rays per pair (default v = 2; near pairs "
      "and emitters at 4^2 receiver points); zbuffer / abuffer: one hemicube of R cells per receiver "
      "(near pairs and emitters: closed form x the hemicube's visibility)",
      "seconds: per row; time_ratio: over ray casting's at v = 2 in this run; l1_vs_raycast: sum over "
      "the 8 rows of |F - F_raycast(v = 2)| / sum of F_raycast; row_sum: mean over the 8 rows of sum_j F_ij"};
  table.columns = {"method",        "samples_or_cells", "seconds", "cpu_seconds", "time_ratio_vs_raycast_2",
                   "l1_vs_raycast", "row_sum"};
  std::vector<std::vector<float>> reference;
  double baseline = 0;
  nlohmann::json rows = nlohmann::json::array();
  std::vector<std::string> lines;
  for (size_t k = 0; k < settings.size(); ++k) {
    steps.Step("form factor rows", k, settings.size());
    RadiosityOptions options = base;
    if (settings[k].method == "raycast") {
      options.visibility_samples = settings[k].value;
    } else {
      options.method =
          settings[k].method == "zbuffer" ? FormFactorMethod::kHemicube : FormFactorMethod::kABuffer;
      options.hemicube_cells = settings[k].value;
    }
    const auto method = MakeFormFactorRows(scene, mesh, options, &occluders);
    std::vector<std::vector<float>> values(receivers.size(), std::vector<float>(n));
    const Timing seconds = TimeIt(
        [&] {
          for (size_t r = 0; r < receivers.size(); ++r) method->Row(receivers[r], values[r].data());
        },
        s.min_seconds);
    const double per_row = seconds.wall / receivers.size(), cpu_per_row = seconds.cpu / receivers.size();
    if (k == 0) reference = values, baseline = per_row;
    double l1 = 0, total = 0, row_sum = 0;
    for (size_t r = 0; r < receivers.size(); ++r)
      for (int j = 0; j < n; ++j) {
        l1 += std::abs(double(values[r][j]) - reference[r][j]);
        total += reference[r][j];
        row_sum += values[r][j] / double(receivers.size());
      }
    table.rows.push_back({settings[k].method, std::to_string(settings[k].value), Fmt(per_row, "%.4e"),
                          Fmt(cpu_per_row, "%.4e"), Fmt(per_row / baseline, "%.3f"), Fmt(l1 / total, "%.3e"),
                          Fmt(row_sum, "%.5f")});
    rows.push_back({{"method", settings[k].method},
                    {"samples_or_cells", settings[k].value},
                    {"seconds_per_row", per_row},
                    {"cpu_seconds_per_row", cpu_per_row},
                    {"time_ratio_vs_raycast_2", per_row / baseline},
                    {"l1_vs_raycast", l1 / total},
                    {"row_sum", row_sum}});
    if (settings[k].value == 2 || settings[k].value == 64)
      lines.push_back(settings[k].method + " " + Fmt(1e3 * per_row, "%.3g") + " ms (x" +
                      Fmt(per_row / baseline, "%.2f") + ", L1 " + Fmt(100 * l1 / total, "%.2f") + "%)");
  }
  Section out;
  out.files = {{"form_factor_rows.csv", table.Text(machine, s.quick)}};
  out.summary = rows;
  std::string line = "form factors  Cornell row (" + std::to_string(n) + " elements): ";
  for (size_t i = 0; i < lines.size(); ++i) line += (i ? ", " : "") + lines[i];
  out.lines.push_back(line);
  return out;
}

}  // namespace lumiere
