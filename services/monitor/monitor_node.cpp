#include "monitor_node.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>

#include "derivlab/lab/event_watch.h"
#include "derivlab/lab/variant_control.h"
#include "derivlab/monitor/report.h"
#include "derivlab/msg/estimate_batch.h"
#include "derivlab/process/environment.h"
#include "derivlab/msg/family.h"
#include "derivlab/service/event_writer.h"

namespace derivlab::monitor_service {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

monitor::EstimateQuality Quality(derivlab_msg_EstimateStatus s) {
  switch (s) {
    case derivlab_msg_ESTIMATE_READY: return monitor::EstimateQuality::kReady;
    case derivlab_msg_ESTIMATE_DEGRADED: return monitor::EstimateQuality::kDegraded;
    case derivlab_msg_ESTIMATE_REJECTED: return monitor::EstimateQuality::kRejected;
    case derivlab_msg_ESTIMATE_NOT_READY: break;
  }
  return monitor::EstimateQuality::kNotReady;
}

derivlab_msg_VariantLiveliness LivelinessOf(monitor::Liveliness l) {
  switch (l) {
    case monitor::Liveliness::kAlive: return derivlab_msg_LIVELINESS_ALIVE;
    case monitor::Liveliness::kLost: return derivlab_msg_LIVELINESS_LOST;
    case monitor::Liveliness::kBack: return derivlab_msg_LIVELINESS_BACK;
    case monitor::Liveliness::kRemoved: return derivlab_msg_LIVELINESS_REMOVED;
    case monitor::Liveliness::kUnknown: break;
  }
  return derivlab_msg_LIVELINESS_UNKNOWN;
}

/// The sample of `v` (the same figures as its report.json entry).
derivlab_msg_VariantSummary SampleOf(const monitor::VariantSummary& v) {
  derivlab_msg_VariantSummary s{};
  msg::SetName(s.variant_id, v.id);
  msg::SetName(s.channel, v.channel);
  s.deriv = static_cast<std::uint8_t>(v.design.deriv);
  s.order = static_cast<std::uint8_t>(v.design.order);
  s.window_s = v.design.window_s;
  s.eval_offset_s = v.design.eval_offset_s;
  s.family = static_cast<derivlab_msg_DifferentiatorFamily>(static_cast<int>(v.design.family));
  msg::SetName(s.params, v.params);
  s.segments = static_cast<std::uint32_t>(v.segments.size());
  s.received = v.received;
  s.matched = v.matched;
  s.not_ready = v.not_ready;
  s.degraded = v.degraded;
  s.input_rejected = v.rejected;
  s.unmatched = v.unmatched;
  s.rmse = v.rmse;
  s.delay_measured_s = v.delay_measured_s;
  s.delay_predicted_s = v.delay_predicted_s;
  s.noise_std_measured = v.noise_std_measured;
  s.noise_std_predicted = v.noise_std_predicted;
  s.error_std_aligned = v.error_std_aligned;
  s.deadline_misses = v.deadline_misses;
  s.latency_count = v.latency_count;
  s.latency_p50_s = v.latency_p50_s;
  s.latency_p99_s = v.latency_p99_s;
  s.latency_max_s = v.latency_max_s;
  s.latency_exact = v.latency_exact;
  s.estimator_latency_p50_s = v.estimator_latency_p50_s;
  s.estimator_latency_p99_s = v.estimator_latency_p99_s;
  s.sequence_gaps = v.sequence_gaps;
  s.gap_events = v.gap_events;
  s.duplicates = v.duplicates;
  s.out_of_order = v.out_of_order;
  s.source_gaps = v.source_gaps;
  s.source_out_of_order = v.source_out_of_order;
  s.liveliness_lost = v.liveliness_lost;
  s.writer_changes = v.writer_changes;
  s.liveliness = LivelinessOf(v.liveliness);
  return s;
}

}  // namespace

MonitorNode::MonitorNode(service::Service& svc, const monitor::MonitorSettings& settings,
                         std::string out_dir)
    : svc_(svc),
      settings_(settings),
      out_dir_(std::move(out_dir)),
      monitor_(settings.monitor),
      truth_(svc.participant(), dds::SensorStreamQos(settings.ts_s, dds::Delivery::kLossless),
             dds::TopicTraits<derivlab_msg_GroundTruth>::kName, svc.LogEvents("ground-truth reader")),
      estimates_(svc.participant(), dds::EstimateQos(settings.ts_s, dds::Delivery::kLossless),
                 dds::TopicTraits<derivlab_msg_Estimate>::kName, svc.LogEvents("estimate reader")),
      batches_(svc.participant(), dds::EstimateBatchQos(settings.ts_s, dds::Delivery::kLossless),
               dds::TopicTraits<derivlab_msg_EstimateBatch>::kName,
               svc.LogEvents("estimate batch reader")),
      health_(svc.participant(), dds::HealthQos(settings.health_period_s)),
      control_(svc.participant(), dds::ControlQos()),
      events_(svc.participant(), dds::EventQos()),
      summaries_(svc.participant(), dds::SummaryQos(),
                 dds::TopicTraits<derivlab_msg_VariantSummary>::kName, svc.LogEvents("summary writer")),
      deadline_ns_(static_cast<long long>(dds::StreamDeadlineS(settings.ts_s) * 1e9)),
      liveliness_timeout_ns_(static_cast<long long>(settings.liveliness_timeout_s * 1e9)),
      start_ns_(dds::WallTimeNs()) {
  svc_.WatchReader(estimates_.counters(), true, estimates_.topic_name());
  // The health's matched-writers figure stays the per-variant topic's (the default estimators);
  // the batch reader's deadlines and liveliness are watched all the same.
  svc_.WatchReader(batches_.counters(), false, batches_.topic_name());
  svc_.WatchReader(truth_.counters(), false, truth_.topic_name());
}

