#pragma once
/// @file
/// Least-squares polynomial derivative estimator design (Mai & Hillermeier, Section II-III).
///
/// A design fits a polynomial of order M to the n+1 samples of a window of length T = n·Ts and
/// evaluates its j-th derivative at one point of the window. The estimate is an FIR filter
/// x̂^(j) = h·y whose weights h (oldest sample first) depend only on (n, Ts, M, j, evaluation point).

#include <complex>
#include <span>
#include <string>
#include <vector>

#include "derivlab/estimator/design_error.h"

namespace derivlab::estimator {

/// Highest polynomial order the library supports (the weights stay accurate up to here).
inline constexpr int kMaxOrder = 6;

/// The check of a derivative j and an order M: 0 ≤ j ≤ kMaxOrder and j ≤ M ≤ kMaxOrder, in
/// that order. Throws DesignError on "deriv" or "order". Pass deriv 0 to check an order alone,
/// order kMaxOrder to check a derivative alone.
void ValidateDerivOrder(int deriv, int order);

/// Where in the window the fitted polynomial is evaluated.
struct EvalPoint {
  enum class Kind {
    kEnd,     ///< the newest sample (online use; the default)
    kCenter,  ///< the middle of the window
    kTime,    ///< `offset_s` seconds after the oldest sample, 0 ≤ offset_s ≤ T
  };
  Kind kind = Kind::kEnd;
  double offset_s = 0.0;  ///< only for kTime

  static EvalPoint End() { return {}; }
  static EvalPoint Center() { return {Kind::kCenter, 0.0}; }
  static EvalPoint At(double offset_s) { return {Kind::kTime, offset_s}; }
  /// Seconds after the oldest sample for a window of length `window_s`.
  double OffsetIn(double window_s) const;
  /// "end", "center" or the offset in seconds.
  std::string ToString() const;
  /// Throws DesignError on "at" when the point lies outside a window of `window_s` seconds,
  /// [0, window_s] (to 1e-12 relative); end and center always lie inside.
  void CheckIn(double window_s) const;
  /// Parses "end"/"newest", "center"/"centre" or a finite number of seconds after the oldest
  /// sample; throws DesignError on "at" naming `text`.
  static EvalPoint Parse(const std::string& text);
  /// Parse(text), then CheckIn(window_s): the `--at` flag and the config field `at`.
  static EvalPoint Parse(const std::string& text, double window_s);
};

/// The parameters of one estimator design.
struct DesignSpec {
  int deriv = 1;         ///< j, the derivative to estimate (0 = smoothed value)
  int order = 1;         ///< M, the order of the fitted polynomial, j ≤ M ≤ kMaxOrder
  int n = 50;            ///< window length in sampling intervals; the window holds n+1 samples
  double ts_s = 1e-3;    ///< sampling time Ts in seconds, > 0
  EvalPoint at = EvalPoint::End();

  double window_s() const { return n * ts_s; }
  /// Throws DesignError naming the field and value when the spec cannot be designed, checked in
  /// this order: ValidateDerivOrder(deriv, order), Ts ≤ 0 or non-finite ("ts_s"), n+1 < M+1
  /// samples ("n"), at.CheckIn(window_s()) ("at").
  void Validate() const;
  /// n for a window of `window_s` seconds; throws DesignError on "ts_s" or "window_s" if the
  /// window is not a whole number of sampling intervals (to 1e-9 relative) or is not positive
  /// and finite.
  static int SamplesForWindow(double window_s, double ts_s);
};

/// Gain and phase of the FIR against the ideal differentiator (jω)^j at one frequency.
struct FrequencyResponse {
  double freq_hz = 0.0;
  std::complex<double> response;  ///< H(e^{jωTs}), referred to the evaluation instant
  double gain = 0.0;              ///< |H|
  double phase_rad = 0.0;         ///< arg H
  double ideal_gain = 0.0;        ///< ω^j
  double ideal_phase_rad = 0.0;   ///< j·π/2
  /// Phase lag behind the ideal differentiator divided by ω (seconds); at low frequency it
  /// tends to the predicted delay. Zero at f = 0.
  double phase_delay_s = 0.0;
};

/// A designed estimator: its weights and its theory (gains, CRB, delay, bias, response).
class Design {
 public:
  /// Designs the estimator; throws std::invalid_argument for a bad spec (see Validate()).
  explicit Design(const DesignSpec& spec);

