// The exporters behind `lumiere export`: the recovered materials on the
// bundle's geometry, for renderers, engines and AR.
//
// glTF 2.0 (one self-contained .gltf, buffers and textures as data URIs):
// one mesh and one material per object, mapped by MapToGltf
// (export_material.h): metallic-roughness, KHR_materials_specular for the
// specular lobe's F0, KHR_materials_anisotropy (with a TANGENT attribute) for
// anisotropic Ward, baseColorTexture for textured objects; emitters
// emissiveFactor = Ke / max(Ke) with KHR_materials_emissive_strength =
// max(Ke); lumiere's model, error and reliability in the material's extras.
// OBJ + MTL: Kd, Ks, Ns, illum by MapToMtl, Ke for emitters, map_Kd (with
// the object's texture coordinates) for objects whose entry names a map.
// json: one entry per object, the model's parameters and both mappings.
// maps: per object NAME_rd/_rs/_alpha... as linear EXR and sRGB PNG.
// docs/export.md gives every mapping with its source and what it loses.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/geometry/scene.h"
#include "export/export_material.h"

namespace lumiere {

// `materials` holds one entry per object of `scene` (ReadExportMaterials);
// `dir` is the recover folder their maps are relative to.

// One self-contained glTF 2.0 document.
std::string Gltf(const Scene& scene, const std::vector<ExportMaterial>& materials,
                 const std::filesystem::path& dir);

// PATH (.obj) and the .mtl beside it, each written atomically.
void WriteObj(const Scene& scene, const std::vector<ExportMaterial>& materials,
              const std::filesystem::path& dir, const std::filesystem::path& path);

// The parameters and both mappings per object, as JSON text; `file` is the
// materials.json they came from.
std::string JsonExport(const std::vector<ExportMaterial>& materials, const Scene& scene,
                       const std::string& file);

// The folder `out` (written as a whole) of per-object EXR + PNG maps, each
// untextured parameter as a constant `size` x `size` map, and maps.json.
void WriteMaps(const Scene& scene, const std::vector<ExportMaterial>& materials,
               const std::filesystem::path& dir, const std::filesystem::path& out, int size);

}  // namespace lumiere
