#include "plant_node.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>
#include <fmt/ranges.h>

#include "derivlab/config/textproto.h"
#include "derivlab/msg/validate.h"
#include "derivlab/plant/recorded_plant.h"

namespace derivlab::plant {

using config::FieldError;
static_assert(kMaxLabTime_s == msg::kMaxSampleTime_s, "a recorded log's origin follows the lab's time range");

PlantSettings LoadPlantSettings(const std::string& file, std::unique_ptr<PlantModel>* model) {
  const auto cfg = config::LoadTextProto<config::PlantConfig>(file);
  PlantSettings s;
  if (!cfg.name().empty()) s.name = cfg.name();
  if (s.name.size() > msg::kMaxNameLength) FieldError(file, "name", s.name, "is longer than 31 bytes");
  if (cfg.ts_s() != 0) s.ts_s = cfg.ts_s();
  if (!(s.ts_s > 0) || !std::isfinite(s.ts_s)) FieldError(file, "ts_s", s.ts_s, "is not a positive number of seconds");
  s.duration_s = cfg.duration_s();
  if (!(s.duration_s >= 0) || !std::isfinite(s.duration_s))
    FieldError(file, "duration_s", s.duration_s, "is not a non-negative number of seconds");
  if (!config::Pacing_IsValid(cfg.pacing()))
    FieldError(file, "pacing", static_cast<int>(cfg.pacing()), "is not REALTIME, AS_FAST_AS_POSSIBLE or LOCKSTEP");
  s.pacing = cfg.pacing();
  s.wait_for_subscribers = cfg.wait_for_subscribers();
  s.wait_for_truth_subscribers = cfg.wait_for_truth_subscribers();
  if (cfg.start_timeout_s() != 0) s.start_timeout_s = cfg.start_timeout_s();
  if (!(s.start_timeout_s > 0)) FieldError(file, "start_timeout_s", s.start_timeout_s, "is not positive");
  s.sigma = cfg.noise().sigma();
  if (!(s.sigma >= 0) || !std::isfinite(s.sigma)) FieldError(file, "noise.sigma", s.sigma, "is not >= 0");
  s.quantum = cfg.noise().quantum();
  if (!(s.quantum >= 0) || !std::isfinite(s.quantum)) FieldError(file, "noise.quantum", s.quantum, "is not >= 0");
  s.seed = cfg.noise().seed();
  if (cfg.health_period_s() != 0) s.health_period_s = cfg.health_period_s();
  if (!(s.health_period_s > 0)) FieldError(file, "health_period_s", s.health_period_s, "is not positive");
  s.metrics = service::MetricsEndpointOf(file, cfg.metrics());
  s.controller = cfg.controller();
  if (s.controller.size() > msg::kMaxNameLength)
    FieldError(file, "controller", s.controller, "is longer than 31 bytes");
  if (cfg.command_timeout_s() != 0) s.command_timeout_s = cfg.command_timeout_s();
  if (!(s.command_timeout_s > 0) || !std::isfinite(s.command_timeout_s))
    FieldError(file, "command_timeout_s", s.command_timeout_s, "is not a positive number of seconds");
  *model = MakePlantModel(cfg, file);
  if (cfg.model_case() == config::PlantConfig::kRecorded) {
    // The log sets the clock: its median spacing is Ts, its rate the pacing.
    const auto& rec = dynamic_cast<const RecordedPlant&>(**model);
    if (cfg.ts_s() != 0)
      FieldError(file, "ts_s", cfg.ts_s(), "cannot be set with recorded (the log's median spacing is Ts)");
    if (cfg.pacing() != config::REALTIME)
      FieldError(file, "pacing", config::Pacing_Name(cfg.pacing()),
                 "cannot be set with recorded: use recorded.rate (0 = as fast as possible)");
    s.recorded = true;
    s.ts_s = rec.spacing_s();
    s.rate = cfg.recorded().has_rate() ? cfg.recorded().rate() : 1.0;
    s.pacing = s.rate == 0 ? config::AS_FAST_AS_POSSIBLE : config::REALTIME;
  }
  if (model->get()->channels().size() > derivlab_msg_MAX_CHANNELS)
    FieldError(file, "model", model->get()->kind(), "has more than 8 channels");
  if (s.pacing == config::LOCKSTEP && !model->get()->takes_input())
    FieldError(file, "pacing", "LOCKSTEP",
               "needs a model that takes a control input (pendulum); the " +
                   std::string(model->get()->kind()) + " model has none: use REALTIME or AS_FAST_AS_POSSIBLE");
  return s;
}

namespace {
dds::Delivery DeliveryFor(config::Pacing p) {
  return p == config::REALTIME ? dds::Delivery::kLatest : dds::Delivery::kLossless;
}
const char* PacingName(config::Pacing p) {
  switch (p) {
    case config::REALTIME: return "real-time";
    case config::AS_FAST_AS_POSSIBLE: return "as-fast-as-possible";
    case config::LOCKSTEP: return "lockstep";
    default: return "?";
  }
}
// The controller writes its commands with CommandQos(10 s) (services/controller); a reader
// must request a deadline no shorter than the offered one.
constexpr double kCommandQosDeadlineS = 10.0;
}  // namespace

PlantNode::PlantNode(service::Service& svc, const PlantSettings& settings,
                     std::unique_ptr<PlantModel> model)
    : svc_(svc),
      settings_(settings),
      model_(std::move(model)),
      sensor_(settings.sigma, settings.quantum, settings.seed),
      peers_matched_(svc.participant()),
      measurements_(svc.participant(), dds::SensorStreamQos(settings.ts_s, DeliveryFor(settings.pacing)),
                    dds::TopicTraits<derivlab_msg_Measurement>::kName,
                    dds::AlsoOnMatched(svc.LogEvents("measurement writer"), [this] { peers_matched_.Trigger(); })),
      truth_(svc.participant(), dds::SensorStreamQos(settings.ts_s, DeliveryFor(settings.pacing)),
             dds::TopicTraits<derivlab_msg_GroundTruth>::kName,
             dds::AlsoOnMatched(svc.LogEvents("ground-truth writer"), [this] { peers_matched_.Trigger(); })),
      command_writer_(svc.participant(), "the controller's command writer"),
      hold_after_s_(dds::StreamDeadlineS(settings.ts_s)),
      events_(svc),
      timing_(svc) {
  svc_.WatchWriter(measurements_.counters(), true, measurements_.topic_name());
  svc_.WatchWriter(truth_.counters(), false, truth_.topic_name());
  if (model_->takes_input()) {
    commands_.emplace(svc.participant(), dds::CommandQos(kCommandQosDeadlineS),
                      dds::TopicTraits<derivlab_msg_ControlCommand>::kName,
                      command_writer_.Wrap(dds::AlsoOnMatched(svc.LogEvents("command reader"),
                                                              [this] { peers_matched_.Trigger(); })));
    svc_.WatchReader(commands_->counters(), true, commands_->topic_name());
  }
  if (settings_.pacing == config::LOCKSTEP) lab_events_.emplace(svc.participant(), dds::EventQos());
}

bool PlantNode::WaitForSubscribers() {
  const unsigned need_m = settings_.wait_for_subscribers;
  const unsigned need_t = settings_.wait_for_truth_subscribers;
  const unsigned need_c = settings_.pacing == config::LOCKSTEP ? 1 : 0;
  if (need_m == 0 && need_t == 0 && need_c == 0) return true;
  svc_.log().info("waiting up to {} s for {} measurement and {} ground-truth reader(s){}",
                  settings_.start_timeout_s, need_m, need_t, need_c ? " and a command writer" : "");
  // Woken by a change of any match count, the stop, or the health period.
  dds::WaitSet ws(svc_.participant());
  ws.Attach(peers_matched_.get(), [this] { peers_matched_.Reset(); });
  ws.AttachStop(svc_.stop_guard());
  const double end = svc_.uptime_s() + settings_.start_timeout_s;
  while (!svc_.stop_requested()) {
    const unsigned got_c = commands_ ? commands_->matched() : 0;
    if (measurements_.matched() >= need_m && truth_.matched() >= need_t && got_c >= need_c) return true;
    if (svc_.uptime_s() > end) {
      svc_.log().error("only {} of {} measurement and {} of {} ground-truth reader(s){} matched "
                       "after {} s (start_timeout_s)",
                       measurements_.matched(), need_m, truth_.matched(), need_t,
                       need_c ? fmt::format(" and {} of {} command writer(s)", got_c, need_c) : "",
                       settings_.start_timeout_s);
      svc_.health().startup_timeouts++;
      return false;
    }
    svc_.MaybePublishHealth();
    if (!ws.WaitOnce(std::clamp(end - svc_.uptime_s(), 0.0, settings_.health_period_s))) break;
  }
  return false;
}

void PlantNode::Publish(std::uint64_t k, double t_s, bool with_measurement) {
  const auto names = model_->channels();
  std::array<TruthValue, derivlab_msg_MAX_CHANNELS> truth{};
  model_->Truth(std::span<TruthValue>(truth.data(), names.size()));
  std::array<double, derivlab_msg_MAX_CHANNELS> values{};
  if (with_measurement && !model_->Measure(std::span<double>(values.data(), names.size()))) {
    for (std::size_t i = 0; i < names.size(); ++i) values[i] = sensor_.Measure(truth[i].d[0]);
  }

  derivlab_msg_Measurement m{};
  derivlab_msg_GroundTruth g{};
  msg::SetName(m.source, settings_.name);
  msg::SetName(g.source, settings_.name);
  // A recording is published with its own sample numbers (RecordedPlant::SampleSeq).
  const auto* rec = dynamic_cast<const RecordedPlant*>(model_.get());
  m.seq = g.seq = rec != nullptr ? rec->SampleSeq(k) : k;
  m.t_s = g.t_s = t_s;
  m.ts_s = settings_.ts_s;
  m.count = g.count = static_cast<std::uint8_t>(names.size());
  for (std::size_t i = 0; i < names.size(); ++i) {
    msg::SetName(m.channels[i].name, names[i]);
    m.channels[i].value = values[i];
    msg::SetName(g.channels[i].name, names[i]);
    g.channels[i].count = static_cast<std::uint8_t>(truth[i].count);
    for (int j = 0; j < truth[i].count; ++j) g.channels[i].d[j] = truth[i].d[j];
  }
  // Flow control (lossless pacing): a write that stays blocked is retried until it goes
  // through or a stop is requested, so nothing is dropped.
  if (with_measurement) {
    m.pub_time_ns = dds::WallTimeNs();
    // Before the write: the command it leads to cannot arrive before its stamp is there.
    PubStamp& stamp = meas_pub_[m.seq % kStartRing];
    stamp.pub_ns.store(m.pub_time_ns, std::memory_order_relaxed);
    stamp.seq.store(m.seq, std::memory_order_release);
    while (!measurements_.Write(m)) {
      svc_.health().write_timeouts++;
      if (svc_.stop_requested()) return;
    }
  }
  g.pub_time_ns = dds::WallTimeNs();
  while (!truth_.Write(g)) {
    svc_.health().write_timeouts++;
    if (svc_.stop_requested()) return;
  }
  last_published_k_ = k;
  last_published_t_s_ = t_s;
  svc_.health().samples_out++;
}

void PlantNode::TakeCommands() {
  const bool lockstep = settings_.pacing == config::LOCKSTEP;
  const auto now = std::chrono::steady_clock::now();
  commands_->Take([&](const derivlab_msg_ControlCommand& c, const dds::SampleInfo& info) {
    if (!info.valid_data) return;
    // A non-finite input is judged below (lockstep holds the cart still for its step).
    if (!svc_.Accept(msg::ValidateEnvelope(c), "control command")) return;
    const std::string source(msg::GetName(c.source));
    if (msg::GetName(c.plant) != settings_.name) return;  // for another plant
    if (!settings_.controller.empty() && source != settings_.controller) {
      svc_.health().rejected_other++;  // another controller's command for this plant
      return;
    }
    svc_.health().samples_in++;
    Cmd cmd{c.u, c.u_dot, c.mode == derivlab_msg_MODE_STOP, false};
    if (!std::isfinite(c.u) || !std::isfinite(c.u_dot)) {
      svc_.health().rejected_non_finite++;
      if (bad_commands_logged_++ < 5)
        svc_.log().warn("command {} from {} for step {} is not finite (u = {}, u_dot = {}): {}", c.seq, source,
                        c.step, c.u, c.u_dot,
                        lockstep ? "the cart is held still for that step" : "ignored");
      if (!lockstep && !cmd.stop) return;
      cmd.u = cmd.u_dot = 0.0;
      cmd.bad = true;
    }
    if (lockstep) {
      if (c.step < next_step_) {
        svc_.health().rejected_out_of_order++;
      } else if (pending_.count(c.step) != 0) {
        svc_.health().rejected_duplicate++;
      } else if (pending_.size() >= 4096) {
        svc_.health().rejected_other++;  // far ahead of the plant; a controller gone wrong
      } else {
        pending_.emplace(c.step, cmd);
        commanded_by_ = source;
      }
      return;
    }
    if (source == latest_source_ && latest_ && c.seq <= latest_seq_) {
      svc_.health().rejected_out_of_order++;
      return;
    }
    latest_ = cmd;
    latest_step_ = c.step;
    // The plan: entry 0 is the command itself; non-finite entries end it (never applied).
    const std::size_t n = std::min<std::size_t>(c.plan_count, derivlab_msg_PLAN_STEPS);
    plan_u_.assign(1, cmd.u);
    plan_u_dot_.assign(1, cmd.u_dot);
    for (std::size_t i = 1; i < n && std::isfinite(c.plan_u[i]) && std::isfinite(c.plan_u_dot[i]); ++i) {
      plan_u_.push_back(c.plan_u[i]);
      plan_u_dot_.push_back(c.plan_u_dot[i]);
    }
    latest_source_ = source;
    latest_seq_ = c.seq;
    latest_at_ = now;
    // Step c.step is applied at the start of step c.step + 1 (ApplyHeldCommand).
    const std::uint64_t needed = c.step + 1;
    if (needed <= current_step_) {
      const auto late = current_step_ - needed < kStartRing
                            ? now - StepStart(needed)
                            : now - StepStart(current_step_) +
                                  std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(
                                      static_cast<double>(current_step_ - needed) * settings_.ts_s));
      lateness_.Add(std::chrono::duration<double>(late).count());
    } else {
      lateness_.Add(0.0);  // here before its step started
    }
    if (cmd.stop) stop_commanded_ = true;
  });
}

