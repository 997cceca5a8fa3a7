#pragma once
/// @file
/// The Kalman differentiator (Family::kKalman): a Kalman filter on an integrator chain of order
/// r = spec.chain_order, state x = (x, ẋ, ..., x^(r−1)), driven by x^(r) = w, white noise of
/// intensity q (units of x² / s^(2r−1)), measured as y_k = x(t_k) + v_k with var v = r_var.
///
/// Discretisation is exact for the actual spacing dt of every sample:
///   Φ(dt)_ab = dt^(b−a) / (b−a)!                                      (b ≥ a, else 0)
///   Q(dt)_ab = q · dt^(2r−1−a−b) / ((r−1−a)! (r−1−b)! (2r−1−a−b))     (a, b = 0..r−1)
/// (Q = ∫₀^dt Φ(s) e_{r−1} q e_{r−1}ᵀ Φ(s)ᵀ ds; Φ(s)e_{r−1} has entries s^(r−1−a)/(r−1−a)!).
/// A gap (dt > 1.5·Ts) is only a longer prediction; it is counted in StreamCounters::gaps. (A
/// spacing within 1e-9·Ts of Ts uses the cached Φ(Ts), Q(Ts): timestamps carry more rounding.)
///
/// Numerics: the filter runs on the states z_a = x^(a)·Ts^a with covariances divided by r_var,
/// so every entry is O(1) on the nominal grid for any Ts, and updates in Joseph form
/// P⁺ = (I−KH)P⁻(I−KH)ᵀ + K·Kᵀ (normalised r_var = 1), which keeps P symmetric positive.
///
/// Initialisation (the exact diffuse prior): the first r accepted samples are interpolated by
/// the polynomial of degree r−1 through them; its derivatives at the r-th sample are the state,
/// and its covariance is the exact one of that interpolation under the model,
/// P₀ = W (C + r_var I) Wᵀ, W the interpolation weights and C the covariance of the process
/// noise's contribution to the earlier samples. This equals the Kalman filter's posterior with an
/// infinitely wide prior, and a polynomial of degree < r is tracked exactly from then on.
///
/// Status: kNotReady until r samples are in; afterwards kNotReady until, for the first time,
/// every diagonal entry of the a-posteriori P is at most 2× its steady-state value on the
/// uniform grid Ts (KalmanSteadyState); from then on kReady, or kDegraded (counted in
/// degraded_estimates) while some diagonal entry exceeds 2× its steady state (after a gap). A
/// kNotReady estimate holds NaN. Estimate::order = r−1, d[a] = x̂^(a) at the newest sample,
/// t_s = newest_t_s.

#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Dense>

#include "derivlab/estimator/differentiator.h"