MonitorNode::VariantMetrics& MonitorNode::MetricsOf(const std::string& id) {
  auto it = variant_metrics_.find(id);
  if (it != variant_metrics_.end()) return it->second;
  auto& m = svc_.metrics();
  const char* latency_help =
      "latency of a variant's estimates by hop: estimator = source sample published to estimate "
      "published, end_to_end = source sample published to estimate received by the monitor";
  VariantMetrics v;
  v.received = &m.Counter("derivlab_estimates_received_total",
                          "estimates received by the monitor, by variant", {{"variant", id}});
  v.estimator_hop = &m.Histogram("derivlab_hop_latency_seconds", latency_help,
                                 {{"variant", id}, {"hop", "estimator"}});
  v.end_to_end = &m.Histogram("derivlab_hop_latency_seconds", latency_help,
                              {{"variant", id}, {"hop", "end_to_end"}});
  return variant_metrics_.emplace(id, v).first->second;
}

MonitorNode::BatchInstance& MonitorNode::BatchInstanceOf(const derivlab_msg_EstimateBatch& b) {
  const std::string_view estimator = msg::GetName(b.estimator);
  const std::string_view channel = msg::GetName(b.channel);
  for (BatchInstance& i : batch_instances_)
    if (i.estimator == estimator && i.channel == channel) return i;
  BatchInstance& i = batch_instances_.emplace_back();
  i.estimator = std::string(estimator);
  i.channel = std::string(channel);
  return i;
}

void MonitorNode::OnBatch(const derivlab_msg_EstimateBatch& b, const dds::SampleInfo& info,
                          long long rx_ns) {
  BatchInstance& inst = BatchInstanceOf(b);
  if (!info.valid_data) {
    // Only the key fields are set: hand the notice on for each variant of the instance.
    for (const BatchSlot& slot : inst.slots) {
      derivlab_msg_Estimate e{};
      msg::SetName(e.variant_id, slot.id);
      std::memcpy(e.channel, b.channel, sizeof e.channel);
      std::memcpy(e.estimator, b.estimator, sizeof e.estimator);
      OnEstimate(e, info, rx_ns);
    }
    return;
  }
  // Entry i is normally the same variant batch after batch: its link, tracker and metrics are
  // looked up by name only when the variant at position i changes (or was not tracked yet).
  if (inst.slots.size() > b.entries._length) inst.slots.resize(b.entries._length);
  for (std::uint32_t i = 0; i < b.entries._length; ++i) {
    const derivlab_msg_EstimateEntry& x = b.entries._buffer[i];
    if (i == inst.slots.size()) inst.slots.emplace_back();
    BatchSlot& slot = inst.slots[i];
    const std::string_view id = msg::GetName(x.variant_id);
    if (slot.id != id) slot = BatchSlot{std::string(id), TrackRefs{}};
    const derivlab_msg_Estimate e = msg::EstimateOf(b, x);
    if (slot.refs.tracker == nullptr) {
      OnEstimate(e, info, rx_ns);  // by name: creates the tracker and link
      if (monitor::VariantTracker* t = monitor_.Find(slot.id)) {
        slot.refs.tracker = t;
        slot.refs.truth = &monitor_.TruthFor(t->channel());
        slot.refs.link = &links_[slot.id];
        slot.refs.metrics = &MetricsOf(slot.id);
      }
      continue;
    }
    if (!svc_.Accept(msg::Validate(e), "estimate")) continue;
    if (!settings_.source.empty() && msg::GetName(e.source) != settings_.source) continue;
    Track(e, info, rx_ns, slot.id, slot.refs, false);
  }
}

void MonitorNode::OnTruth(const derivlab_msg_GroundTruth& s) {
  if (!svc_.Accept(msg::Validate(s), "ground truth")) return;
  if (!settings_.source.empty() && msg::GetName(s.source) != settings_.source) return;
  ++truth_samples_;
  last_truth_rx_ns_ = dds::WallTimeNs();
  for (int c = 0; c < s.count && c < derivlab_msg_MAX_CHANNELS; ++c) {
    const derivlab_msg_TruthChannel& ch = s.channels[c];
    monitor::TruthSample t;
    t.seq = s.seq;
    t.t_s = s.t_s;
    for (int k = 0; k <= monitor::kTruthMaxDeriv; ++k) t.d[k] = k < ch.count ? ch.d[k] : kNaN;
    const std::string name(msg::GetName(ch.name));
    if (monitor_.OnTruth(name, t) != monitor::TruthStatus::kStored) ++truth_rejected_;
    else if (live_) live_->AddTruth(name, s.seq, s.t_s, t.d.data(), std::min<int>(ch.count, monitor::kTruthMaxDeriv + 1));
  }
}

