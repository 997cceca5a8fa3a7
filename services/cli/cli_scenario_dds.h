#pragma once
/// @file
/// `derivlab scenario --distributed`: derivlab-diagnosis and derivlab-controller run as their own
/// processes and talk over DDS; this process is the plant (derivlab::pendulum::PendulumPlant)
/// and the estimator bank (StreamingEstimators publishing derivlab/estimate) and steps the
/// plant in lockstep, when the controller's command for that step arrived.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "derivlab/pendulum/model.h"

namespace derivlab::cli {

struct DistributedResult {
  bool completed = false;          ///< the controller sent MODE_STOP at the end
  bool rail_hit = false;
  bool timed_out = false;          ///< a command did not arrive in time
  std::string failure;             ///< "" or why the run stopped early
  bool have_report = false;
  int kind = 0;                    ///< derivlab_msg_FaultKind
  double estimate = 0.0;
  double r1_mean = 0, r1_var = 0, r2_mean = 0, r2_var = 0, xdev_mean = 0, xdev_var = 0;
  double r1_var_predicted = 0, r2_var_predicted = 0, xdev_var_predicted = 0, decision_t_s = 0;
  double max_abs_phi_last_2s = 0.0, final_angle_rad = 0.0, cart_min_m = 0, cart_max_m = 0;
  int diagnosis_exit = -1, controller_exit = -1;
  std::vector<double> t_s, x_true, phi_true, x_meas, u_cmd;
};

/// Runs the scenario across processes; logs and configs go to `dir`. Throws std::runtime_error
/// when a service cannot be started.
DistributedResult RunDistributedScenario(const pendulum::PendulumFaults& faults, std::uint64_t seed,
                                         bool compensate, const std::filesystem::path& dir,
                                         const std::filesystem::path& bin_dir);

}  // namespace derivlab::cli
