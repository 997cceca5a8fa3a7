#pragma once
/// @file
/// Joins a plant's measurement of step k (Measurement.seq) with the estimates of the same
/// step (Estimate.source_seq) from a set of estimator variants, and hands out the joined steps
/// in order of k with one gap policy: a step whose measurement, or whose estimates, will not
/// come any more is skipped (counted as gaps) once a later step shows it (see Next()).
/// Plain C++: the caller decodes the DDS samples and feeds their fields.

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace derivlab::lab {

/// One variant's estimate of one step.
struct JoinedEstimate {
  /// False: the estimator published the step without a valid estimate (not ready, rejected
  /// input); no other estimate of that step will come from this variant.
  bool usable = false;
  /// d[k] = the k-th derivative (unit/s^k), k = 0..order; empty when not usable.
  std::vector<double> d;
  /// d[k], or NaN when not usable or k is above the fitted order.
  double D(std::size_t k) const;
};

/// A step handed out by StepJoiner::Next().
struct JoinedStep {
  std::uint64_t seq = 0;       ///< the plant's step index k
  double t_s = 0.0;            ///< the measurement's time stamp (s, plant time)
  std::vector<double> values;  ///< the measured values, in the order of the joiner's channels
  /// By variant index (StepJoiner::VariantIndex); empty optional: none arrived.
  std::vector<std::optional<JoinedEstimate>> estimates;
  /// True: the selected variant set is incomplete and a later step is complete; handed out
  /// for bridging (AllowBridging) and counted as one gap.
  bool bridged = false;
  /// The estimate of variant `index`, or nullptr when none arrived.
  const JoinedEstimate* estimate(std::size_t index) const;
};

/// Why a range of steps was skipped.
enum class GapReason {
  kNoMeasurement,  ///< a later step has its measurement, these never had one
  kNoEstimates,    ///< a later step is complete, these lack estimates and bridging is off
};
const char* ToString(GapReason reason);

/// Steps first..last (inclusive) were skipped; Next() goes on at `resume`.
struct Gap {
  std::uint64_t first = 0, last = 0, resume = 0;
  GapReason reason = GapReason::kNoMeasurement;
  std::uint64_t count() const { return last - first + 1; }
};

/// What happened to a sample given to StepJoiner.
enum class Added {
  kAccepted,        ///< stored
  kLate,            ///< its step was handed out or skipped already
  kDuplicate,       ///< its step already has one from the same source: the first one is kept
  kMissingChannel,  ///< the measurement lacks one of the joiner's channels
  kNonFinite,       ///< a channel value or t_s is not finite (with reject_non_finite)
  kUnknownVariant,  ///< the variant is in none of the joiner's variant sets
};

/// What the joiner joins.
struct StepJoinerConfig {
  /// Measurement channels every step needs (e.g. "x", "phi"); at least one, distinct.
  std::vector<std::string> channels;
  /// Alternative sets of variant ids; the selected one (SelectVariantSet, first by default)
  /// completes a step. At least one non-empty set; a variant may be in several sets.
  std::vector<std::vector<std::string>> variant_sets;
  /// Refuse measurements with a non-finite t_s or channel value (Added::kNonFinite).
  bool reject_non_finite = false;
  /// false: the join starts at step 0 (steps before the first sample are gaps); true: at the
  /// lowest step any sample arrived for before the first step was handed out or skipped
  /// (a node that joins a running plant has no gap for what it never listened to).
  bool start_at_first_sample = false;
};

/// Called for every skipped range, before Next() hands out the step after it.
using GapHandler = std::function<void(const Gap&)>;

/// The join of measurements and estimates by step index. Not thread-safe.
class StepJoiner {
 public:
  using Clock = std::chrono::steady_clock;

  /// Throws std::invalid_argument naming the field and value (no channel, an empty or
  /// repeated channel name, no variant set, an empty set, an empty variant id).
  explicit StepJoiner(StepJoinerConfig config, GapHandler on_gap = {});

  /// Adds the measurement of step `seq` taken at `t_s` (s); `channels` are (name, value)
  /// pairs, of which those named in the config are kept (others are ignored). `received` is
  /// when it arrived (for WaitedS).
  Added AddMeasurement(std::uint64_t seq, double t_s, std::span<const std::pair<std::string_view, double>> channels,
                       Clock::time_point received = Clock::now());
  /// Adds `variant`'s estimate of step `source_seq`: d[0..order] when `usable`.
  Added AddEstimate(std::string_view variant, std::uint64_t source_seq, std::span<const double> d, bool usable);

  /// Chooses which of the config's variant sets completes a step from now on. Throws
  /// std::out_of_range for an index past the sets.
  void SelectVariantSet(std::size_t index);
  /// false: the measurement alone completes a step (estimates are no longer needed).
  void RequireEstimates(bool required) { require_estimates_ = required; }
  /// true: a step with its measurement whose selected estimates are incomplete is handed out
  /// (bridged = true, one gap) once a later step is complete, instead of being skipped.
  void AllowBridging(bool allowed) { bridging_ = allowed; }

  /// The next step in order of seq, or nothing when it must wait. The policy, at the step
  /// `next_seq()`:
  /// - without its measurement: skipped (gap kNoMeasurement) up to the first later step that
  ///   has one, if any, else wait;
  /// - with the measurement but an incomplete selected set: if a later step is complete,
  ///   bridged (AllowBridging) or skipped up to it (gap kNoEstimates), else wait;
  /// - complete: handed out.
  /// Each stream is in order (one reliable writer per stream), so a later complete step
  /// means the missing parts were lost or published before the reader listened.
  std::optional<JoinedStep> Next();

  /// The step Next() waits for (everything below was handed out or skipped; with
  /// start_at_first_sample 0 until the first step was).
  std::uint64_t next_seq() const noexcept { return next_seq_; }
  /// True while next_seq() has its measurement but not variant `index`'s estimate.
  bool WaitingFor(std::size_t index) const;
  /// Seconds next_seq() has waited since its measurement arrived (or since RestartWait);
  /// nothing when its measurement is not here.
  std::optional<double> WaitedS(Clock::time_point now = Clock::now()) const;
  /// Restarts the WaitedS clock of next_seq() at `now`.
  void RestartWait(Clock::time_point now = Clock::now());

  /// Index of `variant` in variants(); throws std::invalid_argument when it is not in any set.
  std::size_t VariantIndex(std::string_view variant) const;
  /// Every distinct variant id of the sets, in order of first appearance.
  const std::vector<std::string>& variants() const noexcept { return variants_; }
  /// Steps skipped plus steps bridged, since construction.
  std::uint64_t gaps() const noexcept { return gaps_; }

 private:
  struct Pending {
    bool have_meas = false;
    double t_s = 0.0;
    std::vector<double> values;
    std::vector<std::optional<JoinedEstimate>> estimates;
    Clock::time_point since;
  };
  Pending& At(std::uint64_t seq);
  bool Complete(const Pending& p) const;
  void Skip(std::map<std::uint64_t, Pending>::iterator to, GapReason reason);
  JoinedStep HandOut(std::map<std::uint64_t, Pending>::iterator it, bool bridged);
  std::optional<JoinedStep> NextFromHead();

  StepJoinerConfig config_;
  GapHandler on_gap_;
  std::vector<std::string> variants_;
  std::vector<std::vector<std::size_t>> sets_;  // variant indices per set
  std::size_t set_ = 0;
  bool require_estimates_ = true;
  bool bridging_ = false;
  std::map<std::uint64_t, Pending> pending_;
  std::uint64_t next_seq_ = 0;
  bool started_ = false;  // a step was handed out or skipped
  std::uint64_t gaps_ = 0;
};

}  // namespace derivlab::lab
