#include "core/io/material_model.h"

#include <gtest/gtest.h>

namespace lumiere {
namespace {

TEST(ModelNames, RoundTrip) {
  for (MaterialModel m : {MaterialModel::kDiffuse, MaterialModel::kSpecular, MaterialModel::kDiffuseSpecular,
                          MaterialModel::kIsotropic, MaterialModel::kAnisotropic, MaterialModel::kTextured,
                          MaterialModel::kEmitter, MaterialModel::kUnobserved})
    EXPECT_EQ(ParseModel(ModelName(m)), m) << ModelName(m);
  EXPECT_FALSE(ParseModel("glossy").has_value());
  EXPECT_FALSE(ParseModel("").has_value());
}

TEST(ModelNames, ListsEveryModel) {
  EXPECT_EQ(ModelNames(),
            "diffuse, specular, diffuse_specular, isotropic, anisotropic, textured, emitter or unobserved");
}

}  // namespace
}  // namespace lumiere
