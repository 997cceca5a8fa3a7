#pragma once
/// @file
/// The live A/B comparison: ground truth per channel and one tracker per variant, discovered
/// from the estimates as they come. No DDS here: services/monitor feeds it.

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "derivlab/monitor/truth_store.h"
#include "derivlab/monitor/variant_tracker.h"

namespace derivlab::monitor {

/// Settings of a Monitor.
struct MonitorConfig {
  TrackerConfig tracker;
  /// Truth kept per channel (s); must cover record_s and the delay window plus the search range
  /// and the longest estimator window. 0 picks record_s + delay_window_s + search max + 2 s.
  double truth_keep_s = 0.0;
  /// Throws std::invalid_argument naming the field and value.
  void Validate() const;
  double EffectiveTruthKeepS() const;
};

/// Aligns every variant's estimates with the truth of its channel.
class Monitor {
 public:
  /// Throws std::invalid_argument for a bad config.
  explicit Monitor(const MonitorConfig& config);

  /// Stores a truth sample of `channel` and aligns the estimates that waited for it.
  TruthStatus OnTruth(const std::string& channel, const TruthSample& sample);
  /// Takes an estimate of variant `id` on `channel`; a new id starts a new tracker.
  /// Returns true when the variant was seen for the first time.
  bool OnEstimate(const std::string& id, const std::string& channel, const EstimateSample& e);

  /// The same for a tracker and truth store found before (Find, TruthFor): no lookup by name,
  /// the per-estimate path of a reader that caches them.
  static void OnEstimate(VariantTracker& tracker, const TruthStore& truth, const EstimateSample& e);
  /// The truth store of `channel`, created empty when none arrived yet; it stays at this
  /// address for the Monitor's life.
  const TruthStore& TruthFor(const std::string& channel) { return StoreFor(channel); }

  /// The tracker of `id`, or nullptr.
  VariantTracker* Find(const std::string& id);
  const VariantTracker* Find(const std::string& id) const;
  /// Trackers in the order their variants were discovered.
  const std::vector<std::unique_ptr<VariantTracker>>& trackers() const noexcept {
    return trackers_;
  }
  /// The truth of `channel`, or nullptr if none arrived.
  const TruthStore* Truth(const std::string& channel) const;
  /// Current figures of every variant, in discovery order.
  std::vector<VariantSummary> Summaries() const;
  const MonitorConfig& config() const noexcept { return config_; }

 private:
  TruthStore& StoreFor(const std::string& channel);
  MonitorConfig config_;
  std::map<std::string, TruthStore> truth_;
  std::vector<std::unique_ptr<VariantTracker>> trackers_;
  std::map<std::string, VariantTracker*> by_id_;
  std::map<std::string, std::vector<VariantTracker*>> by_channel_;
};

}  // namespace derivlab::monitor
