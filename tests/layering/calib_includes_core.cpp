// Compiled with lumiere_calib's include root by the test
// layering.allowed_include_compiles: calib/ may include core/.
#include "core/base/error.h"

int main() { return lumiere::AtLine(1).empty() ? 1 : 0; }
