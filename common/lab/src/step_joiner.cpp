#include "derivlab/lab/step_joiner.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace derivlab::lab {

double JoinedEstimate::D(std::size_t k) const {
  return usable && k < d.size() ? d[k] : std::numeric_limits<double>::quiet_NaN();
}

const JoinedEstimate* JoinedStep::estimate(std::size_t index) const {
  return index < estimates.size() && estimates[index] ? &*estimates[index] : nullptr;
}

const char* ToString(GapReason reason) {
  switch (reason) {
    case GapReason::kNoMeasurement: return "no measurement";
    case GapReason::kNoEstimates: return "no estimates";
  }
  return "?";
}

StepJoiner::StepJoiner(StepJoinerConfig config, GapHandler on_gap)
    : config_(std::move(config)), on_gap_(std::move(on_gap)) {
  if (config_.channels.empty()) throw std::invalid_argument("StepJoinerConfig.channels: empty (need at least one)");
  for (std::size_t i = 0; i < config_.channels.size(); ++i) {
    const auto& c = config_.channels[i];
    if (c.empty()) throw std::invalid_argument("StepJoinerConfig.channels[" + std::to_string(i) + "]: empty name");
    if (std::find(config_.channels.begin(), config_.channels.begin() + i, c) != config_.channels.begin() + i) {
      throw std::invalid_argument("StepJoinerConfig.channels[" + std::to_string(i) + "]: \"" + c + "\" repeated");
    }
  }
  if (config_.variant_sets.empty()) {
    throw std::invalid_argument("StepJoinerConfig.variant_sets: empty (need at least one set)");
  }
  for (std::size_t s = 0; s < config_.variant_sets.size(); ++s) {
    const auto& set = config_.variant_sets[s];
    if (set.empty()) throw std::invalid_argument("StepJoinerConfig.variant_sets[" + std::to_string(s) + "]: empty");
    std::vector<std::size_t> indices;
    for (const auto& v : set) {
      if (v.empty()) {
        throw std::invalid_argument("StepJoinerConfig.variant_sets[" + std::to_string(s) + "]: empty variant id");
      }
      auto it = std::find(variants_.begin(), variants_.end(), v);
      if (it == variants_.end()) it = variants_.insert(variants_.end(), v);
      indices.push_back(static_cast<std::size_t>(it - variants_.begin()));
    }
    sets_.push_back(std::move(indices));
  }
}

std::size_t StepJoiner::VariantIndex(std::string_view variant) const {
  const auto it = std::find(variants_.begin(), variants_.end(), variant);
  if (it == variants_.end()) {
    throw std::invalid_argument("StepJoiner: variant \"" + std::string(variant) + "\" is in no variant set");
  }
  return static_cast<std::size_t>(it - variants_.begin());
}

void StepJoiner::SelectVariantSet(std::size_t index) {
  if (index >= sets_.size()) {
    throw std::out_of_range("StepJoiner::SelectVariantSet: index " + std::to_string(index) + " >= " +
                            std::to_string(sets_.size()) + " sets");
  }
  set_ = index;
}

StepJoiner::Pending& StepJoiner::At(std::uint64_t seq) {
  Pending& p = pending_[seq];
  if (p.estimates.empty()) p.estimates.resize(variants_.size());
  return p;
}

Added StepJoiner::AddMeasurement(std::uint64_t seq, double t_s,
                                 std::span<const std::pair<std::string_view, double>> channels,
                                 Clock::time_point received) {
  if (seq < next_seq_) return Added::kLate;
  const double kNaN = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> values(config_.channels.size(), kNaN);
  std::vector<bool> found(config_.channels.size(), false);
  for (const auto& [name, value] : channels) {
    for (std::size_t i = 0; i < config_.channels.size(); ++i) {
      if (name == config_.channels[i]) {
        values[i] = value;
        found[i] = true;
      }
    }
  }
  if (std::find(found.begin(), found.end(), false) != found.end()) return Added::kMissingChannel;
  if (config_.reject_non_finite &&
      (!std::isfinite(t_s) || !std::all_of(values.begin(), values.end(), [](double v) { return std::isfinite(v); }))) {
    return Added::kNonFinite;
  }
  Pending& p = At(seq);
  if (p.have_meas) return Added::kDuplicate;
  p.have_meas = true;
  p.t_s = t_s;
  p.values = std::move(values);
  p.since = received;
  return Added::kAccepted;
}