void PlantNode::StampCommands() {
  const long long rx_ns = dds::WallTimeNs();
  std::lock_guard lock(loop_mu_);
  // Read, not taken: the samples stay for TakeCommands at the next step start. Into a sample of
  // our own (the lab's types are plain data): a loan here would share the reader's one loan
  // buffer with TakeCommands' batches.
  void* buf[1] = {stamp_sample_.get()};
  constexpr std::uint32_t kNotRead = DDS_NOT_READ_SAMPLE_STATE | DDS_ANY_VIEW_STATE | DDS_ANY_INSTANCE_STATE;
  dds_sample_info_t info;
  while (dds_read_mask(commands_->get(), buf, &info, 1, 1, kNotRead) > 0) {
    const derivlab_msg_ControlCommand& c = *stamp_sample_;
    if (!info.valid_data || msg::GetName(c.plant) != settings_.name) continue;
    if (!settings_.controller.empty() && msg::GetName(c.source) != settings_.controller) continue;
    const PubStamp& stamp = meas_pub_[c.step % kStartRing];
    if (stamp.seq.load(std::memory_order_acquire) != c.step) continue;  // not this run's, or overwritten
    loop_latency_.Add(static_cast<double>(rx_ns - stamp.pub_ns.load(std::memory_order_relaxed)) * 1e-9);
    command_delivery_.Add(static_cast<double>(rx_ns - c.pub_time_ns) * 1e-9);
  }
}

