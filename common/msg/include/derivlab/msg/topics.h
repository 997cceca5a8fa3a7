#pragma once
/// @file
/// The lab's DDS types (generated from idl/dds/lab_types.idl) and their topics. Include this,
/// not the generated header, from C++.
///
/// | type                          | topic                        | QoS preset (derivlab/dds/qos.h) |
/// |-------------------------------|------------------------------|---------------------------------|
/// | derivlab_msg_Measurement      | derivlab/measurement         | SensorStreamQos(Ts)             |
/// | derivlab_msg_GroundTruth      | derivlab/ground_truth        | SensorStreamQos(Ts)             |
/// | derivlab_msg_Estimate         | derivlab/estimate            | EstimateQos(Ts)                 |
/// | derivlab_msg_EstimatorControl | derivlab/estimator_control   | ControlQos()                    |
/// | derivlab_msg_ControlCommand   | derivlab/control_command     | CommandQos(deadline)            |
/// | derivlab_msg_FaultReport      | derivlab/fault_report        | ControlQos()                    |
/// | derivlab_msg_ServiceHealth    | derivlab/health              | HealthQos(period)               |
/// | derivlab_msg_LabEvent         | derivlab/lab_event           | EventQos()                      |
/// | derivlab_msg_VariantSummary   | derivlab/variant_summary     | SummaryQos()                    |
/// | derivlab_msg_EstimatorControlReply | derivlab/estimator_control_reply | ControlQos()         |
/// | derivlab_msg_TimingStats      | derivlab/timing              | EventQos()                      |
/// | derivlab_msg_EstimateBatch    | derivlab/estimate_batch      | EstimateBatchQos(Ts)            |

#include <cstring>
#include <string>
#include <string_view>

#include "derivlab/dds/topic.h"
#include "lab_types.h"

DERIVLAB_DDS_TOPIC(derivlab_msg_Measurement, "derivlab/measurement");
DERIVLAB_DDS_TOPIC(derivlab_msg_GroundTruth, "derivlab/ground_truth");
DERIVLAB_DDS_TOPIC(derivlab_msg_Estimate, "derivlab/estimate");
DERIVLAB_DDS_TOPIC(derivlab_msg_EstimatorControl, "derivlab/estimator_control");
DERIVLAB_DDS_TOPIC(derivlab_msg_ControlCommand, "derivlab/control_command");
DERIVLAB_DDS_TOPIC(derivlab_msg_FaultReport, "derivlab/fault_report");
DERIVLAB_DDS_TOPIC(derivlab_msg_ServiceHealth, "derivlab/health");
DERIVLAB_DDS_TOPIC(derivlab_msg_LabEvent, "derivlab/lab_event");
DERIVLAB_DDS_TOPIC(derivlab_msg_VariantSummary, "derivlab/variant_summary");
DERIVLAB_DDS_TOPIC(derivlab_msg_EstimatorControlReply, "derivlab/estimator_control_reply");
DERIVLAB_DDS_TOPIC(derivlab_msg_TimingStats, "derivlab/timing");
DERIVLAB_DDS_TOPIC(derivlab_msg_EstimateBatch, "derivlab/estimate_batch");

namespace derivlab::msg {

/// Copies `text` into a bounded IDL string field (char[N]), truncating to N-1 bytes.
template <std::size_t N>
void SetName(char (&field)[N], std::string_view text) {
  const std::size_t n = std::min(text.size(), N - 1);
  std::memcpy(field, text.data(), n);
  field[n] = '\0';
}

/// The text of a bounded IDL string field.
template <std::size_t N>
std::string_view GetName(const char (&field)[N]) {
  return std::string_view(field, strnlen(field, N));
}

/// Longest name a Name field holds (bytes).
inline constexpr std::size_t kMaxNameLength = 31;

/// The word for a ServiceHealth state ("starting", "running", "degraded", "stopping";
/// "unknown" for a value this build does not know).
inline const char* ServiceStateName(int state) noexcept {
  switch (state) {
    case derivlab_msg_SERVICE_STARTING: return "starting";
    case derivlab_msg_SERVICE_RUNNING: return "running";
    case derivlab_msg_SERVICE_DEGRADED: return "degraded";
    case derivlab_msg_SERVICE_STOPPING: return "stopping";
    default: return "unknown";
  }
}

}  // namespace derivlab::msg
