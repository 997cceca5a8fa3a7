#pragma once
/// @file
/// How well one run of the pendulum experiment went, from its traces: the same scoring for the
/// in-process simulation (RunScenario) and for the distributed lab's run.

#include <string>

#include "derivlab/pendulum/scenario.h"

namespace derivlab::pendulum {

/// Scenario time (s) at which a run of `config` ends: the swing-up's end plus config.stabilise_s.
double ScenarioEnd_s(const ScenarioConfig& config, const LabDesigns& designs);

/// Scores `r` from its traces r.t_s, r.phi_true and r.x_m_true (equal lengths) against
/// `config`'s thresholds, from the LQR's start (the swing-up's end) to ScenarioEnd_s():
///   max_abs_angle_stabilise_rad, rms_cart_stabilise_m (x − `x_ref_m`, m), settle_time_s
///   (|φ| < success_angle_rad from then on), kick_recovery_s (|φ| < 0.01 rad after
///   config.kick_at_s; NaN without a tap), and over the last success_window_s
///   max_abs_angle_last_s_rad and rms_angle_last_s_rad (NaN when the run ended before it).
/// Then the outcome: `failure` when not empty (why the run failed before its angle counts),
/// else a failure when |φ| reached success_angle_rad in the last success_window_s, else
/// "success" (r.success = true).
void ScoreRun(const ScenarioConfig& config, const LabDesigns& designs, double x_ref_m,
              const std::string& failure, ScenarioResult& r);

}  // namespace derivlab::pendulum
