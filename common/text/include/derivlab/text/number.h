#pragma once
/// @file
/// A number as it appears in derivlab's messages: "0.001", "250", "nan", "-inf", "1e-12".

#include <charconv>
#include <cmath>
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

/// `v` in the shortest form that reads back (strtod, std::from_chars) as exactly the same
/// double (std::to_chars without a precision): 1735689600.123456 stays 1735689600.123456,
/// 0.1 stays 0.1, 1e-05 may be written in exponent form. "nan", "inf", "-inf" when not finite.
inline std::string RoundTrip(double v) {
  if (!std::isfinite(v)) return std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf");
  char b[32];  // the longest shortest form, "-2.2250738585072014e-308", has 24 characters
  const auto [end, ec] = std::to_chars(b, b + sizeof b, v);
  return ec == std::errc() ? std::string(b, end) : Num(v, 17);
}

}  // namespace derivlab::text
