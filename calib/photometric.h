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

}  // namespace lumiere
