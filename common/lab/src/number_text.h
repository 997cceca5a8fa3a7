#pragma once
// How common/lab writes a number into a message or a progress line.
#include <cstdio>
#include <string>

namespace derivlab::lab {

/// `v` with up to `digits` significant digits (printf's %.*g; 6 is plain %g).
inline std::string Num(double v, int digits = 10) {
  char b[40];
  std::snprintf(b, sizeof b, "%.*g", digits, v);
  return b;
}

}  // namespace derivlab::lab
