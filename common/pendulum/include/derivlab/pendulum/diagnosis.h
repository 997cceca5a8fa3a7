#pragma once
/// @file
/// Offline fault diagnosis from the diagnostic side-step, eq. (41)-(45).
///
/// Residuals over t_begin ≤ t ≤ t_end (default −1.7 … −0.3 s), with estimates from windows of
/// T = 0.16 s and M = 2 evaluated at the newest sample:
///   r1(t) = x̂'(t) − u*_side(t)                                               eq. (41)
///   r2(t) = (J/m)·φ̂''(t + T/2) + (J/m)·d·φ̂'(t) − (g·l·sin φ_m(t) − l·u̇*_side(t)·cos φ_m(t))   (42)
///   e_x(t) = x_m(t) − x*_side(t),  e_φ(t) = φ_m(t) − φ*_side(t)
/// φ̂'' with M = j = 2 is late by T/2 (Theorem 1), so its value stamped t + T/2 is used for t: the
/// decision can be made once the sample at t_end + T/2 has arrived (default −0.22 s).
///
/// Decision table (single fault, as in the paper). "dev" = the statistic leaves its threshold.
///   | r1 mean or var | r2 mean | e_x mean | isolated fault | size            |
///   |----------------|---------|----------|----------------|-----------------|
///   | dev            | any     | any      | actuator       | f̂_a, eq. (43)   |
///   | ok             | dev     | any      | phi-offset     | f̂_φ, eq. (45)   |
///   | ok             | ok      | dev      | x-offset       | f̂_x, eq. (44)   |
///   | ok             | ok      | ok       | none           | —               |
/// Why: only an actuator fault changes the cart's motion, so r1 = (f_a − 1)·u* (mean and variance
/// grow; r2 = (1 − f_a)·l·u̇*·cos φ grows in variance too, the paper's Fig. 3). An angle offset
/// enters r2 through g·l·sin(φ + f_φ) ≈ g·l·sin φ − g·l·f_φ·cos φ, a mean of ≈ g·l·f_φ near the
/// hanging position, and leaves r1 alone. A cart offset leaves both derivative residuals alone
/// (derivatives remove constants) and shows only in the mean of e_x.
///
/// Thresholds are derived. The fault-free prediction of each statistic has two parts: the
/// deterministic residual of the noise-free nominal signals passed through the same estimator
/// weights (the estimators' bias on the real trajectory), and the noise: each residual is a
/// linear combination c(t) of the sensor noise samples, so its variance is σ²·Σc(t)² (for r1
/// that is σ_x²·NoiseGainExact of the x̂' design) and the variance of its time mean is
/// σ²·Σ_s(mean_t c(t)_s)². σ² = σ_gauss² + q²/12 (quantisation as white noise). A variance
/// deviates above var_multiple × predicted variance, a mean when |mean − predicted mean| exceeds
/// mean_multiple × (predicted std of the mean) + mean_floor_fraction × predicted std of the
/// residual (the floor covers what the white-noise model of the quantiser cannot).

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "derivlab/pendulum/model.h"
#include "derivlab/pendulum/trajectory.h"