void MonitorNode::OnEstimate(const derivlab_msg_Estimate& e, const dds::SampleInfo& info,
                             long long rx_ns) {
  const std::string id(msg::GetName(e.variant_id));
  if (!info.valid_data) {
    VariantLink& link = links_[id];
    // An instance-state notification (seen when samples were still unread).
    if (info.instance_state == DDS_IST_NOT_ALIVE_DISPOSED) {
      if (!link.removed) svc_.log().info("variant {}: removed", id);
      link.removed = true;
      link.alive = false;
      if (auto* t = monitor_.Find(id)) t->MarkRemoved();
    } else if (info.instance_state == DDS_IST_NOT_ALIVE_NO_WRITERS && link.alive) {
      MarkLost(id, link, "its writer is gone");
    }
    return;
  }
  // Before any bookkeeping: a bad sample creates no variant and no link.
  if (!svc_.Accept(msg::Validate(e), "estimate")) return;
  if (!settings_.source.empty() && msg::GetName(e.source) != settings_.source) return;
  const bool is_new = monitor_.Find(id) == nullptr;
  if (is_new) monitor_.OnEstimate(id, std::string(msg::GetName(e.channel)), EstimateSample(e, rx_ns));
  monitor::VariantTracker* t = monitor_.Find(id);
  TrackRefs refs{&links_[id], t, &monitor_.TruthFor(t->channel()), &MetricsOf(id)};
  if (is_new) {
    svc_.log().info("new variant {}: channel {}, deriv {}, order {}, window {} s, from {}", id,
                    msg::GetName(e.channel), e.deriv, e.order, e.window_s,
                    msg::GetName(e.estimator));
    svc_.health().variants = static_cast<std::uint32_t>(monitor_.trackers().size());
  }
  Track(e, info, rx_ns, id, refs, is_new);
}

monitor::EstimateSample MonitorNode::EstimateSample(const derivlab_msg_Estimate& e, long long rx_ns) {
  monitor::EstimateSample s;
  s.seq = e.seq;
  s.source_seq = e.source_seq;
  s.sample_time_s = e.sample_t_s;
  s.deriv = e.deriv;
  s.order = e.order;
  s.window_s = e.window_s;
  s.eval_offset_s = e.eval_offset_s;
  s.family = static_cast<estimator::Family>(static_cast<int>(e.family));
  s.params = msg::FromMsg(e.params);
  s.value = e.value;
  s.predicted_delay_s = e.predicted_delay_s;
  s.predicted_std = e.predicted_std;
  s.quality = Quality(e.status);
  if (e.source_pub_time_ns > 0) {
    s.latency_s = static_cast<double>(rx_ns - e.source_pub_time_ns) * 1e-9;
    if (e.pub_time_ns > 0)
      s.estimator_latency_s = static_cast<double>(e.pub_time_ns - e.source_pub_time_ns) * 1e-9;
  }
  return s;
}

void MonitorNode::Track(const derivlab_msg_Estimate& e, const dds::SampleInfo& info, long long rx_ns,
                        const std::string& id, const TrackRefs& refs, bool offered) {
  VariantLink& link = *refs.link;
  monitor::VariantTracker* t = refs.tracker;
  const long long stamp_ns = info.source_timestamp_ns > 0 ? info.source_timestamp_ns : rx_ns;
  const monitor::EstimateSample s = EstimateSample(e, rx_ns);
  const std::string_view estimator = msg::GetName(e.estimator);
  if (link.estimator != estimator) link.estimator = std::string(estimator);
  if (link.writer != 0 && info.publication_handle != link.writer) {
    svc_.log().info("variant {}: new writer (estimator {}): its output counter restarts", id,
                    link.estimator);
    t->OnNewWriter();
  }
  link.writer = info.publication_handle;
  if (!offered) monitor::Monitor::OnEstimate(*t, *refs.truth, s);
  VariantMetrics& vm = *refs.metrics;
  vm.received->Increment();
  if (std::isfinite(s.estimator_latency_s)) vm.estimator_hop->Observe(s.estimator_latency_s);
  if (std::isfinite(s.latency_s)) vm.end_to_end->Observe(s.latency_s);
  if (live_ && e.status != derivlab_msg_ESTIMATE_NOT_READY && e.status != derivlab_msg_ESTIMATE_REJECTED)
    live_->AddEstimate(id, std::string(msg::GetName(e.channel)), e.deriv, e.source_seq, e.sample_t_s, e.value);

  if (!link.alive) {
    if (link.last_rx_ns != 0 && !link.removed) {
      svc_.log().info("variant {}: back (estimator {})", id, link.estimator);
    } else if (link.removed) {
      svc_.log().debug("variant {}: an estimate after its removal request", id);
    }
    link.alive = true;
    link.removed = false;
    link.missed_in_gap = 0;
    t->SetAlive(true);
  } else if (link.last_rx_ns != 0 && !link.paused) {
    // Deadline misses of this instance over the silence that just ended, judged on the DDS
    // source timestamps (when the estimator wrote), so time this monitor spent elsewhere before
    // taking the samples is not blamed on the variant.
    const auto total = static_cast<std::uint64_t>(std::max(0LL, stamp_ns - link.last_rx_ns) / deadline_ns_);
    if (total > link.missed_in_gap) t->AddDeadlineMisses(total - link.missed_in_gap);
  }
  link.last_rx_ns = stamp_ns;
  link.missed_in_gap = 0;
  link.paused = false;
  svc_.health().samples_in++;
}

