// The photometric reference of the tags' paper (shared/spec/bundle.md,
// paper_albedo): the pixels of each used tag that lie well inside one of its
// cells, with that cell's albedo (white or black), read from the tag's
// bitmap. Pixels within (0.5 + rms_px) pixel footprints of a cell boundary
// are left out (mixed pixels, misregistration), and so are saturated ones.
#pragma once

#include <vector>

#include "calib/register_bundle.h"
#include "core/inverse.h"

namespace lumiere {

PhotometricReference TagPaperReference(const Bundle& bundle, const BundleRegistration& registration,
                                       const std::vector<uint8_t>& saturated);

// The other reference (shared/spec/bundle.md, exposure_scale): the usable,
// unsaturated pixels of the visible emitters of known Ke, each predicted as
// Ke plus what it reflects. An emitter's own reflectance is not known; the
// forward model's default for it (0.5) is used, which on the Cornell box
// (true 0.78) leaves a bias of about 1% of the light's radiance. Emitters
// with fewer than kMinEmitterPixels such pixels are not used.
inline constexpr size_t kMinEmitterPixels = 16;  // a 4 x 4 patch: the light is often small
PhotometricReference EmitterReference(const Bundle& bundle, const BundleRegistration& registration,
                                      const std::vector<uint8_t>& saturated, std::string* why_not);

}  // namespace lumiere
