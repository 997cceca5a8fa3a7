#include "derivlab/monitor/settings.h"

#include <cmath>

#include "derivlab/config/textproto.h"
#include "monitor.pb.h"

namespace derivlab::monitor {

using config::FieldError;

MonitorSettings LoadMonitorSettings(const std::string& file) {
  const auto cfg = config::LoadTextProto<config::MonitorConfig>(file);
  MonitorSettings s;
  auto seconds = [&](const char* field, double v, bool zero_ok) {
    if (!std::isfinite(v) || v < 0 || (!zero_ok && v == 0)) {
      FieldError(file, field, v, zero_ok ? "is not a non-negative number of seconds"
                                         : "is not a positive number of seconds");
    }
    return v;
  };
  if (!cfg.name().empty()) s.name = cfg.name();
  if (s.name.size() > 31) FieldError(file, "name", s.name, "is longer than 31 bytes");
  if (cfg.ts_s() == 0) config::MissingField(file, "ts_s", "the plant's sampling period in seconds");
  s.ts_s = seconds("ts_s", cfg.ts_s(), false);
  s.source = cfg.source();
  if (s.source.size() > 31) FieldError(file, "source", s.source, "is longer than 31 bytes");
  s.duration_s = seconds("duration_s", cfg.duration_s(), true);
  if (cfg.has_health_period_s()) s.health_period_s = seconds("health_period_s", cfg.health_period_s(), false);
  s.metrics_port = cfg.metrics().port();
  s.metrics_bind = cfg.metrics().bind();
  if (cfg.has_table_period_s()) s.table_period_s = seconds("table_period_s", cfg.table_period_s(), false);
  if (cfg.has_print_table()) s.print_table = cfg.print_table();
  s.out = cfg.out();
  if (cfg.has_plots()) s.plots = cfg.plots();
  if (cfg.has_plot_last_s()) s.plot_last_s = seconds("plot_last_s", cfg.plot_last_s(), false);
  if (cfg.has_startup_timeout_s())
    s.startup_timeout_s = seconds("startup_timeout_s", cfg.startup_timeout_s(), false);
  s.report_period_s = seconds("report_period_s", cfg.report_period_s(), true);
  s.reference = cfg.reference();
  if (cfg.has_liveliness_timeout_s())
    s.liveliness_timeout_s = seconds("liveliness_timeout_s", cfg.liveliness_timeout_s(), false);

  if (cfg.dashboard_port() > 65535)
    FieldError(file, "dashboard_port", cfg.dashboard_port(), "is not a TCP port (1..65535)");
  s.dashboard_port = static_cast<int>(cfg.dashboard_port());
  if (!cfg.dashboard_address().empty()) s.dashboard_address = cfg.dashboard_address();
  if (cfg.has_dashboard_window_s())
    s.dashboard_window_s = seconds("dashboard_window_s", cfg.dashboard_window_s(), false);

  monitor::TrackerConfig& t = s.monitor.tracker;
  if (cfg.has_delay_window_s()) t.delay_window_s = seconds("delay_window_s", cfg.delay_window_s(), false);
  if (cfg.has_delay_search_min_s()) {
    t.delay_search_min_s = cfg.delay_search_min_s();
    if (!std::isfinite(t.delay_search_min_s))
      FieldError(file, "delay_search_min_s", t.delay_search_min_s, "is not finite");
  }
  if (cfg.has_delay_search_max_s()) t.delay_search_max_s = cfg.delay_search_max_s();
  if (!std::isfinite(t.delay_search_max_s) || t.delay_search_max_s <= t.delay_search_min_s) {
    FieldError(file, "delay_search_max_s", t.delay_search_max_s,
               "is not above delay_search_min_s (" + std::to_string(t.delay_search_min_s) + ")");
  }
  if (t.delay_window_s < 20 * s.ts_s) {
    FieldError(file, "delay_window_s", t.delay_window_s,
               "is shorter than 20 sampling periods (ts_s " + std::to_string(s.ts_s) + ")");
  }
  if (cfg.has_record_s()) t.record_s = seconds("record_s", cfg.record_s(), true);
  t.latency_max_exact = 16384;
  if (cfg.has_latency_exact_samples()) {
    if (cfg.latency_exact_samples() == 0)
      FieldError(file, "latency_exact_samples", 0, "must be at least 1");
    t.latency_max_exact = cfg.latency_exact_samples();
  }
  return s;
}

}  // namespace derivlab::monitor
