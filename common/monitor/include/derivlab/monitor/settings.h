#pragma once
/// @file
/// derivlab-monitor's validated configuration (from idl/config/monitor.proto).

#include <cstdint>
#include <string>

#include "derivlab/monitor/monitor.h"

namespace derivlab::monitor {

/// Everything the monitor node needs, validated.
struct MonitorSettings {
  std::string name = "monitor";
  double ts_s = 1e-3;             ///< plant sampling period (s)
  std::string source;             ///< only this plant; "" = any
  double duration_s = 0.0;        ///< wall seconds; 0 = until stopped
  double health_period_s = 1.0;
  std::uint32_t metrics_port = 0;  ///< config metrics.port: GET /metrics port (0 = off)
  std::string metrics_bind;        ///< config metrics.bind ("" = the default)
  double table_period_s = 1.0;
  bool print_table = true;
  std::string out;                ///< "" = service::OutputDir()
  bool plots = true;
  double plot_last_s = 1.0;
  double startup_timeout_s = 10.0;
  double report_period_s = 0.0;   ///< 0 = report only at the end
  /// A variant's writer counts as lost after this long without health from its estimator.
  double liveliness_timeout_s = 3.5;
  std::string reference;          ///< what stands in for the truth; "" = the truth
  monitor::MonitorConfig monitor; ///< the measurement settings
  int dashboard_port = 0;         ///< the live dashboard's TCP port; 0 = no dashboard
  std::string dashboard_address = "127.0.0.1";
  double dashboard_window_s = 10.0;  ///< seconds of signal the live plots show
};

/// Loads and validates `file`; throws config::ConfigError naming the file, the field and the
/// value (e.g. `monitor.textproto: field "delay_window_s": value -1 is not > 0`).
MonitorSettings LoadMonitorSettings(const std::string& file);

}  // namespace derivlab::monitor
