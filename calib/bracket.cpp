#include "calib/bracket.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "core/base/error.h"
#include "core/io/image_io.h"

namespace lumiere {

namespace {

std::string Shown(const Bundle& b, const std::string& name) {
  std::string r = b.root.string();
  while (r.size() > 1 && r.back() == '/') r.pop_back();
  r.append("/").append(name);
  return r;
}

std::string FrameField(size_t i, const std::string& field) {
  std::string path = "frames[";
  path.append(std::to_string(i)).append("].").append(field);
  return AtField(path);
}

}  // namespace

BundleBracket LoadBracket(const Bundle& bundle, const std::vector<int>& shots) {
  const std::string frames_json = Shown(bundle, "frames.json");
  BundleBracket out;
  // Shot id -> chosen frame, in the order shots first appear.
  std::vector<int> order;
  std::map<int, size_t> chosen;
  std::map<int, size_t> float_only;
  for (size_t i = 0; i < bundle.frames.size(); ++i) {
    const Frame& f = bundle.frames[i];
    if (!shots.empty() && std::find(shots.begin(), shots.end(), f.shot) == shots.end()) continue;
    if (f.header.is_float) {
      float_only.emplace(f.shot, i);
      continue;
    }
    auto it = chosen.find(f.shot);
    if (it == chosen.end()) {
      order.push_back(f.shot);
      chosen[f.shot] = i;
    } else if (f.header.bits > bundle.frames[it->second].header.bits) {
      it->second = i;
    }
  }
  for (int s : shots)
    if (!chosen.count(s))
      throw InputError(frames_json, AtField("frames"),
                       "no frame with integer codes has shot " + std::to_string(s) +
                           (float_only.count(s) ? " (only a float frame, which carries no codes)" : ""));
  for (const auto& [shot, i] : float_only)
    if (!chosen.count(shot))
      out.warnings.push_back(
          {frames_json, FrameField(i, "file"),
           "'" + bundle.frames[i].file + "' is a float frame: no codes, left out of the bracket"});
  if (order.size() < 2) {
    std::string found = order.empty() ? "none"
                                      : "only shot " + std::to_string(order[0]) + " (" +
                                            bundle.frames[chosen[order[0]]].file + ")";
    throw InputError(
        frames_json, AtField("frames"),
        "a bracket needs at least 2 shots (frames with different 'shot' ids) with integer codes; found " +
            found);
  }
  std::vector<double> scales;
  for (int shot : order) {
    const size_t i = chosen[shot];
    const Frame& f = bundle.frames[i];
    if (!f.exposure_time_s)
      throw InputError(frames_json, FrameField(i, "exposure_time_s"),
                       "missing: every frame of a bracket needs its exposure time (seconds) to be merged or "
                       "to recover the response");
    if (f.header.bits != 8)
      throw InputError(frames_json, FrameField(i, "file"),
                       "'" + f.file + "' has " + std::to_string(f.header.bits) +
                           "-bit codes; response recovery reads 8-bit frames");
    ImageHeader header;
    const Image image = ReadImageRgb(f.path, Shown(bundle, f.file), &header);
    Exposure e;
    e.relative_exposure = *f.exposure_time_s * f.analog_gain.value_or(1.0);
    e.codes.resize(image.pixels.size());
    for (size_t k = 0; k < image.pixels.size(); ++k)
      e.codes[k] = uint16_t(std::lround(image.pixels[k] * 255.0));
    out.bracket.width = image.width, out.bracket.height = image.height;
    out.bracket.exposures.push_back(std::move(e));
    out.frames.push_back(i);
    if (f.exposure_scale)
      scales.push_back(*f.exposure_scale / out.bracket.exposures.back().relative_exposure);
  }
  bool differ = false;
  for (const Exposure& e : out.bracket.exposures)
    differ |= std::abs(e.relative_exposure / out.bracket.exposures[0].relative_exposure - 1) > 1e-6;
  if (!differ)
    throw InputError(frames_json, FrameField(out.frames[0], "exposure_time_s"),
                     "every frame of the bracket has the same exposure_time_s x analog_gain: a bracket needs "
                     "different exposures");
  if (!scales.empty()) {
    std::vector<double> sorted = scales;
    std::sort(sorted.begin(), sorted.end());
    const double k = sorted[sorted.size() / 2];
    out.scale_per_exposure = k;
    double worst = 0;
    for (double s : scales) worst = std::max(worst, std::abs(s / k - 1));
    if (worst > 0.01)
      out.warnings.push_back(
          {frames_json, AtField("frames"),
           "the frames' exposure_scale do not follow exposure_time_s x analog_gain (off by up to " +
               std::to_string(int(std::round(100 * worst))) + "%); the median ratio is used"});
  }
  return out;
}

std::optional<RadianceImage> MergedRadiance(const Bundle& bundle, nlohmann::json* description) {
  std::set<int> shots;
  for (const Frame& f : bundle.frames) {
    shots.insert(f.shot);
    if (!f.header.is_float && (!f.exposure_time_s || f.black_level || f.flat_field)) return std::nullopt;
  }
  if (shots.size() < 2) return std::nullopt;
  BundleBracket b;
  try {
    b = LoadBracket(bundle);
  } catch (const InputError&) {
    return std::nullopt;  // not a bracket lumiere can merge: one frame is used, as before
  }
  const Response& response = *bundle.frames[b.frames[0]].response;
  for (size_t i : b.frames)
    if (bundle.frames[i].response->Name() != response.Name()) return std::nullopt;
  RecoveredResponse table;  // the frames' response as a table, with the default masks
  const int top = (1 << table.bits) - 1;
  for (int z = 0; z <= top; ++z)
    if (response.Saturated(double(z) / top)) {
      table.saturation_code = std::min(table.saturation_code, z);
      break;
    }
  for (int c = 0; c < 3; ++c)
    for (int z = 0; z <= top; ++z)
      table.log_linear[c].push_back(std::log(std::max(response.ToLinear(double(z) / top, c), 1e-9)));
  const MergedBracket merged = MergeBracket(b.bracket, table);
  RadianceImage out;
  out.radiance = merged.radiance;
  out.saturated = merged.saturated;
  out.scale_known = b.scale_per_exposure.has_value();
  if (out.scale_known)
    for (float& v : out.radiance.pixels) v = float(v / *b.scale_per_exposure);
  MaskUnusable(0.0, &out);
  nlohmann::json files = nlohmann::json::array();
  for (size_t i : b.frames) files.push_back(bundle.frames[i].file);
  *description = {{"shots", b.frames.size()},
                  {"frames", files},
                  {"response", response.Name()},
                  {"saturated_in_every_shot", merged.saturated_pixels}};
  return out;
}

}  // namespace lumiere
