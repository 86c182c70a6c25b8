// `lumiere info BUNDLE [--json]`: validates a capture bundle and summarises it.
#include <cstdio>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "app/commands.h"
#include "cli/output.h"
#include "core/base/json_field.h"
#include "core/io/bundle.h"

namespace lumiere {
namespace {

nlohmann::json Vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

nlohmann::json Summarise(const Bundle& b) {
  using nlohmann::json;
  json out;
  out["bundle"] = b.root.string();
  out["bundle_version"] = b.bundle_version;
  const Eigen::AlignedBox3d box = b.scene.Bounds();
  json objects = json::array();
  json emitters = json::array();
  double total_area = 0;
  for (const Object& o : b.scene.objects) {
    json obj = {{"name", o.name},
                {"polygons", o.polygons.size()},
                {"triangles", o.triangles.size()},
                {"area_m2", o.Area()},
                {"emits", b.scene.ObjectEmits(o)}};
    total_area += o.Area();
    objects.push_back(obj);
    if (!b.scene.ObjectEmits(o)) continue;
    double emitting_area = 0;
    const Material* material = nullptr;
    for (const Polygon& p : o.polygons)
      if (b.scene.PolygonEmits(p)) emitting_area += p.area, material = b.scene.MaterialOf(p);
    json e = {{"object", o.name}, {"material", material->name}, {"area_m2", emitting_area}};
    e["Ke"] = material->ke_unknown ? json(nullptr) : Vec(material->Ke);
    e["Ke_unknown"] = material->ke_unknown;
    emitters.push_back(e);
  }
  out["scene"] = {{"objects", objects},
                  {"object_count", b.scene.objects.size()},
                  {"triangles", b.scene.TriangleCount()},
                  {"area_m2", total_area},
                  {"bounds_min", Vec(box.min())},
                  {"bounds_max", Vec(box.max())},
                  {"emitters", emitters}};
  if (!b.groups.empty()) out["groups"] = b.groups;
  if (b.tags) {
    json tags = json::array();
    for (const Tag& t : b.tags->tags)
      tags.push_back(
          {{"id", t.id}, {"size_m", t.size}, {"centre", Vec(t.Centre())}, {"normal", Vec(t.Normal())}});
    out["tags"] = {{"family", b.tags->family}, {"tags", tags}};
    if (b.tags->paper_albedo)
      out["tags"]["paper_albedo"] = {{"white", b.tags->paper_albedo->white},
                                     {"black", b.tags->paper_albedo->black}};
  } else {
    out["tags"] = nullptr;
  }
  if (b.camera) {
    const Camera& c = b.camera->camera;
    out["camera"] = {{"width", c.width},
                     {"height", c.height},
                     {"fx", c.fx},
                     {"fy", c.fy},
                     {"cx", c.cx},
                     {"cy", c.cy},
                     {"distortion", c.distortion},
                     {"fov_x_deg", c.FieldOfViewXDegrees()},
                     {"fov_y_deg", c.FieldOfViewYDegrees()}};
  } else {
    out["camera"] = nullptr;  // intrinsics to be calibrated or estimated
  }
  if (auto pose = b.KnownPose()) {
    json R = json::array();
    for (int r = 0; r < 3; ++r) R.push_back({pose->R(r, 0), pose->R(r, 1), pose->R(r, 2)});
    out["known_pose"] = {{"cam_from_world", {{"R", R}, {"t", Vec(pose->t)}}},
                         {"camera_centre_world", Vec(pose->SourceOriginInTarget())}};
  } else {
    out["known_pose"] = nullptr;
  }
  json frames = json::array();
  std::set<int> shots;
  for (const Frame& f : b.frames) {
    json j = {{"file", f.file},
              {"width", f.header.width},
              {"height", f.header.height},
              {"channels", f.header.channels},
              {"bits", f.header.bits},
              {"float", f.header.is_float},
              {"format", f.header.format},
              {"response", f.response->Name()},
              {"shot", f.shot}};
    j["exposure_scale"] = f.exposure_scale ? json(*f.exposure_scale) : json(nullptr);
    if (f.exposure_time_s) j["exposure_time_s"] = *f.exposure_time_s;
    if (f.analog_gain) j["analog_gain"] = *f.analog_gain;
    if (f.timestamp) j["timestamp"] = *f.timestamp;
    if (f.device) j["device"] = *f.device;
    frames.push_back(j);
    shots.insert(f.shot);
  }
  out["frames"] = frames;
  out["shots"] = shots.size();
  out["render_only"] = b.RenderOnly();
  json warnings = json::array();
  for (const Warning& w : b.warnings) warnings.push_back(w.ToString());
  out["warnings"] = warnings;
  return out;
}

std::string Fixed(double v, int digits = 3) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

std::string Triple(const nlohmann::json& v, int digits = 3) {
  return "(" + Fixed(v[0], digits) + ", " + Fixed(v[1], digits) + ", " + Fixed(v[2], digits) + ")";
}

void PrintText(const nlohmann::json& s, std::ostream& out) {
  out << "bundle  " << s["bundle"].get<std::string>() << "  (bundle_version " << s["bundle_version"] << ")\n";
  const auto& scene = s["scene"];
  out << "\nscene   " << scene["object_count"] << " objects, " << scene["triangles"] << " triangles, "
      << Fixed(scene["area_m2"]) << " m^2; bounds " << Triple(scene["bounds_min"]) << " to "
      << Triple(scene["bounds_max"]) << " m\n";
  out << "  " << std::left << std::setw(24) << "object" << std::right << std::setw(10) << "polygons"
      << std::setw(11) << "triangles" << std::setw(12) << "area m^2"
      << "\n";
  for (const auto& o : scene["objects"])
    out << "  " << std::left << std::setw(24) << o["name"].get<std::string>() << std::right << std::setw(10)
        << o["polygons"].get<size_t>() << std::setw(11) << o["triangles"].get<size_t>() << std::setw(12)
        << Fixed(o["area_m2"], 4) << (o["emits"].get<bool>() ? "  emits" : "") << "\n";
  out << "\nemitters " << scene["emitters"].size() << "\n";
  for (const auto& e : scene["emitters"])
    out << "  " << e["object"].get<std::string>() << ": material " << e["material"].get<std::string>()
        << ", Ke "
        << (e["Ke_unknown"].get<bool>() ? std::string("unknown (to be estimated)") : Triple(e["Ke"], 2))
        << ", " << Fixed(e["area_m2"], 4) << " m^2\n";
  if (s.contains("groups")) {
    out << "\ngroups  " << s["groups"].size() << "\n";
    for (const auto& [name, members] : s["groups"].items()) {
      out << "  " << name << ":";
      for (const auto& m : members) out << " " << m.get<std::string>();
      out << "\n";
    }
  }
  out << "\ntags    ";
  if (s["tags"].is_null()) {
    out << "none (no tags.json)\n";
  } else {
    const auto& t = s["tags"];
    out << t["tags"].size() << " of family " << t["family"].get<std::string>();
    if (t.contains("paper_albedo"))
      out << ", paper albedo white " << t["paper_albedo"]["white"] << " black " << t["paper_albedo"]["black"];
    out << "\n";
    for (const auto& tag : t["tags"])
      out << "  id " << tag["id"] << ": " << Fixed(tag["size_m"], 4) << " m, centre " << Triple(tag["centre"])
          << ", facing " << Triple(tag["normal"], 2) << "\n";
  }
  out << "\ncamera  ";
  if (s["camera"].is_null()) {
    out << "no camera.json: intrinsics will be calibrated or estimated\n";
  } else {
    const auto& c = s["camera"];
    out << c["width"] << "x" << c["height"] << ", fx " << Fixed(c["fx"], 2) << " fy " << Fixed(c["fy"], 2)
        << ", centre (" << Fixed(c["cx"], 2) << ", " << Fixed(c["cy"], 2) << "), field of view "
        << Fixed(c["fov_x_deg"], 1) << " x " << Fixed(c["fov_y_deg"], 1) << " deg, distortion [";
    for (size_t i = 0; i < 5; ++i) out << (i ? ", " : "") << c["distortion"][i].get<double>();
    out << "]\n";
  }
  out << "pose    ";
  if (s["known_pose"].is_null())
    out << "unknown: to be registered from the tags\n";
  else
    out << "known (camera.json cam_from_world), camera at " << Triple(s["known_pose"]["camera_centre_world"])
        << " m\n";
  out << "\nframes  " << s["frames"].size() << " in " << s["shots"] << " shot(s)"
      << (s["render_only"].get<bool>() ? " (render-only bundle)" : "") << "\n";
  for (const auto& f : s["frames"]) {
    out << "  " << f["file"].get<std::string>() << ": " << f["width"] << "x" << f["height"] << ", "
        << f["channels"] << " ch, "
        << (f["float"].get<bool>() ? "float" : std::to_string(f["bits"].get<int>()) + "-bit") << " "
        << f["format"].get<std::string>() << ", response " << f["response"].get<std::string>()
        << ", exposure_scale "
        << (f["exposure_scale"].is_null() ? std::string("unknown") : Fixed(f["exposure_scale"], 4))
        << ", shot " << f["shot"];
    if (f.contains("exposure_time_s")) out << ", " << f["exposure_time_s"].get<double>() << " s";
    if (f.contains("analog_gain")) out << ", gain " << f["analog_gain"].get<double>();
    out << "\n";
  }
  out << "\nwarnings " << s["warnings"].size() << "\n";
}

}  // namespace

CommandRun AddInfoCommand(CLI::App& app) {
  struct Options {
    std::string bundle;
    OutputFlags output;
  };
  auto options = std::make_shared<Options>();
  CLI::App* command = app.add_subcommand("info", "Validate a capture bundle and summarise it");
  command->add_option("BUNDLE", options->bundle, "The bundle folder")->required();
  AddOutputFlags(command, &options->output, "Print the summary as JSON on stdout");
  return [options] {
    const Bundle bundle = LoadBundle(options->bundle);
    PrintWarnings(options->output, bundle.warnings);
    const nlohmann::json summary = Summarise(bundle);
    if (options->output.json)
      PrintJson(summary);
    else if (!options->output.quiet)
      PrintText(summary, std::cout);
    return 0;
  };
}

}  // namespace lumiere
