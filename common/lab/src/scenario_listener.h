#pragma once
// What the scenario process hears on DDS during a distributed run: per plant step the
// measurement, the ground truth, the estimates it traces and the command; the steps whose
// measurement joined with both diagnosis estimates (lab::StepJoiner, the diagnosis service's
// gap policy); the fault report; the services' LabEvents and timing figures; the monitor's
// newest summary of each variant (derivlab/variant_summary). One waitset with a read condition
// per reader and a guard condition for changes of the matches, waited on with a timeout so
// that the caller can check its child processes on every wake-up.

#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "derivlab/dds/topic.h"
#include "derivlab/dds/waitset.h"
#include "derivlab/lab/event_watch.h"
#include "derivlab/lab/step_joiner.h"
#include "derivlab/monitor/timing_figures.h"
#include "derivlab/msg/topics.h"

namespace derivlab::lab {

/// What the scenario heard about one plant step, for its traces.
struct StepData {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  bool meas = false, truth = false, cmd = false;
  double x_m = kNaN, phi_m = kNaN;
  double x = kNaN, phi = kNaN, alpha = kNaN;
  double u = kNaN;
  int mode = -1;
  double diag_pdd = kNaN, fig_pdd = kNaN;  ///< phi'' of diag-phi and fig4-phi (rad/s^2)
};

/// A step the diagnosis service could use: its measurement joined with diag-x and diag-phi.
struct DiagnosisStep {
  std::uint64_t seq = 0;                       ///< the plant's step index k
  double x_m = 0.0, phi_m = 0.0;               ///< measured x (m) and phi (rad)
  double xd = 0.0, pd = 0.0, pdd = 0.0;        ///< x' (m/s), phi' (rad/s), phi'' (rad/s^2); NaN: none
};

class ScenarioListener {
 public:
  using Say = std::function<void(const std::string&)>;
  /// Creates the readers on `domain` (before any service starts, so they match early; the
  /// events are transient-local anyway). `say` prints a progress line. Throws dds::DdsError.
  ScenarioListener(int domain, Say say);

  /// Waits up to `timeout_s` for data or a change of the matches Unmatched() counts, and takes
  /// what arrived; returns the samples taken (plus one for a change of the matches).
  int Wait(double timeout_s);
  /// Takes what arrives until `duration_s` passed.
  void Drain(double duration_s);
  /// "" when the controller's command writer, `estimators` estimate writers and the diagnosis'
  /// report writer matched; else what is missing ("commands 0/1, estimators 1/2, ...").
  std::string Unmatched(std::uint32_t estimators) const;
  /// True once `source` published its EVENT_FINISHED.
  bool Finished(const std::string& source) const;

  const std::vector<StepData>& steps() const noexcept { return steps_; }
  /// The joined steps in order of seq (skipped steps, and the tail still waiting for an
  /// estimate, are not here).
  const std::vector<DiagnosisStep>& diagnosis_steps() const noexcept { return diagnosis_steps_; }
  std::uint64_t last_truth() const noexcept { return last_truth_; }
  int last_mode() const noexcept { return last_mode_; }
  const std::optional<derivlab_msg_FaultReport>& report() const noexcept { return report_; }
  /// Every event heard, in arrival order.
  const std::vector<HeardEvent>& events() const noexcept { return events_; }
  /// The monitor's newest summary of each variant, by variant id.
  const std::map<std::string, derivlab_msg_VariantSummary>& summaries() const noexcept { return summaries_; }
  /// The services' timing figures (TimingStats), in arrival order.
  const std::vector<monitor::TimingFigures>& timing() const noexcept { return timing_; }

 private:
  StepData& At(std::uint64_t k);
  void OnMeasurements();
  void OnTruth();
  void OnEstimates();
  void OnCommands();
  void OnReports();
  void OnEvents();
  void OnSummaries();
  void OnTiming();
  void FlushJoined();

  Say say_;
  dds::Participant participant_;
  dds::Reader<derivlab_msg_Measurement> meas_;
  dds::Reader<derivlab_msg_GroundTruth> truth_;
  dds::GuardCondition matched_;  // triggered when the estimates', commands' or reports' matches change
  dds::Reader<derivlab_msg_Estimate> est_;
  dds::Reader<derivlab_msg_ControlCommand> commands_;
  dds::Reader<derivlab_msg_FaultReport> reports_;
  dds::Reader<derivlab_msg_LabEvent> lab_events_;
  dds::Reader<derivlab_msg_VariantSummary> variant_summaries_;
  dds::Reader<derivlab_msg_TimingStats> timing_stats_;
  dds::WaitSet ws_;
  int taken_ = 0;
  std::vector<StepData> steps_;
  StepJoiner joiner_;
  std::size_t diag_x_ = 0, diag_phi_ = 0;  // joiner_.VariantIndex
  std::vector<DiagnosisStep> diagnosis_steps_;
  std::optional<derivlab_msg_FaultReport> report_;
  std::vector<HeardEvent> events_;
  std::map<std::string, derivlab_msg_VariantSummary> summaries_;
  std::vector<monitor::TimingFigures> timing_;
  int last_mode_ = -1;
  std::uint64_t last_truth_ = 0;
};

}  // namespace derivlab::lab
