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

TEST(ModelNames, AreTheSpecsNames) {
  EXPECT_EQ(ModelName(MaterialModel::kDiffuse), "diffuse");
  EXPECT_EQ(ModelName(MaterialModel::kSpecular), "specular");
  EXPECT_EQ(ModelName(MaterialModel::kDiffuseSpecular), "diffuse_specular");
  EXPECT_EQ(ModelName(MaterialModel::kIsotropic), "isotropic");
  EXPECT_EQ(ModelName(MaterialModel::kAnisotropic), "anisotropic");
  EXPECT_EQ(ModelName(MaterialModel::kTextured), "textured");
  EXPECT_EQ(ModelName(MaterialModel::kEmitter), "emitter");
  EXPECT_EQ(ModelName(MaterialModel::kUnobserved), "unobserved");
}

TEST(ModelNames, SpecularTermsAndWardLobes) {
  for (MaterialModel m : {MaterialModel::kSpecular, MaterialModel::kDiffuseSpecular,
                          MaterialModel::kIsotropic, MaterialModel::kAnisotropic})
    EXPECT_TRUE(HasSpecularTerm(m)) << ModelName(m);
  for (MaterialModel m : {MaterialModel::kDiffuse, MaterialModel::kTextured, MaterialModel::kEmitter,
                          MaterialModel::kUnobserved})
    EXPECT_FALSE(HasSpecularTerm(m)) << ModelName(m);
  EXPECT_TRUE(IsWard(MaterialModel::kIsotropic));
  EXPECT_TRUE(IsWard(MaterialModel::kAnisotropic));
  EXPECT_FALSE(IsWard(MaterialModel::kDiffuseSpecular));
}

TEST(ModelNames, ListsEveryModel) {
  EXPECT_EQ(ModelNames(),
            "diffuse, specular, diffuse_specular, isotropic, anisotropic, textured, emitter or unobserved");
}

}  // namespace
}  // namespace lumiere
