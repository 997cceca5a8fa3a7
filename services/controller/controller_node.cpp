#include "controller_node.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <ctime>
#include <limits>
#include <span>
#include <vector>

#include "derivlab/config/textproto.h"
#include "derivlab/dds/qos.h"
#include "derivlab/msg/channels.h"
#include "pendulum.pb.h"

namespace derivlab::controller_service {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::int64_t NowNs() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

derivlab_msg_ControlMode ToMode(pendulum::Phase p) {
  switch (p) {
    case pendulum::Phase::kSideStep: return derivlab_msg_MODE_SIDESTEP;
    case pendulum::Phase::kSwingUp: return derivlab_msg_MODE_SWING_UP;
    case pendulum::Phase::kStabilise: return derivlab_msg_MODE_STABILIZE;
    case pendulum::Phase::kHold:
    case pendulum::Phase::kSafeStop: return derivlab_msg_MODE_IDLE;
  }
  return derivlab_msg_MODE_IDLE;
}

pendulum::FaultKind FromMsg(derivlab_msg_FaultKind k) {
  switch (k) {
    case derivlab_msg_FAULT_ACTUATOR: return pendulum::FaultKind::kActuator;
    case derivlab_msg_FAULT_X_OFFSET: return pendulum::FaultKind::kXOffset;
    case derivlab_msg_FAULT_PHI_OFFSET: return pendulum::FaultKind::kPhiOffset;
    default: return pendulum::FaultKind::kNone;
  }
}

// Measurements need finite x, phi and t_s; the primary variants complete a step, or the backups
// once switched to (set 1).
lab::StepJoinerConfig JoinerConfig(const ControllerSettings& s) {
  lab::StepJoinerConfig c;
  c.channels = {s.x_channel, s.phi_channel};
  c.variant_sets = {{s.x_variant, s.phi_variant}};
  if (!s.backup_x_variant.empty()) c.variant_sets.push_back({s.backup_x_variant, s.backup_phi_variant});
  c.reject_non_finite = true;
  return c;
}

}  // namespace

