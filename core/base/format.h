// Numbers as text, for messages, reports and tables: one home for the
// formats the outputs use.
#pragma once

#include <string>

namespace lumiere {

// `digits` decimals ("0.250" for Fixed(0.25, 3)).
std::string Fixed(double v, int digits);
// `digits` significant digits, as a stream's default float format writes
// them ("0.25", "1.2e+03").
std::string Significant(double v, int digits);
// One number through a printf format ("%.3g", "%.4e").
std::string Printf(double v, const char* format);

}  // namespace lumiere
