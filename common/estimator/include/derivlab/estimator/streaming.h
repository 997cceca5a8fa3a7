#pragma once
/// @file
/// The online estimator: push (time, value) samples one at a time, read derivatives 0..M of the
/// least-squares polynomial at the evaluation point of the newest window.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "derivlab/estimator/design.h"
#include "derivlab/estimator/refusal.h"

namespace derivlab::estimator {

/// Quality of an estimate.
enum class EstimateStatus : std::uint8_t {
  kNotReady,  ///< fewer samples than the design needs (start-up, or after a long gap)
  kReady,     ///< a full window (uniform: the design's FIR; otherwise an exact fit on the times)
  kDegraded,  ///< the window has a gap (missing samples): exact fit on the samples present
};
const char* ToString(EstimateStatus s);

/// Why an estimate is not ready; kNone when it is ready (or degraded).
enum class NotReady : std::uint8_t {
  kNone,
  kFilling,        ///< the history does not yet reach back a whole window (start-up)
  kTooFewSamples,  ///< the window holds fewer than M+1 samples (after a long gap)
  kTooDense,       ///< samples so close together that a window needs more than
                   ///< StreamConfig::max_samples_held of them
  kPastTheEnd,     ///< batch, offline: the window centred on the sample runs past the record
};
/// "none", "filling", "too-few-samples", "too-dense" or "past-the-end".
const char* ToString(NotReady r);

/// Derivatives 0..M of the fitted polynomial at the evaluation point.
struct Estimate {
  EstimateStatus status = EstimateStatus::kNotReady;
  NotReady why = NotReady::kFilling;  ///< why status is kNotReady (kNone otherwise)
  double t_s = 0.0;        ///< the instant the derivatives refer to (evaluation point)
  double newest_t_s = 0.0; ///< timestamp of the newest sample in the window
  int order = 0;           ///< M; valid entries of `d` are 0..order
  int samples = 0;         ///< samples used by the fit
  std::array<double, kMaxOrder + 1> d{};  ///< d[k] = x̂^(k)(t_s)
  bool ready() const { return status != EstimateStatus::kNotReady; }
};

/// Counters of everything a stream saw; nothing is dropped silently.
struct StreamCounters {
  std::uint64_t accepted = 0;
  std::uint64_t rejected_non_finite = 0;
  std::uint64_t rejected_duplicate = 0;
  std::uint64_t rejected_out_of_order = 0;
  std::uint64_t gaps = 0;            ///< accepted samples that arrived after a missing interval
  std::uint64_t degraded_estimates = 0;
  std::uint64_t reconfigurations = 0;
  std::uint64_t rejected() const {
    return rejected_non_finite + rejected_duplicate + rejected_out_of_order;
  }
};

/// Where StreamingEstimator::PushMany writes what it finds for each sample i; a null pointer is
/// not written.
struct PushManyOutput {
  /// d[i·stride + (k − first)] = Current().d[k] for k = first..last after sample i; NaN when
  /// sample i is refused or the estimate is not ready. 0 ≤ first ≤ last ≤ the order M (also
  /// when d is null).
  double* d = nullptr;
  std::size_t stride = 1;
  int first = 0;
  int last = 0;
  double* t_eval = nullptr;          ///< Current().t_s; NaN when refused or not ready
  Refusal* refusal = nullptr;        ///< what Push returned
  EstimateStatus* status = nullptr;  ///< Current().status after the push
};

/// The streaming configuration: order, window and evaluation point of the fit, plus history.
struct StreamConfig {
  int order = 1;          ///< M, 0 ≤ M ≤ kMaxOrder
  int n = 50;             ///< window length in sampling intervals
  double ts_s = 1e-3;     ///< nominal sampling time
  EvalPoint at = EvalPoint::End();
  /// Samples of history kept beyond the window so that a later, longer design can start at once
  /// (hot swap without a gap). 0 keeps exactly the window.
  int history_samples = 0;
  /// Samples arriving closer together than Ts need more than n+1 of them to span the window:
  /// the history then grows (doubling) up to this many samples; a window that needs more
  /// is not ready (NotReady::kTooDense). Must be ≥ 1; the window itself is always held.
  int max_samples_held = 1 << 20;
  /// A spacing that differs from Ts by more than this fraction of Ts makes the window
  /// non-uniform (exact fit on the actual times); more than 1.5·Ts is a gap.
  double uniform_tolerance = 1e-6;
  /// Samples between exact re-computations of the running moments (0: one window, n+1).
  int resync_interval = 0;