void MonitorNode::CountSilence(long long now_ns) {
  for (auto& [id, link] : links_) {
    if (!link.alive || link.last_rx_ns == 0) continue;
    if (plant_stopping_) link.paused = true;
    if (link.paused) continue;
    const auto total = static_cast<std::uint64_t>((now_ns - link.last_rx_ns) / deadline_ns_);
    if (total > link.missed_in_gap) {
      if (auto* t = monitor_.Find(id)) t->AddDeadlineMisses(total - link.missed_in_gap);
      link.missed_in_gap = total;
    }
  }
}

void MonitorNode::MarkLost(const std::string& id, VariantLink& link, const std::string& why) {
  svc_.log().warn("variant {}: liveliness LOST ({})", id, why);
  link.alive = false;
  if (auto* t = monitor_.Find(id)) t->SetAlive(false);
}

void MonitorNode::CheckLiveliness(long long now_ns) {
  for (auto& [id, link] : links_) {
    if (!link.alive) continue;
    auto it = estimators_.find(link.estimator);
    if (it != estimators_.end()) {
      if (it->second.stopping) {
        MarkLost(id, link, "its estimator " + link.estimator + " is stopping");
      } else if (now_ns - it->second.last_health_ns > liveliness_timeout_ns_) {
        MarkLost(id, link, "no health from its estimator " + link.estimator);
      }
    } else if (now_ns - link.last_rx_ns > liveliness_timeout_ns_ &&
               now_ns - last_truth_rx_ns_ < liveliness_timeout_ns_ / 2) {
      MarkLost(id, link, "no estimate while the plant runs");
    }
  }
}

void MonitorNode::OnControl(const derivlab_msg_EstimatorControl& c) {
  if (!svc_.Accept(msg::Validate(c), "estimator control")) return;
  const std::string id(msg::GetName(c.variant_id));
  switch (c.action) {
    case derivlab_msg_CONTROL_REMOVE: {
      svc_.log().info("variant {}: removal requested", id);
      auto it = links_.find(id);
      if (it != links_.end() && !it->second.removed) {
        it->second.removed = true;
        it->second.alive = false;
        if (auto* t = monitor_.Find(id)) t->MarkRemoved();
      }
      break;
    }
    case derivlab_msg_CONTROL_CHANGE:
      svc_.log().info("variant {}: change requested (order {}, window {} s, at \"{}\"; -1/0/\"\" keep)",
                      id, c.order, c.window_s, msg::GetName(c.at));
      break;
    case derivlab_msg_CONTROL_ADD:
      svc_.log().info("variant {}: addition requested on {}", id, msg::GetName(c.estimator));
      break;
  }
}

void MonitorNode::OnEvent(const derivlab_msg_LabEvent& e) {
  if (e.kind != derivlab_msg_EVENT_REFERENCE) return;
  const std::string source(msg::GetName(e.source));
  if (!settings_.source.empty() && source != settings_.source) return;
  const std::string text(msg::GetName(e.text));
  if (text.empty() || text == announced_reference_) return;
  announced_reference_ = text;
  if (settings_.reference.empty()) {
    svc_.log().info("the ground truth of plant {} is a reference: {}, not the truth", source, text);
  } else {
    svc_.log().info("plant {} announces its ground truth as {}; the configured reference \"{}\" is kept",
                    source, text, settings_.reference);
  }
}

const std::string& MonitorNode::Reference() const {
  return settings_.reference.empty() ? announced_reference_ : settings_.reference;
}

void MonitorNode::OnHealth(const derivlab_msg_ServiceHealth& h) {
  if (!svc_.Accept(msg::Validate(h), "health")) return;
  const std::string name(msg::GetName(h.service));
  EstimatorLink& est = estimators_[name];
  est.last_health_ns = dds::WallTimeNs();
  est.stopping = h.state == derivlab_msg_SERVICE_STOPPING;
  if (msg::GetName(h.kind) == "plant" && (settings_.source.empty() || name == settings_.source)) {
    if (est.stopping && !plant_stopping_) {
      svc_.log().info("plant {} stopped: its silence is not counted as deadline misses", name);
    }
    plant_stopping_ = est.stopping;
  }
  services_[name] = {{"service", name},
                     {"kind", msg::GetName(h.kind)},
                     {"version", msg::GetName(h.version)},
                     {"pid", h.pid},
                     {"state", msg::ServiceStateName(h.state)},
                     {"uptime_s", h.uptime_s},
                     {"samples_in", h.samples_in},
                     {"samples_out", h.samples_out},
                     {"rejected_non_finite", h.rejected_non_finite},
                     {"rejected_duplicate", h.rejected_duplicate},
                     {"rejected_out_of_order", h.rejected_out_of_order},
                     {"rejected_other", h.rejected_other},
                     {"rejected_bad_time", h.rejected_bad_time},
                     {"rejected_out_of_range", h.rejected_out_of_range},
                     {"rejected_unknown_id", h.rejected_unknown_id},
                     {"gaps", h.gaps},
                     {"deadline_missed", h.deadline_missed},
                     {"deadline_missed_offered", h.deadline_missed_offered},
                     {"liveliness_lost", h.liveliness_lost},
                     {"liveliness_regained", h.liveliness_regained},
                     {"samples_lost", h.samples_lost},
                     {"write_timeouts", h.write_timeouts},
                     {"startup_timeouts", h.startup_timeouts},
                     {"variants", h.variants}};
}