ControllerSettings LoadControllerSettings(const std::string& file) {
  const auto c = config::LoadTextProto<config::ControllerServiceConfig>(file);
  ControllerSettings s;
  if (!c.name().empty()) s.name = c.name();
  if (!c.source().empty()) s.source = c.source();
  if (!c.x_channel().empty()) s.x_channel = c.x_channel();
  if (!c.phi_channel().empty()) s.phi_channel = c.phi_channel();
  if (c.x_variant().empty()) config::MissingField(file, "x_variant", "the variant id of x' for the LQR");
  if (c.phi_variant().empty()) config::MissingField(file, "phi_variant", "the variant id of phi' for the LQR");
  s.x_variant = c.x_variant();
  s.phi_variant = c.phi_variant();
  s.backup_x_variant = c.backup_x_variant();
  s.backup_phi_variant = c.backup_phi_variant();
  if (s.backup_x_variant.empty() != s.backup_phi_variant.empty()) {
    config::FieldError(file, s.backup_x_variant.empty() ? "backup_x_variant" : "backup_phi_variant", "",
                       "must be set together with its partner (both backups or none)");
  }
  if (c.has_time_offset_s()) s.time_offset_s = c.time_offset_s();
  if (c.has_compensate()) s.controller.compensate = c.compensate();
  if (c.has_ts_s()) s.controller.ts_s = c.ts_s();
  const auto& l = c.lqr();
  if (l.has_q_x()) s.controller.lqr.q_x = l.q_x();
  if (l.has_q_v()) s.controller.lqr.q_v = l.q_v();
  if (l.has_q_phi()) s.controller.lqr.q_phi = l.q_phi();
  if (l.has_q_omega()) s.controller.lqr.q_omega = l.q_omega();
  if (l.has_r_accel()) s.controller.lqr.r_accel = l.r_accel();
  try {
    s.controller.Validate();
  } catch (const std::invalid_argument& e) {
    throw config::ConfigError(file + ": " + e.what());
  }
  if (c.has_stabilise_s()) s.stabilise_s = c.stabilise_s();
  if (!(s.stabilise_s >= 0.0)) config::FieldError(file, "stabilise_s", s.stabilise_s, "must be >= 0");
  if (c.has_estimate_timeout_s()) s.estimate_timeout_s = c.estimate_timeout_s();
  if (!(s.estimate_timeout_s > 0.0)) {
    config::FieldError(file, "estimate_timeout_s", s.estimate_timeout_s, "must be > 0");
  }
  if (c.has_estimate_deadline_s()) s.estimate_deadline_s = c.estimate_deadline_s();
  if (!(s.estimate_deadline_s >= dds::StreamDeadlineS(s.controller.ts_s)) || !std::isfinite(s.estimate_deadline_s)) {
    config::FieldError(file, "estimate_deadline_s", s.estimate_deadline_s,
                       "must be at least the estimators' offered deadline of " +
                           std::to_string(dds::StreamDeadlineS(s.controller.ts_s)) + " s (else the reader does not match)");
  }
  if (c.has_wait_for_estimate_writers()) s.wait_for_estimate_writers = c.wait_for_estimate_writers();
  if (c.has_start_timeout_s()) s.start_timeout_s = c.start_timeout_s();
  if (!(s.start_timeout_s > 0.0)) config::FieldError(file, "start_timeout_s", s.start_timeout_s, "must be > 0");
  if (c.has_report_wait_s()) s.report_wait_s = c.report_wait_s();
  if (!(s.report_wait_s >= 0.0)) config::FieldError(file, "report_wait_s", s.report_wait_s, "must be >= 0");
  if (c.has_report_due_t_s()) s.report_due_t_s = c.report_due_t_s();
  if (!std::isfinite(s.report_due_t_s) || s.report_due_t_s > 0.0) {
    config::FieldError(file, "report_due_t_s", s.report_due_t_s,
                       "must be a finite time <= 0 s (the report is needed by the swing-up at t = 0)");
  }
  s.duration_s = c.duration_s();
  if (c.has_health_period_s()) s.health_period_s = c.health_period_s();
  if (!(s.health_period_s > 0.0)) config::FieldError(file, "health_period_s", s.health_period_s, "must be > 0");
  s.metrics = service::MetricsEndpointOf(file, c.metrics());
  if (c.has_plant_timeout_s()) s.plant_timeout_s = c.plant_timeout_s();
  if (!(s.plant_timeout_s > 0.0) || !std::isfinite(s.plant_timeout_s)) {
    config::FieldError(file, "plant_timeout_s", s.plant_timeout_s, "must be a positive number of seconds");
  }
  return s;
}

ControllerNode::ControllerNode(service::Service& svc, const ControllerSettings& settings)
    : svc_(svc),
      settings_(settings),
      side_(pendulum::DesignTrajectory(pendulum::PendulumParams{}, pendulum::SideStepSpec())),
      up_(pendulum::DesignTrajectory(pendulum::PendulumParams{}, pendulum::SwingUpSpec())),
      writers_matched_(svc.participant()),
      plant_(svc, settings.source),
      measurements_(svc.participant(), dds::SensorStreamQos(settings.controller.ts_s, dds::Delivery::kLossless),
                    dds::TopicTraits<derivlab_msg_Measurement>::kName, plant_.Wrap(svc.LogEvents("measurement reader"))),
      estimates_(svc.participant(),
                 dds::EstimateQos(settings.controller.ts_s, dds::Delivery::kLossless)
                     .Deadline(settings.estimate_deadline_s),
                 dds::TopicTraits<derivlab_msg_Estimate>::kName,
                 dds::AlsoOnMatched(svc.LogEvents("estimate reader"), [this] { writers_matched_.Trigger(); })),
      reports_(svc.participant(), dds::ControlQos()),
      joiner_(JoinerConfig(settings), [this](const lab::Gap& g) { OnGap(g); }),
      x_(joiner_.VariantIndex(settings.x_variant)),
      p_(joiner_.VariantIndex(settings.phi_variant)),
      bx_(settings.backup_x_variant.empty() ? x_ : joiner_.VariantIndex(settings.backup_x_variant)),
      bp_(settings.backup_phi_variant.empty() ? p_ : joiner_.VariantIndex(settings.backup_phi_variant)),
      events_(svc),
      timing_(svc) {
  ctrl_ = std::make_unique<pendulum::PendulumController>(pendulum::PendulumParams{}, side_, up_,
                                                          settings_.controller);
  svc_.WatchReader(measurements_.counters(), true, measurements_.topic_name());
  svc_.WatchReader(estimates_.counters(), false, estimates_.topic_name());
  svc_.log().info("{}", side_.report().Summary("side-step"));
  svc_.log().info("{}", up_.report().Summary("swing-up"));
  svc_.log().info("LQR gain K = [{:.3f}, {:.3f}, {:.3f}, {:.3f}]; velocities from {}/{} (backup: {})",
                  ctrl_->gain()[0], ctrl_->gain()[1], ctrl_->gain()[2], ctrl_->gain()[3], settings_.x_variant,
                  settings_.phi_variant,
                  settings_.backup_x_variant.empty() ? "none, safe stop" :
                                                       settings_.backup_x_variant + "/" + settings_.backup_phi_variant);
}

