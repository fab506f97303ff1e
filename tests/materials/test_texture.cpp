// Texture lookup orientation and filtering: row 0 of a texture is its top, at v = 1 (OBJ convention;
// the glTF importer flips v).
#include <gtest/gtest.h>

#include "materials/bsdf.h"

namespace candela {
namespace {

Texture two_rows() {
  Texture t;
  t.width = 2;
  t.height = 2;
  t.texels = {Vec3f(1, 0, 0), Vec3f(1, 0, 0),   // row 0: top, red
              Vec3f(0, 0, 1), Vec3f(0, 0, 1)};  // row 1: bottom, blue
  return t;
}

TEST(Texture, TopRowIsAtVOne) {
  Texture t = two_rows();
  Vec3f top = lookup_texture(t, {0.5f, 0.75f});
  Vec3f bottom = lookup_texture(t, {0.5f, 0.25f});
  EXPECT_FLOAT_EQ(top.x, 1.0f);
  EXPECT_FLOAT_EQ(top.z, 0.0f);
  EXPECT_FLOAT_EQ(bottom.x, 0.0f);
  EXPECT_FLOAT_EQ(bottom.z, 1.0f);
}

TEST(Texture, BilinearBetweenTexelCentresAndWrapsAround) {
  Texture t = two_rows();
  Vec3f mid = lookup_texture(t, {0.5f, 0.5f});  // halfway between the rows' centres
  EXPECT_NEAR(mid.x, 0.5f, 1e-6f);
  EXPECT_NEAR(mid.z, 0.5f, 1e-6f);
  Vec3f wrapped = lookup_texture(t, {1.5f, 1.75f});  // repeat addressing
  Vec3f inside = lookup_texture(t, {0.5f, 0.75f});
  EXPECT_NEAR(wrapped.x, inside.x, 1e-6f);
  EXPECT_NEAR(wrapped.z, inside.z, 1e-6f);
}

}  // namespace
}  // namespace candela
