#pragma once
/// @file
/// Flag checks shared by the design/estimate/chen/montecarlo subcommands: each throws
/// UsageError with one line that names the flag and the value.

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "command.h"
#include "derivlab/estimator/design.h"
#include "derivlab/process/environment.h"
#include "derivlab/text/number.h"

namespace derivlab::cli::flags {

using text::Num;

/// The DDS domain of `--domain` when given (0..232), else of $DERIVLAB_DOMAIN (else 0).
inline std::uint32_t DomainOrEnv(const std::optional<int>& flag) {
  if (flag) {
    if (*flag < 0 || *flag > 232) {
      throw UsageError("--domain " + std::to_string(*flag) + " is not a DDS domain id 0..232");
    }
    return static_cast<std::uint32_t>(*flag);
  }
  try {
    return process::DomainFromEnv();
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
}

/// `flag` must be a finite value > 0.
inline void RequirePositive(const std::string& flag, double v, const std::string& unit = "") {
  if (!std::isfinite(v) || v <= 0.0) {
    throw UsageError(flag + " " + Num(v) + " must be a positive number" +
                     (unit.empty() ? "" : " of " + unit));
  }
}

/// The flag that sets each field of a design, as estimator::DesignError::Message names them:
/// deriv → --deriv, order → `order`, n → `n`, ts_s → --ts, window_s → --window, at → --at.
struct DesignFlags {
  std::string order = "--order";
  std::string n = "--n";  ///< e.g. "--window 0.002: n" when n comes from --window
  std::string operator()(const std::string& field) const {
    if (field == "deriv") return "--deriv";
    if (field == "order") return order;
    if (field == "n") return n;
    if (field == "ts_s") return "--ts";
    if (field == "window_s") return "--window";
    if (field == "at") return "--at";
    return field;
  }
};

/// Runs `fn`, turning a design field the library refuses (estimator::DesignError) into a
/// UsageError that names the flag and the value: "--order 0 is below --deriv 1".
template <typename Fn>
auto DesignChecked(const DesignFlags& names, Fn&& fn) -> decltype(fn()) {
  try {
    return fn();
  } catch (const estimator::DesignError& e) {
    throw UsageError(e.Message(names));
  }
}

/// Checks --deriv and `order_flag` (0 ≤ j ≤ M ≤ kMaxOrder) with estimator::ValidateDerivOrder.
inline void RequireDerivOrder(int deriv, int order, const std::string& order_flag = "--order") {
  DesignChecked({.order = order_flag}, [&] { estimator::ValidateDerivOrder(deriv, order); });
}

/// n for `--window window_s` at `--ts ts_s`, or UsageError naming --window.
inline int WindowSamples(double window_s, double ts_s) {
  RequirePositive("--window", window_s, "seconds");
  return DesignChecked({}, [&] { return estimator::DesignSpec::SamplesForWindow(window_s, ts_s); });
}

/// Checks a whole design (estimator::DesignSpec::Validate) whose n came from --n, or from
/// `--window window_s` when `window_given`; UsageError naming the flag of the refused field.
inline void RequireDesign(const estimator::DesignSpec& spec, bool window_given, double window_s) {
  DesignChecked({.n = window_given ? "--window " + Num(window_s) + ": n" : "--n"},
                [&] { spec.Validate(); });
}

/// Parses --at (end, center or seconds after the oldest sample) and checks it lies in the
/// window of `window_s` seconds (estimator::EvalPoint::Parse); UsageError naming --at.
inline estimator::EvalPoint ParseAt(const std::string& text, double window_s) {
  return DesignChecked({}, [&] { return estimator::EvalPoint::Parse(text, window_s); });
}

/// The design flags of `design` and `montecarlo`: --n or --window, --ts, --deriv, --order, --at.
struct DesignOptions {
  int n = 250;
  double window_s = NAN;
  double ts_s = 0.001;
  int deriv = 1;
  int order = -1;  ///< -1: M = j (minimal noise)
  std::string at = "end";
  CLI::Option* window = nullptr;  ///< set by Add; counts whether --window was given

  /// Adds the six options to `sub` (this object must outlive the parse).
  void Add(CLI::App* sub) {
    auto* n_opt = sub->add_option("--n", n, "window length in sampling intervals (n+1 samples)")
                      ->capture_default_str();
    window = sub->add_option("--window", window_s, "window length T in seconds, instead of --n");
    n_opt->excludes(window);
    sub->add_option("--ts", ts_s, "sampling time Ts in seconds")->capture_default_str();
    sub->add_option("--deriv", deriv, "derivative j to estimate")->capture_default_str();
    sub->add_option("--order", order, "polynomial order M >= j (default: M = j)");
    sub->add_option("--at", at, "evaluation point: end (online), center, or seconds after the oldest sample")
        ->capture_default_str();
  }

  /// The checked design; UsageError naming the flag and the value of the first bad one.
  estimator::DesignSpec Spec() const {
    RequirePositive("--ts", ts_s, "seconds");
    estimator::DesignSpec spec;
    spec.deriv = deriv;
    spec.order = order < 0 ? deriv : order;
    RequireDerivOrder(spec.deriv, spec.order);
    spec.ts_s = ts_s;
    const bool window_given = window != nullptr && window->count() > 0;
    spec.n = window_given ? WindowSamples(window_s, ts_s) : n;
    RequireDesign(spec, window_given, window_s);
    spec.at = ParseAt(at, spec.window_s());
    return spec;
  }
};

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

/// Splits a comma-separated `text` of `flag` into its items; UsageError for an empty item.
inline std::vector<std::string> ParseList(const std::string& flag, const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item.empty()) throw UsageError(flag + " '" + text + "' has an empty item");
    out.push_back(item);
  }
  if (out.empty() || text.back() == ',') throw UsageError(flag + " '" + text + "' has an empty item");
  return out;
}

/// Parses a comma-separated list of numbers ("0.001,0.01") for `flag`.
inline std::vector<double> ParseDoubleList(const std::string& flag, const std::string& text) {
  std::vector<double> out;
  for (const std::string& item : ParseList(flag, text)) {
    std::size_t used = 0;
    double v = 0.0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size()) {
      throw UsageError(flag + " " + text + ": '" + item + "' is not a number");
    }
    out.push_back(v);
  }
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