void ControllerNode::OnMeasurements() {
  measurements_.Take([&](const derivlab_msg_Measurement& m, const dds::SampleInfo& info) {
    if (!info.valid_data || msg::GetName(m.source) != settings_.source) return;
    svc_.health().samples_in++;
    if (!svc_.Accept(msg::Validate(m), "measurement")) return;
    plant_clock_.Progress();
    meas_pub_ns_[m.seq % kPubRing] = {m.seq, m.pub_time_ns};
    switch (joiner_.AddMeasurement(m.seq, m.t_s, msg::ChannelValues(m))) {
      case lab::Added::kLate: svc_.health().rejected_out_of_order++; break;
      case lab::Added::kMissingChannel:
      case lab::Added::kNonFinite: svc_.health().rejected_non_finite++; break;
      case lab::Added::kDuplicate: svc_.health().rejected_duplicate++; break;
      default: break;
    }
  });
  Advance();
}

void ControllerNode::OnEstimates() {
  std::string gone;
  estimates_.Take([&](const derivlab_msg_Estimate& e, const dds::SampleInfo& info) {
    if (!info.valid_data) {
      // Only the key is set: the variant's instance was disposed or has no writer left.
      const auto id = std::string(msg::GetName(e.variant_id));
      if (info.instance_gone() && IsPrimary(id) && !finished_) gone = id;
      return;
    }
    if (!svc_.Accept(msg::Validate(e), "estimate")) return;
    if (msg::GetName(e.source) != settings_.source) return;
    if (e.source_seq < joiner_.next_seq()) return;
    const auto id = msg::GetName(e.variant_id);
    const bool ok = e.status == derivlab_msg_ESTIMATE_READY || e.status == derivlab_msg_ESTIMATE_DEGRADED;
    if (id == settings_.x_variant || id == settings_.phi_variant) {
      primary_writer_ = info.publication_handle;
      last_primary_sample_[std::string(id)] = std::chrono::steady_clock::now();
    }
    const std::size_t n = std::min<std::size_t>(e.order + 1u, std::size(e.d));
    joiner_.AddEstimate(id, e.source_seq, std::span<const double>(e.d, n), ok);
  });
  if (!gone.empty() && !use_backup_ && !safe_stopped_) {
    Switch("estimate instance \"" + gone + "\" has no live writer any more (its estimator stopped or lost liveliness)");
  }
  Advance();
}

void ControllerNode::OnReports() {
  reports_.Take([&](const derivlab_msg_FaultReport& r, const dds::SampleInfo& info) {
    if (!info.valid_data || report_) return;
    if (!svc_.Accept(msg::Validate(r), "fault report")) return;
    pendulum::FaultReport rep;
    rep.valid = std::isfinite(r.estimate) || r.kind == derivlab_msg_FAULT_NONE;
    rep.kind = FromMsg(r.kind);
    rep.estimate = std::isfinite(r.estimate) ? r.estimate : 0.0;
    rep.decided_at_s = r.decision_t_s;
    rep.reason = "from " + std::string(msg::GetName(r.source));
    report_ = rep;
    report_kind_ = r.kind;
    svc_.log().info("fault report from {}: {} {:.5g} (decided at t = {:.3f} s)", std::string(msg::GetName(r.source)),
                    pendulum::ToString(rep.kind), rep.estimate, r.decision_t_s);
  });
}

