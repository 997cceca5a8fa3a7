#pragma once
/// @file
/// derivlab-diagnosis' node: joins the plant's measurements with the two estimator variants'
/// estimates of the same sample, feeds SideStepDiagnosis, and publishes the FaultReport once
/// the decision is possible (t_end + T/2 of the side-step).

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>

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
  struct Pending {
    bool have_meas = false, have_x = false, have_phi = false;
    double t_s = 0, x_m = 0, phi_m = 0, xd = 0, pd = 0, pdd = 0;
  };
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
  std::map<std::uint64_t, Pending> pending_;
  std::uint64_t next_seq_ = 0;  // lowest sample not yet flushed
  // Newest sample index seen on each input (+1; 0 = none). Each stream arrives in order
  // (reliable, one writer), so a part still missing below its stream's newest is lost.
  std::uint64_t seen_meas_ = 0, seen_x_ = 0, seen_phi_ = 0;
  bool reported_ = false;
  std::uint64_t rejected_estimates_ = 0;
  service::EventWriter events_;
};

}  // namespace derivlab::diagnosis_service