nlohmann::json MonitorNode::Extra() const {
  nlohmann::json truth = nlohmann::json::object();
  for (const auto& t : monitor_.trackers()) {
    if (truth.contains(t->channel())) continue;
    if (const monitor::TruthStore* s = monitor_.Truth(t->channel())) {
      const auto& c = s->counters();
      truth[t->channel()] = {{"stored", c.stored},         {"missing", c.missing},
                             {"duplicates", c.duplicates}, {"out_of_order", c.out_of_order},
                             {"non_finite", c.non_finite}, {"ts_s", s->ts_s()}};
    }
  }
  nlohmann::json services = nlohmann::json::array();
  for (const auto& [name, h] : services_) services.push_back(h);
  const auto& rc = estimates_.counters();
  nlohmann::json out = {{"monitor", svc_.name()},
          {"uptime_s", svc_.uptime_s()},
          {"ts_s", settings_.ts_s},
          {"deadline_s", dds::StreamDeadlineS(settings_.ts_s)},
          {"truth_samples", truth_samples_},
          {"truth", truth},
          {"estimate_reader", {{"deadline_missed", rc.deadline_missed.load()},
                               {"liveliness_lost", rc.liveliness_lost.load()},
                               {"samples_lost", rc.samples_lost.load()},
                               {"samples_rejected", rc.samples_rejected.load()}}},
          {"estimate_batch_reader", {{"deadline_missed", batches_.counters().deadline_missed.load()},
                                     {"liveliness_lost", batches_.counters().liveliness_lost.load()},
                                     {"samples_lost", batches_.counters().samples_lost.load()},
                                     {"samples_rejected", batches_.counters().samples_rejected.load()}}},
          {"services", services}};
  if (!Reference().empty()) out["reference"] = Reference();
  return out;
}

std::string MonitorNode::Table(const std::vector<monitor::VariantSummary>& summaries) const {
  const std::string table = monitor::FormatTable(summaries, monitor::kTableMaxRows);
  return Reference().empty() ? table : "reference: " + Reference() + ", not the truth\n" + table;
}

bool MonitorNode::WriteReport(bool final_report, const std::vector<monitor::VariantSummary>& summaries) {
  try {
    const auto files = monitor::WriteOutputs(out_dir_, monitor_, summaries, Extra(),
                                             final_report && settings_.plots, settings_.plot_last_s);
    for (const auto& w : files.warnings) svc_.log().warn("{}", w);
    if (final_report) {
      svc_.log().info("wrote {}, {} and {} plot(s)", files.report_json.string(),
                      files.aligned_csv.string(), files.plots.size());
    }
    return true;
  } catch (const std::exception& e) {
    svc_.log().error("cannot write the report into {}: {}", out_dir_, e.what());
    return false;
  }
}

void MonitorNode::PublishSummaries(const std::vector<monitor::VariantSummary>& summaries,
                                   bool final_summary) {
  ++summary_seq_;
  for (const monitor::VariantSummary& v : summaries) {
    derivlab_msg_VariantSummary s = SampleOf(v);
    if (auto it = links_.find(v.id); it != links_.end()) msg::SetName(s.estimator, it->second.estimator);
    msg::SetName(s.monitor, svc_.name());
    s.seq = summary_seq_;
    s.final_summary = final_summary;
    s.pub_time_ns = dds::WallTimeNs();
    if (!summaries_.Write(s)) svc_.health().write_timeouts++;
  }
}

void MonitorNode::Tick() {
  const long long now = dds::WallTimeNs();
  CountSilence(now);
  CheckLiveliness(now);
  const double since_start_s = static_cast<double>(now - start_ns_) * 1e-9;
  if (since_start_s > settings_.startup_timeout_s) {
    if (truth_samples_ == 0 && !warned_no_truth_) {
      svc_.log().warn("no ground truth after {} s (is the plant running on domain {}?)",
                      settings_.startup_timeout_s, svc_.participant().domain());
      warned_no_truth_ = true;
      svc_.health().startup_timeouts++;
    }
    if (monitor_.trackers().empty() && !warned_no_estimates_) {
      svc_.log().warn("no estimates after {} s (is an estimator running?)", settings_.startup_timeout_s);
      warned_no_estimates_ = true;
      svc_.health().startup_timeouts++;
    }
  }
  const bool degraded = (warned_no_truth_ && truth_samples_ == 0) ||
                        std::any_of(links_.begin(), links_.end(),
                                    [](const auto& l) { return !l.second.alive && !l.second.removed; });
  svc_.health().state = degraded ? derivlab_msg_SERVICE_DEGRADED : derivlab_msg_SERVICE_RUNNING;
  // The monitor reports when it prints its table or its report period elapsed: then the
  // figures go on the topic too (computed once for all of them). The dashboard's table is
  // made only while a page listens (the summaries' percentiles and delay searches are most
  // of what the table costs), and it does not publish on its own.
  const bool table = settings_.print_table && !monitor_.trackers().empty();
  const bool page = dashboard_ && dashboard_->listening() && !monitor_.trackers().empty();
  const bool report = settings_.report_period_s > 0 &&
                      now - last_report_ns_ >= static_cast<long long>(settings_.report_period_s * 1e9);
  if (table || report || page) {
    const std::vector<monitor::VariantSummary> summaries = monitor_.Summaries();
    if (dashboard_) SetDashboardTable(summaries, now);
    if (table) {
      const std::string text = Table(summaries);
      std::printf("monitor t=%.1f s\n%s", since_start_s, text.c_str());
      std::fflush(stdout);
    }
    if (report) {
      WriteReport(false, summaries);
      last_report_ns_ = now;
    }
    if (table || report) PublishSummaries(summaries, false);
  }
  svc_.MaybePublishHealth();
}

