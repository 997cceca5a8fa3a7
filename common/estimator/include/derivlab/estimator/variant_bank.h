#pragma once
/// @file
/// The estimator variants one derivlab-estimator process hosts, with no DDS: each variant is a
/// derivlab::estimator::StreamingEstimator on one measurement channel plus its design's predictions
/// (delay, noise standard deviation). Measurements are checked once for their sequence number
/// (duplicate / out of order / gap) and then fed to every variant; add, change and remove
/// happen between two measurements.

#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "derivlab/estimator/design.h"
#include "derivlab/estimator/refusal.h"
#include "derivlab/estimator/streaming.h"

namespace derivlab::estimator {

/// The parameters of one variant.
struct VariantSpec {
  std::string id;
  std::string channel;
  int deriv = 1;           ///< j
  int order = 1;           ///< M
  double window_s = 0.05;  ///< T (a whole number of Ts)
  EvalPoint at = EvalPoint::End();
};

/// A requested change; unset members keep their value.
struct VariantChange {
  std::optional<std::string> channel;
  std::optional<int> deriv;
  std::optional<int> order;
  std::optional<double> window_s;
  std::optional<EvalPoint> at;
};

/// One variant's output for one measurement.
struct VariantOutput {
  const VariantSpec* spec = nullptr;
  std::uint64_t seq = 0;              ///< the variant's output counter, 1, 2, ...
  std::uint32_t revision = 0;         ///< accepted changes so far
  Refusal refusal = Refusal::kNone;
  Estimate estimate;                  ///< valid when refusal == kNone
  double window_s = 0;
  double eval_offset_s = 0;
  double predicted_delay_s = 0;
  double predicted_std = 0;
};

/// Sequence-number bookkeeping of one source.
struct SequenceCheck {
  Refusal refusal = Refusal::kNone;  ///< kNone, kDuplicate or kOutOfOrder
  std::uint64_t missing = 0;  ///< sequence numbers skipped before this one (a gap)
};

/// The variants of one estimator process. Not thread-safe: one loop thread drives it.
class VariantBank {
 public:
  /// `ts_s` the nominal sampling period, `sigma` the sensor noise standard deviation for the
  /// predicted std, `history_s` extra history kept for hot swaps. Throws std::invalid_argument.
  VariantBank(double ts_s, double sigma, double history_s);

  /// Adds a variant; throws std::invalid_argument naming the variant, the field and the value
  /// (duplicate id, order below deriv, window not a whole number of Ts, ...).
  void Add(const VariantSpec& spec);
  /// Changes a variant between two samples, keeping its history and output counter. Throws
  /// std::invalid_argument (unknown id or bad values); the old configuration then stays.
  void Change(const std::string& id, const VariantChange& change);
  /// Removes a variant; false when there is none of that id.
  bool Remove(const std::string& id);
  bool Has(const std::string& id) const { return variants_.count(id) != 0; }
  std::size_t size() const { return variants_.size(); }
  /// The spec of variant `id`, or nullptr.
  const VariantSpec* Find(const std::string& id) const;
  std::vector<std::string> Ids() const;

  /// Checks the sequence number `seq` of `source` against the newest accepted one; accepted
  /// numbers become the newest.
  SequenceCheck CheckSequence(const std::string& source, std::uint64_t seq);

  /// Feeds one measurement (already sequence-checked) to every variant; `value_of(channel)`
  /// returns the channel's value or std::nullopt when absent (Refusal::kNoChannel). Appends one
  /// output per variant.
  template <class ValueOf>
  void Feed(double t_s, ValueOf&& value_of, std::vector<VariantOutput>& out);
  /// Appends an output with `refusal` for every variant (a measurement refused as a whole).
  void RefuseAll(Refusal refusal, std::vector<VariantOutput>& out);

 private:
  struct Variant {
    VariantSpec spec;
    StreamingEstimator stream;
    double predicted_delay_s = 0;
    double predicted_std = 0;
    double eval_offset_s = 0;
    std::uint64_t seq = 0;
    std::uint32_t revision = 0;
  };
  StreamConfig ConfigFor(const VariantSpec& spec) const;
  void Predict(Variant& v) const;
  VariantOutput Output(Variant& v, Refusal r);
  void FeedOne(Variant& v, double t_s, std::optional<double> y, std::vector<VariantOutput>& out);

  double ts_s_;
  double sigma_;
  int history_samples_;
  std::map<std::string, Variant> variants_;
  std::map<std::string, std::uint64_t> newest_seq_;
};

template <class ValueOf>
void VariantBank::Feed(double t_s, ValueOf&& value_of, std::vector<VariantOutput>& out) {
  for (auto& [id, v] : variants_) FeedOne(v, t_s, value_of(v.spec.channel), out);
}

}  // namespace derivlab::estimator
