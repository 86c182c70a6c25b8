// The export stage: a recover folder's materials on the bundle's geometry,
// in one of the exporters' formats (export/exporters.h, docs/export.md).
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "core/base/error.h"
#include "export/exporters.h"

namespace lumiere {

enum class ExportFormat { kGltf, kGlb, kObj, kJson, kMaps };

// The format named on the command line ("gltf", "glb", "obj", "json", "maps").
ExportFormat ExportFormatNamed(const std::string& name);

struct ExportRequest {
  std::filesystem::path dir;  // a recover output folder (holding materials.json)
  ExportFormat format = ExportFormat::kGltf;
  std::filesystem::path out;  // the file (.gltf, .glb, .obj, .json), or the maps folder
  std::string bundle;         // default: the bundle materials.json names
  int map_size = 4;           // texels, the constant maps' edge (kMaps)
};

struct ExportResult {
  std::string bundle;  // the bundle whose geometry was used
  Warnings warnings;   // the bundle's
  size_t objects = 0, triangles = 0;
  std::vector<std::pair<std::string, std::string>> models;  // object name, model
  std::vector<std::string> written;                         // the files written
  bool camera = false;       // glTF: DIR/registration.json's camera was written
  std::vector<ObjMap> maps;  // OBJ: the rd maps written beside it (export/exporters.h)
};

// Reads DIR/materials.json and the bundle, writes `out` (atomically; a maps
// folder as a whole). A glTF gets DIR/registration.json's camera where the
// folder has one. Input errors are InputErrors naming file and field.
ExportResult Export(ExportRequest request);

}  // namespace lumiere
