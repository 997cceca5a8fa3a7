#pragma once
/// @file
/// Everything the monitor knows about one estimator variant: its estimates aligned against the
/// ground truth by source sequence number, and the figures measured from them.
///
/// How the figures are measured (all from estimates whose truth has arrived):
/// - RMS error: estimate − truth at the instant the estimate refers to (its evaluation point),
///   no shift: the error a user of the estimate sees.
/// - Delay: the shift s that minimises the mean of (x̂[k] − x^(j)[k − s])² over the last
///   `delay_window_s` of ready estimates (integer shifts over the search range, parabolic
///   refinement), minus the evaluation point's lead on the newest sample, so it is comparable
///   with Design::DelayS() (the delay behind the evaluation point).
/// - Noise std of a linear family (ls, jacobi, kalman, butterworth): the standard deviation of
///   r = x̂ − h·x, where h is the family's impulse response (Differentiator::ImpulseResponse of
///   the design the estimate names, truncated at kMaxNoiseTaps) applied to the noiseless truth
///   of the same samples. By linearity r = h·η is exactly the sensor noise η carried through
///   the estimator, so for white noise of std σ, E[r²] = σ²·Σh² (theory::NoiseGain, eq. (7) for
///   least squares) whatever the signal: the model bias cancels instead of inflating the figure.
///   (The std of x̂ minus the delay-aligned truth, which keeps the bias, is reported beside it as
///   error_std_aligned.)
/// - Noise std of a nonlinear family (levant, no impulse response): the standard deviation of
///   the error's high-pass part, e[k] − (mean of e over the 2m+1 estimates centred on k) with
///   2m+1 = TrackerConfig::noise_highpass_s / Ts (odd), scaled by √((2m+1)/(2m)) so that white
///   noise keeps its std. The slowly varying bias (delay, model error) is removed, noise and
///   chattering stay; a measurement only, the family has no prediction.
/// Each run of estimates with one design (family, its parameters, deriv, order, window,
/// evaluation point) is a segment; a hot swap starts a new segment, so the figures of each
/// design are kept apart.

#include <cstdint>
#include <deque>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "derivlab/estimator/differentiator.h"
#include "derivlab/estimator/variant_bank.h"
#include "derivlab/monitor/alignment.h"
#include "derivlab/monitor/latency_stats.h"
#include "derivlab/monitor/truth_store.h"

