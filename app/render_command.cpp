// `lumiere render BUNDLE --materials FILE --out IMAGE.exr`: forward rendering
// of the bundle's view with given materials (materials.json's form).
#include <chrono>
#include <iostream>

#include "app/commands.h"
#include "app/output.h"
#include "calib/register_bundle.h"
#include "core/forward.h"
#include "core/image_io.h"
#include "core/json_field.h"
#include "core/materials_file.h"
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
  const CameraFile with_pose = ParseCamera(
      ToJsonText(nlohmann::json{{"width", 1}, {"height", 1}, {"fx", 1}, {"fy", 1}, {"cx", 0}, {"cy", 0},
                                {"cam_from_world", pose.value()}}),
      path + " (cam_from_world)");
  *cam_from_world = *with_pose.cam_from_world;
}

}  // namespace

CommandRun AddRenderCommand(CLI::App& app, const std::function<bool()>& interrupted) {
  struct Options {
    std::string bundle, materials, out, registration;
    double element_size = 0;
    std::string method = "raycast";
    int hemicube_cells = 0;
    ForwardOptions forward;
    OutputFlags output;
  };
  auto options = std::make_shared<Options>();
  CLI::App* command = app.add_subcommand("render", "Render the bundle's view with given materials (radiosity)");
  command->add_option("BUNDLE", options->bundle, "The bundle folder")->required();
  command->add_option("--materials", options->materials, "materials.json (the spec's material output)")->required();
  command->add_option("--out", options->out, "The image to write (linear EXR); a JSON radiance table beside it")
      ->required();
  command->add_option("--registration", options->registration,
                      "Camera and pose from an earlier registration.json (default: camera.json's pose, else "
                      "registration from the tags)");
  command->add_option("--element-size", options->element_size,
                      "Radiosity element size, metres (default: the model's largest extent / 16)")
      ->check(CLI::Range(0.005, 10.0));
  command->add_option("--method", options->method,
                      "Form factors: raycast (closed form + Embree visibility), hemicube (Z-buffer) or abuffer "
                      "(A-buffer hemicube); docs/form_factors.md")
      ->check(CLI::IsMember({"raycast", "hemicube", "abuffer"}))
      ->capture_default_str();
  command->add_option("--hemicube-cells", options->hemicube_cells,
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
    const Bundle bundle = LoadBundle(options->bundle);
    PrintWarnings(options->output, bundle.warnings);
    const MaterialsForRendering materials =
        ParseMaterials(ReadTextFile(options->materials, options->materials), options->materials, bundle.scene);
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
    options->forward.radiosity.method = ParseFormFactorMethod(options->method);
    if (options->hemicube_cells > 0) options->forward.radiosity.hemicube_cells = options->hemicube_cells;
    options->forward.radiosity.mesh.element_size =
        options->element_size > 0 ? options->element_size : bundle.scene.Bounds().sizes().maxCoeff() / 16;
    ProgressLine line(options->output.quiet, interrupted);
    const ForwardModel forward(bundle.scene, bundle.tags ? &*bundle.tags : nullptr, camera, cam_from_world,
                               options->forward, line.Stage("radiosity"));
    line.Done();
    const ForwardResult result = forward.Render(materials.rho, materials.Ke);
    // The per-object radiance table: mean radiance over the object's pixels
    // and its area-weighted radiosity / pi over all its elements.
    const auto& g = forward.pixels();
    const size_t objects = bundle.scene.objects.size();
    std::vector<Eigen::Vector3d> pixel_sum(objects, Eigen::Vector3d::Zero()), element_sum(objects, Eigen::Vector3d::Zero());
    std::vector<size_t> pixel_count(objects, 0);
    std::vector<double> area(objects, 0);
    for (size_t i = 0; i < g.object.size(); ++i)
      if (g.object[i] >= 0 && g.front[i]) {
        for (int c = 0; c < 3; ++c) pixel_sum[g.object[i]][c] += result.image.pixels[3 * i + c];
        ++pixel_count[g.object[i]];
      }
    for (int e = 0; e < forward.system().size(); ++e) {
      const Element& el = forward.system().mesh().elements[e];
      element_sum[el.object] += el.area * result.radiosity.B[e] / M_PI;
      area[el.object] += el.area;
    }
    nlohmann::json table = nlohmann::json::object();
    for (size_t o = 0; o < objects; ++o) {
      const Eigen::Vector3d seen = pixel_count[o] ? Eigen::Vector3d(pixel_sum[o] / double(pixel_count[o])) : Eigen::Vector3d::Zero();
      const Eigen::Vector3d mean = area[o] > 0 ? Eigen::Vector3d(element_sum[o] / area[o]) : Eigen::Vector3d::Zero();
      table[bundle.scene.objects[o].name] = {{"pixels", pixel_count[o]},
                                             {"mean_radiance_seen", {seen.x(), seen.y(), seen.z()}},
                                             {"mean_radiance", {mean.x(), mean.y(), mean.z()}}};
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const nlohmann::json info = {{"image", options->out},
                                 {"elements", forward.system().size()},
                                 {"element_size_m", options->forward.radiosity.mesh.element_size},
                                 {"method", options->method},
                                 {"hemicube_cells", options->forward.radiosity.hemicube_cells},
                                 {"iterations", result.radiosity.iterations},
                                 {"seconds", seconds},
                                 {"objects", table}};
    const std::filesystem::path table_file = std::filesystem::path(options->out).replace_extension(".json");
    WriteImage(options->out, result.image);
    WriteFileAtomic(table_file, ToJsonText(info, 1) + "\n");
    if (options->output.json) {
      nlohmann::json doc = info;
      doc["width"] = camera.width;
      doc["height"] = camera.height;
      doc["written"] = {options->out, table_file.string()};
      PrintJson(doc);
      return 0;
    }
    if (options->output.quiet) return 0;
    std::cout << "rendered " << options->out << " (" << camera.width << "x" << camera.height << ", "
              << forward.system().size() << " elements) in " << seconds << " s\n";
    return 0;
  };
}

}  // namespace lumiere
