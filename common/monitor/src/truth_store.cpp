#include "derivlab/monitor/truth_store.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace derivlab::monitor {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}

TruthStore::TruthStore(double keep_s, std::uint64_t max_bridge)
    : keep_s_(keep_s), max_bridge_(max_bridge) {
  if (!(keep_s > 0.0)) {
    throw std::invalid_argument("TruthStore: keep_s " + std::to_string(keep_s) + " is not > 0");
  }
  if (max_bridge == 0) throw std::invalid_argument("TruthStore: max_bridge must be >= 1");
}

TruthStatus TruthStore::Add(const TruthSample& s) {
  if (!std::isfinite(s.t_s) || !std::isfinite(s.d[0])) {
    ++counters_.non_finite;
    return TruthStatus::kNonFinite;
  }
  if (!ring_.empty()) {
    const std::uint64_t newest = newest_seq();
    if (s.seq == newest) {
      ++counters_.duplicates;
      return TruthStatus::kDuplicate;
    }
    if (s.seq < newest) {
      ++counters_.out_of_order;
      return TruthStatus::kOutOfOrder;
    }
    const std::uint64_t skipped = s.seq - newest - 1;
    if (skipped >= max_bridge_) {
      ++counters_.resets;
      counters_.missing += skipped;
      ring_.clear();
    } else {
      counters_.missing += skipped;
      if (skipped == 0) {
        const double dt = s.t_s - ring_.back().t_s;
        if (dt > 0.0) ts_s_ = dt;
      }
      TruthSample hole;
      hole.d.fill(kNaN);
      hole.t_s = kNaN;
      for (std::uint64_t k = 0; k < skipped; ++k) {
        hole.seq = newest + 1 + k;
        ring_.push_back(hole);
      }
    }
  }
  if (ring_.empty()) first_seq_ = s.seq;
  ring_.push_back(s);
  ++counters_.stored;
  // Forget what is older than keep_s before the newest sample (placeholders go with it).
  while (ring_.size() > 1 &&
         (std::isnan(ring_.front().t_s) || ring_.front().t_s < s.t_s - keep_s_)) {
    ring_.pop_front();
    ++first_seq_;
  }
  return TruthStatus::kStored;
}

const TruthSample* TruthStore::Get(std::uint64_t seq) const {
  if (ring_.empty() || seq < first_seq_ || seq > newest_seq()) return nullptr;
  const TruthSample& s = ring_[seq - first_seq_];
  return std::isnan(s.t_s) ? nullptr : &s;
}

double TruthStore::Interpolate(double seq_pos, int deriv) const {
  if (deriv < 0 || deriv > kTruthMaxDeriv || !std::isfinite(seq_pos) || seq_pos < 0) return kNaN;
  const double lo_f = std::floor(seq_pos);
  const auto lo = static_cast<std::uint64_t>(lo_f);
  const double frac = seq_pos - lo_f;
  const TruthSample* a = Get(lo);
  if (!a) return kNaN;
  if (frac < 1e-12) return a->d[deriv];
  const TruthSample* b = Get(lo + 1);
  if (!b) return kNaN;
  return a->d[deriv] + frac * (b->d[deriv] - a->d[deriv]);
}

}  // namespace derivlab::monitor