void ControllerNode::Switch(const std::string& why) {
  if (!use_backup_ && !settings_.backup_x_variant.empty()) {
    use_backup_ = true;
    joiner_.SelectVariantSet(1);
    events_.Publish(spdlog::level::warn, {derivlab_msg_EVENT_BACKUP_SWITCH},
                    fmt::format("{}: switching to the backup variants {}/{}", why, settings_.backup_x_variant,
                                settings_.backup_phi_variant));
    svc_.health().state = derivlab_msg_SERVICE_DEGRADED;
    return;
  }
  if (!safe_stopped_) {
    safe_stopped_ = true;
    joiner_.RequireEstimates(false);
    events_.Publish(spdlog::level::err, {derivlab_msg_EVENT_SAFE_STOP}, fmt::format("{}: no backup left, safe stop", why));
    svc_.health().state = derivlab_msg_SERVICE_DEGRADED;
  }
}

bool ControllerNode::IsPrimary(const std::string& v) const {
  return !use_backup_ && (v == settings_.x_variant || v == settings_.phi_variant);
}

bool ControllerNode::WaitingFor(const std::string& v) const {
  if (finished_ || (v != settings_.x_variant && v != settings_.phi_variant)) return false;
  return joiner_.WaitingFor(joiner_.VariantIndex(v));
}

void ControllerNode::CheckDdsStatus() {
  // A step waiting for the fault report holds the loop: the status is looked at after it.
  if (finished_ || safe_stopped_ || use_backup_ || step_) return;
  const auto& c = estimates_.counters();
  const std::uint64_t missed = c.deadline_missed.load();
  if (missed != seen_deadline_missed_) {
    seen_deadline_missed_ = missed;
    // The status names the instance that missed last; several may have missed together (a
    // stopped estimator hosts several variants), so every primary instance the controller is
    // waiting for and that has been silent for the deadline counts too.
    std::vector<std::string> candidates;
    dds_requested_deadline_missed_status_t st{};
    derivlab_msg_Estimate key{};
    if (dds_get_requested_deadline_missed_status(estimates_.get(), &st) == DDS_RETCODE_OK &&
        st.last_instance_handle != 0 &&
        dds_instance_get_key(estimates_.get(), st.last_instance_handle, &key) == DDS_RETCODE_OK) {
      candidates.emplace_back(msg::GetName(key.variant_id));
    }
    const auto now = std::chrono::steady_clock::now();
    for (const auto& [id, t] : last_primary_sample_) {
      if (std::chrono::duration<double>(now - t).count() >= settings_.estimate_deadline_s) candidates.push_back(id);
    }
    for (const auto& id : candidates) {
      // The whole loop also stalls when the plant or this controller is slow (lockstep): only a
      // primary instance the controller is waiting for right now is to blame.
      if (IsPrimary(id) && WaitingFor(id)) {
        Switch("requested deadline (" + std::to_string(settings_.estimate_deadline_s) +
               " s) missed on estimate instance \"" + id + "\" while step " + std::to_string(joiner_.next_seq()) +
               " waits for it");
        Advance();
        return;
      }
    }
  }
  const std::uint64_t lost = c.liveliness_lost.load();
  if (lost != seen_liveliness_lost_) {
    seen_liveliness_lost_ = lost;
    dds_liveliness_changed_status_t st{};
    if (dds_get_liveliness_changed_status(estimates_.get(), &st) == DDS_RETCODE_OK && primary_writer_ != 0 &&
        st.last_publication_handle == primary_writer_) {
      Switch("liveliness lost of the primary variants' estimate writer (alive writers now " +
             std::to_string(st.alive_count) + ")");
      Advance();
    }
  }
}

void ControllerNode::CheckTimeouts() {
  if (finished_ || step_) return;
  const std::optional<double> waited = joiner_.WaitedS();
  if (waited && *waited > settings_.estimate_timeout_s) {
    Switch("velocity estimates for step " + std::to_string(joiner_.next_seq()) + " late by more than " +
           std::to_string(settings_.estimate_timeout_s) + " s (deadline missed or writer lost)");
    joiner_.RestartWait();
    Advance();
  }
}

