#pragma once
/// @file
/// derivlab-diagnosis' node: joins the plant's measurements with the two estimator variants'
/// estimates of the same sample, feeds SideStepDiagnosis, and publishes the FaultReport once
/// the decision is possible (t_end + T/2 of the side-step). The join and its gap policy
/// (a step whose parts will not come is skipped once a later step is complete, counted in
/// health as gaps) are lab::StepJoiner's.
///
/// It always ends, with its exit code and EVENT_ENDED (service::EndReason): kCompleted once the
/// report is out (exit_after_report) or on a stop after it; kFailed when stopped before it;
/// before the report, kStartTimeout (no measurement within start_timeout_s), kPeerEnded (the
/// plant `source` published EVENT_RAIL_HIT, EVENT_FINISHED or EVENT_ENDED), kPeerLost (its
/// measurement writer unmatched or not alive past service::PeerWatch's grace), kPeerSilent (no
/// new complete step for input_timeout_s: a plant, or an estimator, that went silent).

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "derivlab/lab/step_joiner.h"
#include "derivlab/pendulum/diagnosis.h"
#include "derivlab/service/end_reason.h"
#include "derivlab/service/event_writer.h"
#include "derivlab/service/input_clock.h"
#include "derivlab/service/plant_watch.h"
#include "derivlab/service/service.h"

namespace derivlab::diagnosis_service {

/// The validated configuration.
struct DiagnosisSettings {
  std::string name = "diagnosis";
  std::string source = "plant";
  std::string x_channel = "x";
  std::string phi_channel = "phi";
  std::string x_variant;
  std::string phi_variant;
  double time_offset_s = -2.0;
  pendulum::DiagnosisConfig diagnosis;
  pendulum::SensorSpec sensors;
  bool exit_after_report = true;
  double input_timeout_s = 10.0;  ///< wall-clock s without a new complete step before the report
  double start_timeout_s = 60.0;  ///< wall-clock s from the start to the first measurement
  double duration_s = 0.0;
  double health_period_s = 1.0;
  service::MetricsEndpoint metrics;  ///< GET /metrics endpoint (config field `metrics`)
};

/// Loads and validates `file`; throws config::ConfigError naming the file, field and value.
DiagnosisSettings LoadDiagnosisSettings(const std::string& file);

class DiagnosisNode {
 public:
  /// Designs the side-step and predicts the thresholds; creates readers and the writer.
  DiagnosisNode(service::Service& svc, const DiagnosisSettings& settings);
  /// Runs until the report is out (exit_after_report), the duration ends, a stop, or one of
  /// the ends above; returns the exit code (0 = a report was published), also published as
  /// EVENT_ENDED.
  int Run(double duration_s);

 private:
  void OnMeasurements();
  void OnEstimates();
  void Flush();
  void Publish(const pendulum::FaultReport& report);
  /// Ends the run when the plant ended or was lost, or the inputs stopped (see above).
  void CheckInputs();
  void EndRun(service::EndReason reason, const std::string& why);

  service::Service& svc_;
  DiagnosisSettings settings_;
  pendulum::Trajectory side_;
  std::unique_ptr<pendulum::SideStepDiagnosis> diag_;
  service::PlantWatch plant_;  // the plant's end events and its measurement writer
  dds::Reader<derivlab_msg_Measurement> measurements_;
  dds::Reader<derivlab_msg_Estimate> estimates_;
  dds::Writer<derivlab_msg_FaultReport> reports_;
  lab::StepJoiner joiner_;
  std::size_t x_, phi_;  // variant indices in joiner_
  bool reported_ = false;
  std::uint64_t rejected_estimates_ = 0;
  std::optional<service::EndReason> end_;  // why the run ends, once decided (EndRun)
  std::string end_why_;
  // start_timeout_s for the first measurement, input_timeout_s after it or the last joined step
  service::InputClock input_clock_{settings_.start_timeout_s, settings_.input_timeout_s};
  service::EventWriter events_;
};

}  // namespace derivlab::diagnosis_service
