#include "diagnosis_node.h"

#include <algorithm>
#include <cmath>
#include <ctime>
#include <span>

#include "derivlab/config/textproto.h"
#include "derivlab/msg/channels.h"
#include "pendulum.pb.h"

namespace derivlab::diagnosis_service {
namespace {


std::int64_t NowNs() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

derivlab_msg_FaultKind ToMsg(pendulum::FaultKind k) {
  switch (k) {
    case pendulum::FaultKind::kActuator: return derivlab_msg_FAULT_ACTUATOR;
    case pendulum::FaultKind::kXOffset: return derivlab_msg_FAULT_X_OFFSET;
    case pendulum::FaultKind::kPhiOffset: return derivlab_msg_FAULT_PHI_OFFSET;
    case pendulum::FaultKind::kNone: break;
  }
  return derivlab_msg_FAULT_NONE;
}

// x' from the x variant; phi' and phi'' from the phi variant; a step needs both.
lab::StepJoinerConfig JoinerConfig(const DiagnosisSettings& s) {
  lab::StepJoinerConfig c;
  c.channels = {s.x_channel, s.phi_channel};
  c.variant_sets = {{s.x_variant, s.phi_variant}};
  c.start_at_first_sample = true;
  return c;
}

}  // namespace

DiagnosisSettings LoadDiagnosisSettings(const std::string& file) {
  const auto c = config::LoadTextProto<config::DiagnosisServiceConfig>(file);
  DiagnosisSettings s;
  if (!c.name().empty()) s.name = c.name();
  if (!c.source().empty()) s.source = c.source();
  if (!c.x_channel().empty()) s.x_channel = c.x_channel();
  if (!c.phi_channel().empty()) s.phi_channel = c.phi_channel();
  if (c.x_variant().empty()) config::MissingField(file, "x_variant", "the variant id of x' (deriv 1, M = 2)");
  if (c.phi_variant().empty()) config::MissingField(file, "phi_variant", "the variant id of phi'' (deriv 2, M = 2)");
  s.x_variant = c.x_variant();
  s.phi_variant = c.phi_variant();
  for (auto [field, v] : {std::pair{"name", &s.name}, {"source", &s.source}, {"x_variant", &s.x_variant},
                          {"phi_variant", &s.phi_variant}}) {
    if (v->size() > msg::kMaxNameLength) config::FieldError(file, field, *v, "is longer than 31 bytes");
  }
  if (c.has_time_offset_s()) s.time_offset_s = c.time_offset_s();
  if (!std::isfinite(s.time_offset_s)) config::FieldError(file, "time_offset_s", s.time_offset_s, "is not finite");
  if (c.has_window_s()) s.diagnosis.window_s = c.window_s();
  if (c.has_ts_s()) s.diagnosis.ts_s = c.ts_s();
  if (c.has_var_multiple()) s.diagnosis.var_multiple = c.var_multiple();
  if (c.has_mean_multiple()) s.diagnosis.mean_multiple = c.mean_multiple();
  if (c.has_exit_after_report()) s.exit_after_report = c.exit_after_report();
  s.duration_s = c.duration_s();
  if (!(s.duration_s >= 0.0)) config::FieldError(file, "duration_s", s.duration_s, "must be >= 0");
  if (c.has_health_period_s()) s.health_period_s = c.health_period_s();
  if (!(s.health_period_s > 0.0)) config::FieldError(file, "health_period_s", s.health_period_s, "must be > 0");
  s.metrics = service::MetricsEndpointOf(file, c.metrics());
  if (c.has_input_timeout_s()) s.input_timeout_s = c.input_timeout_s();
  if (!(s.input_timeout_s > 0.0) || !std::isfinite(s.input_timeout_s)) {
    config::FieldError(file, "input_timeout_s", s.input_timeout_s, "must be a positive number of seconds");
  }
  if (c.has_start_timeout_s()) s.start_timeout_s = c.start_timeout_s();
  if (!(s.start_timeout_s > 0.0) || !std::isfinite(s.start_timeout_s)) {
    config::FieldError(file, "start_timeout_s", s.start_timeout_s, "must be a positive number of seconds");
  }
  const auto& sn = c.sensors();
  if (sn.has_angle_counts_per_rev()) s.sensors.angle_counts_per_rev = sn.angle_counts_per_rev();
  if (sn.has_cart_resolution_m()) s.sensors.cart_resolution_m = sn.cart_resolution_m();
  if (sn.has_angle_noise_std_rad()) s.sensors.angle_noise_std_rad = sn.angle_noise_std_rad();
  if (sn.has_cart_noise_std_m()) s.sensors.cart_noise_std_m = sn.cart_noise_std_m();
  try {
    s.sensors.Validate();
  } catch (const std::invalid_argument& e) {
    throw config::ConfigError(file + ": sensors: " + e.what());
  }
  try {
    s.diagnosis.Validate();
  } catch (const std::invalid_argument& e) {
    throw config::ConfigError(file + ": " + e.what());
  }
  return s;
}

DiagnosisNode::DiagnosisNode(service::Service& svc, const DiagnosisSettings& settings)
    : svc_(svc),
      settings_(settings),
      side_(pendulum::DesignTrajectory(pendulum::PendulumParams{}, pendulum::SideStepSpec())),
      plant_(svc, settings.source),
      measurements_(svc.participant(), dds::SensorStreamQos(settings.diagnosis.ts_s, dds::Delivery::kLossless),
                    dds::TopicTraits<derivlab_msg_Measurement>::kName, plant_.Wrap(svc.LogEvents("measurement reader"))),
      estimates_(svc.participant(), dds::EstimateQos(settings.diagnosis.ts_s, dds::Delivery::kLossless),
                 dds::TopicTraits<derivlab_msg_Estimate>::kName, svc.LogEvents("estimate reader")),
      reports_(svc.participant(), dds::ControlQos()),
      joiner_(JoinerConfig(settings), [this](const lab::Gap& g) { svc_.health().gaps += g.count(); }),
      x_(joiner_.VariantIndex(settings.x_variant)),
      phi_(joiner_.VariantIndex(settings.phi_variant)),
      events_(svc) {
  diag_ = std::make_unique<pendulum::SideStepDiagnosis>(pendulum::PendulumParams{}, side_, settings_.sensors,
                                                         settings_.diagnosis);
  svc_.WatchReader(measurements_.counters(), true, measurements_.topic_name());
  svc_.WatchReader(estimates_.counters(), false, estimates_.topic_name());
  svc_.WatchWriter(reports_.counters(), true, reports_.topic_name());
  svc_.log().info("{}", side_.report().Summary("side-step"));
  svc_.log().info("predicted fault-free var r1 {:.3e}, var r2 {:.3e}; thresholds var r1 {:.3e}, var r2 {:.3e}",
                  diag_->predicted_r1().predicted_var, diag_->predicted_r2().predicted_var,
                  diag_->predicted_r1().var_threshold, diag_->predicted_r2().var_threshold);
  svc_.log().info("waiting for {} channels {}/{} and variants {}, {}; decision at t = {:.3f} s", settings_.source,
                  settings_.x_channel, settings_.phi_channel, settings_.x_variant, settings_.phi_variant,
                  diag_->decision_time_s());
}

void DiagnosisNode::OnMeasurements() {
  measurements_.Take([&](const derivlab_msg_Measurement& m, const dds::SampleInfo& info) {
    if (!info.valid_data || reported_) return;
    if (msg::GetName(m.source) != settings_.source) return;
    svc_.health().samples_in++;
    if (!svc_.Accept(msg::Validate(m), "measurement")) return;
    input_clock_.Heard();  // input_timeout_s from the first one
    switch (joiner_.AddMeasurement(m.seq, m.t_s, msg::ChannelValues(m))) {
      case lab::Added::kLate: svc_.health().rejected_out_of_order++; break;
      case lab::Added::kMissingChannel: svc_.health().rejected_other++; break;
      case lab::Added::kDuplicate: svc_.health().rejected_duplicate++; break;
      default: break;
    }
  });
  Flush();
}

void DiagnosisNode::OnEstimates() {
  estimates_.Take([&](const derivlab_msg_Estimate& e, const dds::SampleInfo& info) {
    if (!info.valid_data || reported_) return;
    if (!svc_.Accept(msg::Validate(e), "estimate")) return;
    const auto id = msg::GetName(e.variant_id);
    if (id != settings_.x_variant && id != settings_.phi_variant) return;
    if (msg::GetName(e.source) != settings_.source) return;
    if (e.source_seq < joiner_.next_seq()) return;  // too late to be used
    if (e.status != derivlab_msg_ESTIMATE_READY && e.status != derivlab_msg_ESTIMATE_DEGRADED) {
      // Not ready (start-up) or rejected input: that sample has no estimate, and none will come.
      joiner_.AddEstimate(id, e.source_seq, {}, false);
      return;
    }
    if (e.order < 2 || std::abs(e.window_s - settings_.diagnosis.window_s) > 1e-9) {
      if (rejected_estimates_++ == 0) {
        svc_.log().warn("variant {} has M = {}, T = {} s; the diagnosis needs M >= 2, T = {} s: ignored",
                        std::string(id), static_cast<int>(e.order), e.window_s, settings_.diagnosis.window_s);
      }
      svc_.health().rejected_other++;
      return;
    }
    const std::size_t n = std::min<std::size_t>(e.order + 1u, std::size(e.d));
    joiner_.AddEstimate(id, e.source_seq, std::span<const double>(e.d, n), true);
  });
  Flush();
}

void DiagnosisNode::Flush() {
  while (!reported_) {
    const std::optional<lab::JoinedStep> s = joiner_.Next();
    if (!s) break;  // may still arrive
    input_clock_.Progress();
    // Complete: both estimates are there (NaN where the estimator had none).
    const double xd = s->estimate(x_)->D(1), pd = s->estimate(phi_)->D(1), pdd = s->estimate(phi_)->D(2);
    const double t = s->t_s + settings_.time_offset_s;
    const bool usable = std::isfinite(xd) && std::isfinite(pd) && std::isfinite(pdd);
    if (usable && !diag_->Add(t, s->values[0], s->values[1], xd, pd, pdd)) svc_.health().rejected_non_finite++;
    if (diag_->ReadyAt(t)) Publish(diag_->Decide());
  }
}

void DiagnosisNode::Publish(const pendulum::FaultReport& r) {
  reported_ = true;
  derivlab_msg_FaultReport m{};
  msg::SetName(m.source, svc_.name());
  m.seq = 1;
  m.kind = r.valid ? ToMsg(r.kind) : derivlab_msg_FAULT_NONE;
  m.estimate = r.valid ? r.estimate : std::nan("");
  m.r1_mean = r.r1.mean;
  m.r1_var = r.r1.var;
  m.r2_mean = r.r2.mean;
  m.r2_var = r.r2.var;
  m.xdev_mean = r.ex.mean;
  m.xdev_var = r.ex.var;
  m.r1_var_predicted = r.r1.predicted_var;
  m.r2_var_predicted = r.r2.predicted_var;
  m.xdev_var_predicted = r.ex.predicted_var;
  m.decision_t_s = r.decided_at_s;
  m.pub_time_ns = NowNs();
  reports_.Write(m);
  svc_.health().samples_out++;
  service::EventFields decision{derivlab_msg_EVENT_FAULT_REPORT};
  decision.t_s = r.decided_at_s - settings_.time_offset_s;  // plant time
  decision.fault = m.kind;
  decision.value = m.estimate;
  events_.Publish(spdlog::level::info, decision,
                  fmt::format("fault report at t = {:.3f} s: {} (estimate {:.5g}): {}", r.decided_at_s,
                              r.valid ? pendulum::ToString(r.kind) : "NO DECISION", r.estimate, r.reason));
  svc_.log().info("var r1 measured {:.3e} predicted {:.3e} | var r2 measured {:.3e} predicted {:.3e} | "
                  "bad samples {}, missing {}",
                  r.r1.var, r.r1.predicted_var, r.r2.var, r.r2.predicted_var, r.bad_samples, r.missing_samples);
  if (settings_.exit_after_report) {
    reports_.WaitForAcks(2.0);  // the events' acks: EventWriter::Ended, at the end of Run
    svc_.RequestStop();
  }
}

void DiagnosisNode::EndRun(service::EndReason reason, const std::string& why) {
  if (end_) return;
  end_ = reason;
  end_why_ = why;
  svc_.RequestStop();
}

void DiagnosisNode::CheckInputs() {
  if (end_) return;
  // After the report the run is complete: the plant's end or loss only ends it.
  if (const auto ended = plant_.Ended(measurements_.counters())) {
    return EndRun(reported_ ? service::EndReason::kCompleted : ended->reason, ended->why);
  }
  if (reported_) return;
  const auto expired = input_clock_.Expired();
  if (!expired) return;
  if (expired->reason == service::EndReason::kStartTimeout) {
    svc_.health().startup_timeouts++;
    return EndRun(expired->reason,
                  fmt::format("no measurement of {} within start_timeout_s = {} s (is the plant running on DDS "
                              "domain {}?)",
                              settings_.source, settings_.start_timeout_s, svc_.participant().domain()));
  }
  EndRun(expired->reason,
         fmt::format("no complete step (measurement and estimates of {} and {}) for {:.1f} s, waiting for step {} "
                     "(input_timeout_s = {} s)",
                     settings_.x_variant, settings_.phi_variant, expired->quiet_s, joiner_.next_seq(),
                     settings_.input_timeout_s));
}

int DiagnosisNode::Run(double duration_s) {
  dds::WaitSet ws(svc_.participant());
  ws.Attach(measurements_.condition(), [this] { OnMeasurements(); });
  ws.Attach(estimates_.condition(), [this] { OnEstimates(); });
  plant_.Attach(ws, [this] { CheckInputs(); });
  ws.AttachStop(svc_.stop_guard());
  svc_.health().state = derivlab_msg_SERVICE_RUNNING;
  svc_.PublishHealth();
  input_clock_.Start();  // start_timeout_s for the first measurement
  // The tick checks the timeouts and a lost writer's grace, and publishes health.
  ws.Run(duration_s, std::min(0.1, settings_.health_period_s), [this] {
    CheckInputs();
    svc_.MaybePublishHealth();
  });
  if (end_) return events_.Ended(*end_, end_why_);
  if (!reported_) {
    return events_.Ended(service::EndReason::kFailed,
                         fmt::format("stopped before a fault report could be made (decision needs t = {:.3f} s)",
                                     diag_->decision_time_s()));
  }
  return events_.Ended(service::EndReason::kCompleted, "fault report published");
}

}  // namespace derivlab::diagnosis_service
