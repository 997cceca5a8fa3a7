#pragma once
/// @file
/// Why a sample was refused: one list for the streaming estimator, the variant bank, the
/// `derivlab estimate` command and the estimator service (which maps it to the message's
/// RejectReason), with the order and finiteness checks that decide it.

#include <cmath>
#include <cstdint>
#include <optional>

namespace derivlab::estimator {

/// Why a sample (or a whole measurement) was not used; kNone when it was.
enum class Refusal : std::uint8_t {
  kNone,        ///< accepted
  kNonFinite,   ///< NaN or ±Inf value or time
  kDuplicate,   ///< the same timestamp (or sequence number) as the newest accepted one
  kOutOfOrder,  ///< older timestamp (or sequence number) than the newest accepted one
  kNoChannel,   ///< the measurement lacks the variant's channel
};

/// "none", "non-finite", "duplicate", "out of order" or "no such channel".
const char* ToString(Refusal r);

/// The order check on a timestamp or sequence number `key` against the newest accepted one:
/// kDuplicate when equal, kOutOfOrder when older, kNone when newer.
template <class Key>
constexpr Refusal CheckOrder(const Key& key, const Key& newest) {
  if (key == newest) return Refusal::kDuplicate;
  if (key < newest) return Refusal::kOutOfOrder;
  return Refusal::kNone;
}

/// The check on one sample (`t_s` seconds, value `y`) given the newest accepted timestamp
/// (std::nullopt before the first): kNonFinite when either is NaN/±Inf, else CheckOrder.
/// Inline: it runs once per sample in the streaming estimator.
inline Refusal CheckSample(double t_s, double y, std::optional<double> newest_t_s) {
  if (!std::isfinite(t_s) || !std::isfinite(y)) return Refusal::kNonFinite;
  return newest_t_s ? CheckOrder(t_s, *newest_t_s) : Refusal::kNone;
}

}  // namespace derivlab::estimator