void ControllerNode::Send(std::uint64_t k, double t_plant, const pendulum::Command& c) {
  derivlab_msg_ControlCommand m{};
  msg::SetName(m.source, svc_.name());
  msg::SetName(m.plant, settings_.source);
  m.seq = ++cmd_seq_;
  m.step = k;
  m.t_s = t_plant;
  m.u = c.u_m_s;
  m.u_dot = c.u_dot_m_s2;
  m.mode = finished_ ? derivlab_msg_MODE_STOP : ToMode(ctrl_->phase());
  if (finished_) {
    m.plan_count = 1;
    m.plan_u[0] = m.u;
    m.plan_u_dot[0] = m.u_dot;
  } else {
    std::array<pendulum::Command, derivlab_msg_PLAN_STEPS> plan;
    m.plan_count = static_cast<std::uint16_t>(ctrl_->Plan(plan));
    for (std::size_t i = 0; i < m.plan_count; ++i) {
      m.plan_u[i] = plan[i].u_m_s;
      m.plan_u_dot[i] = plan[i].u_dot_m_s2;
    }
  }
  m.pub_time_ns = NowNs();
  if (!commands_->Write(m)) svc_.health().write_timeouts++;
  svc_.health().samples_out++;
  plant_clock_.Start();  // the plant answers with its next measurement
}

void ControllerNode::EndRun(service::EndReason reason, const std::string& why) {
  if (end_) return;
  end_ = reason;
  end_why_ = why;
  svc_.RequestStop();
}

void ControllerNode::CheckPlant() {
  if (finished_ || end_) return;
  if (const auto ended = plant_.Ended(measurements_.counters())) {
    return EndRun(ended->reason, ended->why + " (waiting for step " + std::to_string(joiner_.next_seq()) + ")");
  }
  // Silence counts only while the controller waits for the plant: every measurement it has is
  // answered (not waiting for estimates or for the fault report).
  if (step_ || joiner_.WaitedS()) return;
  const auto expired = plant_clock_.Expired();
  if (!expired) return;
  if (expired->reason == service::EndReason::kStartTimeout) {
    svc_.health().startup_timeouts++;
    return EndRun(expired->reason,
                  fmt::format("no measurement of {} within start_timeout_s = {} s of the command writer (is the "
                              "plant running on DDS domain {}?)",
                              settings_.source, settings_.start_timeout_s, svc_.participant().domain()));
  }
  EndRun(expired->reason, fmt::format("no measurement of step {} from {} for {:.1f} s (plant_timeout_s = {} s)",
                                      joiner_.next_seq(), settings_.source, expired->quiet_s,
                                      settings_.plant_timeout_s));
}

void ControllerNode::OnGap(const lab::Gap& g) {
  if (g.reason == lab::GapReason::kNoMeasurement) {
    // A free-running plant does not send a measurement again that was lost, rejected or
    // published before this reader matched: once a later one is here, go on from it rather
    // than wait forever (a lockstep plant never has a later measurement before this step's
    // command, so there this only waits).
    svc_.log().warn("no measurement of step(s) {}..{} (lost, rejected, or published before this controller "
                    "listened): going on at step {}",
                    g.first, g.last, g.resume);
  } else {
    // Nothing to bridge with yet: the first estimates went out before the estimators'
    // writers had matched this controller's reader (discovery is not symmetric). Start at
    // the first complete step instead of timing out on step 0 and stopping safely.
    service::EventFields skipped{derivlab_msg_EVENT_ESTIMATES_SKIPPED};
    skipped.step = g.last;
    skipped.value = static_cast<double>(g.count());
    events_.Publish(spdlog::level::warn, skipped,
                    fmt::format("no estimates of step(s) {}..{} (published before this controller's reader was "
                                "matched by the estimators): going on at step {}",
                                g.first, g.last, g.resume));
  }
  svc_.health().gaps += g.count();
}

void ControllerNode::PublishControllerEvents(derivlab_msg_LabEventKind kind, std::uint64_t k, double t_plant) {
  for (; events_logged_ < ctrl_->events().size(); ++events_logged_) {
    service::EventFields f{kind};
    f.t_s = t_plant;
    f.step = k;
    f.mode = ToMode(ctrl_->phase());
    if (kind == derivlab_msg_EVENT_FAULT_REPORT && report_) {
      f.fault = report_kind_;
      f.value = report_->estimate;
    }
    events_.Publish(spdlog::level::info, f, ctrl_->events()[events_logged_]);
  }
}

