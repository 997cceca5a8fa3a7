#pragma once
/// @file
/// A number as it appears in derivlab's messages: "0.001", "250", "nan", "-inf", "1e-12".

#include <cstdio>
#include <string>

namespace derivlab::text {

/// `v` with up to `digits` significant digits and no trailing zeros (printf's %.*g): 10 digits
/// keep every value a user types into a flag or a config recognisable; 6 is plain %g.
inline std::string Num(double v, int digits = 10) {
  char b[40];
  std::snprintf(b, sizeof b, "%.*g", digits, v);
  return b;
}

}  // namespace derivlab::text