std::chrono::steady_clock::time_point PlantNode::StepStart(std::uint64_t k) const {
  return step_start_[k % kStartRing];
}

PlantNode::Await PlantNode::AwaitCommand(std::uint64_t k, dds::WaitSet& ws, Cmd* out) {
  next_step_ = k;
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(settings_.command_timeout_s);
  const auto stops = [&](service::EndReason reason, std::string why) {
    return Await{false, reason, std::move(why)};
  };
  for (;;) {
    // Commands first: a controller that ended normally sent its MODE_STOP before its end.
    TakeCommands();
    if (auto it = pending_.find(k); it != pending_.end()) {
      *out = it->second;
      pending_.erase(pending_.begin(), std::next(it));
      return Await{true, service::EndReason::kCompleted, {}};
    }
    if (svc_.stop_requested()) return stops(service::EndReason::kCompleted, "stop requested");
    if (const std::string ended = ControllerEnded(); !ended.empty()) {
      return stops(service::EndReason::kPeerEnded,
                   fmt::format("the controller ended while step {} waited for its command: {}", k, ended));
    }
    if (const std::string lost = command_writer_.Lost(commands_->counters()); !lost.empty()) {
      return stops(service::EndReason::kPeerLost, fmt::format("{} while step {} waited for its command", lost, k));
    }
    const double left_s = std::chrono::duration<double>(end - std::chrono::steady_clock::now()).count();
    if (left_s <= 0) {
      return stops(service::EndReason::kPeerSilent,
                   fmt::format("no command for step {} (t = {} s) from {} within {} s (command_timeout_s)", k,
                               static_cast<double>(k) * settings_.ts_s,
                               settings_.controller.empty() ? "any controller" : settings_.controller,
                               settings_.command_timeout_s));
    }
    // Woken by a command, the controller's events, a change of its writer, the stop, or the
    // first of: the health period, the timeout, the end of the writer's liveliness grace.
    ws.WaitOnce(std::min({left_s, settings_.health_period_s, command_writer_.DueInS().value_or(left_s)}));
    svc_.MaybePublishHealth();
  }
}