namespace derivlab::monitor {

/// Quality the estimator gave an estimate.
enum class EstimateQuality : std::uint8_t {
  kReady,     ///< full uniform window
  kDegraded,  ///< window with a gap, exact fit on the samples present
  kNotReady,  ///< not enough samples yet (no value)
  kRejected,  ///< the input sample was rejected (no new value)
};
const char* ToString(EstimateQuality q);

/// One estimate as the monitor receives it.
struct EstimateSample {
  /// The variant's own output counter (1, 2, 3, ... without gaps); 0 = not given, then the
  /// output's sequence is judged by source_seq instead.
  std::uint64_t seq = 0;
  std::uint64_t source_seq = 0;  ///< sequence number of the newest input sample
  double sample_time_s = 0.0;    ///< sample time of that input sample
  int deriv = 1;                 ///< j
  int order = 1;                 ///< M
  double window_s = 0.0;         ///< T = n·Ts
  double eval_offset_s = 0.0;    ///< evaluation point, seconds after the window's oldest sample
  estimator::Family family = estimator::Family::kLeastSquares;
  estimator::FamilyParams params;  ///< the family's own parameters (not ls)
  double value = 0.0;            ///< x̂^(j) at the evaluation point
  double predicted_delay_s = 0.0;
  double predicted_std = 0.0;
  EstimateQuality quality = EstimateQuality::kReady;
  /// Source sample published (wall clock) → this estimate received (wall clock); NaN unknown.
  double latency_s = std::numeric_limits<double>::quiet_NaN();
  /// The part of latency_s spent before the estimate was published (source sample published →
  /// estimate published, both wall clock); NaN unknown. The rest is the estimate's delivery.
  double estimator_latency_s = std::numeric_limits<double>::quiet_NaN();
};

/// The design an estimate was made with; a change starts a new segment.
struct DesignKey {
  int deriv = 0;
  int order = 0;
  double window_s = 0.0;
  double eval_offset_s = 0.0;
  estimator::Family family = estimator::Family::kLeastSquares;
  estimator::FamilyParams params;
  bool operator==(const DesignKey& o) const;
  /// The differentiator of this design at sampling time `ts_s` (not validated).
  estimator::DifferentiatorSpec Spec(double ts_s) const;
  /// DifferentiatorSpec::ParamsText of Spec(ts_s): "M=1 T=0.05s at=end", "r=2 q=10000 ...".
  std::string ParamsText(double ts_s) const;
};

/// Most taps of a recursive family's impulse response the noise measurement applies.
inline constexpr int kMaxNoiseTaps = 8192;

/// Tuning of the measurements.
struct TrackerConfig {
  double delay_window_s = 2.0;       ///< sliding window of the delay measurement, > 0
  double delay_search_min_s = -0.1;  ///< delay search range, relative to the evaluation point
  double delay_search_max_s = 0.5;
  double record_s = 30.0;            ///< aligned signals kept for the CSV and plots (≥ 0)
  /// Latencies kept verbatim per variant (4 bytes each; beyond: a uniform reservoir). 2^16 is
  /// 65 s at 1 kHz in 256 kB, so 64 variants stay well inside a 30 MB monitor.
  std::size_t latency_max_exact = std::size_t{1} << 16;
  std::size_t max_pending = 20000;   ///< estimates waiting for their truth before dropping
  /// Span of the centred mean a nonlinear family's noise is measured against (> 0; the file
  /// comment): shorter keeps more of the bias out, longer keeps more of the noise in.
  double noise_highpass_s = 0.011;
  /// Throws std::invalid_argument naming the field and value.
  void Validate() const;
};

/// Figures of one segment (one design).
struct SegmentSummary {
  DesignKey design;
  std::string params;                ///< design.ParamsText at the truth's Ts (Summary())
  std::uint64_t first_seq = 0;
  std::uint64_t last_seq = 0;
  std::uint64_t estimates = 0;       ///< estimates with this design (any quality)
  std::uint64_t matched = 0;         ///< with a value and their truth found
  double predicted_delay_s = std::numeric_limits<double>::quiet_NaN();
  double predicted_std = std::numeric_limits<double>::quiet_NaN();
  double delay_measured_s = std::numeric_limits<double>::quiet_NaN();  ///< NaN: not measurable
  int delay_pairs = 0;
  double noise_std_measured = std::numeric_limits<double>::quiet_NaN();
  double noise_mean = std::numeric_limits<double>::quiet_NaN();
  std::uint64_t noise_samples = 0;
  double error_std_aligned = std::numeric_limits<double>::quiet_NaN();
  double rmse = std::numeric_limits<double>::quiet_NaN();
};

/// Liveliness of the variant's writer as seen by the monitor.
enum class Liveliness : std::uint8_t { kUnknown, kAlive, kLost, kBack, kRemoved };
const char* ToString(Liveliness l);

/// Figures of one variant (the current design's measurements plus whole-run counters).
struct VariantSummary {
  std::string id;
  std::string channel;
  /// The newest used estimate's design; before one, the design of the rejected estimates (a
  /// variant whose every input is rejected shows the j, M, T it runs with, not zeros).
  DesignKey design;
  std::string params;                ///< design.ParamsText at the truth's Ts ("" before any truth)
  std::uint64_t received = 0;
  std::uint64_t matched = 0;
  std::uint64_t not_ready = 0;
  std::uint64_t degraded = 0;
  std::uint64_t rejected = 0;        ///< estimates flagged "input rejected"
  std::uint64_t unmatched = 0;       ///< estimates whose truth never came
  double rmse = std::numeric_limits<double>::quiet_NaN();
  double delay_measured_s = std::numeric_limits<double>::quiet_NaN();
  double delay_predicted_s = std::numeric_limits<double>::quiet_NaN();
  double noise_std_measured = std::numeric_limits<double>::quiet_NaN();
  double noise_std_predicted = std::numeric_limits<double>::quiet_NaN();
  double error_std_aligned = std::numeric_limits<double>::quiet_NaN();
  std::uint64_t deadline_misses = 0;
  std::uint64_t latency_count = 0;
  double latency_p50_s = std::numeric_limits<double>::quiet_NaN();
  double latency_p99_s = std::numeric_limits<double>::quiet_NaN();
  double latency_max_s = std::numeric_limits<double>::quiet_NaN();
  bool latency_exact = true;
  /// Split of the latency: source published → estimate published (p50/p99).
  double estimator_latency_p50_s = std::numeric_limits<double>::quiet_NaN();
  double estimator_latency_p99_s = std::numeric_limits<double>::quiet_NaN();
  std::uint64_t sequence_gaps = 0;   ///< output sequence numbers missing (estimates lost)
  std::uint64_t gap_events = 0;      ///< times the output skipped ahead
  std::uint64_t duplicates = 0;      ///< output sequence numbers received twice (dropped)
  std::uint64_t out_of_order = 0;    ///< output sequence numbers older than the newest (dropped)
  /// Input samples (source sequence numbers) the variant's estimates skipped, e.g. while its
  /// estimator was down; estimates flagged "input rejected" are not counted here.
  std::uint64_t source_gaps = 0;
  std::uint64_t source_out_of_order = 0;  ///< valued estimates whose input went backwards (dropped)
  std::uint64_t liveliness_lost = 0; ///< times the writer's liveliness was lost
  std::uint64_t writer_changes = 0;  ///< times a new writer took the variant over
  Liveliness liveliness = Liveliness::kUnknown;
  std::vector<SegmentSummary> segments;
};

/// One row of the aligned-signal record (for the CSV and the plots).
struct AlignedRow {
  std::uint64_t seq = 0;
  double t_s = 0.0;       ///< the instant the estimate refers to
  double estimate = 0.0;
  double truth = 0.0;     ///< x^(j) at t_s
};

/// Tracks one variant. Not thread-safe: one thread feeds it (the monitor's loop).
class VariantTracker {
 public:
  /// Throws std::invalid_argument for a bad config.
  VariantTracker(std::string id, std::string channel, const TrackerConfig& config);