namespace derivlab::estimator {

/// The transition matrix Φ(dt) of the integrator chain of order r (physical units): r×r.
Eigen::MatrixXd KalmanTransition(int r, double dt_s);
/// The exact process noise covariance Q(dt) of the chain driven by white noise of intensity q
/// (physical units: entry (a, b) in x²/s^(a+b)): r×r.
Eigen::MatrixXd KalmanProcessNoise(int r, double q, double dt_s);

/// The steady state of the filter on the uniform grid Ts, from the discrete algebraic Riccati
/// equation P⁻ = Φ P⁻ Φᵀ − Φ P⁻ Hᵀ (H P⁻ Hᵀ + r_var)⁻¹ H P⁻ Φᵀ + Q (solved by the structure-
/// preserving doubling algorithm, then polished by plain Riccati steps). Physical units: entry
/// (a, b) of a covariance in x²/s^(a+b), gain entry a in 1/s^a.
struct KalmanSteady {
  Eigen::VectorXd gain;         ///< K = P⁻Hᵀ / (H P⁻ Hᵀ + r_var), r entries
  Eigen::MatrixXd p_predicted;  ///< P⁻, the a-priori (one-step prediction) error covariance
  Eigen::MatrixXd p_filtered;   ///< P⁺ = (I − KH) P⁻, the a-posteriori error covariance
  /// sqrt(diag P⁺): the predicted std of the error x̂^(a) − x^(a) when x IS the model's random
  /// process (integrated white noise of intensity q) measured with noise of variance r_var.
  Eigen::VectorXd std;
  /// The part of P⁺ due to the measurement noise alone: r_var·Σ_k F^k K Kᵀ F^kᵀ with
  /// F = (I−KH)Φ; its diagonal is r_var·Σh² of ImpulseResponse() for each derivative, the
  /// variance of the estimate of a constant (or any polynomial of degree < r) in white noise.
  Eigen::MatrixXd p_noise;
  Eigen::VectorXd noise_std;    ///< sqrt(diag p_noise)
};

/// The steady state for `spec` (family kKalman; its chain_order, q, r_var and ts_s). Throws
/// std::invalid_argument naming the field and value for a bad one of those.
KalmanSteady KalmanSteadyState(const DifferentiatorSpec& spec);

/// The Kalman differentiator for `spec` (family kKalman, 1 ≤ chain_order ≤ kMaxOrder+1,
/// 0 ≤ deriv < chain_order, ts_s, q, r_var > 0). Throws std::invalid_argument naming the field
/// and value otherwise.
std::unique_ptr<Differentiator> MakeKalman(const DifferentiatorSpec& spec);

/// The concrete class, for callers (and tests) that need its covariance.
class KalmanDifferentiator final : public Differentiator {
 public:
  /// Throws std::invalid_argument as MakeKalman.
  explicit KalmanDifferentiator(const DifferentiatorSpec& spec);

  Refusal Push(double t_s, double y) override;
  const Estimate& Current() override;
  /// Same chain order: keeps the state and covariance, the new q, r_var and Ts apply from the
  /// next sample. Another chain order starts again (as Reset). Counted in reconfigurations.
  void Reconfigure(const DifferentiatorSpec& spec) override;
  void Reset() override;
  const DifferentiatorSpec& spec() const noexcept override { return spec_; }
  const StreamCounters& counters() const noexcept override { return counters_; }
  /// h[k] = (F^k K)_j, F = (I−KH)Φ(Ts), from the steady state (units 1/s^j per unit of x);
  /// truncated after max_taps taps or once the Ts-scaled state F^k K has decayed below 1e-12
  /// of its peak (max-norm).
  std::optional<std::vector<double>> ImpulseResponse(int max_taps = 100000) const override;

  /// The a-posteriori error covariance after the newest sample (physical units); empty before
  /// the filter is initialised.
  Eigen::MatrixXd Covariance() const;
  /// The state (x̂, x̂', ..., x̂^(r−1)) after the newest sample (physical units), whatever the
  /// status; empty before the filter is initialised.
  Eigen::VectorXd State() const;
  /// The steady state the readiness rule compares with.
  const KalmanSteady& steady() const noexcept { return steady_; }

 private:
  // At most kMaxOrder+1 states: the hot path allocates nothing.
  using Mat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor,
                            kMaxOrder + 1, kMaxOrder + 1>;
  using Vec = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxOrder + 1, 1>;
  void Initialise();
  void Step(double dt_s, double y);
  void Rebuild();

  DifferentiatorSpec spec_;
  StreamCounters counters_;
  KalmanSteady steady_;
  Eigen::VectorXd steady_diag_;  // diag of the normalised steady P⁺
  int r_ = 2;
  // Normalised state z_a = x^(a)·Ts^a and covariance P/r_var of z, valid once initialised_.
  Vec z_;
  Mat p_;
  Mat phi1_, q1_;        // Φ and Q of the scaled states for one step of Ts
  double lambda_ = 0.0;  // q·Ts^(2r−1)/r_var
  bool initialised_ = false;
  bool converged_ = false;
  std::vector<double> start_t_, start_y_;  // the first r samples
  std::optional<double> last_t_;
  long long samples_ = 0;  // accepted since Reset
  Estimate current_;
  bool current_valid_ = false;
};

}  // namespace derivlab::estimator
