#include "pipeline/render.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>

#include "calib/register_bundle.h"
#include "core/base/json_field.h"
#include "core/base/output_folder.h"
#include "core/base/seconds.h"
#include "core/base/text_file.h"
#include "core/geometry/raycaster.h"
#include "core/io/image_io.h"
#include "core/io/materials_file.h"
#include "core/render/index_map.h"
#include "pipeline/stopwatch.h"

namespace lumiere {
namespace {

// The stages' seconds and rays, as render's table states them: {key: value}.
nlohmann::json StageSeconds(const Stopwatch& watch) {
  nlohmann::json out = nlohmann::json::object();
  for (const ReportStage& stage : watch.stages()) out[stage.key] = stage.seconds;
  return out;
}
nlohmann::json StageRays(const Stopwatch& watch) {
  nlohmann::json out = nlohmann::json::object();
  for (const ReportStage& stage : watch.stages()) out[stage.key] = stage.rays;
  return out;
}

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

// Hierarchical radiosity (core/render/hierarchical.h) for the indirect light, then
// the synthetic image as ForwardModel makes it (core/render/synthetic.h): each
// pixel's direct light from the emitters, and the indirect irradiance
// gathered over the hierarchy's links at each element of a regular mesh
// (HierarchicalRadiosity::GatherIndirect), interpolated over the elements'
// vertices.
Rendered RenderHierarchical(const Scene& scene, const TagSet* tags, const Camera& camera,
                            const Rigid3d& cam_from_world, const ForwardOptions& forward,
                            const HierarchicalOptions& options, const MaterialsForRendering& materials,
                            ProgressSink& line, Stopwatch& clock) {
  Rendered out;
  const RayCaster occluders(scene);
  const HierarchicalRadiosity solution(scene, materials.rho, options, &occluders, &materials.Ke,
                                       line.Stage("hierarchical radiosity"));
  clock.Lap("hierarchy", "hierarchy");
  // Sampled polygon by polygon (HierarchicalRadiosity::LeafAt): no clusters.
  MeshOptions sampled = forward.radiosity.mesh;
  sampled.cluster = false;
  out.mesh = std::make_unique<Mesh>(BuildMesh(scene, sampled));
  out.tracer = std::make_unique<SurfaceTracer>(scene, tags, *out.mesh, forward.synthetic);
  out.pixels = out.tracer->TraceCamera(camera, cam_from_world, line.Stage("pixels"));
  line.Done();
  clock.Lap("pixels", "pixels");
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

// Per object, the pixels of `g` (the view's pixel geometry) that see it from behind.
template <class PixelGeometry>
std::vector<size_t> SeenFromBehind(const PixelGeometry& g, size_t objects) {
  std::vector<size_t> behind(objects, 0);
  for (size_t i = 0; i < g.object.size(); ++i)
    if (g.object[i] >= 0 && size_t(g.object[i]) < objects && !g.front[i]) ++behind[g.object[i]];
  return behind;
}

// The per-object radiance table: mean radiance over the object's pixels
// (`g`: the view's pixel geometry) and its area-weighted radiosity / pi over
// all its elements.
template <class PixelGeometry, class Radiosities>
nlohmann::json ObjectTable(const Scene& scene, const Mesh& mesh, const Radiosities& B, const PixelGeometry& g,
                           const Image& image) {
  const size_t objects = scene.objects.size();
  std::vector<Eigen::Vector3d> pixel_sum(objects, Eigen::Vector3d::Zero()),
      element_sum(objects, Eigen::Vector3d::Zero());
  std::vector<size_t> pixel_count(objects, 0);
  std::vector<double> area(objects, 0);
  for (size_t i = 0; i < g.object.size(); ++i)
    if (g.object[i] >= 0 && g.front[i]) {
      for (int c = 0; c < 3; ++c) pixel_sum[g.object[i]][c] += image.pixels[3 * i + c];
      ++pixel_count[g.object[i]];
    }
  for (size_t e = 0; e < mesh.elements.size(); ++e) {
    const Element& el = mesh.elements[e];
    element_sum[el.object] += el.area * B[e] / M_PI;
    area[el.object] += el.area;
  }
  nlohmann::json table = nlohmann::json::object();
  for (size_t o = 0; o < objects; ++o) {
    const Eigen::Vector3d seen =
        pixel_count[o] ? Eigen::Vector3d(pixel_sum[o] / double(pixel_count[o])) : Eigen::Vector3d::Zero();
    const Eigen::Vector3d mean =
        area[o] > 0 ? Eigen::Vector3d(element_sum[o] / area[o]) : Eigen::Vector3d::Zero();
    table[scene.objects[o].name] = {{"pixels", pixel_count[o]},
                                    {"mean_radiance_seen", {seen.x(), seen.y(), seen.z()}},
                                    {"mean_radiance", {mean.x(), mean.y(), mean.z()}}};
  }
  return table;
}

}  // namespace

RenderResult Render(RenderRequest request, ProgressSink& sink, const CancelToken& cancel) {
  CancellableProgress line(sink, cancel);
  const auto start = std::chrono::steady_clock::now();
  Stopwatch clock;
  request.forward.radiosity.max_memory_gib = request.hierarchical.max_memory_gib = request.max_memory_gib;
  CheckOptions("options", [&] {
    request.forward.Check();
    request.hierarchical.Check();
  });
  const std::vector<std::filesystem::path> inputs = {request.bundle, request.materials, request.registration};
  request.out = CheckOutputFile("--out", request.out, inputs).string();
  CheckOutputFile("--out", std::filesystem::path(request.out).replace_extension(".json"),
                  inputs);  // its table
  line.Begin("load bundle");
  const Bundle bundle = LoadBundle(request.bundle);
  for (const Warning& w : bundle.warnings) line.Warn(w);
  RenderResult result;
  const MaterialsForRendering materials =
      ParseMaterials(ReadTextFile(request.materials, request.materials), request.materials, bundle.scene);
  Camera camera;
  Rigid3d cam_from_world;
  if (!request.registration.empty()) {
    const Registration registration = ReadRegistration(request.registration, request.registration);
    camera = registration.camera;
    cam_from_world = registration.cam_from_world;
    if (auto why = ImplausiblePose(bundle.scene, cam_from_world))
      throw InputError(request.registration, "field 'cam_from_world.t'", *why);
  } else if (bundle.KnownPose() && bundle.camera) {
    camera = bundle.camera->camera;
    cam_from_world = *bundle.KnownPose();
  } else {
    const BundleRegistration reg = RegisterBundle(bundle, {});
    camera = reg.registration.camera;
    cam_from_world = reg.registration.cam_from_world;
  }
  if (request.scale != 1) camera = ScaledCamera(camera, request.scale);
  const bool hierarchical = request.method == "hierarchical";
  if (!hierarchical) request.forward.radiosity.method = ParseFormFactorMethod(request.method);
  if (request.hemicube_cells > 0) request.forward.radiosity.hemicube_cells = request.hemicube_cells;
  request.forward.radiosity.mesh.element_size =
      request.element_size > 0 ? request.element_size : bundle.scene.Bounds().sizes().maxCoeff() / 16;
  const TagSet* tags = bundle.tags ? &*bundle.tags : nullptr;
  Rendered rendered;
  clock.Lap("bundle", "bundle");
  if (hierarchical) {
    rendered = RenderHierarchical(bundle.scene, tags, camera, cam_from_world, request.forward,
                                  request.hierarchical, materials, line, clock);
  } else {
    // ForwardModel's progress runs to 0.5 over the form factors, then over
    // the pixels: the first call past 0.5 splits its time.
    const Progress shown = line.Stage("radiosity");
    std::atomic<bool> form_factors_done{false};  // called from the worker threads
    rendered.forward = std::make_unique<ForwardModel>(
        bundle.scene, tags, camera, cam_from_world, request.forward, [&](double fraction) {
          if (fraction > 0.5 && !form_factors_done.exchange(true)) clock.Lap("form_factors", "form_factors");
          return shown(fraction);
        });
    line.Done();
    clock.Lap("pixels", "pixels");
    ForwardResult forward = rendered.forward->Render(materials.rho, materials.Ke);
    rendered.B = std::move(forward.radiosity.B);
    rendered.image = std::move(forward.image);
    rendered.about = {{"iterations", forward.radiosity.iterations}};
  }
  clock.Lap("render", "render");
  const Mesh& mesh = rendered.Elements();
  const auto& g = rendered.Pixels();
  for (const Warning& w : BackFaceWarnings(bundle.scene, SeenFromBehind(g, bundle.scene.objects.size()),
                                           request.bundle + "/" + bundle.scene_file))
    line.Warn(w);
  const nlohmann::json table = ObjectTable(bundle.scene, mesh, rendered.B, g, rendered.image);
  clock.Lap("table", "table");
  WriteImage(
      request.out, rendered.image, false,
      LumiereMetadata("the scene rendered with the given materials from the bundle's camera (R G B)",
                      "radiance in the bundle's unit (that of Ke in scene.mtl; W sr^-1 m^-2 where Ke is)"));
  clock.Lap("image", "image");
  // Since the command began (the process's own start and the libraries'
  // loading come before it: docs/forward.md).
  const double seconds = SecondsSince(start);
  nlohmann::json info = {{"image", request.out},
                         {"elements", mesh.elements.size()},
                         {"element_size_m", request.forward.radiosity.mesh.element_size},
                         {"method", request.method},
                         {"hemicube_cells", request.forward.radiosity.hemicube_cells},
                         {"seconds", seconds},
                         {"width", camera.width},
                         {"height", camera.height},
                         {"stage_seconds", StageSeconds(clock)},
                         {"stage_rays", StageRays(clock)},
                         {"objects", table}};
  info.update(rendered.about);
  const std::filesystem::path table_file = std::filesystem::path(request.out).replace_extension(".json");
  WriteFileAtomic(table_file, ToJsonText(info, 1) + "\n");
  result.table = std::move(info);
  result.table_file = table_file;
  result.width = camera.width;
  result.height = camera.height;
  result.elements = mesh.elements.size();
  result.seconds = seconds;
  return result;
}

}  // namespace lumiere