  /// Takes one received estimate: checks its output sequence number (duplicates and
  /// out-of-order ones are counted and dropped, skipped numbers are counted as gaps) and its
  /// source sequence number, records its latency and queues it until its truth is there.
  /// Call Advance() afterwards.
  void Offer(const EstimateSample& e);
  /// Aligns every queued estimate whose truth has arrived in `truth`.
  void Advance(const TruthStore& truth);

  void AddDeadlineMisses(std::uint64_t n) noexcept { deadline_misses_ += n; }
  /// Records the writer's liveliness; a change from alive to not alive counts as one loss.
  void SetAlive(bool alive) noexcept;
  /// The variant was removed on purpose (estimator control): not a liveliness loss. A later
  /// estimate makes it alive again.
  void MarkRemoved() noexcept;
  /// Another writer now publishes the variant (its estimator restarted, or the variant moved):
  /// its output counter starts afresh, so the sequence check restarts from its next estimate.
  void OnNewWriter() noexcept;

  /// Current figures, measuring the delay of the current segment over its sliding window.
  VariantSummary Summary(const TruthStore& truth) const;

  const std::string& id() const noexcept { return id_; }
  const std::string& channel() const noexcept { return channel_; }
  /// Aligned signals of the last `record_s` seconds.
  const std::deque<AlignedRow>& record() const noexcept { return record_; }
  int deriv() const noexcept { return last_design_.deriv; }

 private:
  struct Segment {
    SegmentSummary s;
    RunningStats err;
    RunningStats noise;
    int n = -1;                  // noise FIR length - 1 in samples (-1: not yet)
    std::vector<double> fir;     // impulse response, oldest tap first (empty: none)
    std::deque<double> hp;       // nonlinear family: the newest errors for the high-pass
    std::uint64_t hp_next = 0;   // source_seq the next error in hp must have
    std::deque<double> window;   // delay window values, window[i] has seq window_first + i
    std::uint64_t window_first = 0;
    bool frozen = false;         // delay measured when the segment ended
  };
  void Process(const EstimateSample& e, const TruthStore& truth);
  // Measures the delay (and the aligned error std) of `seg` into `out`.
  void MeasureDelay(const Segment& seg, const TruthStore& truth, SegmentSummary& out) const;
  static void EnsureFir(Segment& seg, double ts_s);
  void AddHighPass(Segment& seg, std::uint64_t seq, double err, double ts_s) const;

  std::string id_;
  std::string channel_;
  TrackerConfig config_;
  // Estimates waiting for their truth: pending_[pending_head_ ..] in arrival order. A vector
  // reused in place (its storage stays once grown), so queueing allocates nothing per estimate.
  std::vector<EstimateSample> pending_;
  std::size_t pending_head_ = 0;
  std::vector<Segment> segments_;
  DesignKey last_design_;
  bool have_seq_ = false;
  std::uint64_t last_seq_ = 0;         // newest output (or source) sequence number
  bool have_source_ = false;
  std::uint64_t last_source_ = 0;      // newest source_seq queued
  VariantSummary counters_;  // counters and predictions; figures are filled in by Summary()
  RunningStats err_all_;
  LatencyStats latency_;
  LatencyStats estimator_latency_;
  std::uint64_t deadline_misses_ = 0;
  std::deque<AlignedRow> record_;
};

}  // namespace derivlab::monitor
