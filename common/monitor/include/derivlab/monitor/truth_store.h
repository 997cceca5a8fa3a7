#pragma once
/// @file
/// The recent ground truth of one channel, indexed by the plant's sequence number.

#include <array>
#include <cstdint>
#include <deque>
#include <optional>

namespace derivlab::monitor {

/// Highest derivative order the monitor keeps from the truth (value = order 0).
inline constexpr int kTruthMaxDeriv = 6;

/// One ground-truth sample of one channel.
struct TruthSample {
  std::uint64_t seq = 0;  ///< the plant's sequence number (shared with the measurement)
  double t_s = 0.0;       ///< sample time in seconds
  /// d[k] = x^(k)(t_s), k = 0..kTruthMaxDeriv; NaN for an order the plant does not provide.
  std::array<double, kTruthMaxDeriv + 1> d{};
};

/// What happened to one truth sample offered to the store.
enum class TruthStatus : std::uint8_t { kStored, kDuplicate, kOutOfOrder, kNonFinite };

/// Counters of the truth stream.
struct TruthCounters {
  std::uint64_t stored = 0;
  std::uint64_t duplicates = 0;
  std::uint64_t out_of_order = 0;
  std::uint64_t non_finite = 0;     ///< samples whose time or value was not finite
  std::uint64_t missing = 0;        ///< sequence numbers skipped by the stream
  std::uint64_t resets = 0;         ///< jumps too large to bridge (history restarted)
};

/// Ring of recent truth samples with O(1) lookup by sequence number. Sequence numbers the
/// stream skipped are held as NaN placeholders so lookups stay O(1); a jump of more than
/// `max_bridge` numbers restarts the history. Samples older than `keep_s` seconds before the
/// newest are forgotten.
class TruthStore {
 public:
  /// Throws std::invalid_argument unless keep_s > 0 and max_bridge ≥ 1.
  explicit TruthStore(double keep_s = 60.0, std::uint64_t max_bridge = 100000);

  /// Stores a sample if it is newer than the newest; otherwise counts it and ignores it.
  TruthStatus Add(const TruthSample& s);

  /// The sample with sequence number `seq`, if held (placeholders and forgotten ones: none).
  const TruthSample* Get(std::uint64_t seq) const;
  /// x^(deriv) at a fractional sequence position (linear interpolation between neighbours);
  /// NaN when a neighbour is missing or the order is unknown.
  double Interpolate(double seq_pos, int deriv) const;

  bool empty() const noexcept { return ring_.empty(); }
  std::uint64_t first_seq() const noexcept { return first_seq_; }
  std::uint64_t newest_seq() const noexcept { return first_seq_ + ring_.size() - 1; }
  std::size_t size() const noexcept { return ring_.size(); }
  /// The sampling time seen between consecutive sequence numbers (0 until two have arrived).
  double ts_s() const noexcept { return ts_s_; }
  const TruthCounters& counters() const noexcept { return counters_; }

 private:
  double keep_s_;
  std::uint64_t max_bridge_;
  std::deque<TruthSample> ring_;  // ring_[i] has seq first_seq_ + i
  std::uint64_t first_seq_ = 0;
  double ts_s_ = 0.0;
  TruthCounters counters_;
};

}  // namespace derivlab::monitor