  /// The design of the uniform window with derivative j.
  DesignSpec AsDesign(int deriv) const { return DesignSpec{deriv, order, n, ts_s, at}; }
  /// Throws DesignError naming the field and value (DesignSpec::Validate of AsDesign(0)), or
  /// std::invalid_argument naming a streaming field.
  void Validate() const;
};

/// Online least-squares derivative estimator.
///
/// The history holds the window plus one sample (and `history_samples`); when samples arrive
/// closer together than Ts it grows until it spans the window, so after that (and on a
/// uniform stream always) a push allocates nothing. On a uniform window it costs O(M²) per sample, independent of the window length: it keeps
/// running moments Σ y·u^k of the window about a fixed origin, adds the newest sample and
/// removes the oldest, and re-computes the moments exactly from the history every
/// `resync_interval` samples so rounding cannot accumulate. A window with a gap or with
/// non-uniform times is fitted exactly on the actual timestamps (O(n·M²)).
class StreamingEstimator {
 public:
  /// Throws std::invalid_argument for a bad configuration.
  explicit StreamingEstimator(const StreamConfig& config);

  /// Pushes one sample: Refusal::kNone when accepted; a refused sample (CheckSample against
  /// the newest accepted time: kNonFinite, kDuplicate, kOutOfOrder) is counted and leaves the
  /// state unchanged.
  Refusal Push(double t_s, double y);
  /// The estimate for the newest accepted sample (computed lazily and cached).
  const Estimate& Current();
  /// Push and return the estimate in one call; a rejected sample returns the previous estimate.
  const Estimate& Update(double t_s, double y, Refusal* refusal = nullptr);
  /// Push(t_s[i], y[i]) then Current() for every i, bit for bit, writing into `out` (which
  /// must have room for t_s.size() samples). Faster than that loop: the steady state of a
  /// uniform stream (finite samples Ts apart, moments sliding) runs inline with the moments in
  /// registers; every other sample takes Push and Current. Throws std::invalid_argument when
  /// t_s and y differ in size or out.first..out.last is not within 0..M.
  void PushMany(std::span<const double> t_s, std::span<const double> y,
                const PushManyOutput& out);

  /// Changes order, window or evaluation point between two samples. The history is kept, so
  /// the next estimate uses the new design at once when the history covers its window.
  /// Throws std::invalid_argument for a bad configuration (the old one stays in force).
  void Reconfigure(const StreamConfig& config);

  const StreamConfig& config() const noexcept { return config_; }
  const StreamCounters& counters() const noexcept { return counters_; }
  /// Forgets the history (counters are kept).
  void Reset();

 private:
  struct Sample {
    double t;
    double y;
  };
  void Rebuild();
  void Relayout(std::size_t capacity);
  // Inline (defined in streaming.cpp, their only user): they run once per sample.
  inline bool CoversWindow(std::size_t held, double newest_t_s) const;
  void Resync();
  void ComputeUniform();
  void ComputeNonUniform();
  // ComputeNonUniform for a design of `order` (≤ the stream's) evaluated at `at`, with its own
  // `warm` flag, estimate and count of degraded estimates (SharedWindow's members).
  void ComputeNonUniformFor(int order, const EvalPoint& at, bool warm, Estimate& e,
                            std::uint64_t& degraded) const;
  // The combination matrix G (row-major, kMaxOrder+1 wide) of `config`'s order and point.
  static void Combination(const StreamConfig& config, double* g);
  inline const Sample& FromNewest(int k) const;  // k = 0 newest
  friend class SharedWindow;
  template <int M>
  void PushManyOfOrder(const double* t_s, const double* y, std::size_t count,
                       const PushManyOutput& out);

