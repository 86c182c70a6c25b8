// The usable-pixel mask (docs/method.md): pixels near object contours are
// unreliable (misregistration, mixed pixels), so the contours are thickened
// and those pixels dropped; where that would leave an object too few pixels,
// it is not applied to that object.
#pragma once

#include <cstdint>
#include <vector>

#include "core/io/image.h"
#include "core/render/index_map.h"

namespace lumiere {

struct UsableMaskOptions {
  // Pixels within this distance (pixels) of a contour are dropped. From the
  // registration: ContourRadius(rms_px).
  int radius = 2;
  // An object keeps all its (front-facing) pixels when thickening would leave
  // it fewer than this many: an 8 x 8 patch, the least a mean and a histogram
  // are worth computing on.
  size_t min_pixels = 64;
};

// The thickening radius for a registration of RMS `rms_px`: one pixel for the
// mixed pixels on the contour itself, plus two sigma of misregistration.
int ContourRadius(double rms_px);

struct UsableMask {
  std::vector<uint8_t> usable;        // 1 = usable, per pixel
  std::vector<uint16_t> unthickened;  // index values whose objects kept every pixel
};

// A pixel is a contour pixel when a 4-neighbour has another index value.
// Back-facing and empty pixels are never usable.
UsableMask ComputeUsableMask(const IndexMap& map, const UsableMaskOptions& options);

// JPEG codes each block of pixels on its own (8 x 8 DCT blocks, 16 x 16
// with the usual 4:2:0 chroma subsampling): the error a coarse quantisation
// leaves (ringing, a neighbour's colour bled in) stays inside the blocks an
// edge crosses, whatever the usable mask's radius. Drops from `usable` every
// pixel of a block (aligned to the image's origin) that sees more than one
// index value, a pixel around it included, except where that would leave an
// object fewer than `min_pixels`. Returns the pixels dropped.
inline constexpr int kJpegBlock = 16;
size_t DropCompressionBlocks(const IndexMap& map, int block, size_t min_pixels, std::vector<uint8_t>* usable);

// A clipped pixel is an edge in value: the coding's error around it (ringing
// a few codes under the ceiling) stays inside the blocks it lies in, so a
// pixel there within kJpegClipMargin of the ceiling may be clipped too.
// Returns `saturated` (1 = clipped, per pixel of `codes`) with those pixels
// set: in a block that holds a saturated pixel, a pixel around it included,
// those whose brightest channel code (normalised to [0, 1]) is at least
// `ceiling` (the response's lowest saturated code) - kJpegClipMargin. The margin, 8 codes of 255: on the
// tuning rooms' JPEGs with clipped areas (docs/ladder.md), the codes pile up above their flat count from 7
// codes under the ceiling, none from 9.
inline constexpr double kJpegClipMargin = 8.0 / 255.0;
std::vector<uint8_t> ClippedBlocks(const std::vector<uint8_t>& saturated, const Image& codes, double ceiling,
                                   int block);

}  // namespace lumiere