std::string PlantNode::ControllerEnded() {
  lab_events_->Take([&](const derivlab_msg_LabEvent& e, const dds::SampleInfo& info) {
    if (!info.valid_data || e.kind != derivlab_msg_EVENT_ENDED) return;
    const std::string& controller = settings_.controller.empty() ? commanded_by_ : settings_.controller;
    if (controller.empty() || msg::GetName(e.source) != controller) return;
    controller_end_ = fmt::format("{} ended with code {}: {}", controller, e.code, msg::GetName(e.text));
  });
  return controller_end_;
}

void PlantNode::ApplyHeldCommand(std::uint64_t k) {
  TakeCommands();
  const auto now = std::chrono::steady_clock::now();
  if (stop_commanded_) return;  // the run ends here (RunPaced)
  if (!latest_) {
    model_->SetInput(0.0, 0.0);
    return;  // no controller yet: the cart is at rest anyway
  }
  // AdvanceTo(k * Ts) integrates [t_{k-1}, t_k]: the input of step j = k - 1.
  const std::uint64_t j = k == 0 ? 0 : k - 1;
  const std::uint64_t age = j > latest_step_ ? j - latest_step_ : 0;
  command_age_.Add(static_cast<double>(age) * settings_.ts_s);
  if (age < plan_u_.size()) {
    model_->SetInput(plan_u_[age], plan_u_dot_[age]);  // its own command, or the plan for step j
    ++(age == 0 ? applied_.own : applied_.planned);
  } else if (std::chrono::duration<double>(now - latest_at_).count() <= hold_after_s_) {
    model_->SetInput(latest_->u, latest_->u_dot);  // zero-order hold
    ++applied_.held;
  } else {
    model_->SetInput(0.0, 0.0);
    ++applied_.zero;
    ++held_steps_;
    svc_.health().gaps++;
    if (!holding_) {
      holding_ = true;
      svc_.log().warn("no command for more than {} s at step {} (t = {} s): holding the cart still (u = 0)",
                      hold_after_s_, k, static_cast<double>(k) * settings_.ts_s);
    }
    return;
  }
  if (holding_) {
    holding_ = false;
    svc_.log().info("commands resumed at step {}", k);
  }
}