  StreamConfig config_;
  StreamCounters counters_;
  // History ring buffer of accepted samples.
  std::vector<Sample> ring_;
  std::size_t head_ = 0;   // index of the next write
  std::size_t size_ = 0;   // samples held
  std::size_t mask_ = 0;   // ring_.size() − 1 (a power of two minus one)
  std::size_t max_ring_ = 0;  // the ring may grow up to this many samples (a power of two)
  double last_t_ = 0.0;    // timestamp of the newest accepted sample
  // Uniform-window state.
  int window_ = 0;                    // n+1
  int uniform_run_ = 0;               // consecutive uniformly spaced samples ending at newest
  // Combination matrix: d = A · S(δ) · μ, (M+1)×(M+1), row-major.
  std::array<double, (kMaxOrder + 1) * (kMaxOrder + 1)> a_{};
  std::array<double, kMaxOrder + 1> mu_{};  // running moments about origin_
  double y_ref_ = 0.0;                 // value subtracted from all samples in the moments
  double origin_ = 0.0;                // moment origin, in sample indices
  std::int64_t abs_index_ = 0;         // index of the newest sample since the last resync
  int since_resync_ = 0;
  int interval_ = 1;                   // samples between resynchronisations
  double tolerance_s_ = 0.0;           // uniform_tolerance · Ts
  double inv_scale_ = 1.0;
  double eval_from_newest_s_ = 0.0;    // evaluation instant minus newest sample time
  bool moments_valid_ = false;
  double scale_ = 1.0;                 // n/2: index units per unit of u
  double eval_u_ = 0.0;                // evaluation point in v, relative to window centre
  bool warm_ = false;                  // has been ready since the last Reset()
  Estimate current_;
  bool current_valid_ = false;
};

/// One estimate of a whole recorded signal (batch mode).
struct BatchResult {
  std::vector<double> t_s;        ///< instant each estimate refers to
  std::vector<double> value;      ///< x̂^(j) at t_s (NaN where no estimate exists)
  std::vector<EstimateStatus> status;
  /// Why an entry is kNotReady: a NotReady reason for an accepted sample, kNone for a ready or
  /// degraded entry and for a sample a stream refuses (CheckSample says why).
  std::vector<NotReady> why;
  int order = 0;             ///< M of the fit
  /// With all_derivatives: d0..dM at t_s of every entry, M+1 values per entry (entry k at
  /// all[k·(M+1) + i]), NaN where no estimate exists; empty otherwise.
  std::vector<double> all;
};

/// How a batch estimate is placed in time.
enum class BatchMode {
  kCausal,   ///< online: window ending at each sample, evaluated at `at`, stamped at its instant
  kOffline,  ///< delay removed (Section IV): for M = j the window is centred on each sample
};

/// Estimates the j-th derivative of a recorded signal with strictly increasing (possibly
/// non-uniform) timestamps. Causal: each output refers to the evaluation point of the window
/// ending at that sample. Offline: each output refers to its sample itself, computed from the
/// window centred on it (non-causal, zero delay for M = j). Samples that a stream would reject
/// are reported with status kNotReady and value NaN. Throws std::invalid_argument for a bad
/// design or mismatched lengths. `all_derivatives` also fills BatchResult::all.
BatchResult EstimateBatch(std::span<const double> t_s, std::span<const double> y,
                          const StreamConfig& config, int deriv, BatchMode mode,
                          bool all_derivatives = false);

/// Fast batch path for a uniformly sampled signal: out[k] = h·y[k-n..k] for k ≥ n, NaN before.
std::vector<double> FilterUniform(const Design& design, std::span<const double> y);

}  // namespace derivlab::estimator
