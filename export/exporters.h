// The exporters behind `lumiere export`: the recovered materials on the
// bundle's geometry, for renderers, engines and AR.
//
// glTF 2.0 (one self-contained .gltf, buffers and textures as data URIs, or
// a .glb): one mesh and one material per object, mapped by MapToGltf
// (export_material.h): metallic-roughness, KHR_materials_ior and
// KHR_materials_specular for the specular lobe's F0 (factor 0 on Lambertian
// surfaces), KHR_materials_anisotropy (with a TANGENT attribute) for
// anisotropic Ward, baseColorTexture for textured objects; emitters
// emissiveFactor = Ke (over 1: Ke / max(Ke) with
// KHR_materials_emissive_strength = max(Ke)); lumiere's model, error and
// reliability in the material's extras; the registered camera's node; +Y up.
// OBJ + MTL: Kd, Ka, Ks, Ns, Pr, Pm, illum by MapToMtl (for Blender's
// importers), Ke for emitters, map_Kd (a PNG beside the OBJ, with the
// object's texture coordinates) for textured objects.
// json: one entry per object, the model's parameters and both mappings.
// maps: per object NAME_rd/_rs/_alpha... as linear EXR and sRGB PNG.
// docs/export.md gives every mapping with its source and what it loses.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/geometry/camera.h"
#include "core/geometry/rigid3.h"
#include "core/geometry/scene.h"
#include "export/export_material.h"

namespace lumiere {

// `materials` holds one entry per object of `scene` (ReadExportMaterials);
// `dir` is the recover folder their maps are relative to.

// The registered view, written as the glTF's camera node.
struct ExportView {
  Camera camera;
  Rigid3d cam_from_world;
};
// The near plane of that camera, metres (glTF's zfar is left out: infinite).
inline constexpr double kCameraNearM = 0.01;

// One self-contained glTF 2.0 document (.gltf: buffers and textures as data
// URIs), with the view's camera when given.
std::string Gltf(const Scene& scene, const std::vector<ExportMaterial>& materials,
                 const std::filesystem::path& dir, const std::optional<ExportView>& view = std::nullopt);
// The same as a binary glTF (.glb): the buffer and the textures in its BIN chunk.
std::string Glb(const Scene& scene, const std::vector<ExportMaterial>& materials,
                const std::filesystem::path& dir, const std::optional<ExportView>& view = std::nullopt);

// PATH (.obj), the .mtl beside it and, per textured object, its rd map as
// PATH's stem_NAME_rd.png (8-bit sRGB, unseen texels filled with the mean
// rd) and .exr (linear, unseen NaN), each written atomically.
struct ObjMap {
  std::string object, png, exr;  // file names beside the OBJ
  size_t unseen_texels = 0;      // filled in the PNG
};
struct ObjExport {
  std::vector<std::filesystem::path> written;  // the OBJ, the MTL, the maps
  std::vector<ObjMap> maps;
};
// The maps' paths are checked against `inputs` (CheckOutputFile) before
// anything is written.
ObjExport WriteObj(const Scene& scene, const std::vector<ExportMaterial>& materials,
                   const std::filesystem::path& dir, const std::filesystem::path& path,
                   const std::vector<std::filesystem::path>& inputs);

// The parameters and both mappings per object, as JSON text; `file` is the
// materials.json they came from.
std::string JsonExport(const std::vector<ExportMaterial>& materials, const Scene& scene,
                       const std::string& file);

// The folder `out` (written as a whole) of per-object EXR + PNG maps, each
// untextured parameter as a constant `size` x `size` map, and maps.json.
void WriteMaps(const Scene& scene, const std::vector<ExportMaterial>& materials,
               const std::filesystem::path& dir, const std::filesystem::path& out, int size);

}  // namespace lumiere