double PlantNode::ChannelValue(const std::string& name) const {
  const auto ch = model_->channels();
  std::vector<TruthValue> truth(ch.size());
  model_->Truth(truth);
  for (std::size_t i = 0; i < ch.size(); ++i) {
    if (ch[i] == name) return truth[i].d[0];
  }
  return std::numeric_limits<double>::quiet_NaN();
}

int PlantNode::Fail(std::uint64_t k, const std::string& why) {
  Publish(k, static_cast<double>(k) * settings_.ts_s, /*with_measurement=*/false);  // the last truth
  // The one failure a model reports is the pendulum's rail hit.
  service::EventFields hit{derivlab_msg_EVENT_RAIL_HIT};
  hit.t_s = static_cast<double>(k) * settings_.ts_s;
  hit.step = k;
  hit.value = ChannelValue("x");
  events_.Publish(spdlog::level::err, hit, fmt::format("{}: experiment stopped", why));
  svc_.health().state = derivlab_msg_SERVICE_DEGRADED;  // the IDL has no FAILED state
  return Finish(service::EndReason::kFailed, fmt::format("{} at step {}", why, k));
}

int PlantNode::RunLockstep(std::uint64_t last_k) {
  dds::WaitSet ws(svc_.participant());
  ws.Attach(commands_->condition(), [this] { TakeCommands(); });
  ws.Attach(lab_events_->condition(), [this] { ControllerEnded(); });
  ws.Attach(command_writer_.condition(), [this] { command_writer_.Reset(); });
  ws.AttachStop(svc_.stop_guard());
  std::string done = "the simulated duration ended";
  for (std::uint64_t k = 0;; ++k) {
    const double t_s = static_cast<double>(k) * settings_.ts_s;
    Publish(k, t_s);
    svc_.MaybePublishHealth();
    if (svc_.stop_requested()) {
      done = "stop requested";
      break;
    }
    if (k >= last_k) break;
    Cmd cmd;
    const Await r = AwaitCommand(k, ws, &cmd);
    if (!r.got && r.end == service::EndReason::kCompleted) {
      done = r.why;
      break;
    }
    if (!r.got) {
      svc_.health().state = derivlab_msg_SERVICE_DEGRADED;
      return Finish(r.end, r.why + ": stopping");
    }
    if (cmd.stop) {
      svc_.log().info("MODE_STOP received for step {} (t = {} s)", k, t_s);
      done = fmt::format("MODE_STOP for step {}", k);
      break;
    }
    model_->SetInput(cmd.u, cmd.u_dot);
    model_->AdvanceTo(static_cast<double>(k + 1) * settings_.ts_s);
    if (auto why = model_->failure(); !why.empty()) return Fail(k + 1, why);
  }
  return Finish(service::EndReason::kCompleted, done);
}