void MonitorNode::HandleInbox() {
  for (const derivlab_msg_GroundTruth& t : inbox_truth_) OnTruth(t);
  inbox_truth_.clear();
  for (const StashedEstimate& x : inbox_estimates_) OnEstimate(x.estimate, x.info, x.rx_ns);
  inbox_estimates_.clear();
  for (std::size_t i = 0; i < inbox_batch_count_; ++i) {
    const StashedBatch& x = inbox_batches_[i];
    OnBatch(x.batch, x.info, x.rx_ns);
  }
  inbox_batch_count_ = 0;  // the entries' storage stays for the next ones
}

void MonitorNode::TakeStreams(long long rx_ns) {
  // inbox_mu_ until the takes end: a listener that stashed between the inbox and the takes
  // would put older samples behind newer ones (counted as gaps, then thrown away as late).
  std::lock_guard inbox(inbox_mu_);
  HandleInbox();
  truth_.Take([this](const derivlab_msg_GroundTruth& s, const dds::SampleInfo& info) {
    if (info.valid_data) OnTruth(s);
  });
  estimates_.Take([this, rx_ns](const derivlab_msg_Estimate& e, const dds::SampleInfo& info) {
    OnEstimate(e, info, rx_ns);
  });
  batches_.Take([this, rx_ns](const derivlab_msg_EstimateBatch& b, const dds::SampleInfo& info) {
    OnBatch(b, info, rx_ns);
  });
}

void MonitorNode::SetDashboardTable(const std::vector<monitor::VariantSummary>& summaries, long long now_ns) {
  dashboard_table_ = monitor::ReportJson(summaries)["variants"];
  for (auto& v : dashboard_table_) {
    if (auto it = links_.find(v.value("id", "")); it != links_.end()) v["estimator"] = it->second.estimator;
  }
  dashboard_table_fresh_ = true;
  dashboard_table_ns_ = now_ns;
}