  const DesignSpec& spec() const noexcept { return spec_; }
  /// FIR weights for the j-th derivative, oldest sample first (n+1 of them).
  const std::vector<double>& weights() const noexcept { return weights_; }
  /// Weights for every derivative 0..M, row k for derivative k (k > M rows do not exist).
  const std::vector<std::vector<double>>& all_weights() const noexcept { return all_weights_; }

  /// Exact variance gain Var(x̂^(j))/σ² = Σh² = cᵀ(VᵀV)⁻¹c, eq. (7), (14).
  double NoiseGainExact() const noexcept { return gain_exact_; }
  /// Approximate variance gain from the Hilbert-matrix inverse, eq. (26)-(28).
  double NoiseGainApprox() const noexcept { return gain_approx_; }
  /// Cramér-Rao bound for x^(j) at the evaluation point under white Gaussian noise, per σ²,
  /// eq. (16)-(17); computed from the Fisher information, not from the weights.
  double CrbGain() const noexcept { return crb_gain_; }
  /// Predicted standard deviation of the estimate for sensor noise of standard deviation sigma.
  double PredictedStd(double sigma) const;
  /// Predicted delay τ (s) for a signal of degree j+1 (Section III): the estimate equals the true
  /// j-th derivative τ seconds before the evaluation point. T/2 for M = j at the newest sample
  /// (Theorem 1), 0 for M ≥ j+1, t_eval − T/2 for M = j at another evaluation point.
  double DelayS() const noexcept { return delay_s_; }
  /// Leading bias of the estimate per unit of the signal's (M+1)-th derivative: for a signal
  /// whose (M+1)-th derivative is constant, estimate − truth = BiasPerUnit()·x^(M+1).
  /// For M ≥ j+1 this is what takes the delay's place.
  double BiasPerUnit() const noexcept { return bias_per_unit_; }
  /// μ_m = Σ h_i (t_i − t_e)^m / m! about the evaluation point t_e (units of h times s^m): for
  /// a signal with Taylor expansion x(t) = Σ_m x^(m)(t_e)(t − t_e)^m/m!, the estimate is
  /// Σ_m μ_m x^(m)(t_e). μ_m = 0 for m < j, μ_j = 1, and μ_m = 0 up to M except m = j;
  /// DelayS() is −μ_{j+1} for M = j and BiasPerUnit() is μ_{M+1}. Throws std::invalid_argument
  /// for m < 0.
  double Moment(int m) const;
  /// Frequency response at `freq_hz` (≥ 0, up to Nyquist), referred to the evaluation instant.
  FrequencyResponse Response(double freq_hz) const;
  /// Applies the j-th derivative weights to a full window (n+1 values, oldest first).
  double Apply(std::span<const double> window) const;

 private:
  DesignSpec spec_;
  std::vector<double> weights_;
  std::vector<std::vector<double>> all_weights_;
  double gain_exact_ = 0.0;
  double gain_approx_ = 0.0;
  double crb_gain_ = 0.0;
  double delay_s_ = 0.0;
  double bias_per_unit_ = 0.0;
};

/// Least-squares fit of a polynomial of order `order` to samples at arbitrary, strictly
/// increasing `times_s`, evaluated at `eval_time_s`: returns the weights, one row per
/// derivative 0..max_deriv (max_deriv ≤ order), so that x̂^(k)(eval) = row_k · y.
/// Numerically stable: QR of a centred and scaled Vandermonde matrix.
/// `sample_weights` (empty: all 1) makes it a weighted fit, minimising Σ w_i (y_i − p(t_i))²,
/// one positive finite weight per sample (the Jacobi family, jacobi.h); the QR is then of
/// diag(√w)·V and h = diag(√w)·Q·R⁻ᵀ·e.
/// Throws std::invalid_argument when there are fewer than order+1 samples or bad arguments.
std::vector<std::vector<double>> FitWeights(std::span<const double> times_s, int order,
                                            int max_deriv, double eval_time_s,
                                            std::span<const double> sample_weights = {});

/// Exact Cramér-Rao bound per σ² for x^(deriv)(eval_time_s) given samples at `times_s`, from the
/// Fisher information (normal matrix in a centred, scaled basis, Cholesky-inverted).
double CrbGainAt(std::span<const double> times_s, int order, int deriv, double eval_time_s);

/// Approximate gain from eq. (28) for a window of n intervals of Ts, evaluated `offset_s`
/// after the oldest sample.
double ApproxGain(int n, double ts_s, int order, int deriv, double offset_s);

/// [H_{m}^{-1}]_{ij} of the m×m Hilbert matrix, eq. (26), exact (i, j are 1-based).
double HilbertInverseEntry(int m, int i, int j);

}  // namespace derivlab::estimator
