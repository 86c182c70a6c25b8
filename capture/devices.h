// The cameras this machine has: every V4L2 capture node under /dev (its
// card, driver, formats and controls) and, where lumiere is built with it,
// every libcamera camera, as the document `lumiere devices --json` prints.
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "capture/frame_source.h"

namespace lumiere {

// {"v4l2": [...], "libcamera": [...]} ("libcamera" only where built with it).
nlohmann::json ListCameras();

// The frame source a --source names: "v4l2:/dev/videoN", "libcamera:N" or
// "replay:BUNDLE"; `width` the V4L2 or libcamera width (height 3/4 of it),
// `realtime` a replay at the bundle's frame times. A CaptureError of the
// request for any other name.
std::unique_ptr<FrameSource> OpenFrameSource(const std::string& spec, int width, bool realtime);
// The CaptureError of the request OpenFrameSource throws for a spec of no
// known form (a libcamera: spec where lumiere is built without it), without
// opening anything: for a front end that opens its source later.
void CheckSourceSpec(const std::string& spec);

}  // namespace lumiere
