#pragma once
/// @file
/// derivlab-controller's node: for every plant measurement k it waits for the velocity
/// estimates of sample k from the configured variant, runs PendulumController::Step and
/// publishes the ControlCommand for step k (the plant steps when it arrives: lockstep).
/// A primary variant that misses its DDS deadline while the controller waits for it
/// (requested-deadline-missed on its instance, the instance key naming the variant), or whose
/// writer loses liveliness (liveliness-changed naming that writer, or the instance left
/// without writers), is replaced by the backup variant, or the controller stops safely; the
/// wall-clock estimate_timeout_s stays the fallback for a variant that never published.
/// With a free-running (REALTIME) plant, a step whose estimates never come is bridged with the
/// last estimates once a later step is complete (counted as a gap), so the controller always
/// answers the newest measurement. The join and its gap policy are lab::StepJoiner's.
/// A step due to use the fault report waits for it (report_wait_s) on the node's waitset,
/// which keeps handling estimates, measurements and the stop meanwhile.
///
/// The controller always ends, and says why as its exit code and its EVENT_ENDED (code and
/// text, service::EndReason), on the same waitset:
/// - kCompleted: the sequence ran to its end in the stabilise phase (MODE_STOP sent);
/// - kFailed: it ended in hold or safe stop, or was stopped (SIGINT/SIGTERM) before the end;
/// - kStartTimeout: the estimate writers did not match, or no measurement of `source` came,
///   within start_timeout_s;
/// - kPeerEnded: the plant `source` published EVENT_RAIL_HIT, EVENT_FINISHED or EVENT_ENDED on
///   derivlab/lab_event (the experiment is over);
/// - kPeerLost: the plant's measurement writer is not matched any more after it was, or not
///   alive past service::PeerWatch's grace (after a kill -9: its 1 s liveliness lease plus the
///   1 s grace, SensorStreamQos);
/// - kPeerSilent: no measurement for plant_timeout_s while every measurement was answered.
/// Each command carries the controller's plan for the next steps (PendulumController::Plan,
/// up to PLAN_STEPS = 256 steps: the open-loop side-step and swing-up in full, the LQR's
/// prediction for feedback_plan_steps = 256), which a free-running plant applies by step stamp while
/// the next commands are late. At its end the controller publishes (TimingStats) and logs the
/// distribution of the estimates' age at use: wall time from the measurement's pub_time_ns to
/// the step's Step().

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "derivlab/lab/step_joiner.h"
#include "derivlab/monitor/latency_stats.h"
#include "derivlab/pendulum/controller.h"
#include "derivlab/service/end_reason.h"
#include "derivlab/service/event_writer.h"
#include "derivlab/service/input_clock.h"
#include "derivlab/service/plant_watch.h"
#include "derivlab/service/timing_writer.h"
#include "derivlab/service/service.h"

namespace derivlab::controller_service {

struct ControllerSettings {
  std::string name = "controller";
  std::string source = "plant";
  std::string x_channel = "x";
  std::string phi_channel = "phi";
  std::string x_variant, phi_variant;
  std::string backup_x_variant, backup_phi_variant;
  double time_offset_s = -2.0;
  pendulum::ControllerConfig controller;
  double stabilise_s = 5.0;
  double estimate_timeout_s = 1.0;
  double estimate_deadline_s = 0.5;
  unsigned wait_for_estimate_writers = 1;
  double start_timeout_s = 60.0;
  double report_wait_s = 5.0;
  double report_due_t_s = 0.0;
  double duration_s = 0.0;
  double health_period_s = 1.0;
  service::MetricsEndpoint metrics;  ///< GET /metrics endpoint (config field `metrics`)
  double plant_timeout_s = 10.0;  ///< wall-clock s without a measurement while waiting for one
};

/// Loads and validates `file`; throws config::ConfigError naming the file, field and value.
ControllerSettings LoadControllerSettings(const std::string& file);

class ControllerNode {
 public:
  ControllerNode(service::Service& svc, const ControllerSettings& settings);
  /// Runs until the stabilisation ended (MODE_STOP sent), a stop, the duration, or one of the
  /// ends above; returns the exit code of its EndReason (0 only when the sequence ran to its end
  /// in the stabilise phase), also published as EVENT_ENDED.
  int Run(double duration_s);