void ControllerNode::Advance() {
  const double t_end = up_.end_s() + settings_.stabilise_s;
  while (!finished_) {
    if (!step_) {
      // A free-running plant does not wait: once a later step is complete, a step's missing
      // estimates will not come in time; it is bridged with the last ones (a lockstep plant
      // never has a later measurement before this step's command).
      joiner_.AllowBridging(have_last_);
      step_ = joiner_.Next();
      if (!step_) return;  // wait (DDS status, CheckTimeouts)
      if (step_->bridged) svc_.health().gaps++;
      // What this step uses is decided now, also when it then waits for the fault report.
      step_backup_ = use_backup_;
      step_safe_stop_ = safe_stopped_;
    }
    const lab::JoinedStep& s = *step_;
    const double t = s.t_s + settings_.time_offset_s;
    OnReports();
    if (!report_ && t >= std::min(settings_.report_due_t_s, up_.t0_s()) - 1e-9 && settings_.report_wait_s > 0) {
      // Lockstep: simulated time may outrun the diagnosis' wall time; give it a bounded wait,
      // on the waitset (a report, estimates, the stop or the tick resume this step).
      const auto now = std::chrono::steady_clock::now();
      if (!report_wait_end_) {
        report_wait_end_ = now + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                     std::chrono::duration<double>(settings_.report_wait_s));
      }
      if (now < *report_wait_end_ && !svc_.stop_requested()) return;
    }
    report_wait_end_.reset();
    if (report_ && !ctrl_->report_received()) {
      ctrl_->OnFaultReport(*report_, t);
      PublishControllerEvents(derivlab_msg_EVENT_FAULT_REPORT, s.seq, s.t_s);
    }
    if (step_safe_stop_ && ctrl_->phase() != pendulum::Phase::kSafeStop) {
      ctrl_->SafeStop("velocity estimate source lost and no backup", t);
      PublishControllerEvents(derivlab_msg_EVENT_SAFE_STOP, s.seq, s.t_s);
    }
    pendulum::ControlInput in;
    in.t_s = t;
    in.x_m = s.values[0];
    in.phi_m = s.values[1];
    const auto value = [&](std::size_t v) {
      const lab::JoinedEstimate* e = s.estimate(v);
      return e ? e->D(1) : kNaN;
    };
    double xd = value(step_backup_ ? bx_ : x_);
    double pd = value(step_backup_ ? bp_ : p_);
    if (s.bridged) {
      xd = last_xd_;
      pd = last_pd_;
    } else if (std::isfinite(xd) && std::isfinite(pd)) {
      last_xd_ = xd;
      last_pd_ = pd;
      have_last_ = true;
    }
    in.xdot_hat = xd;
    in.phidot_hat = pd;
    in.estimates_ok = std::isfinite(xd) && std::isfinite(pd);
    if (const auto& [seq, pub_ns] = meas_pub_ns_[s.seq % kPubRing]; seq == s.seq && pub_ns != 0) {
      estimate_age_.Add(static_cast<double>(NowNs() - pub_ns) * 1e-9);
    }
    const pendulum::Command c = ctrl_->Step(in);
    if (t >= t_end - 1e-9) finished_ = true;
    Send(s.seq, s.t_s, c);
    PublishControllerEvents(derivlab_msg_EVENT_PHASE, s.seq, s.t_s);
    step_.reset();
  }
  commands_->WaitForAcks(2.0);
  svc_.RequestStop();
}