int MonitorNode::Run() {
  dds::WaitSet ws(svc_.participant());
  // Ground truth and estimates are taken on Cyclone's receive thread (data-available
  // listeners): the receipt time of an estimate is stamped where it arrives, without waiting
  // for this thread to wake up, and no cache fills up between two wake-ups at high rates.
  // Health, control and the tick run on this waitset thread; mu_ serialises them all.
  // The listeners are removed on every way out of Run (they use this node's state); a handler
  // that throws stops the loop, and its error is raised after the final report.
  const dds::Reader<derivlab_msg_GroundTruth>::ListenerScope truth_scope(truth_);
  const dds::Reader<derivlab_msg_Estimate>::ListenerScope estimates_scope(estimates_);
  const dds::Reader<derivlab_msg_EstimateBatch>::ListenerScope batches_scope(batches_);
  const auto stop = [this] { svc_.RequestStop(); };
  // A listener that finds mu_ taken (the tick computing the summaries, which takes a while
  // with many variants) copies the samples into the inbox and returns: waiting there would
  // stall Cyclone's receive thread, and with it every sample behind, until the writers'
  // histories overflow. Whoever holds mu_ next handles the inbox first (its storage is reused).
  truth_.SetDataListener([this] {
    std::unique_lock lock(mu_, std::try_to_lock);
    if (!lock.owns_lock()) {
      std::lock_guard inbox(inbox_mu_);
      truth_.Take([this](const derivlab_msg_GroundTruth& s, const dds::SampleInfo& info) {
        if (info.valid_data) inbox_truth_.push_back(s);
      });
      return;
    }
    std::lock_guard inbox(inbox_mu_);  // until the take ends (see TakeStreams)
    HandleInbox();
    truth_.Take([this](const derivlab_msg_GroundTruth& s, const dds::SampleInfo& info) {
      if (info.valid_data) OnTruth(s);
    });
  }, stop);
  estimates_.SetDataListener([this] {
    // Receipt is now, not when this thread gets the lock.
    const long long rx_ns = dds::WallTimeNs();
    std::unique_lock lock(mu_, std::try_to_lock);
    if (!lock.owns_lock()) {
      std::lock_guard inbox(inbox_mu_);
      estimates_.Take([this, rx_ns](const derivlab_msg_Estimate& e, const dds::SampleInfo& info) {
        inbox_estimates_.push_back({e, info, rx_ns});
      });
      return;
    }
    std::lock_guard inbox(inbox_mu_);  // until the take ends (see TakeStreams)
    HandleInbox();
    estimates_.Take([this, rx_ns](const derivlab_msg_Estimate& e, const dds::SampleInfo& info) {
      OnEstimate(e, info, rx_ns);
    });
  }, stop);
  batches_.SetDataListener([this] {
    const long long rx_ns = dds::WallTimeNs();
    std::unique_lock lock(mu_, std::try_to_lock);
    if (!lock.owns_lock()) {
      std::lock_guard inbox(inbox_mu_);
      batches_.Take([this, rx_ns](const derivlab_msg_EstimateBatch& b, const dds::SampleInfo& info) {
        if (inbox_batch_count_ == inbox_batches_.size()) inbox_batches_.emplace_back();
        StashedBatch& x = inbox_batches_[inbox_batch_count_++];
        x.batch = b;
        x.entries.assign(b.entries._buffer, b.entries._buffer + b.entries._length);
        x.batch.entries._buffer = x.entries.data();
        x.batch.entries._release = false;
        x.info = info;
        x.rx_ns = rx_ns;
      });
      return;
    }
    std::lock_guard inbox(inbox_mu_);  // until the take ends (see TakeStreams)
    HandleInbox();
    batches_.Take([this, rx_ns](const derivlab_msg_EstimateBatch& b, const dds::SampleInfo& info) {
      OnBatch(b, info, rx_ns);
    });
  }, stop);
  ws.Attach(health_.condition(), [this] {
    std::lock_guard lock(mu_);
    health_.Take([this](const derivlab_msg_ServiceHealth& h, const dds::SampleInfo& info) {
      if (info.valid_data) OnHealth(h);
    });
  });
  ws.Attach(control_.condition(), [this] {
    std::lock_guard lock(mu_);
    control_.Take([this](const derivlab_msg_EstimatorControl& c, const dds::SampleInfo& info) {
      if (info.valid_data) OnControl(c);
    });
  });
  ws.Attach(events_.condition(), [this] {
    std::lock_guard lock(mu_);
    events_.Take([this](const derivlab_msg_LabEvent& e, const dds::SampleInfo& info) {
      if (!info.valid_data) return;
      OnEvent(e);
      if (dashboard_) OnLabEvent(e);  // the pendulum view's phase and events
    });
  });
  ws.AttachStop(svc_.stop_guard());
  svc_.health().state = derivlab_msg_SERVICE_RUNNING;
  svc_.PublishHealth();
  svc_.log().info("monitoring (Ts {} s, deadline {} s, delay window {} s), output to {}",
                  settings_.ts_s, dds::StreamDeadlineS(settings_.ts_s),
                  settings_.monitor.tracker.delay_window_s, out_dir_);
  StartDashboard();
  if (fault_reports_) {
    ws.Attach(fault_reports_->condition(), [this] {
      std::lock_guard lock(mu_);
      fault_reports_->Take([this](const derivlab_msg_FaultReport& r, const dds::SampleInfo& info) {
        if (info.valid_data) OnFaultReport(r);
      });
    });
  }
  const double tick_s = std::min(settings_.table_period_s, settings_.health_period_s);
  ws.Run(settings_.duration_s, tick_s, [this] {
    std::lock_guard lock(mu_);
    {
      std::lock_guard inbox(inbox_mu_);
      HandleInbox();  // what was stashed while another handler held mu_, before the silence checks
    }
    Tick();
    TakeStreams(dds::WallTimeNs());  // what the listeners left while the tick ran
  });
  dashboard_.reset();  // its hooks take mu_
  // Stop the listeners (each returns once a handler in progress is done), drain what already
  // arrived, then report.
  truth_.SetDataListener({});
  estimates_.SetDataListener({});
  batches_.SetDataListener({});
  ws.WaitOnce(0.0);  // health and control (their handlers lock mu_ themselves)
  std::lock_guard lock(mu_);
  TakeStreams(dds::WallTimeNs());
  CountSilence(dds::WallTimeNs());
  const std::vector<monitor::VariantSummary> summaries = monitor_.Summaries();
  PublishSummaries(summaries, true);
  const bool ok = WriteReport(true, summaries);
  std::printf("monitor final table (%zu variant(s), %.1f s)\n%s", monitor_.trackers().size(),
              svc_.uptime_s(), Table(summaries).c_str());
  std::fflush(stdout);
  // A reader that has not got the final summaries when this process exits never will
  // (transient-local data leaves with its writer).
  if (!summaries_.WaitForAcks(service::EventWriter::kEndAckTimeoutS)) {
    svc_.log().warn("not every reader acknowledged the final variant summaries within {} s",
                    service::EventWriter::kEndAckTimeoutS);
  }
  truth_.RethrowListenerError();  // the report holds what came in before; the error says why
  estimates_.RethrowListenerError();
  batches_.RethrowListenerError();
  return ok ? 0 : 1;
}

