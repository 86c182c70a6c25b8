#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "core/base/base64.h"
#include "core/base/error.h"
#include "core/base/json_field.h"
#include "core/base/output_folder.h"
#include "core/base/text_file.h"
#include "core/io/display.h"
#include "core/io/image_io.h"
#include "export/exporters.h"
#include "export/textures.h"

namespace lumiere {

namespace fs = std::filesystem;

// maps/: per object, NAME_P.exr (linear float) and NAME_P.png for each of
// its parameters P: rd (sRGB-encoded PNG), rs (sRGB-encoded), alpha or
// alpha_x and alpha_y (a grey PNG of the value itself: a roughness is not a
// colour). Untextured objects get constant size x size maps; a textured one
// its rd map (unseen texels NaN in the EXR, transparent in the PNG).
// Emitters and unobserved objects have no reflectance: none. maps.json lists
// the files per object.
void WriteMaps(const Scene& scene, const std::vector<ExportMaterial>& materials, const fs::path& dir,
               const fs::path& out, int size) {
  StagedDir staged(out);
  nlohmann::json index = nlohmann::json::object();
  std::set<std::string> names;
  for (size_t o = 0; o < scene.objects.size(); ++o) {
    const ExportMaterial& m = materials[o];
    if (m.model == MaterialModel::kEmitter || m.model == MaterialModel::kUnobserved) continue;
    const std::string base = SafeFileName(scene.objects[o].name, &names);
    nlohmann::json files = nlohmann::json::object();
    const MapSource map = MapOf(dir, m);
    const std::string& object = scene.objects[o].name;
    auto write = [&](const std::string& what, const Image& linear, bool colour) {
      const std::string stem = base + "_" + what;
      const bool reflectance = what == "rd" || what == "rs";
      const std::string quantity =
          (what == "rd"   ? "the diffuse reflectance rd"
           : what == "rs" ? "the specular reflectance rs"
                          : "the Ward lobe's " + what + " (RMS microfacet slope" +
                                (what == "alpha_x"   ? " along `direction`)"
                                 : what == "alpha_y" ? " across `direction`)"
                                                     : ")")) +
          (reflectance ? " (R G B)" : " (Y)") + " of object '" + object + "'" +
          (reflectance && !map.path.empty() && what == "rd" ? ", NaN where no pixel saw the texel" : "");
      WriteImage(
          staged.path() / (stem + ".exr"), linear, true,
          LumiereMetadata(quantity, reflectance ? kReflectanceUnits : "slope (tan of an angle), 0 to 1"));
      Image png = colour ? SrgbRgba(linear, true, Eigen::Vector3d::Zero()) : linear;
      if (!colour)
        for (float& v : png.pixels) v = std::isfinite(v) ? std::clamp(v, 0.f, 1.f) : 0.f;
      WriteImage(staged.path() / (stem + ".png"), png);
      files[what] = {stem + ".exr", stem + ".png"};
    };
    auto constant = [&](const Eigen::Vector3d& v) {
      Image image(size, size, 3);
      for (size_t i = 0; i < image.pixels.size(); ++i) image.pixels[i] = float(v[i % 3]);
      return image;
    };
    write("rd", map.path.empty() ? constant(m.rd) : ReadImageRgb(map.path, map.shown), true);
    if (m.HasSpecular() || m.model == MaterialModel::kSpecular) write("rs", constant(m.rs), true);
    if (m.model == MaterialModel::kIsotropic)
      write("alpha", constant(Eigen::Vector3d::Constant(m.alpha_x)), false);
    if (m.model == MaterialModel::kAnisotropic) {
      write("alpha_x", constant(Eigen::Vector3d::Constant(m.alpha_x)), false);
      write("alpha_y", constant(Eigen::Vector3d::Constant(m.alpha_y)), false);
    }
    index[scene.objects[o].name] = {{"model", ModelName(m.model)}, {"files", files}};
  }
  WriteFileAtomic(staged.path() / "maps.json",
                  ToJsonText({{"encoding",
                               {{"exr", "linear float"},
                                {"png", "8-bit; rd, rs sRGB-encoded (IEC 61966-2-1); alpha* linear grey"}}},
                              {"objects", index}},
                             1) +
                      "\n");
  staged.Commit();
}

}  // namespace lumiere
