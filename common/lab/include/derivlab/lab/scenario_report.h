#pragma once
/// @file
/// The report of one `derivlab scenario` run (paper Section V-B): the diagnosis of the
/// side-step (residual statistics against their fault-free prediction, the decision and the
/// fault's size), the swing-up's outcome, the optional M = j vs M = j + 1 closed-loop A/B and,
/// for the distributed run, how each process ended and derivlab-monitor's delay table.
///
/// ScenarioReport holds every figure once; ToJson() and ToText() only format them, so the
/// JSON (report.json, `--json`) and the text (report.txt) always tell the same numbers.
/// WriteScenarioReport() also writes the Fig. 3/4/5-style CSV and PNG files.

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "derivlab/pendulum/diagnosis.h"
#include "derivlab/pendulum/model.h"
#include "derivlab/pendulum/scenario.h"
// DistributedResult, ServiceOutcome, MonitoredVariant: the distributed run's results.
#include "derivlab/lab/scenario.h"

namespace derivlab::lab {

/// The distributed run's processes (what RunDistributedScenario returned).
struct ProcessRuns {
  const DistributedResult* run = nullptr;          ///< required
  const DistributedResult* ab_m_j = nullptr;       ///< the A/B runs' processes, if any
  const DistributedResult* ab_m_j_plus_1 = nullptr;
  int domain = 0;                   ///< DDS domain of every process
  bool realtime = false;            ///< plant REALTIME instead of LOCKSTEP
  bool backup = true;               ///< a second (backup) estimator process ran
  std::filesystem::path dir;        ///< where the processes' logs and configs are
};

/// What a report is made from.
struct ScenarioReportInputs {
  std::string fault_spec = "none";  ///< the injected fault as the user wrote it ("actuator:0.8")
  pendulum::PendulumFaults faults;  ///< that fault, parsed
  std::uint64_t seed = 1;           ///< sensor noise seed
  bool compensation = true;         ///< the controller compensated the diagnosed fault
  double swing_up_end_s = 0.0;      ///< plant time (s) at which the LQR takes over
  const pendulum::ScenarioResult* run = nullptr;         ///< required
  /// The same scenario without the fault (Fig. 3's fault-free curve, the fault-free variances);
  /// required, may be `run` itself when no fault is injected.
  const pendulum::ScenarioResult* fault_free = nullptr;
  /// The A/B closed loops, LQR velocities from M = j = 1 and M = j + 1 = 2: both or neither.
  const pendulum::ScenarioResult* ab_m_j = nullptr;
  const pendulum::ScenarioResult* ab_m_j_plus_1 = nullptr;
  double ab_window_s = 0.2;         ///< window T (s) of the A/B velocity variants
  double ab_tap_rad_s = 1.0;        ///< φ' (rad/s) of the in-process A/B's tap on the pole
  std::optional<ProcessRuns> processes;  ///< the distributed run; empty for the in-process run
  std::filesystem::path dir;        ///< output directory of report.json/.txt and the figures
  bool plots = true;                ///< PNGs when gnuplot is available (false: CSV only)
};

/// One diagnosis residual as the report shows it.
struct ResidualFigures {
  std::string key;                  ///< JSON member: "r1", "r2", "x_dev", "phi_dev"
  std::string label;                ///< text label: "r1", "r2", "x_m-x*", "phi_m-phi*"
  std::string mean_unit;            ///< text unit of the mean row (" [m/s]", "")
  bool var_row = false;             ///< the text table has a variance row
  pendulum::ResidualStats stats;    ///< this run's
  /// Fault-free variance, predicted by the diagnosis vs measured in the fault-free run
  /// (r1, r2 and x_dev only).
  struct FaultFreeVariance {
    double predicted = 0.0, measured = 0.0;
    std::string note;               ///< text after the measured value
  };
  std::optional<FaultFreeVariance> fault_free;
};

/// One A/B closed loop.
struct AbLoopFigures {
  std::string key;                  ///< JSON member: "M_j", "M_j_plus_1"
  std::string label;                ///< text label: "M = j = 1  ", "M = j+1 = 2"
  bool success = false;
  std::string outcome;
  double max_abs_angle_after_lqr_rad = 0.0;
  double rms_angle_last_2s_rad = 0.0;      ///< NaN: the run ended before the last 2 s
  double recovery_after_tap_s = 0.0;       ///< |φ| < 0.01 from then on; NaN: never
  double settle_time_after_lqr_start_s = 0.0;  ///< |φ| < 0.05 from then on; NaN: never
  double rms_cart_m = 0.0;
};

/// The M = j vs M = j + 1 comparison.
struct AbFigures {
  double window_s = 0.0;
  std::optional<double> tap_rad_s;  ///< the tap on the pole; empty: no tap (distributed run)
  std::array<AbLoopFigures, 2> loops;
};

/// The distributed run's own figures.
struct ProcessesFigures {
  std::string dir;                  ///< logs and configs
  std::vector<ServiceOutcome> services;
  double wall_s = 0.0;
  std::uint64_t plant_steps = 0;
  int domain = 0;
  bool fault_report_received = false;  ///< derivlab-diagnosis published its report
  std::string failed_service;       ///< "" or the first process that failed and why
  std::vector<MonitoredVariant> monitor;  ///< empty: see monitor_note
  std::string monitor_note;         ///< why there is no monitor table, or why it is not final
  /// Real time only: the services' timing figures (the plant's command lateness and age, the
  /// controller's estimate age); JSON "timing": {service: {quantity: {unit, count, p50, p90,
  /// p99, p99_9, max[, steps_own, steps_planned, steps_held, steps_zero]}}}.
  std::vector<monitor::TimingFigures> timing;
};

/// Every figure of one scenario report.
struct ScenarioReport {
  std::string mode;                 ///< how the lab ran ("in-process lockstep", "distributed ...")
  std::string header;               ///< first text line
  std::uint64_t seed = 0;
  std::string fault_injected;       ///< as the user wrote it
  std::string fault_injected_text;  ///< "actuator f_a = 0.8"
  pendulum::FaultKind fault_kind = pendulum::FaultKind::kNone;  ///< the injected fault's kind
  std::optional<double> fault_true; ///< its size (f_a, m or rad); empty for none
  bool compensation = true;
  std::array<std::string, 2> designs;  ///< side-step and swing-up summaries
  // The diagnosis.
  pendulum::DiagnosisConfig diagnosis;
  pendulum::FaultReport decision;
  std::string fault_detected;       ///< kind, "undecided" or "no report"
  bool report_received = false;     ///< the controller received the fault report
  std::vector<ResidualFigures> residuals;  ///< r1, r2, x_dev, phi_dev
  std::string fault_free_label;     ///< where the fault-free variances come from
  // The outcome.
  bool success = false;
  std::string outcome;
  double final_angle_rad = 0.0;
  double max_abs_angle_last_2s_rad = 0.0;  ///< NaN: the run ended before the last 2 s
  double cart_min_m = 0.0, cart_max_m = 0.0;
  bool rail_hit = false;
  std::vector<std::string> events;
  std::optional<AbFigures> ab;
  std::optional<ProcessesFigures> processes;
  bool processes_ok = true;         ///< no process failed (always true in-process)
  // Files.
  std::vector<std::string> files;   ///< figures written (CSV, PNG)
  std::string plot_note;            ///< why plots are missing, if they are
  std::string report_json;          ///< path of report.json

