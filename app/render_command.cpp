// `lumiere render BUNDLE --materials FILE --out IMAGE.exr`: forward rendering
// of the bundle's view with given materials (materials.json's form).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <iostream>

#include "app/commands.h"
#include "app/output.h"
#include "calib/register_bundle.h"
#include "core/forward.h"
#include "core/hierarchical.h"
#include "core/image_io.h"
#include "core/json_field.h"
#include "core/materials_file.h"
#include "core/raycaster.h"
#include "core/seconds.h"
#include "core/text_file.h"

namespace lumiere {
namespace {

// The camera and pose of an earlier registration.json.
void ReadRegistration(const std::string& path, Camera* camera, Rigid3d* cam_from_world) {
  const nlohmann::json doc = ReadJsonFile(path, path);
  const JsonField top(doc, path);
  const CameraFile parsed = ParseCamera(ToJsonText(top["camera"].value()), path + " (camera)");
  *camera = parsed.camera;
  const JsonField pose = top["cam_from_world"];
  const CameraFile with_pose = ParseCamera(ToJsonText(nlohmann::json{{"width", 1},
                                                                     {"height", 1},
                                                                     {"fx", 1},
                                                                     {"fy", 1},
                                                                     {"cx", 0},
                                                                     {"cy", 0},
                                                                     {"cam_from_world", pose.value()}}),
                                           path + " (cam_from_world)");
  *cam_from_world = *with_pose.cam_from_world;
}

// The same camera at `scale` times its resolution: the image plane keeps its
// field of view, so the focal lengths scale with the width and height, and
// the principal point with the pixel grid (pixel centres at integer
// coordinates: the edge of the image, -0.5, stays where it was). The
// distortion is in normalised coordinates and does not change.
Camera ScaledCamera(const Camera& camera, double scale) {
  Camera out = camera;
  out.width = std::max(1, int(std::lround(camera.width * scale)));
  out.height = std::max(1, int(std::lround(camera.height * scale)));
  const double sx = double(out.width) / camera.width, sy = double(out.height) / camera.height;
  out.fx = camera.fx * sx;
  out.fy = camera.fy * sy;
  out.cx = (camera.cx + 0.5) * sx - 0.5;
  out.cy = (camera.cy + 0.5) * sy - 0.5;
  return out;
}

// Wall time and rays of the command's stages (since the previous mark).
class StageClock {
 public:
  void Mark(const std::string& stage) {
    const auto now = std::chrono::steady_clock::now();
    const uint64_t rays = RayCaster::RaysTraced();
    seconds_[stage] = std::chrono::duration<double>(now - last_).count();
    rays_[stage] = rays - last_rays_;
    last_ = now;
    last_rays_ = rays;
  }
  const nlohmann::json& seconds() const { return seconds_; }
  const nlohmann::json& rays() const { return rays_; }

 private:
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
  uint64_t last_rays_ = RayCaster::RaysTraced();
  nlohmann::json seconds_ = nlohmann::json::object(), rays_ = nlohmann::json::object();
};

// What either method renders: the mesh the pixels see, the radiosity per
// element of it, the view's pixels and the image.
struct Rendered {
  std::unique_ptr<ForwardModel> forward;  // ray casting and the hemicubes
  std::unique_ptr<Mesh> mesh;             // hierarchical radiosity, sampled on this mesh
  std::unique_ptr<SurfaceTracer> tracer;
  PixelGeometry pixels;
  std::vector<Eigen::Vector3d> B;
  Image image;
  nlohmann::json about;  // method-specific fields of the table

