#pragma once
/// @file
/// derivlab-plant's node: steps a PlantModel at period Ts and publishes measurements (the
/// model's own sensors, or the generic sensor noise) and ground truth on DDS. A model that takes
/// an input (the pendulum) also reads ControlCommands:
/// - LOCKSTEP: publish measurement k and truth k, wait for the command with step == k, apply it
///   over [t_k, t_k + Ts], advance. The wait ends the run when the controller is gone:
///   its EVENT_ENDED on derivlab/lab_event (source `controller`, or the source of its commands)
///   ends it with EndReason::kPeerEnded; its command writer unmatched, or not alive for longer
///   than PeerWatch's grace (kPeerLost): after a kill -9 of the controller that is noticed within
///   the command writer's liveliness lease (dds::kCommandLeaseS, 1 s) plus the grace (1 s), about
///   2 s, and the plant has exited about 1.5 s later (the lost controller's readers get
///   EventWriter::kLostPeerAckTimeoutS per ack wait), not after the participant lease (10 s);
///   no command for command_timeout_s of wall time (kPeerSilent).
/// - REALTIME / AS_FAST_AS_POSSIBLE: the input of step j (the interval [t_j, t_j + Ts]) is, by
///   the newest command's step stamp s: its own (u, u_dot) when s == j; else its plan entry for
///   j while j - s < plan_count (the controller's planned inputs, ControlCommand.plan_u); else
///   a zero-order hold of its (u, u_dot) while it arrived no longer than the stream deadline
///   (50 ms) ago; else u = 0 (cart held still), counted in health `gaps`. A stall of the
///   controller or the estimators shorter than the plan therefore leaves the open-loop
///   side-step and swing-up exactly as designed.
///   Why a plan of 256 steps: on this lab's 2-core machine, shared with other work, with one
///   more core kept busy, the controller's command for a step came up to 100-400 ms late
///   (command lateness over 9100 steps: p50 below 1 ms, p99.9 34-174 ms, the longest stall
///   seen 398 ms);
///   without the plan those steps held a stale u and the swing-up hit the rail at t = 4.2 s.
///   The 50 ms hold after the plan is the fallback of a longer stall.
///   At its end the plant publishes (TimingStats) and logs the distribution of the commands'
///   lateness (ms after the start of the step that applies them) and of the age of the
///   command applied per step (steps), with the count of steps that applied their own
///   command, a plan entry, a held command or u = 0.
///   REALTIME also measures the closed loop: a data listener on the command reader stamps each
///   command's receipt (it reads, the step loop still takes), and "loop_latency" (us) is that
///   receipt minus the publication of the measurement of the command's step (plant ->
///   estimator -> controller -> plant, one clock), "command_delivery" (us) the receipt minus
///   the command's pub_time_ns (its last hop alone).
/// A MODE_STOP command ends the run (kCompleted, exit 0); a model failure (rail hit) ends it with
/// kFailed (exit 1). Every end is published as EVENT_ENDED with its code (end_reason.h).

#include <chrono>
#include <cstdint>
#include <atomic>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "derivlab/monitor/latency_stats.h"
#include "derivlab/service/end_reason.h"
#include "derivlab/service/event_writer.h"
#include "derivlab/service/peer_watch.h"
#include "derivlab/service/timing_writer.h"
#include "derivlab/service/service.h"
#include "derivlab/plant/pacer.h"
#include "plant.pb.h"
#include "derivlab/plant/plant_model.h"
#include "derivlab/plant/recorded_plant.h"
#include "derivlab/plant/sensor.h"

namespace derivlab::plant {

/// The validated plant configuration.
struct PlantSettings {
  std::string name = "plant";
  double ts_s = 1e-3;
  double duration_s = 0.0;  ///< simulated seconds; 0 = until stopped
  config::Pacing pacing = config::REALTIME;
  unsigned wait_for_subscribers = 0;
  unsigned wait_for_truth_subscribers = 0;
  double start_timeout_s = 30.0;
  double sigma = 0.0;
  double quantum = 0.0;
  std::uint64_t seed = 0;
  double health_period_s = 1.0;
  service::MetricsEndpoint metrics;  ///< GET /metrics endpoint (config field `metrics`)
  std::string controller;          ///< ControlCommand source obeyed; empty = any
  double command_timeout_s = 10.0; ///< LOCKSTEP: wall-clock wait for each step's command
  /// A recorded log: playback speed (1 = its own time, N = N times faster); 0 with
  /// AS_FAST_AS_POSSIBLE pacing. ts_s is then the log's median spacing.
  double rate = 1.0;
  bool recorded = false;
};

/// Loads and validates `file`; throws config::ConfigError naming the file, field and value.
/// `model` receives the model the config selects.
PlantSettings LoadPlantSettings(const std::string& file, std::unique_ptr<PlantModel>* model);

class PlantNode {
 public:
  /// Creates the writers (and the command reader for a model that takes an input). Throws
  /// dds::DdsError.
  PlantNode(service::Service& svc, const PlantSettings& settings,
            std::unique_ptr<PlantModel> model);
  /// Runs until the simulated duration ends, a MODE_STOP command, a stop request (kCompleted),
  /// or: start-up timeout (kStartTimeout), rail hit (kFailed), and in LOCKSTEP the controller's
  /// end (kPeerEnded), loss (kPeerLost) or silence for command_timeout_s (kPeerSilent).
  /// Returns the exit code, ExitCode(reason), also published as EVENT_ENDED.
  int Run();