  /// Fills every figure from `in` (no file is written, `files` stays empty). Throws
  /// std::invalid_argument when `run`, `fault_free` or `processes->run` is missing, or only one
  /// A/B run is given.
  static ScenarioReport From(const ScenarioReportInputs& in);
  /// report.json: one object (keys sorted); a figure that is not finite is null.
  nlohmann::json ToJson() const;
  /// report.txt: the human-readable report, one line per figure group.
  std::string ToText() const;
  /// The swing-up and stabilisation succeeded and no process failed (the command's exit 0).
  bool Passed() const { return success && processes_ok; }
};

/// The Fig. 3/4/5-style CSV files (and PNGs when `png`) of run `r` into `dir`; `fault_free`
/// adds Fig. 3's fault-free curves and is Fig. 4's source when given (Fig. 4 is the fault-free
/// case, as in the paper). Returns the paths written; throws std::runtime_error when a file
/// cannot be written or gnuplot fails.
std::vector<std::string> WriteFigures(const std::filesystem::path& dir, const pendulum::ScenarioResult& r,
                                      const pendulum::ScenarioResult* fault_free, bool png);

/// Builds the report of `in`, writes its figures (a plot that fails is noted in plot_note,
/// not thrown), then in.dir/report.json and in.dir/report.txt; returns the report.
ScenarioReport WriteScenarioReport(const ScenarioReportInputs& in);

/// "actuator f_a = 0.8", "x-offset f_x = 0.03 m", "none".
std::string FaultText(const pendulum::PendulumFaults& f);
/// The injected fault's size: f_a, f_x (m) or f_φ (rad); 0 for none.
double TrueSize(const pendulum::PendulumFaults& f);

}  // namespace derivlab::lab
