#pragma once
/// @file
/// derivlab-diagnosis' node: joins the plant's measurements with the two estimator variants'
/// estimates of the same sample, feeds SideStepDiagnosis, and publishes the FaultReport once
/// the decision is possible (t_end + T/2 of the side-step). The join and its gap policy
/// (a step whose parts will not come is skipped once a later step is complete, counted in
/// health as gaps) are lab::StepJoiner's.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "derivlab/lab/step_joiner.h"
#include "derivlab/pendulum/diagnosis.h"
#include "derivlab/service/event_writer.h"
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
  double duration_s = 0.0;
  double health_period_s = 1.0;
};

/// Loads and validates `file`; throws config::ConfigError naming the file, field and value.
DiagnosisSettings LoadDiagnosisSettings(const std::string& file);

class DiagnosisNode {
 public:
  /// Designs the side-step and predicts the thresholds; creates readers and the writer.
  DiagnosisNode(service::Service& svc, const DiagnosisSettings& settings);
  /// Runs until the report is out (exit_after_report), the duration ends or a stop; returns
  /// the exit code (0 = a report was published).
  int Run(double duration_s);

 private:
  void OnMeasurements();
  void OnEstimates();
  void Flush();
  void Publish(const pendulum::FaultReport& report);

  service::Service& svc_;
  DiagnosisSettings settings_;
  pendulum::Trajectory side_;
  std::unique_ptr<pendulum::SideStepDiagnosis> diag_;
  dds::Reader<derivlab_msg_Measurement> measurements_;
  dds::Reader<derivlab_msg_Estimate> estimates_;
  dds::Writer<derivlab_msg_FaultReport> reports_;
  lab::StepJoiner joiner_;
  std::size_t x_, phi_;  // variant indices in joiner_
  bool reported_ = false;
  std::uint64_t rejected_estimates_ = 0;
  service::EventWriter events_;
};

}  // namespace derivlab::diagnosis_service
