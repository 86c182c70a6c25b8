// Compiled with lumiere_calib's include root by the test
// layering.forbidden_include_fails_to_compile: calib/ may not include
// capture/, so this must fail to compile, saying the header is not found.
#include "capture/frame_source.h"
