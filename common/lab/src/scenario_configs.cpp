#include "derivlab/lab/scenario_configs.h"

#include <fstream>
#include <stdexcept>

#include <google/protobuf/text_format.h>

namespace derivlab::lab {
namespace {

constexpr double kTs = 1e-3;
constexpr double kTimeOffset = -2.0;  // scenario time = plant time - 2 s (the side-step starts at -2)
constexpr double kStartTimeout = 60.0;

void AddVariant(config::EstimatorConfig& c, const std::string& id, const std::string& channel, int deriv,
                int order, double window_s) {
  config::Variant* v = c.add_variant();
  v->set_id(id);
  v->set_channel(channel);
  v->set_deriv(deriv);
  v->set_order(order);
  v->set_window_s(window_s);
  v->set_at("end");
}

config::EstimatorConfig EstimatorBase(const DistributedSpec& s, const std::string& name) {
  config::EstimatorConfig c;
  c.set_name(name);
  c.set_ts_s(kTs);
  c.set_source("plant");
  c.set_history_s(0.2);
  c.set_startup_timeout_s(kStartTimeout);
  c.set_lossless(!s.realtime);
  return c;
}

}  // namespace

config::PlantConfig PlantConfigFor(const DistributedSpec& s, int measurement_readers, int truth_readers) {
  config::PlantConfig c;
  c.set_name("plant");
  c.set_ts_s(kTs);
  c.set_pacing(s.realtime ? config::REALTIME : config::LOCKSTEP);
  // Lockstep ends with the controller's MODE_STOP at 9.1 s; the duration is a backstop.
  c.set_duration_s(s.realtime ? 9.6 : 12.0);
  c.set_wait_for_subscribers(measurement_readers);
  c.set_wait_for_truth_subscribers(truth_readers);
  c.set_start_timeout_s(kStartTimeout);
  c.set_controller("controller");
  c.set_command_timeout_s(30);
  c.set_health_period_s(1);
  c.mutable_noise()->set_seed(s.scenario.plant.sensors.seed);
  config::PendulumModel* p = c.mutable_pendulum();
  const pendulum::PendulumFaults& f = s.scenario.plant.faults;
  if (f.actuator_gain != 1.0) p->set_actuator_gain(f.actuator_gain);
  if (f.x_offset_m != 0.0) p->set_x_offset_m(f.x_offset_m);
  if (f.phi_offset_rad != 0.0) p->set_phi_offset_rad(f.phi_offset_rad);
  return c;
}

config::EstimatorConfig EstimatorConfigFor(const DistributedSpec& s) {
  config::EstimatorConfig c = EstimatorBase(s, "est");
  AddVariant(c, "diag-x", "x", 1, 2, 0.16);
  AddVariant(c, "diag-phi", "phi", 2, 2, 0.16);
  AddVariant(c, "vel-x", "x", 1, s.velocity_order, s.velocity_window_s);
  AddVariant(c, "vel-phi", "phi", 1, s.velocity_order, s.velocity_window_s);
  AddVariant(c, "fig4-phi", "phi", 2, 2, 0.08);
  return c;
}

config::EstimatorConfig BackupEstimatorConfigFor(const DistributedSpec& s) {
  config::EstimatorConfig c = EstimatorBase(s, "est-backup");
  AddVariant(c, "vel-x-slow", "x", 1, 2, 0.08);
  AddVariant(c, "vel-phi-slow", "phi", 1, 2, 0.08);
  return c;
}

config::DiagnosisServiceConfig DiagnosisConfigFor(const DistributedSpec&) {
  config::DiagnosisServiceConfig c;
  c.set_name("diagnosis");
  c.set_source("plant");
  c.set_x_variant("diag-x");
  c.set_phi_variant("diag-phi");
  c.set_time_offset_s(kTimeOffset);
  c.set_window_s(0.16);
  c.set_exit_after_report(true);
  c.set_duration_s(600);
  return c;
}

config::ControllerServiceConfig ControllerConfigFor(const DistributedSpec& s) {
  config::ControllerServiceConfig c;
  c.set_name("controller");
  c.set_source("plant");
  c.set_x_variant("vel-x");
  c.set_phi_variant("vel-phi");
  if (s.backup) {
    c.set_backup_x_variant("vel-x-slow");
    c.set_backup_phi_variant("vel-phi-slow");
  }
  c.set_time_offset_s(kTimeOffset);
  c.set_compensate(s.scenario.controller.compensate);
  c.set_estimate_timeout_s(1.0);
  c.set_estimate_deadline_s(0.5);
  c.set_report_wait_s(s.realtime ? 0 : 5);
  // Lockstep: the step of the diagnosis' decision (t = -0.22 s) waits for its report, so the
  // compensation starts at the same step in every run.
  if (!s.realtime) c.set_report_due_t_s(-0.22);
  c.set_wait_for_estimate_writers(s.backup ? 2 : 1);
  c.set_start_timeout_s(kStartTimeout);
  c.set_duration_s(600);
  return c;
}

config::MonitorConfig MonitorConfigFor(const DistributedSpec& s) {
  config::MonitorConfig c;
  c.set_name("monitor");
  c.set_ts_s(kTs);
  c.set_source("plant");
  c.set_out((s.dir / "monitor").string());
  // The delay is fitted over the whole run (the stabilisation alone is too quiet to show one).
  c.set_delay_window_s(9);
  c.set_delay_search_min_s(-0.1);
  c.set_delay_search_max_s(0.3);
  c.set_record_s(10);
  c.set_plot_last_s(2);
  c.set_plots(s.monitor_plots);
  c.set_print_table(false);
  c.set_startup_timeout_s(kStartTimeout);
  return c;
}

std::string ConfigText(const google::protobuf::Message& message) {
  std::string text;
  if (!google::protobuf::TextFormat::PrintToString(message, &text)) {
    throw std::runtime_error("cannot print the " + message.GetTypeName() + " in text format");
  }
  return "# written by derivlab scenario\n" + text;
}

void WriteConfig(const std::filesystem::path& file, const google::protobuf::Message& message) {
  std::ofstream f(file);
  f << ConfigText(message);
  if (!f) throw std::runtime_error("cannot write " + file.string());
}

void WriteScenarioConfigs(const DistributedSpec& spec) {
  const auto& dir = spec.dir;
  const int estimators = spec.backup ? 2 : 1;
  WriteConfig(dir / "est.textproto", EstimatorConfigFor(spec));
  if (spec.backup) WriteConfig(dir / "est-backup.textproto", BackupEstimatorConfigFor(spec));
  WriteConfig(dir / "diagnosis.textproto", DiagnosisConfigFor(spec));
  WriteConfig(dir / "controller.textproto", ControllerConfigFor(spec));
  if (spec.monitor) WriteConfig(dir / "monitor.textproto", MonitorConfigFor(spec));
  // Measurement readers: estimators, diagnosis, controller and this process; truth: this
  // process and the monitor; the recorder reads both. Without the recorder in the count, its
  // readers stood in for this process's, and a fast lockstep run could end before this process
  // matched (its report then saw no step).
  const int recorder = spec.record.empty() ? 0 : 1;
  WriteConfig(dir / "plant.textproto",
              PlantConfigFor(spec, estimators + 3 + recorder, (spec.monitor ? 2 : 1) + recorder));
}

}  // namespace derivlab::lab
