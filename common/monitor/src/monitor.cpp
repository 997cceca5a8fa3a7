#include "derivlab/monitor/monitor.h"

#include <cmath>
#include <stdexcept>

namespace derivlab::monitor {

void MonitorConfig::Validate() const {
  tracker.Validate();
  if (!(truth_keep_s >= 0.0) || !std::isfinite(truth_keep_s)) {
    throw std::invalid_argument("truth_keep_s " + std::to_string(truth_keep_s) +
                                " must be >= 0 (0: automatic)");
  }
}

double MonitorConfig::EffectiveTruthKeepS() const {
  if (truth_keep_s > 0.0) return truth_keep_s;
  return tracker.record_s + tracker.delay_window_s + std::max(0.0, tracker.delay_search_max_s) +
         2.0;
}

Monitor::Monitor(const MonitorConfig& config) : config_(config) { config_.Validate(); }

TruthStore& Monitor::StoreFor(const std::string& channel) {
  auto it = truth_.find(channel);
  if (it == truth_.end()) {
    it = truth_.emplace(channel, TruthStore(config_.EffectiveTruthKeepS())).first;
  }
  return it->second;
}

TruthStatus Monitor::OnTruth(const std::string& channel, const TruthSample& sample) {
  TruthStore& store = StoreFor(channel);
  const TruthStatus st = store.Add(sample);
  if (st == TruthStatus::kStored) {
    auto it = by_channel_.find(channel);
    if (it != by_channel_.end()) {
      for (VariantTracker* t : it->second) t->Advance(store);
    }
  }
  return st;
}

bool Monitor::OnEstimate(const std::string& id, const std::string& channel,
                         const EstimateSample& e) {
  bool is_new = false;
  auto it = by_id_.find(id);
  if (it == by_id_.end()) {
    trackers_.push_back(std::make_unique<VariantTracker>(id, channel, config_.tracker));
    it = by_id_.emplace(id, trackers_.back().get()).first;
    by_channel_[channel].push_back(trackers_.back().get());
    is_new = true;
  }
  VariantTracker& t = *it->second;
  t.Offer(e);
  t.Advance(StoreFor(t.channel()));
  return is_new;
}

void Monitor::OnEstimate(VariantTracker& tracker, const TruthStore& truth, const EstimateSample& e) {
  tracker.Offer(e);
  tracker.Advance(truth);
}

VariantTracker* Monitor::Find(const std::string& id) {
  auto it = by_id_.find(id);
  return it == by_id_.end() ? nullptr : it->second;
}
const VariantTracker* Monitor::Find(const std::string& id) const {
  auto it = by_id_.find(id);
  return it == by_id_.end() ? nullptr : it->second;
}

const TruthStore* Monitor::Truth(const std::string& channel) const {
  auto it = truth_.find(channel);
  return it == truth_.end() ? nullptr : &it->second;
}

std::vector<VariantSummary> Monitor::Summaries() const {
  static const TruthStore kEmpty(1.0);
  std::vector<VariantSummary> out;
  out.reserve(trackers_.size());
  for (const auto& t : trackers_) {
    const TruthStore* truth = Truth(t->channel());
    out.push_back(t->Summary(truth ? *truth : kEmpty));
  }
  return out;
}

}  // namespace derivlab::monitor