int PlantNode::RunPaced(std::uint64_t last_k) {
  const bool realtime = settings_.pacing == config::REALTIME;
  std::atomic<bool> stop{false};
  std::unique_ptr<Pacer> pacer;
  if (realtime && settings_.recorded) {
    pacer = std::make_unique<LogTimePacer>(settings_.rate, dds::StreamDeadlineS(settings_.ts_s), stop);
  } else if (realtime) {
    pacer = std::make_unique<RealtimePacer>(settings_.ts_s, dds::StreamDeadlineS(settings_.ts_s), stop);
  } else {
    pacer = std::make_unique<FreeRunPacer>(stop);
  }
  std::string done = "the simulated duration ended";
  // The listener goes on every way out (it uses this node's state); Finish removes it first.
  std::optional<dds::Reader<derivlab_msg_ControlCommand>::ListenerScope> loop_scope;
  if (commands_ && realtime) {
    loop_scope.emplace(*commands_);
    commands_->SetDataListener([this] { StampCommands(); });
  }
  const std::optional<double> t0_s = model_->SampleTime(0, settings_.ts_s);
  for (std::uint64_t k = 0; k <= last_k; ++k) {
    const std::optional<double> sample_t_s = model_->SampleTime(k, settings_.ts_s);
    if (!sample_t_s) {
      done = "the recorded log ended";
      break;
    }
    const double t_s = *sample_t_s;
    // A recorded log's duration is of its own time (its samples need not be Ts apart).
    if (settings_.recorded && settings_.duration_s > 0 && t_s - *t0_s > settings_.duration_s * (1 + 1e-12)) break;
    stop = svc_.stop_requested();
    if (!pacer->WaitForSample(k, t_s)) {
      done = "stop requested";
      break;
    }
    current_step_ = k;
    step_start_[k % kStartRing] = std::chrono::steady_clock::now();
    if (commands_) {
      ApplyHeldCommand(k);
      if (stop_commanded_) {
        svc_.log().info("MODE_STOP received at step {} (t = {} s)", k, t_s);
        done = fmt::format("MODE_STOP at step {}", k);
        break;
      }
    }
    model_->AdvanceTo(t_s);
    if (auto why = model_->failure(); !why.empty()) return Fail(k, why);
    Publish(k, t_s);
    svc_.MaybePublishHealth();
  }
  if (pacer->overruns() > 0)
    svc_.log().warn("{} step(s) started late by more than the stream deadline; schedule re-anchored",
                    pacer->overruns());
  if (held_steps_ > 0)
    svc_.log().warn("{} step(s) held the cart still for lack of a command", held_steps_);
  return Finish(service::EndReason::kCompleted, done);
}

