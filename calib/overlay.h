// The registration overlay: the model's edges (the index map's contours, so
// occlusion is right) and the projected vs detected tag corners, drawn over
// the photo.
#pragma once

#include "calib/grey_image.h"
#include "core/io/image.h"

namespace lumiere {

struct BundleRegistration;

// RGB, values in [0, 1] (display-encoded, for an 8-bit PNG).
Image DrawRegistrationOverlay(const GreyImage& photo, const BundleRegistration& registration);

}  // namespace lumiere
