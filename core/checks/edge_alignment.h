// Does the model land on the photo where the photo's own edges are? A check
// of the pose (and of the model's geometry) that needs no tags: the index
// map's contours (where one pixel sees another surface than its neighbour;
// not against nothing, index 0, nor a tag's paper, whose black square the
// tags already fix) against the photo's steps in log luminance. For each whole-pixel offset
// in a window, the mean absolute step of the photo across every contour
// pixel pair, moved by that offset; the offset of the largest mean, refined
// to a fraction of a pixel by a parabola through its neighbours, is where
// the photo's edges are relative to the model's.
//
// Misregistered by more than the usable-pixel mask's contour radius, the
// pixels that recovery takes as one object's are partly its neighbour's
// (core/checks/usable_mask.h): docs/stability.md measures what that does.
#pragma once

#include <cstdint>
#include <vector>

#include "core/io/image.h"
#include "core/render/index_map.h"

namespace lumiere {

inline constexpr int kEdgeSearchRadius = 8;  // pixels each way

struct EdgeAlignment {
  bool measured = false;   // enough contour pixels with contrast across them
  double dx = 0, dy = 0;   // photo edges minus model edges, pixels
  bool at_window = false;  // the best offset is on the window's border: at least that far
  size_t contour_pairs = 0;
  double contrast_gain = 0;  // best mean step / the mean step at offset 0
  double Offset() const;     // length of (dx, dy)
};

// `photo`: RGB, linear in radiance (any scale).
EdgeAlignment MeasureEdgeAlignment(const Image& photo, const IndexMap& map, int radius = kEdgeSearchRadius);

}  // namespace lumiere
