// The tags' paper that the checks measure on a JPEG (calib/photometric.h).
#include "calib/photometric.h"

#include <gtest/gtest.h>

#include "core/render/index_map.h"

namespace lumiere {
namespace {

// Four 16 x 16 blocks of tag paper side by side: all black cells; black and
// white; black on two tags; black but for one pixel of no one colour (a
// cell boundary's margin). Only the first is whole.
TEST(PaperInWholeBlocks, KeepsOnlyBlocksOfOneColourOnOneTag) {
  IndexMap map;
  map.width = 64, map.height = 16;
  map.ids.assign(size_t(map.width) * map.height, kTagIndexBase);
  std::vector<uint8_t> colour(map.ids.size(), kBlackCell);
  for (int y = 0; y < map.height; ++y)
    for (int x = 0; x < map.width; ++x) {
      const size_t i = size_t(y) * map.width + x;
      if (x >= 24 && x < 32) colour[i] = kWhiteCell;
      if (x >= 32 && x < 48 && y >= 8) map.ids[i] = kTagIndexBase + 1;
    }
  colour[size_t(5) * map.width + 50] = kNoCellColour;
  PhotometricReference paper;
  for (size_t i = 0; i < map.ids.size(); ++i) {
    if (colour[i] == kNoCellColour) continue;
    paper.pixels.push_back(i);
    paper.albedo.push_back(colour[i] == kWhiteCell ? 0.8 : 0.04);
    paper.tag.push_back(map.ids[i] - kTagIndexBase);
  }
  const PhotometricReference kept = PaperInWholeBlocks(paper, colour, map, 16);
  ASSERT_EQ(kept.pixels.size(), 256u);
  for (size_t k = 0; k < kept.pixels.size(); ++k) {
    EXPECT_LT(kept.pixels[k] % map.width, 16u);
    EXPECT_EQ(kept.albedo[k], 0.04);
  }
  // An emitter's reference is not paper: left as it is.
  PhotometricReference emitter = paper;
  emitter.emission.assign(paper.pixels.size(), Eigen::Vector3d::Ones());
  EXPECT_EQ(PaperInWholeBlocks(emitter, colour, map, 16).pixels.size(), paper.pixels.size());
}

}  // namespace
}  // namespace lumiere
