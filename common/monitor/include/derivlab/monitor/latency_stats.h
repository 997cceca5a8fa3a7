#pragma once
/// @file
/// Latency statistics with exact percentiles: every value is kept (as whole nanoseconds, 4 bytes,
/// 0 .. 4.29 s; beyond that range clamped and counted) up to a cap, after which a uniform
/// reservoir sample of the cap's size stands for the whole stream (a sketch whose percentiles
/// stay unbiased). min, max, mean and count are always exact, in double precision.

#include <cstddef>
#include <cstdint>
#include <vector>

namespace derivlab::monitor {

/// Collects latencies (seconds) and answers nearest-rank percentiles.
class LatencyStats {
 public:
  /// `max_exact` values are kept verbatim (≥ 1); beyond that a reservoir of that size is kept.
  /// Throws std::invalid_argument if max_exact is 0.
  explicit LatencyStats(std::size_t max_exact = std::size_t{1} << 16, std::uint64_t seed = 1);

  /// Adds one latency in seconds. A non-finite value is not added; it is counted in rejected().
  void Add(double latency_s);

  /// Nearest-rank percentile, p in [0, 100]: the smallest kept value v such that at least p % of
  /// the kept values are ≤ v (p = 0 gives the minimum), to the nanosecond. NaN when nothing was
  /// added. Exact while count() ≤ max_exact. Throws std::invalid_argument for p outside [0, 100].
  double Percentile(double p) const;

  std::uint64_t count() const noexcept { return count_; }
  std::uint64_t rejected() const noexcept { return rejected_; }
  /// Values outside 0 .. 4.29 s, kept as the nearest end of that range (min/max stay exact).
  std::uint64_t clamped() const noexcept { return clamped_; }
  /// True while every value added is kept, so percentiles are exact.
  bool exact() const noexcept { return count_ <= max_exact_; }
  double min_s() const noexcept;   ///< NaN when empty
  double max_s() const noexcept;   ///< NaN when empty
  double mean_s() const noexcept;  ///< NaN when empty

 private:
  std::size_t max_exact_;
  std::uint64_t rng_;
  std::vector<std::uint32_t> kept_;  // nanoseconds
  std::uint64_t count_ = 0;
  std::uint64_t rejected_ = 0;
  std::uint64_t clamped_ = 0;
  double min_ = 0.0;
  double max_ = 0.0;
  double sum_ = 0.0;
};

}  // namespace derivlab::monitor
