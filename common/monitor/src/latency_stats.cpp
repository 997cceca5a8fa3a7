#include "derivlab/monitor/latency_stats.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace derivlab::monitor {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// splitmix64: small, fast and good enough to pick reservoir slots.
std::uint64_t Next(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
}  // namespace

LatencyStats::LatencyStats(std::size_t max_exact, std::uint64_t seed)
    : max_exact_(max_exact), rng_(seed) {
  if (max_exact == 0) throw std::invalid_argument("LatencyStats: max_exact must be at least 1");
}

void LatencyStats::Add(double latency_s) {
  if (!std::isfinite(latency_s)) {
    ++rejected_;
    return;
  }
  if (count_ == 0) {
    min_ = max_ = latency_s;
  } else {
    min_ = std::min(min_, latency_s);
    max_ = std::max(max_, latency_s);
  }
  sum_ += latency_s;
  ++count_;
  const double ns = std::round(latency_s * 1e9);
  std::uint32_t v = 0;
  if (ns < 0.0 || ns > 4294967295.0) {
    ++clamped_;
    v = ns < 0.0 ? 0u : 4294967295u;
  } else {
    v = static_cast<std::uint32_t>(ns);
  }
  if (kept_.size() < max_exact_) {
    kept_.push_back(v);
    return;
  }
  // Reservoir sampling (Algorithm R): value number count_ replaces a random slot with
  // probability max_exact / count_, so the kept values stay a uniform sample of the stream.
  const std::uint64_t slot = Next(rng_) % count_;
  if (slot < max_exact_) kept_[slot] = v;
}

double LatencyStats::Percentile(double p) const {
  if (!(p >= 0.0 && p <= 100.0)) {
    throw std::invalid_argument("LatencyStats: percentile " + std::to_string(p) +
                                " is outside [0, 100]");
  }
  if (kept_.empty()) return kNaN;
  std::vector<std::uint32_t> v = kept_;
  const std::size_t n = v.size();
  // p·n/100 in that order, less a hair, so that e.g. p = 99, n = 100 gives rank 99 exactly.
  std::size_t rank =
      static_cast<std::size_t>(std::ceil(p * static_cast<double>(n) / 100.0 - 1e-9));
  if (rank < 1) rank = 1;
  if (rank > n) rank = n;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(rank - 1), v.end());
  return static_cast<double>(v[rank - 1]) * 1e-9;
}

double LatencyStats::min_s() const noexcept { return count_ ? min_ : kNaN; }
double LatencyStats::max_s() const noexcept { return count_ ? max_ : kNaN; }
double LatencyStats::mean_s() const noexcept {
  return count_ ? sum_ / static_cast<double>(count_) : kNaN;
}

}  // namespace derivlab::monitor
