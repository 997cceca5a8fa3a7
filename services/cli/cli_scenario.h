#pragma once
/// @file
/// `derivlab scenario`'s flags and its two runs: cli_scenario.cpp checks the flags,
/// cli_scenario_run.cpp runs the lab (in this process or as processes over DDS) and prints its
/// lab::ScenarioReport.

#include <cstdint>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>

#include "derivlab/pendulum/model.h"
#include "derivlab/pendulum/scenario.h"

namespace derivlab::cli {

/// The flags of `derivlab scenario`.
struct ScenarioArgs {
  std::string fault = "none";
  bool no_compensation = false;
  std::uint64_t seed = 1;
  std::string out = "out/scenario";
  bool json_out = false;
  bool realtime = false;
  bool ab = false;
  double ab_window_s = 0.2;
  double ab_kick_rad_s = 1.0;
  bool no_plot = false;
  bool distributed = false;  ///< accepted for old scripts: the distributed run is the default
  bool in_process = false;
  std::optional<int> domain;
  double kill_primary_at_s = std::numeric_limits<double>::quiet_NaN();
  bool no_backup = false;
  bool no_monitor = false;
  int dashboard_port = 0;  ///< --dashboard: the monitor serves the live dashboard on this port
  std::string record;  ///< --record RUN.mcap ("" = none)
};

/// The whole lab in this process (pendulum::RunScenario) with the fault-free companion run and
/// the optional A/B runs (velocity windows of `ab_n` samples); prints the report, sets the exit code.
void RunScenarioInProcess(const ScenarioArgs& a, const pendulum::PendulumFaults& faults,
                          const pendulum::LabDesigns& designs, pendulum::ScenarioConfig cfg, int ab_n,
                          const std::filesystem::path& dir);

/// Every part of the lab as its own process over DDS (RunDistributedScenario); `cfg` gives the
/// in-process fault-free companion run. Prints the report, sets the exit code.
void RunScenarioDistributed(const ScenarioArgs& a, const pendulum::PendulumFaults& faults,
                            const pendulum::LabDesigns& designs, const pendulum::ScenarioConfig& cfg, int ab_n,
                            const std::filesystem::path& dir);

}  // namespace derivlab::cli
