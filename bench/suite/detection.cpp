#include "bench/suite/common.h"

namespace lumiere {
namespace {

// ---------------------------------------------------------------- item 6
}  // namespace

Section Detection(const BenchSettings& s, const Machine& machine, Steps& steps) {
  const std::filesystem::path photo_path = s.fixtures / "room_diffuse/bundle/frames/frame0.png";
  const GreyImage photo = ReadGreyImage(photo_path, photo_path.string());
  const cv::Mat native(photo.height, photo.width, CV_8UC1, const_cast<uint8_t*>(photo.pixels.data()));
  const std::vector<double> scales =
      s.quick ? std::vector<double>{0.5, 1, 2} : std::vector<double>{0.5, 0.75, 1, 1.5, 2, 3};
  const std::vector<double> decimations = {1, 2, 4};
  Table table;
  table.notes = {"the diffuse room's photo (fixtures/room_diffuse frame0.png, " +
                     std::to_string(photo.width) + "x" + std::to_string(photo.height) +
                     ", four tags of 30-45 px) resized by OpenCV (area down, "
                     "bilinear up); lumiere's TagDetector (libapriltag tag36h11), one thread",
                 "time_ratio: seconds over decimation 1's at the same resolution in this run"};
  table.columns = {"scale",      "width",   "height",     "pixels",
                   "decimation", "seconds", "tags_found", "time_ratio_vs_dec1",
                   "cpu_seconds"};
  std::vector<ChartSeries> series;
  for (double d : decimations) series.push_back({"decimation " + Fmt(d, "%g"), {}, {}, true, true});
  nlohmann::json rows = nlohmann::json::array();
  std::vector<std::string> lines;
  size_t step = 0;
  for (double scale : scales) {
    cv::Mat resized;
    cv::resize(native, resized, cv::Size(), scale, scale, scale < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
    GreyImage image;
    image.width = resized.cols, image.height = resized.rows;
    image.pixels.assign(resized.data, resized.data + size_t(resized.cols) * resized.rows);
    double dec1 = 0;
    for (size_t k = 0; k < decimations.size(); ++k) {
      steps.Step("detection", step++, scales.size() * decimations.size());
      TagDetectorOptions options;
      options.decimate = decimations[k];
      const TagDetector detector(options);
      size_t found = 0;
      const Timing seconds = TimeIt([&] { found = detector.Detect(image).size(); }, s.min_seconds);
      if (k == 0) dec1 = seconds;
      const double pixels = double(image.width) * image.height;
      table.rows.push_back({Fmt(scale, "%g"), std::to_string(image.width), std::to_string(image.height),
                            Fmt(pixels, "%.0f"), Fmt(decimations[k], "%g"), Fmt(seconds, "%.4e"),
                            std::to_string(found), Fmt(seconds / dec1, "%.3f"), Fmt(seconds.cpu, "%.4e")});
      rows.push_back({{"width", image.width},
                      {"height", image.height},
                      {"decimation", decimations[k]},
                      {"seconds", seconds.wall},
                      {"cpu_seconds", seconds.cpu},
                      {"tags_found", found}});
      series[k].x.push_back(pixels), series[k].y.push_back(seconds);
      if (scale == 1)
        lines.push_back("decimation " + Fmt(decimations[k], "%g") + " " + Fmt(1e3 * seconds, "%.3g") +
                        " ms (" + std::to_string(found) + " tags)");
    }
  }
  std::string slopes;
  for (const ChartSeries& c : series)
    slopes += (slopes.empty() ? "" : ", ") + c.name + " " + Fmt(FitPowerLaw(c.x, c.y).slope, "%.3f");
  table.notes.push_back("fitted slopes of log10 seconds on log10 pixels: " + slopes);
  Chart chart;
  chart.title = "Tag detection: time vs resolution and decimation";
  chart.x_label = "pixels";
  chart.y_label = "seconds per image";
  chart.notes = {"tags found per run in detection.csv; dashed: the fitted power law", machine.Line()};
  chart.series = series;

  Section out;
  out.files = {{"detection.csv", table.Text(machine, s.quick)}, {"detection.svg", LogLogSvg(chart)}};
  out.summary = rows;
  std::string line =
      "detection     " + std::to_string(photo.width) + "x" + std::to_string(photo.height) + ": ";
  for (size_t i = 0; i < lines.size(); ++i) line += (i ? ", " : "") + lines[i];
  out.lines.push_back(line);
  return out;
}

}  // namespace lumiere