int PlantNode::Finish(service::EndReason reason, const std::string& why) {
  // The stream ended: dispose the instances (readers see NOT_ALIVE_DISPOSED and stop counting
  // deadline misses on them), and let reliable readers get everything before the writers go.
  derivlab_msg_Measurement mkey{};
  msg::SetName(mkey.source, settings_.name);
  derivlab_msg_GroundTruth gkey{};
  msg::SetName(gkey.source, settings_.name);
  measurements_.Dispose(mkey);
  truth_.Dispose(gkey);
  const bool lossless = settings_.pacing != config::REALTIME;
  // A lost peer's readers never acknowledge (they stay matched until its participant's lease
  // expires): wait no longer than for the events; the live readers acknowledged what was sent
  // long before, while this plant waited out the lost writer's lease and grace.
  const bool lost = reason == service::EndReason::kPeerLost;
  const double ack_s = lost ? service::EventWriter::kLostPeerAckTimeoutS : lossless ? 10.0 : 2.0;
  const bool acked = measurements_.WaitForAcks(ack_s) && truth_.WaitForAcks(std::min(ack_s, 2.0));
  const std::uint64_t last = last_published_k_.value_or(0);
  const double first_t_s = model_->SampleTime(0, settings_.ts_s).value_or(0.0);
  const std::string done = fmt::format("published {} samples (t = {} .. {} s){}", svc_.health().samples_out.load(),
                                      first_t_s, last_published_t_s_,
                                      acked ? "" : "; not every reader acknowledged them");
  if (reason == service::EndReason::kCompleted) {
    service::EventFields finished{derivlab_msg_EVENT_FINISHED};
    finished.t_s = last_published_t_s_;
    finished.step = last;
    finished.value = static_cast<double>(last + 1);
    events_.Publish(spdlog::level::info, finished, done);
  } else {
    svc_.log().info("{}", done);
  }
  if (commands_ && settings_.pacing != config::LOCKSTEP) {
    timing_.Publish(monitor::FiguresOf("command_lateness", "ms", 1e-3, lateness_));
    if (settings_.pacing == config::REALTIME) {
      commands_->SetDataListener({});  // returns once a StampCommands in progress is done
      std::lock_guard lock(loop_mu_);
      timing_.Publish(monitor::FiguresOf("loop_latency", "us", 1e-6, loop_latency_));
      timing_.Publish(monitor::FiguresOf("command_delivery", "us", 1e-6, command_delivery_));
      svc_.log().info("closed loop (measurement published -> its command received): mean {:.1f} us over {} steps",
                      loop_latency_.mean_s() * 1e6, loop_latency_.count());
    }
    monitor::TimingFigures age = monitor::FiguresOf("command_age", "steps", settings_.ts_s, command_age_);
    age.steps = applied_;
    timing_.Publish(age);
    timing_.WaitForAcks(service::EventWriter::EndAckTimeoutS(reason));
  }
  if (const auto* rec = dynamic_cast<const RecordedPlant*>(model_.get())) {
    for (const std::string& d : rec->damage())
      svc_.log().warn("the recording is damaged: {}: played the {} sample(s) before the damage", d, rec->samples());
  }
  svc_.PublishHealth();
  return events_.Ended(reason, why, last_published_t_s_);
}