 private:
  /// One accepted command.
  struct Cmd {
    double u = 0.0, u_dot = 0.0;
    bool stop = false;   ///< MODE_STOP
    bool bad = false;    ///< non-finite u or u_dot: applied as u = 0, u_dot = 0
  };
  /// How waiting for a step's command ended.
  struct Await {
    bool got = false;                                   ///< the command is in `out`
    service::EndReason end = service::EndReason::kCompleted;  ///< else why the run ends
    std::string why;                                    ///< what ended it, for the event
  };

  bool WaitForSubscribers();
  /// Counts the log's bad rows in health and logs them, and what stands in for its truth.
  void LogRecorded(const RecordedPlant& rec);
  void Publish(std::uint64_t k, double t_s, bool with_measurement = true);
  void TakeCommands();
  Await AwaitCommand(std::uint64_t k, dds::WaitSet& ws, Cmd* out);
  /// The controller's EVENT_ENDED text ("" when it has not ended); takes the lab events.
  std::string ControllerEnded();
  /// Paced: sets the input of the interval that AdvanceTo(k * Ts) integrates, step k - 1.
  void ApplyHeldCommand(std::uint64_t k);
  /// Paced: the wall-clock start of step k (when its input was needed, see RunPaced).
  std::chrono::steady_clock::time_point StepStart(std::uint64_t k) const;
  int RunLockstep(std::uint64_t last_k);
  int RunPaced(std::uint64_t last_k);
  /// The model failed after stepping to step k: log, publish the last truth, end kFailed.
  int Fail(std::uint64_t k, const std::string& why);
  /// Disposes the streams, waits for their acknowledgement, publishes EVENT_FINISHED (kCompleted
  /// only) and EVENT_ENDED; returns the exit code.
  int Finish(service::EndReason reason, const std::string& why);
  /// The model's true value of channel `name` now; NaN when it has no such channel.
  double ChannelValue(const std::string& name) const;
  /// REALTIME, on the receive thread: the loop latency of each command not looked at before.
  void StampCommands();

  service::Service& svc_;
  PlantSettings settings_;
  std::unique_ptr<PlantModel> model_;
  SensorModel sensor_;
  dds::GuardCondition peers_matched_;  // triggered when a match count of the three below changes
  dds::Writer<derivlab_msg_Measurement> measurements_;
  dds::Writer<derivlab_msg_GroundTruth> truth_;
  service::PeerWatch command_writer_;  // the controller's command writer (LOCKSTEP waits on it)
  std::optional<dds::Reader<derivlab_msg_ControlCommand>> commands_;
  std::optional<dds::Reader<derivlab_msg_LabEvent>> lab_events_;  // LOCKSTEP: the controller's end
  std::string commanded_by_;  // source of the last accepted command
  std::string controller_end_;  // the controller's EVENT_ENDED, once heard
  std::optional<std::uint64_t> last_published_k_;
  double last_published_t_s_ = 0.0;

  // LOCKSTEP: commands by step, the step awaited (older ones are rejected).
  std::map<std::uint64_t, Cmd> pending_;
  std::uint64_t next_step_ = 0;
  // Paced: the newest command, its step stamp, plan and arrival; the steps' start times (a
  // ring of the last kStartRing) and what the steps applied.
  std::optional<Cmd> latest_;
  std::uint64_t latest_step_ = 0;
  std::vector<double> plan_u_, plan_u_dot_;  // entry i for step latest_step_ + i
  std::string latest_source_;
  std::uint64_t latest_seq_ = 0;
  std::chrono::steady_clock::time_point latest_at_;
  double hold_after_s_ = 0.05;
  service::EventWriter events_;
  service::TimingWriter timing_;
  static constexpr std::size_t kStartRing = 4096;
  std::vector<std::chrono::steady_clock::time_point> step_start_ = std::vector<std::chrono::steady_clock::time_point>(kStartRing);
  std::uint64_t current_step_ = 0;
  monitor::LatencyStats lateness_;     // s: command taken - start of the step that applies it
  monitor::LatencyStats command_age_;  // s of simulated time: (step applied - command's step) * Ts
  monitor::AppliedSteps applied_;
  // REALTIME: the measurements' publication times by seq (a ring of kStartRing, written by the
  // step loop before the write, read by StampCommands), and the loop figures (under loop_mu_).
  struct PubStamp {
    std::atomic<std::uint64_t> seq{~std::uint64_t{0}};
    std::atomic<long long> pub_ns{0};
  };
  std::unique_ptr<PubStamp[]> meas_pub_ = std::make_unique<PubStamp[]>(kStartRing);
  std::mutex loop_mu_;
  std::unique_ptr<derivlab_msg_ControlCommand> stamp_sample_ = std::make_unique<derivlab_msg_ControlCommand>();
  monitor::LatencyStats loop_latency_;      // s: measurement k published -> command for k received
  monitor::LatencyStats command_delivery_;  // s: command published -> received
  bool holding_ = false;
  std::uint64_t held_steps_ = 0;
  bool stop_commanded_ = false;
  std::uint64_t bad_commands_logged_ = 0;
};

}  // namespace derivlab::plant