Added StepJoiner::AddEstimate(std::string_view variant, std::uint64_t source_seq, std::span<const double> d,
                              bool usable) {
  const auto it = std::find(variants_.begin(), variants_.end(), variant);
  if (it == variants_.end()) return Added::kUnknownVariant;
  if (source_seq < next_seq_) return Added::kLate;
  auto& slot = At(source_seq).estimates[static_cast<std::size_t>(it - variants_.begin())];
  if (slot) return Added::kDuplicate;
  slot = JoinedEstimate{usable, usable ? std::vector<double>(d.begin(), d.end()) : std::vector<double>{}};
  return Added::kAccepted;
}

bool StepJoiner::Complete(const Pending& p) const {
  if (!p.have_meas) return false;
  if (!require_estimates_) return true;
  return std::all_of(sets_[set_].begin(), sets_[set_].end(), [&](std::size_t v) { return p.estimates[v].has_value(); });
}

void StepJoiner::Skip(std::map<std::uint64_t, Pending>::iterator to, GapReason reason) {
  const Gap gap{next_seq_, to->first - 1, to->first, reason};
  started_ = true;
  gaps_ += gap.count();
  next_seq_ = to->first;
  pending_.erase(pending_.begin(), to);
  if (on_gap_) on_gap_(gap);
}

JoinedStep StepJoiner::HandOut(std::map<std::uint64_t, Pending>::iterator it, bool bridged) {
  JoinedStep s;
  s.seq = it->first;
  s.t_s = it->second.t_s;
  s.values = std::move(it->second.values);
  s.estimates = std::move(it->second.estimates);
  s.bridged = bridged;
  if (bridged) gaps_++;
  started_ = true;
  // Everything below (only late samples of skipped steps could be there) goes with it.
  pending_.erase(pending_.begin(), std::next(it));
  next_seq_ = s.seq + 1;
  return s;
}

std::optional<JoinedStep> StepJoiner::Next() {
  if (started_ || !config_.start_at_first_sample) return NextFromHead();
  if (pending_.empty()) return std::nullopt;
  // Start at the lowest step seen so far; until a step goes out, a lower one may still come.
  const std::uint64_t before = next_seq_;
  next_seq_ = pending_.begin()->first;
  auto step = NextFromHead();
  if (!started_) next_seq_ = before;
  return step;
}

std::optional<JoinedStep> StepJoiner::NextFromHead() {
  for (;;) {
    auto it = pending_.find(next_seq_);
    if (it == pending_.end() || !it->second.have_meas) {
      const auto later = std::find_if(pending_.upper_bound(next_seq_), pending_.end(),
                                      [](const auto& kv) { return kv.second.have_meas; });
      if (later == pending_.end()) return std::nullopt;
      Skip(later, GapReason::kNoMeasurement);
      it = later;
    }
    if (Complete(it->second)) return HandOut(it, false);
    const auto later =
        std::find_if(std::next(it), pending_.end(), [this](const auto& kv) { return Complete(kv.second); });
    if (later == pending_.end()) return std::nullopt;
    if (bridging_) return HandOut(it, true);
    Skip(later, GapReason::kNoEstimates);
  }
}

bool StepJoiner::WaitingFor(std::size_t index) const {
  const auto it = pending_.find(next_seq_);
  if (it == pending_.end() || !it->second.have_meas || index >= variants_.size()) return false;
  return !it->second.estimates[index].has_value();
}

std::optional<double> StepJoiner::WaitedS(Clock::time_point now) const {
  const auto it = pending_.find(next_seq_);
  if (it == pending_.end() || !it->second.have_meas) return std::nullopt;
  return std::chrono::duration<double>(now - it->second.since).count();
}

void StepJoiner::RestartWait(Clock::time_point now) {
  const auto it = pending_.find(next_seq_);
  if (it != pending_.end() && it->second.have_meas) it->second.since = now;
}

}  // namespace derivlab::lab
