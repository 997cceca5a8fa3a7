#pragma once
/// @file
/// The whole pendulum experiment in one process, in lockstep: plant → sensors → streaming
/// estimators (derivlab::estimator::StreamingEstimator) → diagnosis → controller → plant, one Ts at a time.
/// Deterministic for a given seed, so the science can be tested without DDS.

#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "derivlab/estimator/streaming.h"
#include "derivlab/pendulum/controller.h"
#include "derivlab/pendulum/diagnosis.h"
#include "derivlab/pendulum/model.h"
#include "derivlab/pendulum/trajectory.h"

namespace derivlab::pendulum {

/// The two designed trajectories of the lab (design once, run many scenarios).
struct LabDesigns {
  Trajectory side_step;
  Trajectory swing_up;
};
/// Designs the paper's side-step and swing-up; throws DesignError when either cannot be solved.
LabDesigns DesignLab(const PendulumParams& params);

/// An estimator variant feeding the controller's velocities (one stream for x, one for φ).
struct VelocityVariant {
  std::string name = "fast";
  estimator::StreamConfig stream{2, 50, 1e-3, estimator::EvalPoint::End()};  ///< M = 2, T = 0.05 s, newest sample
};

/// Everything one run needs.
struct ScenarioConfig {
  PlantConfig plant;               ///< faults and sensors (seed) live here; initial state is set
  DiagnosisConfig diagnosis;
  ControllerConfig controller;
  VelocityVariant velocity;        ///< the primary variant
  std::optional<VelocityVariant> backup;  ///< used when the primary is lost
  double stabilise_s = 5.0;        ///< stabilisation time after the swing-up
  double success_window_s = 2.0;   ///< |φ| < success_angle_rad over the last this many seconds
  double success_angle_rad = 0.05;
  bool deliver_report = true;      ///< false: the report never reaches the controller (deadline test)
  double primary_lost_at_s = std::numeric_limits<double>::quiet_NaN();  ///< simulate a lost source
  double kick_at_s = std::numeric_limits<double>::quiet_NaN();  ///< tap the pole at this time
  double kick_omega_rad_s = 0.0;   ///< φ' added by the tap
  /// Called once per step with the plant time before the plant steps (e.g. real-time pacing).
  std::function<void(double)> on_step;
  std::vector<double> figure_windows_s{0.08, 0.16};  ///< extra M = 2 φ̂'' estimators (Fig. 4)
  /// Sets the plant's initial state to the side-step's start (hanging rest at x = 0.6, t = −2).
  static ScenarioConfig Default();
};

/// Traces (every Ts) and the outcome.
struct ScenarioResult {
  bool success = false;
  std::string outcome;             ///< why it failed, or "success"
  bool rail_hit = false;
  bool report_received = false;
  FaultReport report;
  DiagnosisConfig diagnosis;
  double final_angle_rad = 0.0;    ///< wrapped true φ at the end
  double max_abs_angle_last_s_rad = 0.0;  ///< max |φ| over the success window (NaN: the run ended before it)
  double rms_angle_last_s_rad = 0.0;  ///< rms φ over the success window (NaN: the run ended before it)
  double cart_min_m = 0.0, cart_max_m = 0.0;
  double settle_time_s = std::numeric_limits<double>::quiet_NaN();  ///< after the LQR starts, |φ| < 0.05 from then on
  double max_abs_angle_stabilise_rad = 0.0;  ///< max |φ| after the LQR took over
  double rms_cart_stabilise_m = 0.0;         ///< RMS of x − x_ref while stabilising
  double kick_recovery_s = std::numeric_limits<double>::quiet_NaN();  ///< after the tap, |φ| < 0.01 from then on
  std::string velocity_source;     ///< the variant in use at the end
  Phase final_phase = Phase::kSideStep;
  std::vector<std::string> events;
  std::string side_step_summary, swing_up_summary;
  // Traces.
  std::vector<double> t_s, x_m_true, phi_true, x_meas, phi_meas, u_cmd, alpha_true;
  std::vector<double> alpha_star;  ///< φ''* of the side-step (0 outside)
  std::vector<double> figure_windows_s;        ///< the windows of alpha_hat
  std::vector<std::vector<double>> alpha_hat;  ///< per figure window, online estimate at t
  std::vector<int> phase;
  SideStepDiagnosis::Series residuals;
  std::uint64_t rejected_samples = 0;
};

/// One step of a run's traces: the true and measured cart position (m) and angle (rad), the
/// commanded cart velocity (m/s), the true φ'' (rad/s²) and the controller's phase.
struct TraceSample {
  double t_s = 0.0;
  double x_true_m = 0.0, phi_true_rad = 0.0;
  double x_meas_m = 0.0, phi_meas_rad = 0.0;
  double u_cmd_m_s = 0.0;
  double alpha_true_rad_s2 = 0.0;
  Phase phase = Phase::kHold;
};

/// Appends one step to `r`'s traces, with the side-step's nominal φ''* of `designs` at `s.t_s`
/// (0 after the side-step). The in-process and the distributed run both fill their traces so.
void AppendTrace(ScenarioResult& r, const TraceSample& s, const LabDesigns& designs);

/// Runs the experiment from t = −2 to the end of the stabilisation.
ScenarioResult RunScenario(const ScenarioConfig& config, const LabDesigns& designs);

}  // namespace derivlab::pendulum