void MonitorNode::StartDashboard() {
  int port = settings_.dashboard_port;
  if (const char* env = std::getenv("DERIVLAB_DASHBOARD_PORT"); env != nullptr && *env != '\0') {
    char* end = nullptr;
    const long p = std::strtol(env, &end, 10);
    if (*end != '\0' || p < 1 || p > 65535)
      throw std::invalid_argument(std::string("DERIVLAB_DASHBOARD_PORT: value \"") + env +
                                  "\" is not a TCP port (1..65535)");
    port = static_cast<int>(p);
  }
  if (port == 0) return;
  {
    std::lock_guard lock(mu_);
    live_ = std::make_unique<dashboard::LiveSeries>(settings_.dashboard_window_s, 500);
  }
  dashboard::ServerOptions o;
  o.address = settings_.dashboard_address;
  o.port = port;
  o.www_dir = process::SelfDir().parent_path() / "share" / "derivlab" / "dashboard";
  dashboard::ServerHooks hooks;
  hooks.state = [this] { return DashboardState(); };
  hooks.next_event = [this] { return DashboardEvent(); };
  hooks.control = [this](const lab::VariantRequest& r) {
    svc_.log().info("dashboard: variant request for {}", r.id);
    return lab::SendVariantRequest(r, 10.0);
  };
  fault_reports_ = std::make_unique<dds::Reader<derivlab_msg_FaultReport>>(svc_.participant(), dds::ControlQos());
  dashboard_ = std::make_unique<dashboard::Server>(o, std::move(hooks));
  const std::filesystem::path token_file = std::filesystem::path(out_dir_) / "dashboard.token";
  std::filesystem::create_directories(out_dir_);
  {
    std::ofstream f(token_file, std::ios::trunc);
    f << dashboard_->token() << '\n';
    if (!f) throw std::runtime_error("cannot write the dashboard token into " + token_file.string());
  }
  std::filesystem::permissions(token_file, std::filesystem::perms::owner_read | std::filesystem::perms::owner_write);
  std::printf("dashboard: %s#token=%s\ndashboard: control token %s (also in %s)\n",
              dashboard_->url().c_str(), dashboard_->token().c_str(), dashboard_->token().c_str(),
              token_file.string().c_str());
  std::fflush(stdout);
  svc_.log().info("dashboard at {} (token in {})", dashboard_->url(), token_file.string());
}

void MonitorNode::OnLabEvent(const derivlab_msg_LabEvent& e) {
  const nlohmann::json j = lab::ToJson(lab::FromMsg(e));
  if (e.kind == derivlab_msg_EVENT_PHASE && j.contains("mode")) dashboard_phase_ = j["mode"].get<std::string>();
  dashboard_events_.push_back(j);
  constexpr std::size_t kKeptEvents = 50;
  if (dashboard_events_.size() > kKeptEvents) dashboard_events_.erase(dashboard_events_.begin());
  dashboard_pendulum_fresh_ = true;
}

void MonitorNode::OnFaultReport(const derivlab_msg_FaultReport& r) {
  if (!svc_.Accept(msg::Validate(r), "fault report")) return;
  const auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  const char* kind = "none";
  switch (r.kind) {
    case derivlab_msg_FAULT_ACTUATOR: kind = "actuator"; break;
    case derivlab_msg_FAULT_X_OFFSET: kind = "x_offset"; break;
    case derivlab_msg_FAULT_PHI_OFFSET: kind = "phi_offset"; break;
    case derivlab_msg_FAULT_NONE: break;
  }
  const std::string source(msg::GetName(r.source));
  dashboard_faults_[source] = {
      {"source", source}, {"seq", r.seq}, {"kind", kind}, {"estimate", num(r.estimate)},
      {"decision_t_s", num(r.decision_t_s)},
      {"residuals", nlohmann::json::array({
           {{"name", "r1"}, {"mean", num(r.r1_mean)}, {"var", num(r.r1_var)}, {"var_predicted", num(r.r1_var_predicted)}},
           {{"name", "r2"}, {"mean", num(r.r2_mean)}, {"var", num(r.r2_var)}, {"var_predicted", num(r.r2_var_predicted)}},
           {{"name", "x - x*"}, {"mean", num(r.xdev_mean)}, {"var", num(r.xdev_var)},
            {"var_predicted", num(r.xdev_var_predicted)}}})}};
  dashboard_pendulum_fresh_ = true;
}

nlohmann::json MonitorNode::Pendulum() const {
  nlohmann::json faults = nlohmann::json::array();
  for (const auto& [source, f] : dashboard_faults_) faults.push_back(f);
  return {{"phase", dashboard_phase_}, {"events", dashboard_events_}, {"faults", std::move(faults)}};
}

nlohmann::json MonitorNode::DashboardState() {
  std::lock_guard lock(mu_);
  // A page that opens gets the table as it is now, not as the last page saw it.
  const long long now = dds::WallTimeNs();
  if (!monitor_.trackers().empty() &&
      now - dashboard_table_ns_ > static_cast<long long>(settings_.table_period_s * 1e9))
    SetDashboardTable(monitor_.Summaries(), now);
  nlohmann::json services = nlohmann::json::array();
  for (const auto& [name, h] : services_) services.push_back(h);
  nlohmann::json out = {{"monitor", svc_.name()},
                        {"uptime_s", svc_.uptime_s()},
                        {"ts_s", settings_.ts_s},
                        {"variants", dashboard_table_},
                        {"services", std::move(services)},
                        {"series", live_ ? live_->History() : nlohmann::json::object()},
                        {"pendulum", Pendulum()}};
  if (!settings_.reference.empty()) out["reference"] = settings_.reference;
  return out;
}

nlohmann::json MonitorNode::DashboardEvent() {
  std::lock_guard lock(mu_);
  nlohmann::json out = {{"uptime_s", svc_.uptime_s()},
                        {"series", live_ ? live_->TakeNew() : nlohmann::json::object()}};
  if (dashboard_table_fresh_) {
    out["variants"] = dashboard_table_;
    nlohmann::json services = nlohmann::json::array();
    for (const auto& [name, h] : services_) services.push_back(h);
    out["services"] = std::move(services);
    dashboard_table_fresh_ = false;
  }
  if (dashboard_pendulum_fresh_) {
    out["pendulum"] = Pendulum();
    dashboard_pendulum_fresh_ = false;
  }
  return out;
}

}  // namespace derivlab::monitor_service
