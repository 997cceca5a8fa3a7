#pragma once
/// @file
/// The figures of one timing quantity a service measured over its run: count, nearest-rank
/// percentiles p50, p90, p99, p99.9 and the maximum, in the quantity's unit (ms, or plant steps),
/// and for the plant's "command_age" what its steps applied. Plain data: the services publish
/// it (service::TimingWriter, TimingStats on "derivlab/timing"), the scenario reports it. The
/// quantities are named in idl/dds/lab_types.idl (TimingStats).

#include <cstdint>
#include <string>

#include "derivlab/monitor/latency_stats.h"

namespace derivlab::monitor {

/// What a free-running plant applied at its steps.
struct AppliedSteps {
  std::uint64_t own = 0;      ///< the command for that very step
  std::uint64_t planned = 0;  ///< a plan entry of an earlier command
  std::uint64_t held = 0;     ///< an earlier command's u (zero-order hold)
  std::uint64_t zero = 0;     ///< u = 0: no recent command
  std::uint64_t total() const noexcept { return own + planned + held + zero; }
};

/// One quantity's figures, in its unit.
struct TimingFigures {
  std::string source;         ///< the service that measured
  std::string quantity, unit; ///< "command_lateness" / "ms", "command_age" / "steps", ...
  std::uint64_t count = 0;
  double p50 = 0.0, p90 = 0.0, p99 = 0.0, p999 = 0.0, max = 0.0;  ///< NaN when count is 0
  AppliedSteps steps;         ///< command_age only; all 0 otherwise
  /// "command_lateness [ms]: n = 9100, p50 0.012, p90 0.031, p99 0.4, p99.9 3.1, max 12", and
  /// "; steps applied: ..." when steps has any.
  std::string Summary() const;
};

/// The figures of `stats` (values in seconds) in units of `unit_s` seconds (1e-3: ms; the
/// plant's Ts: steps). Throws std::invalid_argument unless unit_s > 0.
TimingFigures FiguresOf(const std::string& quantity, const std::string& unit, double unit_s,
                        const LatencyStats& stats);

}  // namespace derivlab::monitor
