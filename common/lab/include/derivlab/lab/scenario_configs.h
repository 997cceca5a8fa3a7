#pragma once
/// @file
/// The config of every service of a distributed scenario run, built as its protobuf message
/// (the schemas in idl/config/) and written in text format.

#include <filesystem>
#include <string>

#include <google/protobuf/message.h>

#include "derivlab/lab/scenario.h"
#include "estimator.pb.h"
#include "monitor.pb.h"
#include "pendulum.pb.h"
#include "plant.pb.h"

namespace derivlab::lab {

/// derivlab-plant "plant": LOCKSTEP (REALTIME with spec.realtime) with spec.scenario's faults
/// and seed; it waits for `measurement_readers` measurement and `truth_readers` ground-truth
/// readers before the first step.
config::PlantConfig PlantConfigFor(const DistributedSpec& spec, int measurement_readers, int truth_readers);
/// derivlab-estimator "est": diag-x/diag-phi (M = 2, T = 0.16 s), vel-x/vel-phi (spec's M and
/// T) and fig4-phi (φ'', M = 2, T = 0.08 s).
config::EstimatorConfig EstimatorConfigFor(const DistributedSpec& spec);
/// derivlab-estimator "est-backup": vel-x-slow/vel-phi-slow (M = 2, T = 0.08 s).
config::EstimatorConfig BackupEstimatorConfigFor(const DistributedSpec& spec);
/// derivlab-diagnosis "diagnosis" on diag-x/diag-phi; exits after its report.
config::DiagnosisServiceConfig DiagnosisConfigFor(const DistributedSpec& spec);
/// derivlab-controller "controller" on vel-x/vel-phi (backups with spec.backup).
config::ControllerServiceConfig ControllerConfigFor(const DistributedSpec& spec);
/// derivlab-monitor "monitor", its report and plots into <spec.dir>/monitor.
config::MonitorConfig MonitorConfigFor(const DistributedSpec& spec);

/// `message` in protobuf text format, after a "# written by derivlab scenario" line.
std::string ConfigText(const google::protobuf::Message& message);
/// Writes ConfigText(message) to `file`; throws std::runtime_error naming the file when it
/// cannot be written.
void WriteConfig(const std::filesystem::path& file, const google::protobuf::Message& message);

/// Writes every config file a run of `spec` needs into spec.dir (est, est-backup with
/// spec.backup, diagnosis, controller, monitor with spec.monitor, plant); throws as WriteConfig.
void WriteScenarioConfigs(const DistributedSpec& spec);

}  // namespace derivlab::lab
