// cpp-httplib, as the service includes it: its <resolv.h> defines `_res` as
// a macro, which Eigen uses as a parameter name; nothing of ours needs the
// resolver's global, so the macro goes.
#pragma once
#include <httplib.h>
#undef _res
