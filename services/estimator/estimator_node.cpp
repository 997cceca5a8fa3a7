#include "estimator_node.h"

#include "control_request.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <ostream>

#include "derivlab/config/textproto.h"
#include "derivlab/msg/estimate_batch.h"
#include "derivlab/msg/family.h"

namespace derivlab::estimator_service {

using config::FieldError;

namespace {
// A refused value printed as it is (no quotes): numbers.
struct Verbatim {
  const std::string& text;
};
std::ostream& operator<<(std::ostream& os, const Verbatim& v) { return os << v.text; }

// The estimator library refused a design field of variant `variant` (e.g. "variant[0]"): a
// config error on "variant[0].<field>" with the value; `at` is a string in the config.
[[noreturn]] void DesignFieldError(const std::string& file, const std::string& variant,
                                   const estimator::DesignError& e) {
  const std::string field = variant + "." + e.field();
  if (e.field() == "at") FieldError(file, field, e.value(), e.Problem());
  FieldError(file, field, Verbatim{e.value()}, e.Problem());
}
// The bank refused variant `variant`: "variant \"v\": kalman: q -1 is not positive" (the words
// of DifferentiatorSpec::Validate) becomes a config error on "variant[0].q" with value -1; any
// other refusal is reported on the variant as a whole.
[[noreturn]] void FamilyFieldError(const std::string& file, const std::string& variant,
                                   const estimator::VariantSpec& spec, const std::string& what) {
  const std::string family_prefix = std::string(ToString(spec.family)) + ": ";
  const std::size_t at = what.find(family_prefix);
  if (at != std::string::npos) {
    const std::string rest = what.substr(at + family_prefix.size());
    const std::size_t a = rest.find(' ');
    const std::size_t b = a == std::string::npos ? a : rest.find(' ', a + 1);
    if (b != std::string::npos) {
      std::string field = rest.substr(0, a);
      if (field == "n") field = "window_s";
      FieldError(file, variant + "." + field, Verbatim{rest.substr(a + 1, b - a - 1)}, rest.substr(b + 1));
    }
  }
  FieldError(file, variant, spec.id, "is invalid: " + what);
}
}  // namespace

EstimatorSettings LoadEstimatorSettings(const std::string& file) {
  const auto cfg = config::LoadTextProto<config::EstimatorConfig>(file);
  EstimatorSettings s;
  if (!cfg.name().empty()) s.name = cfg.name();
  if (s.name.size() > msg::kMaxNameLength) FieldError(file, "name", s.name, "is longer than 31 bytes");
  if (cfg.ts_s() != 0) s.ts_s = cfg.ts_s();
  if (!(s.ts_s > 0) || !std::isfinite(s.ts_s)) FieldError(file, "ts_s", s.ts_s, "is not a positive number of seconds");
  s.sigma = cfg.sigma();
  if (!(s.sigma >= 0) || !std::isfinite(s.sigma)) FieldError(file, "sigma", s.sigma, "is not >= 0");
  s.source = cfg.source();
  if (cfg.has_history_s()) s.history_s = cfg.history_s();
  if (!(s.history_s >= 0) || !std::isfinite(s.history_s)) FieldError(file, "history_s", s.history_s, "is not >= 0");
  s.lossless = cfg.lossless();
  if (cfg.recorded_source()) s.clock = msg::SampleClock::kLogged;
  s.duration_s = cfg.duration_s();
  if (!(s.duration_s >= 0)) FieldError(file, "duration_s", s.duration_s, "is not >= 0");
  if (cfg.health_period_s() != 0) s.health_period_s = cfg.health_period_s();
  if (!(s.health_period_s > 0)) FieldError(file, "health_period_s", s.health_period_s, "is not positive");
  s.metrics = service::MetricsEndpointOf(file, cfg.metrics());
  if (cfg.startup_timeout_s() != 0) s.startup_timeout_s = cfg.startup_timeout_s();
  if (!(s.startup_timeout_s > 0)) FieldError(file, "startup_timeout_s", s.startup_timeout_s, "is not positive");
  switch (cfg.publish()) {
    case config::EstimatorConfig::PER_VARIANT: s.publish = PublishMode::kPerVariant; break;
    case config::EstimatorConfig::BATCH: s.publish = PublishMode::kBatch; break;
    case config::EstimatorConfig::BOTH: s.publish = PublishMode::kBoth; break;
    default:
      FieldError(file, "publish", Verbatim{std::to_string(static_cast<int>(cfg.publish()))},
                 "is not PER_VARIANT, BATCH or BOTH");
  }

  // Check every variant as the bank will, so a bad one is reported with its field.
  estimator::VariantBank check(s.ts_s, s.sigma, s.history_s);
  for (int i = 0; i < cfg.variant_size(); ++i) {
    const auto& v = cfg.variant(i);
    const std::string f = "variant[" + std::to_string(i) + "]";
    estimator::VariantSpec spec;
    spec.id = v.id();
    if (spec.id.empty()) config::MissingField(file, f + ".id");
    if (spec.id.size() > msg::kMaxNameLength) FieldError(file, f + ".id", spec.id, "is longer than 31 bytes");
    if (check.Has(spec.id)) FieldError(file, f + ".id", spec.id, "is used by an earlier variant");
    spec.channel = v.channel();
    if (spec.channel.empty()) config::MissingField(file, f + ".channel");
    spec.deriv = static_cast<int>(v.deriv());
    spec.order = static_cast<int>(v.order());
    spec.window_s = v.window_s();
    if (!v.family().empty()) {
      const auto family = estimator::ParseFamily(v.family());
      if (!family) FieldError(file, f + ".family", v.family(), "is not ls, jacobi, kalman, levant or butterworth");
      spec.family = *family;
    }
    const bool windowed = spec.family == estimator::Family::kLeastSquares ||
                          spec.family == estimator::Family::kJacobi;
    if (!windowed) {
      // The recursive families have neither M nor a window: setting them is a mistake.
      if (v.order() != 0) FieldError(file, f + ".order", v.order(), "is not a parameter of family " + v.family());
      if (v.window_s() != 0) FieldError(file, f + ".window_s", v.window_s(), "is not a parameter of family " + v.family());
      spec.order = spec.deriv;
    }
    if (!v.at().empty() && spec.family != estimator::Family::kLeastSquares)
      FieldError(file, f + ".at", v.at(), "is not a parameter of family " + std::string(ToString(spec.family)) +
                                              " (it evaluates at the newest sample)");
    if (v.has_alpha()) spec.params.alpha = v.alpha();
    if (v.has_beta()) spec.params.beta = v.beta();
    if (v.has_chain_order()) spec.params.chain_order = static_cast<int>(v.chain_order());
    if (v.has_q()) spec.params.q = v.q();
    if (v.has_r_var()) spec.params.r_var = v.r_var();
    if (v.has_levant_order()) spec.params.levant_order = static_cast<int>(v.levant_order());
    if (v.has_lipschitz()) spec.params.lipschitz = v.lipschitz();
    if (v.has_filter_order()) spec.params.filter_order = static_cast<int>(v.filter_order());
    if (v.has_cutoff_hz()) spec.params.cutoff_hz = v.cutoff_hz();
    try {
      if (windowed) {
        estimator::ValidateDerivOrder(spec.deriv, spec.order);
        if (!(spec.window_s > 0)) FieldError(file, f + ".window_s", spec.window_s, "is not a positive number of seconds");
        if (!v.at().empty()) spec.at = estimator::EvalPoint::Parse(v.at(), spec.window_s);
      }
    } catch (const estimator::DesignError& e) {
      DesignFieldError(file, f, e);
    }
    try {
      check.Add(spec);
    } catch (const std::invalid_argument& e) {
      FamilyFieldError(file, f, spec, e.what());
    }
    s.variants.push_back(spec);
  }
  for (int i = 0; i < cfg.channel_size(); ++i) {
    const std::string f = "channel[" + std::to_string(i) + "]";
    const std::string& c = cfg.channel(i);
    if (c.empty()) FieldError(file, f, c, "is empty");
    if (c.size() > msg::kMaxNameLength) FieldError(file, f, c, "is longer than 31 bytes");
    if (std::find(s.channels.begin(), s.channels.end(), c) != s.channels.end())
      FieldError(file, f, c, "is listed twice");
    s.channels.push_back(c);
  }
  if (!s.channels.empty()) {
    for (std::size_t i = 0; i < s.variants.size(); ++i) {
      const std::string& c = s.variants[i].channel;
      if (std::find(s.channels.begin(), s.channels.end(), c) == s.channels.end())
        FieldError(file, "variant[" + std::to_string(i) + "].channel", c,
                   "is not in the config's channel list");
    }
  }
  return s;
}

namespace {
// The one mapping of the library's refusals onto the Estimate message's RejectReason.
derivlab_msg_RejectReason ToMsg(estimator::Refusal r) {
  switch (r) {
    case estimator::Refusal::kNone: return derivlab_msg_REJECT_NONE;
    case estimator::Refusal::kNonFinite: return derivlab_msg_REJECT_NON_FINITE;
    case estimator::Refusal::kDuplicate: return derivlab_msg_REJECT_DUPLICATE;
    case estimator::Refusal::kOutOfOrder: return derivlab_msg_REJECT_OUT_OF_ORDER;
    case estimator::Refusal::kNoChannel: return derivlab_msg_REJECT_NO_CHANNEL;
  }
  return derivlab_msg_REJECT_NONE;
}
derivlab_msg_EstimateStatus ToMsg(estimator::EstimateStatus s) {
  switch (s) {
    case estimator::EstimateStatus::kNotReady: return derivlab_msg_ESTIMATE_NOT_READY;
    case estimator::EstimateStatus::kReady: return derivlab_msg_ESTIMATE_READY;
    case estimator::EstimateStatus::kDegraded: return derivlab_msg_ESTIMATE_DEGRADED;
  }
  return derivlab_msg_ESTIMATE_NOT_READY;
}
derivlab_msg_DifferentiatorFamily ToMsg(estimator::Family f) {
  return static_cast<derivlab_msg_DifferentiatorFamily>(static_cast<int>(f));
}

}  // namespace

std::string EstimatorNode::Describe(const estimator::VariantSpec& s) const {
  return DescribeVariant(s, settings_.ts_s);
}

/// How long the estimator waits for a recorded lab's recorder before it goes on without.
constexpr double kAwaitRecorderS = 30.0;

EstimatorNode::EstimatorNode(service::Service& svc, const EstimatorSettings& settings)
    : svc_(svc),
      settings_(settings),
      bank_(settings.ts_s, settings.sigma, settings.history_s),
      measurements_(svc.participant(), dds::SensorStreamQos(settings.ts_s, dds::Delivery::kLossless),
                    dds::TopicTraits<derivlab_msg_Measurement>::kName,
                    svc.LogEvents("measurement reader")),
      // Control writers (the CLI) come and go: their liveliness is no health matter.
      control_(svc.participant(), dds::ControlQos()),
      estimates_(svc.participant(),
                 dds::EstimateQos(settings.ts_s, settings.lossless ? dds::Delivery::kLossless
                                                                   : dds::Delivery::kLatest),
                 dds::TopicTraits<derivlab_msg_Estimate>::kName, svc.LogEvents("estimate writer")),
      replies_(svc.participant(), dds::ControlQos()),
      on_receive_thread_(!settings.lossless),
      known_channels_(settings.channels.begin(), settings.channels.end()) {
  for (const auto& v : settings.variants) {
    bank_.Add(v);
    svc_.log().info("variant {}", Describe(v));
  }
  svc_.health().variants = static_cast<std::uint32_t>(bank_.size());
  // Batched sends (flushed once per measurement, in Handle) for the real-time case. A lossless
  // writer may block in flow control, and a blocked write must not hold unsent samples back:
  // it sends each sample at once.
  estimates_.SetBatching(!settings.lossless);
  if (settings.publish != PublishMode::kPerVariant) {
    batches_.emplace(svc.participant(),
                     dds::EstimateBatchQos(settings.ts_s, settings.lossless ? dds::Delivery::kLossless
                                                                            : dds::Delivery::kLatest),
                     dds::TopicTraits<derivlab_msg_EstimateBatch>::kName,
                     svc.LogEvents("estimate batch writer"));
    batches_->SetBatching(!settings.lossless);
  }
  svc_.WatchReader(measurements_.counters(), true, measurements_.topic_name());
  svc_.WatchWriter(estimates_.counters(), settings.publish != PublishMode::kBatch, estimates_.topic_name());
  // The health's matched-readers figure is the topic that carries the estimates (BOTH: the
  // per-variant one).
  if (batches_) svc_.WatchWriter(batches_->counters(), settings.publish == PublishMode::kBatch, batches_->topic_name());
  cost_ = &svc_.metrics().Histogram(
      "derivlab_estimator_cost_seconds",
      "compute time of one measurement: every hosted variant updated (wall clock)", {});
}

int EstimatorNode::Run(double duration_s) {
  // A recorded lab's recording holds every estimate: measurements wait in the reader meanwhile.
  if (settings_.publish != PublishMode::kBatch)
    svc_.AwaitRecorder(estimates_, "estimate writer", kAwaitRecorderS);
  if (batches_) svc_.AwaitRecorder(*batches_, "estimate batch writer", kAwaitRecorderS);
  dds::WaitSet ws(svc_.participant());
  const auto locked = [this](void (EstimatorNode::*fn)()) {
    return [this, fn] {
      std::lock_guard lock(mu_);
      (this->*fn)();
    };
  };
  ws.Attach(control_.condition(), locked(&EstimatorNode::OnControl));
  // Health is published by the service's tick; the start-up timeout is checked there too.
  svc_.log().info("{} variant(s), Ts = {} s, sigma = {}, publishing {}, waiting for measurements{}{} ({})",
                  bank_.size(), settings_.ts_s, settings_.sigma,
                  settings_.publish == PublishMode::kPerVariant ? "per variant on derivlab/estimate"
                  : settings_.publish == PublishMode::kBatch    ? "batches on derivlab/estimate_batch"
                                                                : "per variant and batches",
                  settings_.source.empty() ? "" : " from " + settings_.source,
                  settings_.clock == msg::SampleClock::kLogged ? " of a recorded log (its own times)" : "",
                  on_receive_thread_ ? "real time: handled on the DDS receive thread"
                                     : "lossless: handled on the waitset thread");
  // The listener is removed on every way out of Run (it uses this node's state).
  const dds::Reader<derivlab_msg_Measurement>::ListenerScope listener_scope(measurements_);
  if (on_receive_thread_) {
    measurements_.SetDataListener(locked(&EstimatorNode::OnMeasurements), [this] { svc_.RequestStop(); });
  } else {
    ws.Attach(measurements_.condition(), locked(&EstimatorNode::OnMeasurements));
  }
  ws.AttachStop(svc_.stop_guard());
  svc_.PublishHealth();
  const bool timed_out = ws.Run(duration_s, settings_.health_period_s, locked(&EstimatorNode::Tick));
  measurements_.SetDataListener({});  // returns once a handler in progress is done
  measurements_.RethrowListenerError();  // a failed handler stopped the loop: say why, exit 1
  estimates_.WaitForAcks(1.0);
  if (batches_) batches_->WaitForAcks(1.0);
  svc_.log().info("stopping ({}): {} measurements in, {} estimates out, {} rejected",
                  timed_out ? "duration over" : "stop requested", svc_.health().samples_in.load(),
                  svc_.health().samples_out.load(), svc_.health().rejected_total());
  return 0;
}

void EstimatorNode::Tick() {
  if (!got_data_ && !startup_timeout_reported_ && svc_.uptime_s() > settings_.startup_timeout_s) {
    startup_timeout_reported_ = true;
    svc_.health().startup_timeouts++;
    svc_.health().state = derivlab_msg_SERVICE_DEGRADED;
    svc_.log().warn("no measurement after {} s (startup_timeout_s): is a plant running on "
                    "DDS domain {}?",
                    settings_.startup_timeout_s, svc_.participant().domain());
  }
  svc_.PublishHealth();
}

void EstimatorNode::OnMeasurements() {
  // Into a sample of our own, not Reader::Take's loan of 64: Cyclone clears the whole loan when
  // it is returned, which for 64 measurements cost more than the rest of this handler
  // (callgrind: 27 000 of 45 000 instructions per measurement). The lab's types are plain data,
  // so the sample needs no freeing. The listener finds about one measurement per call.
  derivlab_msg_Measurement m{};  // zeroed once: a bounded string leaves the bytes after its end as they were
  void* buf[1] = {&m};
  for (;;) {
    dds_sample_info_t info;
    const dds_return_t n = dds_take(measurements_.get(), buf, &info, 1, 1);
    if (n < 0) throw dds::DdsError(n, "dds_take");
    if (n == 0) return;
    if (info.valid_data) {
      Handle(m);
    } else if (info.instance_state != DDS_IST_ALIVE) {
      svc_.log().info("source {} is gone (no writer left)", msg::GetName(m.source));
    }
  }
}

void EstimatorNode::Handle(const derivlab_msg_Measurement& m) {
  const std::string_view source = msg::GetName(m.source);
  if (!settings_.source.empty() && source != settings_.source) return;
  auto& h = svc_.health();
  h.samples_in++;
  // A non-finite channel value is refused per variant below (a REJECTED estimate).
  const msg::SampleCheck check = msg::ValidateEnvelope(m, settings_.clock);
  if (!check.ok() && !hinted_clock_ && check.fault == msg::SampleFault::kBadTime &&
      settings_.clock == msg::SampleClock::kGrid && msg::ValidateEnvelope(m, msg::SampleClock::kLogged).ok()) {
    hinted_clock_ = true;
    svc_.log().warn("measurement {} from {} at t = {} s is not on its grid seq * ts_s = {} s: if {} plays a "
                    "recorded log, set recorded_source: true in this estimator's config",
                    m.seq, source, m.t_s, static_cast<double>(m.seq) * m.ts_s, source);
  }
  if (!svc_.Accept(check, "measurement")) return;
  for (int i = 0; i < m.count; ++i) {
    const std::string_view name = msg::GetName(m.channels[i].name);
    if (known_channels_.find(name) == known_channels_.end()) known_channels_.emplace(name);
  }
  if (!got_data_) {
    got_data_ = true;
    h.state = derivlab_msg_SERVICE_RUNNING;
    svc_.log().info("first measurement from {} (seq {})", source, m.seq);
  }
  if (!warned_ts_ && std::abs(m.ts_s - settings_.ts_s) > 1e-9 * settings_.ts_s) {
    warned_ts_ = true;
    svc_.log().warn("{} samples every {} s but ts_s is {} s: windows and delays are off",
                    source, m.ts_s, settings_.ts_s);
  }
  outputs_.clear();
  const estimator::SequenceCheck seq = bank_.CheckSequence(std::string(source), m.seq);
  if (seq.refusal != estimator::Refusal::kNone) {
    (seq.refusal == estimator::Refusal::kDuplicate ? h.rejected_duplicate : h.rejected_out_of_order)++;
    svc_.log().warn("measurement {} from {} rejected: {}", m.seq, source, ToString(seq.refusal));
    bank_.RefuseAll(seq.refusal, outputs_);
  } else {
    if (seq.missing > 0) {
      h.gaps += seq.missing;
      svc_.log().warn("{} measurement(s) from {} missing before seq {}", seq.missing, source, m.seq);
    }
    const int count = std::min<int>(m.count, derivlab_msg_MAX_CHANNELS);
    const auto cost_start = std::chrono::steady_clock::now();
    bank_.Feed(
        m.t_s,
        [&](const std::string& channel) -> std::optional<double> {
          for (int i = 0; i < count; ++i)
            if (msg::GetName(m.channels[i].name) == channel) return m.channels[i].value;
          return std::nullopt;
        },
        outputs_);
    cost_->Observe(std::chrono::duration<double>(std::chrono::steady_clock::now() - cost_start).count());
    bool non_finite = false, other = false;
    for (const auto& o : outputs_) {
      non_finite |= o.refusal == estimator::Refusal::kNonFinite;
      other |= o.refusal == estimator::Refusal::kNoChannel || o.refusal == estimator::Refusal::kDuplicate ||
               o.refusal == estimator::Refusal::kOutOfOrder;
    }
    if (non_finite) {
      h.rejected_non_finite++;
      svc_.log().warn("measurement {} from {} rejected: non-finite value or time", m.seq, source);
    } else if (other) {
      h.rejected_other++;
    }
  }
  if (slots_.size() < outputs_.size()) slots_.resize(outputs_.size());
  if (settings_.publish != PublishMode::kBatch) {
    for (std::size_t i = 0; i < outputs_.size(); ++i) {
      if (!WriteOrCount(estimates_, EstimateOf(m, outputs_[i]))) continue;
      svc_.health().samples_out++;
      SlotOf(i).published->Increment();
    }
    estimates_.Flush();  // one measurement's estimates leave together (batched writes)
  }
  if (batches_) PublishBatches(m);
}

EstimatorNode::OutputSlot& EstimatorNode::SlotOf(std::size_t i) {
  // The bank's outputs keep their order until a control request changes the bank (Apply
  // forgets the slots then): position i's counter and batch are looked up by name only when
  // the variant there is another one.
  OutputSlot& slot = slots_[i];
  const estimator::VariantSpec* spec = outputs_[i].spec;
  if (slot.published == nullptr || slot.spec != spec || slot.id != spec->id) {
    slot.spec = spec;
    slot.id = spec->id;
    auto it = published_.find(spec->id);
    if (it == published_.end())
      it = published_.emplace(spec->id, &svc_.metrics().Counter(
                                            "derivlab_estimates_published_total",
                                            "estimates published, by variant (rejected ones too)",
                                            {{"variant", spec->id}})).first;
    slot.published = it->second;
    slot.batch = nullptr;
    if (batches_) {
      auto b = batch_by_channel_.find(spec->channel);
      if (b == batch_by_channel_.end()) {
        b = batch_by_channel_.emplace(spec->channel, BatchState{}).first;
        msg::SetName(b->second.sample.estimator, svc_.name());
        msg::SetName(b->second.sample.channel, spec->channel);
      }
      slot.batch = &b->second;
    }
  }
  return slot;
}

void EstimatorNode::PublishBatches(const derivlab_msg_Measurement& m) {
  for (auto& [channel, b] : batch_by_channel_) {
    b.entries.clear();
    b.counters.clear();
  }
  for (std::size_t i = 0; i < outputs_.size(); ++i) {
    OutputSlot& slot = SlotOf(i);
    slot.batch->entries.push_back(msg::EntryOf(EstimateOf(m, outputs_[i])));
    slot.batch->counters.push_back(slot.published);
  }
  for (auto& [channel, b] : batch_by_channel_) {
    if (b.entries.empty()) continue;
    derivlab_msg_EstimateBatch& batch = b.sample;  // estimator and channel set once
    std::memcpy(batch.source, m.source, sizeof batch.source);
    batch.seq = ++b.seq;
    batch.source_seq = m.seq;
    batch.sample_t_s = m.t_s;
    batch.source_pub_time_ns = m.pub_time_ns;
    batch.entries._buffer = b.entries.data();
    batch.entries._length = static_cast<std::uint32_t>(b.entries.size());
    batch.entries._maximum = batch.entries._length;
    batch.entries._release = false;  // the vector owns the entries
    batch.pub_time_ns = dds::WallTimeNs();
    if (!WriteOrCount(*batches_, batch) || settings_.publish != PublishMode::kBatch) continue;
    svc_.health().samples_out += b.entries.size();
    for (prometheus::Counter* c : b.counters) c->Increment();
  }
  batches_->Flush();
}

template <class W, class T>
bool EstimatorNode::WriteOrCount(W& writer, const T& sample) {
  while (!writer.Write(sample)) {
    writer.Flush();  // nothing queued may wait behind a blocked write
    const auto timeouts = ++svc_.health().write_timeouts;
    if (on_receive_thread_) {
      // Never retry on the receive thread (see the header): this sample is lost, counted in
      // health, and the reader sees the gap in its sequence numbers.
      if (timeouts == 1 || timeouts % 1000 == 0)
        svc_.log().warn("{} writer blocked by a slow reader: {} sample(s) dropped so far",
                        writer.topic_name(), timeouts);
      return false;
    }
    if (svc_.stop_requested()) return false;
  }
  return true;
}

derivlab_msg_Estimate EstimatorNode::EstimateOf(const derivlab_msg_Measurement& m,
                                                const estimator::VariantOutput& o) const {
  derivlab_msg_Estimate e{};
  msg::SetName(e.variant_id, o.spec->id);
  msg::SetName(e.channel, o.spec->channel);
  msg::SetName(e.estimator, svc_.name());
  std::memcpy(e.source, m.source, sizeof e.source);
  e.seq = o.seq;
  e.source_seq = m.seq;
  e.sample_t_s = m.t_s;
  e.source_pub_time_ns = m.pub_time_ns;
  e.deriv = static_cast<std::uint8_t>(o.spec->deriv);
  e.order = static_cast<std::uint8_t>(o.order);
  e.family = ToMsg(o.spec->family);
  e.params = msg::ToMsg(o.spec->params);
  e.window_s = o.window_s;
  e.eval_offset_s = o.eval_offset_s;
  e.predicted_delay_s = o.predicted_delay_s;
  e.predicted_std = o.predicted_std;
  e.config_revision = o.revision;
  e.reject_reason = ToMsg(o.refusal);
  if (o.refusal != estimator::Refusal::kNone) {
    e.status = derivlab_msg_ESTIMATE_REJECTED;
    e.eval_t_s = m.t_s;
    e.value = std::nan("");
    for (double& d : e.d) d = std::nan("");
  } else {
    e.status = ToMsg(o.estimate.status);
    e.eval_t_s = o.estimate.t_s;
    for (int k = 0; k <= estimator::kMaxOrder; ++k)
      e.d[k] = (o.estimate.ready() && k <= o.estimate.order) ? o.estimate.d[k] : std::nan("");
    e.value = e.d[o.spec->deriv];
  }
  e.pub_time_ns = dds::WallTimeNs();
  return e;
}

void EstimatorNode::OnControl() {
  control_.Take([this](const derivlab_msg_EstimatorControl& c, const dds::SampleInfo& info) {
    if (!info.valid_data || !svc_.Accept(msg::Validate(c), "estimator control")) return;
    Apply(c);
  });
}

void EstimatorNode::Apply(const derivlab_msg_EstimatorControl& c) {
  const ControlOutcome o =
      ApplyControl(bank_, c, {svc_.name(), settings_.source, settings_.ts_s, known_channels_});
  if (!o.for_me) return;
  auto& h = svc_.health();
  slots_.clear();  // the bank may have changed: positions are looked up again
  if (o.removed) {
    derivlab_msg_Estimate key{};
    msg::SetName(key.variant_id, o.removed->first);
    msg::SetName(key.channel, o.removed->second);
    estimates_.Dispose(key);
    estimates_.Flush();
  }
  if (batches_) {
    // A channel's batch instance ends with its last variant (no deadline to miss), whether that
    // variant was removed or moved to another channel.
    for (auto it = batch_by_channel_.begin(); it != batch_by_channel_.end();) {
      bool left = false;
      for (const auto& v : bank_.Ids()) left |= bank_.Find(v)->channel == it->first;
      if (left) {
        ++it;
        continue;
      }
      derivlab_msg_EstimateBatch bkey{};
      msg::SetName(bkey.estimator, svc_.name());
      msg::SetName(bkey.channel, it->first);
      it = batch_by_channel_.erase(it);
      batches_->Dispose(bkey);
      batches_->Flush();
    }
  }
  if (!o.refusal.empty()) {
    (o.unknown_channel ? h.rejected_unknown_id : h.rejected_other)++;
    svc_.log().error("control {} for variant {} rejected: {}", c.request_id, msg::GetName(c.variant_id),
                     o.refusal);
  } else if (!o.done.empty()) {
    svc_.log().info("control {}: {}", c.request_id, o.done);
  }
  Reply(c, o.refusal);
  h.variants = static_cast<std::uint32_t>(bank_.size());
}

void EstimatorNode::Reply(const derivlab_msg_EstimatorControl& c, const std::string& refusal) {
  derivlab_msg_EstimatorControlReply r{};
  msg::SetName(r.estimator, svc_.name());
  std::memcpy(r.variant_id, c.variant_id, sizeof r.variant_id);
  r.request_id = c.request_id;
  r.action = c.action;
  r.accepted = refusal.empty();
  msg::SetName(r.reason, refusal);
  for (const auto& k : known_channels_) {
    if (r.channel_count == derivlab_msg_MAX_CHANNELS) break;
    msg::SetName(r.channels[r.channel_count++], k);
  }
  r.pub_time_ns = dds::WallTimeNs();
  replies_.Write(r);
}

}  // namespace derivlab::estimator_service
