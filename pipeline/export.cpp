#include "pipeline/export.h"

#include "calib/register_bundle.h"
#include "core/base/json_field.h"
#include "core/base/output_folder.h"
#include "core/base/text_file.h"
#include "core/io/bundle.h"
#include "export/export_material.h"
#include "export/exporters.h"

namespace lumiere {

namespace fs = std::filesystem;

ExportFormat ExportFormatNamed(const std::string& name) {
  if (name == "gltf") return ExportFormat::kGltf;
  if (name == "glb") return ExportFormat::kGlb;
  if (name == "obj") return ExportFormat::kObj;
  if (name == "json") return ExportFormat::kJson;
  if (name == "maps") return ExportFormat::kMaps;
  throw InputError("--format", "", "'" + name + "' is not one of gltf, glb, obj, json, maps");
}

ExportResult Export(ExportRequest request) {
  const std::string file = (request.dir / "materials.json").string();
  const nlohmann::json doc = ReadJsonFile(file, file);
  ExportResult result;
  result.bundle = request.bundle;
  if (result.bundle.empty()) result.bundle = JsonField(doc, file)["lumiere"]["bundle"].String();
  // Nothing read is ever written over: not the recover folder, its
  // materials.json or the bundle (core/base/output_folder.h).
  const std::vector<fs::path> inputs = {request.dir, file, result.bundle};
  request.out = request.format == ExportFormat::kMaps ? CheckOutputFolder("--out", request.out, inputs, false)
                                                      : CheckOutputFile("--out", request.out, inputs);
  if (request.format == ExportFormat::kObj) {
    const fs::path mtl = fs::path(request.out).replace_extension(".mtl");
    if (mtl == request.out)
      throw InputError("--out", "",
                       request.out.string() +
                           " would be the OBJ and its MTL at once: name the .obj (the .mtl "
                           "is written beside it)");
    // `mtllib` names the MTL on one line that readers split at spaces.
    const std::string stem = request.out.stem().string();
    if (stem.find_first_of(" \t") != std::string::npos)
      throw InputError("--out", "",
                       "'" + request.out.filename().string() +
                           "': an OBJ's file name must have no spaces (its mtllib line names the MTL)");
    CheckOutputFile("--out", mtl, inputs);  // the MTL beside it
  }
  const Bundle bundle = LoadBundle(result.bundle);
  result.warnings = bundle.warnings;
  const auto materials = ReadExportMaterials(file, doc, bundle.scene);
  result.written = {request.out.string()};
  std::optional<ExportView> view;
  const fs::path registration = request.dir / "registration.json";
  if (request.format == ExportFormat::kGltf || request.format == ExportFormat::kGlb) {
    std::error_code error;
    if (fs::is_regular_file(registration, error)) {
      const Registration r = ReadRegistration(registration, registration.string());
      view = ExportView{r.camera, r.cam_from_world};
      result.camera = true;
    }
  }
  // Each format reads all it needs before it makes the output's folder
  // (as the maps' folder is made) and writes.
  auto write = [&](const std::string& text) {
    MakeParentFolder("--out", request.out);
    WriteFileAtomic(request.out, text);
  };
  switch (request.format) {
    case ExportFormat::kGltf:
      write(Gltf(bundle.scene, materials, request.dir, view));
      break;
    case ExportFormat::kGlb:
      write(Glb(bundle.scene, materials, request.dir, view));
      break;
    case ExportFormat::kObj: {
      const ObjExport obj = WriteObj(bundle.scene, materials, request.dir, request.out, inputs);
      result.written.clear();
      for (const fs::path& p : obj.written) result.written.push_back(p.string());
      result.maps = obj.maps;
      break;
    }
    case ExportFormat::kJson:
      write(JsonExport(materials, bundle.scene, file));
      break;
    case ExportFormat::kMaps:
      WriteMaps(bundle.scene, materials, request.dir, request.out, request.map_size);
      result.written = FilesUnder(request.out);
      break;
  }
  result.objects = bundle.scene.objects.size();
  result.triangles = bundle.scene.TriangleCount();
  for (size_t o = 0; o < bundle.scene.objects.size(); ++o)
    result.models.emplace_back(bundle.scene.objects[o].name, std::string(ModelName(materials[o].model)));
  return result;
}

}  // namespace lumiere
