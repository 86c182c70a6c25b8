// The photometric reference of the tags' paper (docs/bundle_format.md,
// paper_albedo): the pixels of each used tag that lie well inside one of its
// cells, with that cell's albedo (white or black), read from the tag's
// bitmap. Pixels within (0.5 + rms_px + 3 sigma) pixel footprints of a cell
// boundary are left out (mixed pixels, misregistration, and the photo's blur
// sigma measured at the tags' edges: calib/edge_blur.h), and so are the
// `clipped_pixels` (1 per pixel: saturated, or possibly so). Where more than
// kPaperClippedShare of a tag's white (or black) pixels are clipped, none of
// its white (black) pixels is kept: the unclipped ones left are those
// something darkens (a neighbouring cell mixed in, a shadow), a biased
// sample that would set the scale low. 3 sigma: a blurred step still moves
// a pixel 2.3% of the black-white contrast at 2 sigma, 0.13% at 3 (a black
// cell of albedo 0.04 is 5% of it).
#pragma once

#include <vector>

#include "calib/register_bundle.h"
#include "core/inverse/inverse.h"

namespace lumiere {

inline constexpr double kPaperBlurSigmas = 3.0;
// A tenth: where noise alone clips pixels of a paper under the ceiling, the
// share clipped is 0-5% at 20 codes of noise (room_degraded/noise_20's tags)
// and 2-17% at 30, and the mean of the rest is low by about 0.2 sigma at a
// tenth (a normal distribution cut at its top 10%); where the paper's own
// light is over the ceiling it is 75-100% (the randomised family's tuning
// rooms).
inline constexpr double kPaperClippedShare = 0.1;
// `cell_colour` (optional, per pixel): kBlackCell or kWhiteCell where the
// pixel's square of that margin lies in cells of one colour, kNoCellColour
// elsewhere (clipped or not; off the tags).
inline constexpr uint8_t kNoCellColour = 0, kBlackCell = 1, kWhiteCell = 2;
PhotometricReference TagPaperReference(const Bundle& bundle, const BundleRegistration& registration,
                                       const std::vector<uint8_t>& clipped_pixels,
                                       std::vector<uint8_t>* cell_colour = nullptr);

// The paper pixels of `paper` whose whole coding block (block x block
// pixels, aligned to the image's origin) lies in cells of one colour on
// one tag (`cell_colour`, TagPaperReference's). JPEG codes each block on
// its own: in a block that a black-white step crosses, the quantisation
// leaves ringing, which on the randomised family's tags (30-40 px, 4-5 px
// cells, quality 90) put the black cells at 0.97-1.20 x the white cells'
// scale, where the same rooms' PNGs read 0.95-1.02 and the objects' rds
// were no further off; in a block of one colour it leaves only the block's
// mean, which the coding keeps (core/checks/radiometric_check.h,
// CodingRdError). A 16-pixel block must fit in a region of one colour in
// line with the grid: cells of about 10 px or more. An emitter reference is
// returned as it is.
PhotometricReference PaperInWholeBlocks(const PhotometricReference& paper,
                                        const std::vector<uint8_t>& cell_colour, const IndexMap& map,
                                        int block);

// The other reference (docs/bundle_format.md, exposure_scale): the usable,
// unsaturated pixels of the visible emitters of known Ke, each predicted as
// Ke plus what it reflects. An emitter's own reflectance is not known; the
// forward model's default for it (0.5) is used, which on the Cornell box
// (true 0.78) leaves a bias of about 1% of the light's radiance. Emitters
// with fewer than kMinEmitterPixels such pixels are not used.
inline constexpr size_t kMinEmitterPixels = 16;  // a 4 x 4 patch: the light is often small
PhotometricReference EmitterReference(const Bundle& bundle, const BundleRegistration& registration,
                                      const std::vector<uint8_t>& saturated, std::string* why_not);

}  // namespace lumiere