  const Mesh& Elements() const { return forward ? forward->system().mesh() : *mesh; }
  const PixelGeometry& Pixels() const { return forward ? forward->pixels() : pixels; }
};

// Hierarchical radiosity (core/hierarchical.h) for the indirect light, then
// the synthetic image as ForwardModel makes it (core/synthetic.h): each
// pixel's direct light from the emitters, and the indirect irradiance
// gathered over the hierarchy's links at each element of a regular mesh
// (HierarchicalRadiosity::GatherIndirect), interpolated over the elements'
// vertices.
Rendered RenderHierarchical(const Scene& scene, const TagSet* tags, const Camera& camera,
                            const Rigid3d& cam_from_world, const ForwardOptions& forward,
                            const HierarchicalOptions& options, const MaterialsForRendering& materials,
                            ProgressLine& line, StageClock& clock) {
  Rendered out;
  const RayCaster occluders(scene);
  const HierarchicalRadiosity solution(scene, materials.rho, options, &occluders, &materials.Ke,
                                       line.Stage("hierarchical radiosity"));
  clock.Mark("hierarchy");
  out.mesh = std::make_unique<Mesh>(BuildMesh(scene, forward.radiosity.mesh));
  out.tracer = std::make_unique<SurfaceTracer>(scene, tags, *out.mesh, forward.synthetic);
  out.pixels = out.tracer->TraceCamera(camera, cam_from_world, line.Stage("pixels"));
  line.Done();
  clock.Mark("pixels");
  const auto indirect = solution.GatherIndirect(*out.mesh, &occluders, options.visibility_samples);
  const auto irradiance = PixelIrradiance(out.pixels, VertexValues(*out.mesh, indirect), materials.Ke);
  out.image = RenderSynthetic(scene, tags, *out.mesh, out.pixels, irradiance, materials.rho, materials.Ke);
  out.B = solution.SampleMesh(*out.mesh, HierarchicalRadiosity::Quantity::kRadiosity);
  const HierarchicalStats& stats = solution.stats();
  out.about = {{"iterations", stats.iterations},
               {"hierarchical",
                {{"epsilon", options.epsilon},
                 {"min_contribution", options.min_contribution},
                 {"min_area_m2", stats.min_area},
                 {"links", stats.links},
                 {"nodes", stats.nodes},
                 {"leaves", stats.leaves},
                 {"iterations", stats.iterations},
                 {"residual", stats.residual}}}};
  return out;
}

}  // namespace

CommandRun AddRenderCommand(CLI::App& app, const std::function<bool()>& interrupted) {
  struct Options {
    std::string bundle, materials, out, registration;
    double element_size = 0;
    double scale = 1;
    std::string method = "raycast";
    int hemicube_cells = 0;
    ForwardOptions forward;
    HierarchicalOptions hierarchical;
    OutputFlags output;
  };
  auto options = std::make_shared<Options>();
  CLI::App* command =
      app.add_subcommand("render", "Render the bundle's view with given materials (radiosity)");
  command->add_option("BUNDLE", options->bundle, "The bundle folder")->required();
  command->add_option("--materials", options->materials, "materials.json (the spec's material output)")
      ->required();
  command
      ->add_option("--out", options->out, "The image to write (linear EXR); a JSON radiance table beside it")
      ->required();
  command->add_option("--registration", options->registration,
                      "Camera and pose from an earlier registration.json (default: camera.json's pose, else "
                      "registration from the tags)");
  command
      ->add_option("--element-size", options->element_size,
                   "Radiosity element size, metres (default: the model's largest extent / 16)")
      ->check(CLI::Range(0.005, 10.0));
  command
      ->add_option("--method", options->method,
                   "Form factors: raycast (closed form + Embree visibility), hemicube (Z-buffer) or abuffer "
                   "(A-buffer hemicube); docs/form_factors.md. Or hierarchical: hierarchical radiosity "
                   "(quadtrees and links refined by BF, docs/forward.md) for the indirect light")
      ->check(CLI::IsMember({"raycast", "hemicube", "abuffer", "hierarchical"}))
      ->capture_default_str();
  command
      ->add_option(
          "--epsilon", options->hierarchical.epsilon,
          "Hierarchical radiosity's BF threshold: a link is refined while its error estimate exceeds "
          "epsilon x the radiosity it carries")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  command
      ->add_option("--scale", options->scale,
                   "Output resolution as a fraction of the camera's (0.5: 256 x 256 for a 512 x 512 camera); "
                   "the intrinsics scale with it, the field of view stays")
      ->check(CLI::Range(0.01, 4.0))
      ->capture_default_str();
  command
      ->add_option(
          "--single-ray-below", options->forward.radiosity.single_ray_below,
          "Ray casting: far pairs whose form factor is under this take one visibility ray instead of "
          "4 (0: off; docs/forward.md)")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  command
      ->add_option(
          "--far-factor", options->forward.radiosity.far_factor,
          "Ray casting: pairs farther apart than this x the larger element's size take the differential "
          "form factor instead of the closed form (0: off, else >= 1; docs/forward.md)")
      ->capture_default_str();
  command
      ->add_option("--emitter-pair-samples", options->forward.radiosity.emitter_pair_samples,
                   "Ray casting: k, k^2 receiver points for the element pairs whose source emits (0: as near "
                   "pairs, 4 x 4; docs/forward.md)")
      ->check(CLI::Range(0, 32))
      ->capture_default_str();
  command
      ->add_option("--emitter-samples", options->forward.synthetic.emitter_samples,
                   "k: k^2 shadow rays from each pixel to each emitter polygon")
      ->check(CLI::Range(1, 16))
      ->capture_default_str();
  command
      ->add_option("--hemicube-cells", options->hemicube_cells,
                   "Hemicube resolution R (R x R top cells, even; default " +
                       std::to_string(RadiosityOptions{}.hemicube_cells) + ")")
      ->check(CLI::Range(2, 4096))
      ->check([](const std::string& value) {
        return std::stoi(value) % 2 ? "hemicube cells must be even, got " + value : std::string();
      });
  AddOutputFlags(command, &options->output,
                 "Print the radiance table (the JSON written beside the image) on stdout, with \"written\"");
  return [options, interrupted] {
    const auto start = std::chrono::steady_clock::now();
    StageClock clock;
    const Bundle bundle = LoadBundle(options->bundle);
    PrintWarnings(options->output, bundle.warnings);
    const MaterialsForRendering materials = ParseMaterials(
        ReadTextFile(options->materials, options->materials), options->materials, bundle.scene);
    Camera camera;
    Rigid3d cam_from_world;
    if (!options->registration.empty()) {
      ReadRegistration(options->registration, &camera, &cam_from_world);
    } else if (bundle.KnownPose() && bundle.camera) {
      camera = bundle.camera->camera;
      cam_from_world = *bundle.KnownPose();
    } else {
      const BundleRegistration reg = RegisterBundle(bundle, {});
      camera = reg.registration.camera;
      cam_from_world = reg.registration.cam_from_world;
    }
    if (options->scale != 1) camera = ScaledCamera(camera, options->scale);
    const bool hierarchical = options->method == "hierarchical";
    if (!hierarchical) options->forward.radiosity.method = ParseFormFactorMethod(options->method);
    if (options->hemicube_cells > 0) options->forward.radiosity.hemicube_cells = options->hemicube_cells;
    options->forward.radiosity.mesh.element_size =
        options->element_size > 0 ? options->element_size : bundle.scene.Bounds().sizes().maxCoeff() / 16;
    ProgressLine line(options->output.quiet, interrupted);
    const TagSet* tags = bundle.tags ? &*bundle.tags : nullptr;
    Rendered rendered;
    clock.Mark("bundle");
    if (hierarchical) {
      rendered = RenderHierarchical(bundle.scene, tags, camera, cam_from_world, options->forward,
                                    options->hierarchical, materials, line, clock);
    } else {
      // ForwardModel's progress runs to 0.5 over the form factors, then over
      // the pixels: the first call past 0.5 splits its time.
      const Progress shown = line.Stage("radiosity");
      std::atomic<bool> form_factors_done{false};  // called from the worker threads
      rendered.forward = std::make_unique<ForwardModel>(
          bundle.scene, tags, camera, cam_from_world, options->forward, [&](double fraction) {
            if (fraction > 0.5 && !form_factors_done.exchange(true)) clock.Mark("form_factors");
            return shown(fraction);
          });
      line.Done();
      clock.Mark("pixels");
      ForwardResult result = rendered.forward->Render(materials.rho, materials.Ke);
      rendered.B = std::move(result.radiosity.B);
      rendered.image = std::move(result.image);
      rendered.about = {{"iterations", result.radiosity.iterations}};
    }
    clock.Mark("render");
    const Mesh& mesh = rendered.Elements();
    // The per-object radiance table: mean radiance over the object's pixels
    // and its area-weighted radiosity / pi over all its elements.
    const auto& g = rendered.Pixels();
    const size_t objects = bundle.scene.objects.size();
    std::vector<Eigen::Vector3d> pixel_sum(objects, Eigen::Vector3d::Zero()),
        element_sum(objects, Eigen::Vector3d::Zero());
    std::vector<size_t> pixel_count(objects, 0);
    std::vector<double> area(objects, 0);
    for (size_t i = 0; i < g.object.size(); ++i)
      if (g.object[i] >= 0 && g.front[i]) {
        for (int c = 0; c < 3; ++c) pixel_sum[g.object[i]][c] += rendered.image.pixels[3 * i + c];
        ++pixel_count[g.object[i]];
      }
    for (size_t e = 0; e < mesh.elements.size(); ++e) {
      const Element& el = mesh.elements[e];
      element_sum[el.object] += el.area * rendered.B[e] / M_PI;
      area[el.object] += el.area;
    }
    nlohmann::json table = nlohmann::json::object();
    for (size_t o = 0; o < objects; ++o) {
      const Eigen::Vector3d seen =
          pixel_count[o] ? Eigen::Vector3d(pixel_sum[o] / double(pixel_count[o])) : Eigen::Vector3d::Zero();
      const Eigen::Vector3d mean =
          area[o] > 0 ? Eigen::Vector3d(element_sum[o] / area[o]) : Eigen::Vector3d::Zero();
      table[bundle.scene.objects[o].name] = {{"pixels", pixel_count[o]},
                                             {"mean_radiance_seen", {seen.x(), seen.y(), seen.z()}},
                                             {"mean_radiance", {mean.x(), mean.y(), mean.z()}}};
    }
    clock.Mark("table");
    WriteImage(options->out, rendered.image);
    clock.Mark("image");
    // Since the command began (the process's own start and the libraries'
    // loading come before it: docs/forward.md).
    const double seconds = SecondsSince(start);
    nlohmann::json info = {{"image", options->out},
                           {"elements", mesh.elements.size()},
                           {"element_size_m", options->forward.radiosity.mesh.element_size},
                           {"method", options->method},
                           {"hemicube_cells", options->forward.radiosity.hemicube_cells},
                           {"seconds", seconds},
                           {"width", camera.width},
                           {"height", camera.height},
                           {"stage_seconds", clock.seconds()},
                           {"stage_rays", clock.rays()},
                           {"objects", table}};
    info.update(rendered.about);
    const std::filesystem::path table_file = std::filesystem::path(options->out).replace_extension(".json");
    WriteFileAtomic(table_file, ToJsonText(info, 1) + "\n");
    if (options->output.json) {
      nlohmann::json doc = info;
      doc["written"] = {options->out, table_file.string()};
      PrintJson(doc);
      return 0;
    }
    if (options->output.quiet) return 0;
    std::cout << "rendered " << options->out << " (" << camera.width << "x" << camera.height << ", "
              << mesh.elements.size() << " elements) in " << seconds << " s\n";
    return 0;
  };
}

}  // namespace lumiere