void PlantNode::LogRecorded(const RecordedPlant& rec) {
  auto& h = svc_.health();
  for (const BadRow& b : rec.bad_rows()) {
    (b.why == estimator::Refusal::kNonFinite   ? h.rejected_non_finite
     : b.why == estimator::Refusal::kDuplicate ? h.rejected_duplicate
                                               : h.rejected_out_of_order)++;
  }
  constexpr std::size_t kShown = 10;
  for (std::size_t i = 0; i < rec.bad_rows().size() && i < kShown; ++i) {
    const BadRow& b = rec.bad_rows()[i];
    svc_.log().warn("{}{}{}: time {} is {}: {} not published", rec.file().string(), rec.mcap() ? ": sample " : ":",
                    b.line, b.t_s, estimator::ToString(b.why), rec.mcap() ? "sample" : "row");
  }
  for (const std::string& d : rec.damage())
    svc_.log().warn("{} (playing the {} sample(s) read before the damage)", d, rec.samples());
  if (rec.bad_rows().size() > kShown)
    svc_.log().warn("{} more bad row(s) not published", rec.bad_rows().size() - kShown);
  svc_.log().info("{}: {} sample(s), median spacing {} s{}", rec.file().string(), rec.samples(), rec.spacing_s(),
                  rec.bad_rows().empty() ? "" : fmt::format(", {} bad row(s) left out", rec.bad_rows().size()));
  if (rec.origin_s() != 0.0)
    svc_.log().info("{}: its times lie outside the lab's 0 .. {} s: lab time 0 is the log's first time {} s, "
                    "and samples are published at their time minus it",
                    rec.file().string(), kMaxLabTime_s, rec.origin_s());
  if (!rec.reference_channels().empty()) {
    // Announced on the lab events (transient-local), so that the monitor heads its results
    // with it; the text is what stands in for the truth.
    service::EventFields ref{derivlab_msg_EVENT_REFERENCE};
    ref.value = rec.spacing_s();
    events_.Publish(spdlog::level::info, ref, rec.ReferenceText());
    svc_.log().info("ground truth of {} is the offline estimate (M = {}, T = {} s), not the truth",
                    fmt::join(rec.reference_channels(), ", "), rec.reference().order, rec.reference().window_s);
  }
}

int PlantNode::Run() {
  if (!WaitForSubscribers()) {
    if (svc_.stop_requested()) return events_.Ended(service::EndReason::kCompleted, "stop requested before the start");
    return events_.Ended(service::EndReason::kStartTimeout,
                         fmt::format("its readers and writers did not match within start_timeout_s = {} s",
                                     settings_.start_timeout_s));
  }
  // A recorded lab's recording starts with the plant's first sample.
  svc_.AwaitRecorder(measurements_, "measurement writer", settings_.start_timeout_s);
  svc_.AwaitRecorder(truth_, "ground-truth writer", settings_.start_timeout_s);
  if (svc_.stop_requested()) return events_.Ended(service::EndReason::kCompleted, "stop requested before the start");
  if (const auto* rec = dynamic_cast<const RecordedPlant*>(model_.get())) LogRecorded(*rec);
  const std::uint64_t last_k =
      settings_.duration_s > 0 && !settings_.recorded ? static_cast<std::uint64_t>(std::llround(settings_.duration_s / settings_.ts_s))
                               : UINT64_MAX;
  const std::string noise = model_->kind() == "pendulum"   ? "own encoders"
                            : model_->kind() == "recorded" ? fmt::format("rate = {}", settings_.rate)
                                                           : fmt::format("sigma = {}", settings_.sigma);
  svc_.log().info("{} plant, Ts = {} s, {}, {} pacing{}, {}", model_->kind(), settings_.ts_s, noise,
                  PacingName(settings_.pacing),
                  commands_ ? fmt::format(", commands from {}", settings_.controller.empty() ? "any controller"
                                                                                          : settings_.controller)
                            : std::string(),
                  last_k == UINT64_MAX ? std::string("until stopped")
                                       : "for " + std::to_string(settings_.duration_s) + " s");
  svc_.health().state = derivlab_msg_SERVICE_RUNNING;
  svc_.PublishHealth();
  return settings_.pacing == config::LOCKSTEP ? RunLockstep(last_k) : RunPaced(last_k);
}

}  // namespace derivlab::plant