 private:
  void OnMeasurements();
  void OnEstimates();
  void OnReports();
  void Advance();
  void OnGap(const lab::Gap& gap);
  void CheckTimeouts();
  /// Ends the run (EndRun) when the plant reported its end, its measurement writer was lost,
  /// or it was silent too long (plant_timeout_s; start_timeout_s before its first measurement).
  void CheckPlant();
  void EndRun(service::EndReason reason, const std::string& why);
  void CheckDdsStatus();
  bool WaitingFor(const std::string& variant) const;
  bool IsPrimary(const std::string& variant) const;
  void Switch(const std::string& why);
  void Send(std::uint64_t k, double t_plant, const pendulum::Command& c);
  /// Logs and publishes the PendulumController's events since the last call as `kind`.
  void PublishControllerEvents(derivlab_msg_LabEventKind kind, std::uint64_t k, double t_plant);

  service::Service& svc_;
  ControllerSettings settings_;
  pendulum::Trajectory side_, up_;
  std::unique_ptr<pendulum::PendulumController> ctrl_;
  dds::GuardCondition writers_matched_;  // triggered when the estimate reader's matches change
  service::PlantWatch plant_;  // the plant's end events and its measurement writer
  dds::Reader<derivlab_msg_Measurement> measurements_;
  dds::Reader<derivlab_msg_Estimate> estimates_;
  dds::Reader<derivlab_msg_FaultReport> reports_;
  std::optional<dds::Writer<derivlab_msg_ControlCommand>> commands_;  // made in Run()
  dds_instance_handle_t primary_writer_ = 0;  // publication handle of the primary's estimates
  std::map<std::string, std::chrono::steady_clock::time_point> last_primary_sample_;
  std::uint64_t seen_deadline_missed_ = 0;
  std::uint64_t seen_liveliness_lost_ = 0;
  double last_xd_ = 0.0, last_pd_ = 0.0;  // bridging a missing step (free-running plant)
  bool have_last_ = false;
  lab::StepJoiner joiner_;
  std::size_t x_, p_, bx_, bp_;  // variant indices in joiner_ (backups = primaries when none)
  std::optional<lab::JoinedStep> step_;  // handed out, not yet answered (waits for the report)
  bool step_backup_ = false, step_safe_stop_ = false;  // what step_ uses, fixed at hand-out
  std::optional<std::chrono::steady_clock::time_point> report_wait_end_;
  std::uint64_t cmd_seq_ = 0;
  bool use_backup_ = false;
  bool safe_stopped_ = false;
  bool finished_ = false;
  std::optional<pendulum::FaultReport> report_;
  derivlab_msg_FaultKind report_kind_ = derivlab_msg_FAULT_NONE;  // report_'s kind as received
  std::size_t events_logged_ = 0;
  std::optional<service::EndReason> end_;  // why the run ends, once decided (EndRun)
  std::string end_why_;
  // start_timeout_s for the first measurement, plant_timeout_s after the last one or the last
  // command sent (the plant answers it with its next measurement)
  service::InputClock plant_clock_{settings_.start_timeout_s, settings_.plant_timeout_s};
  service::EventWriter events_;
  service::TimingWriter timing_;
  // Measurements' pub_time_ns by seq (a ring of the last kPubRing) and the estimates' age at use.
  static constexpr std::size_t kPubRing = 4096;
  std::vector<std::pair<std::uint64_t, std::int64_t>> meas_pub_ns_ =
      std::vector<std::pair<std::uint64_t, std::int64_t>>(kPubRing, {0, 0});
  monitor::LatencyStats estimate_age_;
};

}  // namespace derivlab::controller_service
