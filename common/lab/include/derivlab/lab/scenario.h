#pragma once
/// @file
/// The distributed run of the pendulum scenario: every part of the lab is its own process,
/// started with process::ChildProcess on a DDS domain of the caller's choosing:
///   derivlab-plant       LOCKSTEP (or REALTIME) pendulum with the injected fault and seed
///   derivlab-estimator   "est": the diagnosis' diag-x/diag-phi (T = 0.16 s, M = 2), the LQR's
///                        velocity variants and the Fig. 4 variant
///   derivlab-estimator   "est-backup": the controller's backup velocity variants
///   derivlab-diagnosis   residuals, decision table, fault report
///   derivlab-controller  side-step, compensation, swing-up, LQR; MODE_STOP at the end
///   derivlab-monitor     every variant against the ground truth: measured delay and noise
/// This process only listens (measurements, ground truth, estimates, commands, the fault
/// report and the services' LabEvents) and turns what it heard into a pendulum::ScenarioResult,
/// scored by pendulum::ScoreRun like the in-process simulation, so that the report, the figures
/// and the JSON are made by the same code.

#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "derivlab/monitor/timing_figures.h"
#include "derivlab/pendulum/scenario.h"

namespace derivlab::lab {

/// What one distributed run does.
struct DistributedSpec {
  /// The experiment: faults (plant.faults), noise seed (plant.sensors.seed), compensation
  /// (controller.compensate) and the scoring thresholds (stabilise_s, success_*).
  pendulum::ScenarioConfig scenario = pendulum::ScenarioConfig::Default();
  bool realtime = false;          ///< plant REALTIME (the lab pace) instead of LOCKSTEP
  int domain = 0;                 ///< DERIVLAB_DOMAIN of every process
  std::filesystem::path dir;      ///< configs and <name>.log of every process
  std::filesystem::path bin_dir;  ///< where the derivlab-* executables are
  /// LQR velocity variants: M and T (s) of the primary, and whether a backup (M = 2,
  /// T = 0.08 s, in a second estimator process) exists.
  int velocity_order = 2;
  double velocity_window_s = 0.05;
  bool backup = true;
  /// Plant time (s, from 0) at which the primary estimator process is killed with SIGKILL
  /// (a crashed service: the controller must switch to the backup or stop safely); NaN = never.
  double kill_primary_at_s = std::numeric_limits<double>::quiet_NaN();
  bool monitor = true;            ///< also derivlab-monitor: each variant against the ground truth
  bool monitor_plots = false;     ///< the monitor's own PNGs (into <dir>/monitor)
  /// "" = no recording; else derivlab-recorder records every derivlab/* topic into this MCAP
  /// file: started first, stopped last, and the streams' writers wait for it (as in
  /// `lab up --record`). Its failure fails the run but does not stop it.
  std::filesystem::path record;
  std::string label = "run";      ///< progress-line prefix
  bool progress = true;           ///< progress lines on stderr
};

/// How one child process ended.
struct ServiceOutcome {
  std::string name;
  int exit_code = -1;             ///< -1 when killed by a signal
  int term_signal = 0;
  bool failed = false;            ///< crashed, non-zero exit, or had to be killed
  std::string description;        ///< process::ProcessResult::Describe()
  std::vector<std::string> last_log_lines;
};

/// One estimator variant as derivlab-monitor measured it against the ground truth.
struct MonitoredVariant {
  std::string id, channel;
  int deriv = 0, order = 0;
  double window_s = 0.0;
  double delay_measured_s = 0.0, delay_predicted_s = 0.0;  ///< least-squares shift vs Theorem 1
  double rmse = 0.0, noise_std_measured = 0.0;
  std::uint64_t received = 0;
};

/// What the run produced.
struct DistributedResult {
  pendulum::ScenarioResult result;   ///< traces, outcome and (local) residuals
  bool have_report = false;          ///< the diagnosis process published a fault report
  pendulum::FaultReport service_report;  ///< kind/estimate/decision time of that report
  std::vector<ServiceOutcome> services;
  std::string failed_service;        ///< "" or the first process that failed and why
  std::string failed_name;           ///< "" or that process's name
  double wall_s = 0.0;               ///< from the first start to the last exit
  std::uint64_t steps = 0;           ///< plant steps observed
  /// The monitor's newest summary of each variant, heard on derivlab/variant_summary (its
  /// final one when the run ended normally); sorted by id; empty without a monitor.
  std::vector<MonitoredVariant> monitored;
  std::string monitor_note;          ///< why there is no monitor table, or why it is not final
  /// The services' timing figures: the plant's command_lateness and command_age (free-running
  /// plant only), the controller's estimate_age (idl/dds/lab_types.idl, TimingStats).
  std::vector<monitor::TimingFigures> timing;
};

/// Runs the scenario across processes; throws std::runtime_error when a config cannot be
/// written or a process cannot be started at all. `designs` are the side-step and swing-up
/// (for the nominal traces and the scoring).
DistributedResult RunDistributedScenario(const DistributedSpec& spec, const pendulum::LabDesigns& designs);

}  // namespace derivlab::lab
