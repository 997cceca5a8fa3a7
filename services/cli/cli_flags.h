#pragma once
/// @file
/// Flag checks shared by the design/estimate/chen/montecarlo subcommands: each throws
/// UsageError with one line that names the flag and the value.

#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "command.h"
#include "derivlab/estimator/design.h"

namespace derivlab::cli::flags {

/// Shortest round-trip-ish text for a number in a message ("0.001", "nan").
inline std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

/// `flag` must be a finite value > 0.
inline void RequirePositive(const std::string& flag, double v, const std::string& unit = "") {
  if (!std::isfinite(v) || v <= 0.0) {
    throw UsageError(flag + " " + Num(v) + " must be a positive number" +
                     (unit.empty() ? "" : " of " + unit));
  }
}

/// Checks --deriv and --order (0 ≤ j ≤ M ≤ kMaxOrder) with the flags' names.
inline void RequireDerivOrder(int deriv, int order, const std::string& order_flag = "--order") {
  if (deriv < 0) throw UsageError("--deriv " + std::to_string(deriv) + " must be 0 or more");
  if (order < deriv) {
    throw UsageError(order_flag + " " + std::to_string(order) + " is below --deriv " +
                     std::to_string(deriv) + " (the fit must have order M >= j)");
  }
  if (order > estimator::kMaxOrder) {
    throw UsageError(order_flag + " " + std::to_string(order) + " is above the maximum order " +
                     std::to_string(estimator::kMaxOrder));
  }
}

/// n for `--window window_s` at `--ts ts_s`, or UsageError naming --window.
inline int WindowSamples(double window_s, double ts_s) {
  RequirePositive("--window", window_s, "seconds");
  try {
    return estimator::DesignSpec::SamplesForWindow(window_s, ts_s);
  } catch (const std::invalid_argument& e) {
    throw UsageError("--window " + Num(window_s) + ": " + e.what());
  }
}

/// Parses --at (end, center or seconds after the oldest sample) and checks it lies in the
/// window of `window_s` seconds.
inline estimator::EvalPoint ParseAt(const std::string& text, double window_s) {
  estimator::EvalPoint at;
  try {
    at = estimator::EvalPoint::Parse(text);
  } catch (const std::invalid_argument&) {
    throw UsageError("--at " + text +
                     " is not end, center or a time in seconds after the oldest sample");
  }
  if (at.kind == estimator::EvalPoint::Kind::kTime && (at.offset_s < 0.0 || at.offset_s > window_s)) {
    throw UsageError("--at " + text + " is outside the window [0, " + Num(window_s) + "] s");
  }
  return at;
}

/// Parses a comma-separated list of orders ("1,2") for `flag`.
inline std::vector<int> ParseIntList(const std::string& flag, const std::string& text) {
  std::vector<int> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    std::size_t used = 0;
    int v = 0;
    try {
      v = std::stoi(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size()) {
      throw UsageError(flag + " " + text + ": '" + item + "' is not a whole number");
    }
    out.push_back(v);
  }
  if (out.empty()) throw UsageError(flag + " '" + text + "' lists no values");
  return out;
}

/// Runs `fn`, turning the library's std::invalid_argument into a UsageError prefixed `what`.
template <typename Fn>
auto Refused(const std::string& what, Fn&& fn) -> decltype(fn()) {
  try {
    return fn();
  } catch (const std::invalid_argument& e) {
    throw UsageError(what + ": " + e.what());
  }
}

}  // namespace derivlab::cli::flags