namespace derivlab::pendulum {

/// Settings of the diagnosis (defaults: the paper's).
struct DiagnosisConfig {
  double window_s = 0.16;       ///< T of the M = 2 estimators
  int order = 2;                ///< M
  double ts_s = 1e-3;
  double t_begin_s = -1.7;
  double t_end_s = -0.3;
  double var_multiple = 3.0;    ///< variance threshold = this × predicted fault-free variance
  double mean_multiple = 6.0;   ///< mean threshold in predicted std of the time mean
  double mean_floor_fraction = 0.25;  ///< plus this × predicted std of the residual itself
  double max_missing_fraction = 0.1;  ///< more missing samples than this: no decision
  /// Throws std::invalid_argument naming the field and value.
  void Validate() const;
};

/// Mean and variance of one residual against its fault-free prediction.
struct ResidualStats {
  std::string name;
  int samples = 0;
  double mean = 0.0;
  double var = 0.0;
  double predicted_mean = 0.0;      ///< deterministic part (nominal through the estimators)
  double predicted_signal_var = 0.0;///< time variance of the deterministic part
  double predicted_noise_var = 0.0; ///< from the sensor noise and the variance gains
  double predicted_var = 0.0;       ///< signal + noise
  double predicted_mean_std = 0.0;  ///< std of the time mean from the noise
  double mean_threshold = 0.0;      ///< on |mean − predicted_mean|
  double var_threshold = 0.0;       ///< on var (0 = not used)
  bool mean_deviates = false;
  bool var_deviates = false;
};

/// The outcome of the diagnosis.
struct FaultReport {
  bool valid = false;           ///< false: too many bad/missing samples to decide (see reason)
  FaultKind kind = FaultKind::kNone;
  double estimate = 0.0;        ///< f̂_a, f̂_x (m) or f̂_φ (rad); 0 for none
  double fa_hat = 1.0;          ///< eq. (43) with x̂'* (u* through the estimator) as denominator
  double fa_hat_paper = 1.0;    ///< eq. (43) exactly as printed (x̂'/u*), biased by the estimator
  double fx_hat_m = 0.0;        ///< eq. (44)
  double fphi_hat_rad = 0.0;    ///< eq. (45)
  double decided_at_s = 0.0;
  ResidualStats r1, r2, ex, ephi;
  std::uint64_t bad_samples = 0;      ///< non-finite, duplicate or out-of-order, ignored
  std::uint64_t missing_samples = 0;  ///< samples of the interval that never arrived
  std::string reason;                 ///< human-readable decision path
  /// The compensation to apply: u/f̂_a, x_m − f̂_x, φ_m − f̂_φ (identity for none).
  double comp_fa() const { return kind == FaultKind::kActuator ? estimate : 1.0; }
  double comp_fx_m() const { return kind == FaultKind::kXOffset ? estimate : 0.0; }
  double comp_fphi_rad() const { return kind == FaultKind::kPhiOffset ? estimate : 0.0; }
};

/// Collects the side-step's measurements and estimates, then decides.
class SideStepDiagnosis {
 public:
  /// Predicts the fault-free statistics from the nominal side-step and the sensor noise.
  /// Throws std::invalid_argument for a bad config or a trajectory that does not cover the
  /// interval.
  SideStepDiagnosis(const PendulumParams& params, const Trajectory& side_step,
                    const SensorSpec& sensors, const DiagnosisConfig& config);

  /// One sample: the measurements at t_s and the estimates of windows ending at t_s
  /// (x̂', φ̂', φ̂'' evaluated at the newest sample). Returns false (and counts it) for a
  /// non-finite, duplicate or out-of-order sample, or a time off the Ts grid.
  bool Add(double t_s, double x_m, double phi_m, double xdot_hat, double phidot_hat,
           double phiddot_hat);
  /// True once the sample at t_end + T/2 arrived (or a later one).
  bool ReadyAt(double t_s) const;
  /// The earliest instant a decision is possible: t_end + T/2.
  double decision_time_s() const noexcept { return decision_time_s_; }
  /// Computes the residuals, the statistics and the decision.
  FaultReport Decide() const;

  /// The residual time series over the interval (for plots); NaN where samples are missing.
  struct Series {
    std::vector<double> t_s, r1, r2, ex, ephi, r2_nominal;
  };
  Series Residuals() const;
  /// Fault-free predictions (available at construction).
  const ResidualStats& predicted_r1() const noexcept { return pred_r1_; }
  const ResidualStats& predicted_r2() const noexcept { return pred_r2_; }

 private:
  struct Slot {
    bool have = false;
    double x_m = 0, phi_m = 0, xd = 0, pd = 0, pdd = 0;
  };
  long Index(double t_s) const;
  PendulumParams params_;
  Trajectory side_;
  SensorSpec sensors_;
  DiagnosisConfig config_;
  int half_ = 80;           // T/2 in samples
  long first_ = 0;          // index of t_begin
  long count_ = 0;          // samples in [t_begin, t_end]
  double decision_time_s_ = 0.0;
  std::vector<Slot> slots_; // indices first_ .. first_ + count_ - 1 + half_
  std::optional<double> last_t_;
  std::uint64_t bad_ = 0;
  ResidualStats pred_r1_, pred_r2_, pred_ex_, pred_ephi_;
  std::vector<double> r2_nominal_;
  std::vector<double> xd_nominal_;  // x̂' of the noise-free nominal (for eq. 43's check)
};

}  // namespace derivlab::pendulum
