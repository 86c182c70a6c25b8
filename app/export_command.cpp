// `lumiere export DIR --format gltf|glb|obj|json|maps --out PATH`: the recovered
// materials on the bundle's geometry, for renderers, engines and AR
// (pipeline/export.h; the mappings in export/ and docs/export.md).
#include <iostream>

#include "app/commands.h"
#include "cli/output.h"
#include "pipeline/export.h"

namespace lumiere {

CommandRun AddExportCommand(CLI::App& app) {
  struct Options {
    std::string dir, format = "gltf", out, bundle;
    int map_size = 4;
    OutputFlags output;
  };
  auto options = std::make_shared<Options>();
  CLI::App* command = app.add_subcommand(
      "export", "Export recovered materials (glTF 2.0 / .glb, OBJ + MTL, JSON, or per-object maps)");
  command->add_option("DIR", options->dir, "A recover output folder (holding materials.json)")->required();
  command
      ->add_option("--format", options->format,
                   "gltf (with the geometry and the registered camera), glb (the same, binary), obj (+ "
                   ".mtl), json (parameters and their glTF/MTL mappings), "
                   "maps (a folder of EXR + PNG maps)")
      ->check(CLI::IsMember({"gltf", "glb", "obj", "json", "maps"}))
      ->capture_default_str();
  command
      ->add_option("--out", options->out,
                   "The file to write (.gltf, .glb, .obj with a .mtl beside it, .json), or for "
                   "maps the folder (written as a whole)")
      ->required();
  command->add_option("--bundle", options->bundle, "The bundle (default: the one materials.json names)");
  command->add_option("--map-size", options->map_size, "Edge in texels of the constant maps (--format maps)")
      ->check(CLI::Range(1, 4096))
      ->capture_default_str();
  AddOutputFlags(command, &options->output, "Print what was written as JSON on stdout");
  return [options] {
    const ExportResult result = Export(
        {options->dir, ExportFormatNamed(options->format), options->out, options->bundle, options->map_size});
    PrintWarnings(options->output, result.warnings);
    if (options->output.json) {
      nlohmann::json models = nlohmann::json::object(), maps = nlohmann::json::object();
      for (const auto& [name, model] : result.models) models[name] = model;
      for (const ObjMap& m : result.maps)
        maps[m.object] = {{"png", m.png}, {"exr", m.exr}, {"unseen_texels_filled", m.unseen_texels}};
      PrintJson({{"format", options->format},
                 {"out", options->out},
                 {"bundle", result.bundle},
                 {"objects", result.objects},
                 {"triangles", result.triangles},
                 {"models", models},
                 {"camera", result.camera},
                 {"maps", maps},
                 {"written", result.written}});
      return 0;
    }
    if (options->output.quiet) return 0;
    std::cout << "wrote " << options->out << " (" << result.objects << " objects, " << result.triangles
              << " triangles)\n";
    return 0;
  };
}

}  // namespace lumiere
