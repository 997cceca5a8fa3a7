#pragma once
/// @file
/// The design procedure of the paper's Section IV ("trade-off between parameters") as a
/// computation: for a derivative j, a sampling time Ts, a sensor noise σ, how the estimate is
/// used, and bounds B_K ≥ |x^(K)| on the signal's derivatives, every allowed order M and
/// window n gets a predicted RMS error sqrt(bias² + noise²), and the (M, T) with the smallest
/// one is recommended, with the reasons in words.
///
/// - noise: the exact standard deviation σ·‖h‖ of the estimate (eq. (7), (14));
/// - bias: the leading term of the estimate's Taylor error against the truth it refers to,
///   |e_K|·B_K, with e_K = μ_K − (−τ)^{K−j}/(K−j)! (estimator::Design::Moment, τ the delay):
///   K = M+1, or M+2 when that term vanishes (M = j against its delayed truth, the centred
///   window's even terms). It is the bias of a signal whose x^(K) stays at B_K, not a strict
///   bound under |x^(K)| ≤ B_K (where the window's terms differ in sign a signal could do
///   somewhat worse); a signal that reaches B_K only now and then has a smaller error;
/// - delay: T/2 for M = j at the newest sample (Theorem 1), none for M ≥ j+1 or a centred
///   window. An online M = j estimate is judged against the derivative T/2 ago.
///
/// Uses (Section IV): closed-loop tolerates no delay (M ≥ j+1 at the newest sample); online
/// tolerates a delay up to a maximum (M = j while T/2 ≤ max delay, and M ≥ j+1); offline
/// centres the window on the instant it estimates (every M, no delay; noise is the concern).

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "derivlab/estimator/design.h"

namespace derivlab::analysis {

/// How the estimate is used; decides the orders, the evaluation point and the delay allowed.
enum class DesignUse {
  kClosedLoop,  ///< fed back in a control loop: no delay, M ≥ j+1, newest sample
  kOnline,      ///< online, a delay up to max_delay_s is tolerable
  kOffline,     ///< a recording: centred window, no delay
};

/// "closed-loop", "online", "offline".
const char* ToString(DesignUse use);
/// Parses ToString's names; throws estimator::DesignError on "use" naming `text` otherwise.
DesignUse ParseDesignUse(std::string_view text);

/// Default largest window of the search, in sampling intervals.
inline constexpr int kAssistantMaxN = 20000;

/// What the assistant is told.
struct AssistantSpec {
  int deriv = 1;                       ///< j, 0..kMaxOrder−1 (at least one order above it)
  double ts_s = 1e-3;                  ///< sampling time Ts (s), > 0
  double sigma = 0.0;                  ///< sensor noise std, ≥ 0
  DesignUse use = DesignUse::kOnline;
  std::optional<double> max_delay_s;   ///< online only: tolerable delay (s), ≥ 0; none: any
  std::map<int, double> bounds;        ///< K → B_K ≥ |x^(K)|, K > j, B_K ≥ 0 and finite
  int max_n = kAssistantMaxN;          ///< largest window searched, in sampling intervals

  /// Throws estimator::DesignError naming the field ("deriv", "ts_s", "sigma", "max_delay_s",
  /// "bound", "max_n") and the value, in that order.
  void Validate() const;
};

/// One (M, n): its predicted error and delay.
struct Candidate {
  int order = 0;               ///< M
  int n = 0;                   ///< window in sampling intervals (n+1 samples)
  double window_s = 0.0;       ///< T = n·Ts
  double bias = 0.0;           ///< |e_K|·B_K: for x^(K) at its bound throughout
  double noise = 0.0;          ///< σ·‖h‖
  double predicted_rms = 0.0;  ///< sqrt(bias² + noise²)
  double delay_s = 0.0;        ///< the estimate refers to the truth this long before its instant
};

/// One order's search.
struct OrderSearch {
  int order = 0;
  estimator::EvalPoint at;
  bool usable = false;          ///< false: skipped, `skipped_why` says why
  std::string skipped_why;
  int bias_deriv = 0;           ///< K of the bias term (0 when skipped for another reason)
  int min_n = 0, max_n = 0;     ///< the windows the order may use (intervals), when usable
  /// The grid, by increasing n (empty when skipped), from min_n until the bias dominates and
  /// the error exceeds 100 times its lowest (or max_n).
  std::vector<Candidate> curve;
  Candidate best;               ///< smallest predicted_rms of the order, refined to a whole n
  bool best_at_edge = false;    ///< best lies at the smallest or largest window allowed
};

/// The recommendation and everything it was chosen from.
struct AssistantResult {
  AssistantSpec spec;
  Candidate recommended;
  std::vector<OrderSearch> orders;  ///< every order j..kMaxOrder, in order
  std::vector<std::string> why;     ///< the reasons, one sentence each
};

/// The evaluation point the use implies (end, or center for offline).
estimator::EvalPoint EvalPointFor(DesignUse use);

/// The predicted error of order `order` with a window of `n` intervals under `spec`, or
/// std::nullopt when `spec.bounds` lacks the bound its bias needs (`needed_bound`, when given,
/// receives that K). Throws estimator::DesignError for a design the estimator refuses. Does
/// not check whether the use allows the order or its delay.
std::optional<Candidate> PredictCandidate(const AssistantSpec& spec, int order, int n,
                                          int* needed_bound = nullptr);

/// Runs the procedure. Throws estimator::DesignError for a bad spec (Validate), and on "bound"
/// when no allowed order has the bound its bias needs (the message names the K to give).
AssistantResult RunDesignAssistant(const AssistantSpec& spec);

/// Writes every order's curve, one row per (M, n): columns order, n, window_s, bias, noise,
/// predicted_rms, delay_s. Throws std::runtime_error when the file cannot be written.
void WriteDesignAssistantCsv(const std::filesystem::path& csv, const AssistantResult& result);

/// Plots the predicted RMS error against T for every usable order (log-log) with the
/// recommendation marked, and the recommended order's bias and noise, with gnuplot. Throws
/// std::runtime_error when gnuplot is missing or fails.
void WriteDesignAssistantPng(const std::filesystem::path& png, const AssistantResult& result);

/// σ and bounds estimated from a uniformly sampled recording.
struct RecordingEstimate {
  double sigma = 0.0;
  std::string sigma_how;                ///< how σ was found, one sentence
  std::map<int, double> bounds;         ///< K → B_K (only those it could estimate)
  std::map<int, std::string> bound_how; ///< K → how, or why it could not be estimated
};

/// Safety factor on the smoothed derivative maxima of EstimateFromRecording.
inline constexpr double kBoundSafetyFactor = 2.0;

/// Estimates σ and bounds on |x^(K)| for each K in `orders` from samples `y` taken every `ts_s`:
/// σ from the residual of a centred cubic least-squares fit (the value at the centre minus
/// the fit), divided by that residual's noise gain, over windows of 8, 16 and 32 intervals,
/// keeping the smallest (the least signal leaks into it); B_K as kBoundSafetyFactor times the
/// largest |x̂^(K)| of a centred order-K fit whose window is the shortest on a doubling grid
/// whose noise std (σ·‖h‖) is at most a tenth of that largest value. Throws
/// std::invalid_argument when there are fewer than 64 finite samples or ts_s ≤ 0.
RecordingEstimate EstimateFromRecording(const std::vector<double>& y, double ts_s,
                                        const std::vector<int>& orders);

/// Bound orders K the procedure may need for derivative j: j+1 .. kMaxOrder+2.
std::vector<int> BoundOrdersFor(int deriv);

}  // namespace derivlab::analysis