int ControllerNode::Run(double duration_s) {
  // The command writer is what a lockstep plant waits for: offer it only once the estimators'
  // writers matched, so that no estimate of the first steps is sent before we listen.
  if (settings_.wait_for_estimate_writers > 0) {
    svc_.log().info("waiting for {} estimate writer(s) (start_timeout_s {})", settings_.wait_for_estimate_writers,
                    settings_.start_timeout_s);
    // Woken by a change of the estimate reader's matches, the stop, or the timeout.
    dds::WaitSet start(svc_.participant());
    start.Attach(writers_matched_.get(), [this] { writers_matched_.Reset(); });
    start.AttachStop(svc_.stop_guard());
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(settings_.start_timeout_s);
    while (estimates_.matched() < settings_.wait_for_estimate_writers) {
      const double left_s = std::chrono::duration<double>(end - std::chrono::steady_clock::now()).count();
      if (svc_.stop_requested() || (left_s > 0 && !start.WaitOnce(left_s))) {
        return events_.Ended(service::EndReason::kCompleted, "stop requested before the start");
      }
      if (left_s <= 0) {
        svc_.health().startup_timeouts++;
        return events_.Ended(service::EndReason::kStartTimeout,
                             fmt::format("only {} of {} estimate writers matched within start_timeout_s = {} s (are "
                                         "the estimators running on DDS domain {}?)",
                                         estimates_.matched(), settings_.wait_for_estimate_writers,
                                         settings_.start_timeout_s, svc_.participant().domain()));
      }
    }
  }
  commands_.emplace(svc_.participant(), dds::CommandQos(10.0));
  svc_.WatchWriter(commands_->counters(), true, commands_->topic_name());
  dds::WaitSet ws(svc_.participant());
  ws.Attach(measurements_.condition(), [this] { OnMeasurements(); });
  ws.Attach(estimates_.condition(), [this] { OnEstimates(); });
  ws.Attach(reports_.condition(), [this] {
    OnReports();
    if (step_) Advance();  // the step that waits for the report
  });
  plant_.Attach(ws, [this] { CheckPlant(); });
  ws.AttachStop(svc_.stop_guard());
  svc_.health().state = derivlab_msg_SERVICE_RUNNING;
  plant_clock_.Start();  // start_timeout_s for the first measurement
  ws.Run(duration_s, 0.02, [this] {
    if (report_wait_end_ && std::chrono::steady_clock::now() >= *report_wait_end_) Advance();  // waited enough
    CheckDdsStatus();
    CheckTimeouts();
    CheckPlant();  // also the end of a lost writer's grace and the plant's silence
    svc_.MaybePublishHealth();
  });
  // Stopped while a step waited for the report: it is answered without (as after the wait),
  // unless the plant is gone.
  if (step_ && !finished_ && !end_) Advance();
  const pendulum::Phase ph = ctrl_->phase();
  service::EventFields end{derivlab_msg_EVENT_FINISHED};
  end.mode = ToMode(ph);
  end.value = static_cast<double>(cmd_seq_);
  // FINISHED carries the last phase and the command count in every case; its text says whether
  // the run got there by itself or was cut short by a peer (then ENDED says why).
  events_.Publish(spdlog::level::info, end,
                  fmt::format("{} in phase {} after {} commands{}", end_ ? "stopped" : "finished",
                              pendulum::ToString(ph), cmd_seq_,
                              ctrl_->stop_reason().empty() ? "" : ": " + ctrl_->stop_reason()));
  timing_.Publish(monitor::FiguresOf("estimate_age", "ms", 1e-3, estimate_age_));
  // One wait for the acks of both writers: the timing's, then the events' in what is left of it.
  const auto reason = end_ ? *end_
                      : finished_ && ph == pendulum::Phase::kStabilise ? service::EndReason::kCompleted
                                                                         : service::EndReason::kFailed;
  const auto wait_start = std::chrono::steady_clock::now();
  const double budget_s = service::EventWriter::EndAckTimeoutS(reason);
  timing_.WaitForAcks(budget_s);
  // ENDED goes out after the timing's acks (a reader that stops at ENDED has the timing), and
  // keeps at least the short wait even when a dead timing reader used up the budget.
  const double left_s =
      std::max(service::EventWriter::kLostPeerAckTimeoutS,
               budget_s - std::chrono::duration<double>(std::chrono::steady_clock::now() - wait_start).count());
  if (end_) return events_.Ended(reason, end_why_, kNaN, left_s);
  if (reason == service::EndReason::kCompleted) {
    return events_.Ended(reason, fmt::format("sequence done after {} commands", cmd_seq_), kNaN, left_s);
  }
  return events_.Ended(reason,
                       fmt::format("{} in phase {}{}", finished_ ? "the sequence ended" : "stopped before its end",
                                   pendulum::ToString(ph),
                                   ctrl_->stop_reason().empty() ? "" : ": " + ctrl_->stop_reason()),
                       kNaN, left_s);
}

}  // namespace derivlab::controller_service
