#include "derivlab/replay/replay.h"

#include <dds/dds.h>
#include <dds/ddsi/ddsi_serdata.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <set>
#include <thread>

#include "derivlab/dds/entity.h"
#include "derivlab/dds/qos.h"
#include "derivlab/mcap/measurements.h"
#include "derivlab/mcap/reader.h"
#include "derivlab/msg/topics.h"

namespace derivlab::replay {
namespace {

// Refused samples named in Result::refused (the rest are only counted per topic).
constexpr std::size_t kNamedRefusals = 20;

using Clock = std::chrono::steady_clock;

/// The writer side of a topic's preset, for a stream sampled every `ts_s` (0: unknown).
using QosFor = dds::Qos (*)(double ts_s);

struct TopicKind {
  const char* name;
  const dds_topic_descriptor_t* descriptor;
  QosFor qos;
  const char* preset;  // for the note
};

// Every derivlab topic with the writer side of its preset (derivlab/dds/qos.h). Streams are
// lossless: a replay must not lose what was recorded. A preset whose writer offers a deadline
// the recording does not tell (commands, health) offers none: it matches readers that request
// none (tools, the recorder).
const std::vector<TopicKind>& Kinds() {
  static const std::vector<TopicKind> kinds = {
      {"derivlab/measurement", dds::TopicTraits<derivlab_msg_Measurement>::descriptor(),
       [](double ts) { return dds::SensorStreamQos(ts, dds::Delivery::kLossless); },
       "SensorStreamQos(Ts, lossless)"},
      {"derivlab/ground_truth", dds::TopicTraits<derivlab_msg_GroundTruth>::descriptor(),
       [](double ts) { return dds::SensorStreamQos(ts, dds::Delivery::kLossless); },
       "SensorStreamQos(Ts, lossless)"},
      {"derivlab/estimate", dds::TopicTraits<derivlab_msg_Estimate>::descriptor(),
       [](double ts) { return dds::EstimateQos(ts, dds::Delivery::kLossless); },
       "EstimateQos(Ts, lossless)"},
      {"derivlab/estimator_control", dds::TopicTraits<derivlab_msg_EstimatorControl>::descriptor(),
       [](double) { return dds::ControlQos(); }, "ControlQos()"},
      {"derivlab/control_command", dds::TopicTraits<derivlab_msg_ControlCommand>::descriptor(),
       [](double) { return dds::CommandQos(-1.0); }, "CommandQos(no deadline)"},
      {"derivlab/fault_report", dds::TopicTraits<derivlab_msg_FaultReport>::descriptor(),
       [](double) { return dds::ControlQos(); }, "ControlQos()"},
      {"derivlab/health", dds::TopicTraits<derivlab_msg_ServiceHealth>::descriptor(),
       [](double) { return dds::HealthQos(0.0); }, "HealthQos(no deadline)"},
      {"derivlab/lab_event", dds::TopicTraits<derivlab_msg_LabEvent>::descriptor(),
       [](double) { return dds::EventQos(); }, "EventQos()"},
      {"derivlab/variant_summary", dds::TopicTraits<derivlab_msg_VariantSummary>::descriptor(),
       [](double) { return dds::SummaryQos(); }, "SummaryQos()"},
      {"derivlab/estimator_control_reply",
       dds::TopicTraits<derivlab_msg_EstimatorControlReply>::descriptor(),
       [](double) { return dds::ControlQos(); }, "ControlQos()"},
      {"derivlab/timing", dds::TopicTraits<derivlab_msg_TimingStats>::descriptor(),
       [](double) { return dds::EventQos(); }, "EventQos()"},
  };
  return kinds;
}

const TopicKind* KindOf(const std::string& topic) {
  for (const auto& k : Kinds())
    if (topic == k.name) return &k;
  return nullptr;
}

std::string Join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s.empty() ? "(none)" : s;
}

// Owns one reference to a sertype.
struct SertypeRef {
  ddsi_sertype* type = nullptr;
  SertypeRef() = default;
  explicit SertypeRef(ddsi_sertype* t) : type(t) {}
  SertypeRef(SertypeRef&& o) noexcept : type(std::exchange(o.type, nullptr)) {}
  SertypeRef& operator=(SertypeRef&& o) noexcept {
    std::swap(type, o.type);
    return *this;
  }
  ~SertypeRef() {
    if (type != nullptr) ddsi_sertype_unref(type);
  }
};

// The sertype Cyclone uses for `topic`: Cyclone 0.10 has no call that returns it, but every
// serdata carries its type. One zero sample goes from a writer to a reader of the topic in a
// partition only this process uses (so no other reader matches them), is taken as a serdata,
// and its type kept. Both endpoints are deleted again. Throws dds::DdsError.
SertypeRef TopicSertype(dds_entity_t participant, dds_entity_t topic, const TopicKind& kind) {
  const std::string partition = "derivlab.replay.sertype." + std::to_string(::getpid());
  const std::unique_ptr<dds_qos_t, void (*)(dds_qos_t*)> pq(dds_create_qos(), dds_delete_qos);
  dds_qset_partition1(pq.get(), partition.c_str());
  dds::Entity pub(dds_create_publisher(participant, pq.get(), nullptr), "dds_create_publisher");
  dds::Entity sub(dds_create_subscriber(participant, pq.get(), nullptr), "dds_create_subscriber");
  dds::Qos q;
  q.Reliable(1.0).KeepLast(1).Volatile();
  dds::Entity w(dds_create_writer(pub.get(), topic, q.get(), nullptr), "dds_create_writer (sertype)");
  dds::Entity r(dds_create_reader(sub.get(), topic, q.get(), nullptr), "dds_create_reader (sertype)");
  // A zero sample: empty strings and sequences, zero numbers and enums.
  std::vector<std::max_align_t> zero(kind.descriptor->m_size / sizeof(std::max_align_t) + 1);
  dds::Check(dds_write(w.get(), zero.data()), "dds_write (sertype)");
  dds::Entity ws(dds_create_waitset(participant), "dds_create_waitset");
  dds::Entity cond(dds_create_readcondition(r.get(), DDS_ANY_STATE), "dds_create_readcondition");
  dds::Check(dds_waitset_attach(ws.get(), cond.get(), 0), "dds_waitset_attach");
  ddsi_serdata* sd = nullptr;
  dds_sample_info_t info;
  dds_return_t n = 0;
  const auto until = Clock::now() + std::chrono::seconds(5);
  while ((n = dds_takecdr(r.get(), &sd, 1, &info, DDS_ANY_STATE)) == 0 && Clock::now() < until)
    dds_waitset_wait(ws.get(), nullptr, 0, DDS_MSECS(100));
  dds::Check(n, "dds_takecdr (sertype)");
  if (n != 1 || sd == nullptr)
    throw dds::DdsError(DDS_RETCODE_TIMEOUT, std::string("sertype of ") + kind.name);
  SertypeRef ref(ddsi_sertype_ref(sd->type));
  ddsi_serdata_unref(sd);
  dds_waitset_detach(ws.get(), cond.get());
  return ref;
}

// One replayed topic: its topic, writer and sertype.
struct Out {
  const TopicKind* kind = nullptr;
  dds::Entity topic;
  dds::Entity writer;
  SertypeRef type;
  TopicResult result;
  bool dirty = false;  // written since the last flush
};

struct Stopped {};  // thrown from on_message to end ReadFile early

// The smallest Measurement.ts_s among the first recorded measurements (0: none): the preset's
// deadline for the streams, so the writers offer what their readers request.
// Also the recorded topics and, per topic, the first and last publish time (log time where
// the publish time is 0).
struct Span {
  std::uint64_t first_ns = UINT64_MAX, last_ns = 0;
};
double RecordedTs(const std::filesystem::path& path, std::vector<std::string>* topics,
                  std::map<std::string, Span>* spans) {
  double ts = 0.0;
  int seen = 0;
  mcap::ReadOptions ro;
  ro.keep_messages = false;
  ro.on_message = [&](const mcap::Message& m, const mcap::Recording& rec) {
    const mcap::Channel* c = rec.ChannelOf(m);
    if (c == nullptr) return;
    Span& span = (*spans)[c->topic];
    const std::uint64_t t_ns = m.publish_time_ns != 0 ? m.publish_time_ns : m.log_time_ns;
    span.first_ns = std::min(span.first_ns, t_ns);
    span.last_ns = std::max(span.last_ns, t_ns);
    if (seen >= 64 || c->topic != mcap::kMeasurementTopic) return;
    try {
      const auto meas = mcap::DecodeMeasurement(m.data.data(), m.data.size());
      if (meas.ts_s > 0 && std::isfinite(meas.ts_s) && (ts == 0.0 || meas.ts_s < ts)) ts = meas.ts_s;
      ++seen;
    } catch (const std::exception&) {  // a sample that does not decode says nothing of Ts
    }
  };
  const mcap::Recording rec = mcap::ReadFile(path, ro);
  std::set<std::string> names;
  for (const auto& [id, c] : rec.channels) names.insert(c.topic);
  topics->assign(names.begin(), names.end());
  return ts;
}

// Waits up to `timeout_s` until every writer of `outs` has `count` matched readers, on the
// publication-matched status (a waitset, no polling). Returns the topics still short of them.
// A stop request ends the wait within 0.1 s.
std::vector<std::string> WaitForReaders(dds_entity_t participant, std::vector<Out>& outs,
                                        std::uint32_t count, double timeout_s,
                                        const std::function<bool()>& stop_requested) {
  dds::Entity ws(dds_create_waitset(participant), "dds_create_waitset");
  for (auto& o : outs) {
    dds::Check(dds_set_status_mask(o.writer.get(), DDS_PUBLICATION_MATCHED_STATUS), "dds_set_status_mask");
    dds::Check(dds_waitset_attach(ws.get(), o.writer.get(), 0), "dds_waitset_attach");
  }
  const auto until = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                        std::chrono::duration<double>(std::max(0.0, timeout_s)));
  std::vector<std::string> short_of;
  for (;;) {
    short_of.clear();
    for (auto& o : outs) {
      dds_publication_matched_status_t st{};
      dds::Check(dds_get_publication_matched_status(o.writer.get(), &st), "publication_matched");
      o.result.readers = st.current_count;
      if (st.current_count < count) short_of.push_back(o.kind->name);
    }
    const auto now = Clock::now();
    if (short_of.empty() || now >= until || (stop_requested && stop_requested())) break;
    dds_waitset_wait(ws.get(), nullptr, 0,
                     std::chrono::duration_cast<std::chrono::nanoseconds>(
                         std::min<Clock::duration>(until - now, std::chrono::milliseconds(100)))
                         .count());
  }
  for (auto& o : outs) dds_waitset_detach(ws.get(), o.writer.get());
  return short_of;
}

std::string Fixed(double v, int digits) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

}  // namespace

std::vector<std::string> RecordedTopics(const std::filesystem::path& path) {
  mcap::ReadOptions ro;
  ro.keep_messages = false;
  const mcap::Recording rec = mcap::ReadFile(path, ro);
  std::set<std::string> names;
  for (const auto& [id, c] : rec.channels) names.insert(c.topic);
  return {names.begin(), names.end()};
}

ReplayResult Replay(const ReplayOptions& options, const ReplayHooks& hooks) {
  if (!(options.rate >= 0.0) || !std::isfinite(options.rate))
    throw std::invalid_argument("rate " + std::to_string(options.rate) + " is not >= 0");
  if (!(options.start_s >= 0.0) || !std::isfinite(options.start_s))
    throw std::invalid_argument("start " + std::to_string(options.start_s) + " s is not >= 0");
  const std::string file = options.file.string();
  auto note = [&](const std::string& line) {
    if (hooks.on_note) hooks.on_note(line);
  };

  // First pass: the recorded topics, and Ts for the stream presets.
  std::vector<std::string> recorded;
  std::map<std::string, Span> spans;
  const double ts_s = RecordedTs(options.file, &recorded, &spans);
  std::vector<std::string> wanted;
  if (options.topics.empty()) {
    for (const auto& t : kDefaultTopics)
      if (std::find(recorded.begin(), recorded.end(), t) != recorded.end()) wanted.push_back(t);
    if (wanted.empty())
      throw ReplayError(file + ": none of the default topics (" + Join(kDefaultTopics) +
                        ") is recorded; recorded topics: " + Join(recorded) +
                        " (choose with --topics)");
  } else {
    for (const auto& t : options.topics) {
      if (std::find(recorded.begin(), recorded.end(), t) == recorded.end())
        throw ReplayError(file + ": topic \"" + t + "\" is not recorded; recorded topics: " +
                          Join(recorded));
      if (KindOf(t) == nullptr)
        throw ReplayError(file + ": topic \"" + t + "\" is not a derivlab topic that can be replayed");
      if (std::find(wanted.begin(), wanted.end(), t) == wanted.end()) wanted.push_back(t);
    }
  }

  Span span;
  for (const auto& t : wanted) {
    const auto it = spans.find(t);
    if (it == spans.end()) continue;
    span.first_ns = std::min(span.first_ns, it->second.first_ns);
    span.last_ns = std::max(span.last_ns, it->second.last_ns);
  }
  if (span.first_ns != UINT64_MAX && span.last_ns >= span.first_ns &&
      options.start_s * 1e9 > static_cast<double>(span.last_ns - span.first_ns)) {
    throw std::invalid_argument("start " + Fixed(options.start_s, 6) + " s is past the recording's " +
                                Fixed(static_cast<double>(span.last_ns - span.first_ns) * 1e-9, 6) +
                                " s of the replayed topics");
  }
  const std::uint64_t from_ns =
      span.first_ns == UINT64_MAX ? 0 : span.first_ns + static_cast<std::uint64_t>(std::llround(options.start_s * 1e9));
  const double span_s =
      span.last_ns > from_ns ? static_cast<double>(span.last_ns - from_ns) * 1e-9 : 0.0;

  // The bursts of a fast replay go out in few packets (flushed every kFlushEvery samples and
  // before each wait); the 32 MB writer-history watermarks let a keep-all writer run ahead of
  // its readers' acknowledgements before flow control holds it.
  dds::Participant participant(static_cast<dds_domainid_t>(options.domain), dds::kBurstWriterConfig);
  std::vector<Out> outs;
  std::map<std::string, std::size_t> index_of;  // topic -> outs index
  for (const auto& t : wanted) {
    Out o;
    o.kind = KindOf(t);
    o.result.topic = t;
    o.topic = dds::Entity(dds_create_topic(participant.get(), o.kind->descriptor, t.c_str(),
                                           nullptr, nullptr),
                          ("dds_create_topic " + t).c_str());
    o.writer = dds::Entity(dds_create_writer(participant.get(), o.topic.get(),
                                             o.kind->qos(ts_s).get(), nullptr),
                           ("dds_create_writer " + t).c_str());
    o.type = TopicSertype(participant.get(), o.topic.get(), *o.kind);
    index_of[t] = outs.size();
    outs.push_back(std::move(o));
  }
  for (const auto& o : outs) {
    note(o.kind->name + std::string(": writer ") + o.kind->preset +
         (ts_s > 0 ? ", Ts " + Fixed(ts_s * 1e3, 3) + " ms (recorded)" : ""));
  }
  if (options.start_s > 0)
    note("starting " + Fixed(options.start_s, 6) + " s after the first recorded sample");
  note(options.rate == 0.0 ? std::string("rate: max (as fast as the readers take the samples)")
                           : "rate: " + Fixed(options.rate, 3) + " x the recorded timing");

  if (options.wait_for_readers_s > 0) {
    note("waiting up to " + Fixed(options.wait_for_readers_s, 1) + " s for " +
         std::to_string(options.readers) + " reader(s) on each topic, on DDS domain " +
         std::to_string(options.domain));
    const auto missing = WaitForReaders(participant.get(), outs, options.readers, options.wait_for_readers_s,
                                        hooks.stop_requested);
    std::string matched;
    for (const auto& o : outs)
      matched += (matched.empty() ? "" : ", ") + o.result.topic + " " + std::to_string(o.result.readers);
    if (hooks.stop_requested && hooks.stop_requested()) {
      note("stopped while waiting for readers (" + matched + ")");
    } else {
      note(missing.empty() ? "readers matched: " + matched
                           : "not enough readers after " + Fixed(options.wait_for_readers_s, 1) +
                                 " s (" + matched + "): replaying anyway");
    }
  } else {
    WaitForReaders(participant.get(), outs, 0, 0.0, nullptr);  // only counts them
    note("not waiting for readers (samples without a reader are lost)");
  }

  // Second pass: write each chunk's samples as it checks out.
  ReplayResult result;
  constexpr int kFlushEvery = 64;
  int unflushed = 0;
  auto flush = [&] {
    for (auto& o : outs)
      if (o.dirty) {
        dds_write_flush(o.writer.get());
        o.dirty = false;
      }
    unflushed = 0;
  };
  bool started = false;
  std::uint64_t t0_ns = 0, last_t_ns = 0;
  Clock::time_point start, next_progress, last_write;
  const auto period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(std::max(0.1, options.progress_period_s)));
  mcap::ReadOptions ro;
  ro.keep_messages = false;
  ro.on_message = [&](const mcap::Message& m, const mcap::Recording& rec) {
    const mcap::Channel* c = rec.ChannelOf(m);
    if (c == nullptr) return;
    const auto it = index_of.find(c->topic);
    if (it == index_of.end()) return;
    if (hooks.stop_requested && hooks.stop_requested()) throw Stopped{};
    Out& o = outs[it->second];
    const std::uint64_t t_ns = m.publish_time_ns != 0 ? m.publish_time_ns : m.log_time_ns;
    if (t_ns < from_ns) return;  // before --start
    if (!started) {
      started = true;
      t0_ns = t_ns;
      start = Clock::now();
      next_progress = start + period;
    }
    if (options.rate > 0.0 && t_ns > t0_ns) {
      const auto due = start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(
                                   static_cast<double>(t_ns - t0_ns) * 1e-9 / options.rate));
      if (due > Clock::now()) {
        flush();
        // In slices, so that a stop request is seen within 0.1 s.
        while (Clock::now() < due) {
          if (hooks.stop_requested && hooks.stop_requested()) throw Stopped{};
          std::this_thread::sleep_until(std::min(due, Clock::now() + std::chrono::milliseconds(100)));
        }
      }
    }
    ddsrt_iovec_t iov;
    iov.iov_base = const_cast<std::uint8_t*>(m.data.data());
    iov.iov_len = static_cast<ddsrt_iov_len_t>(m.data.size());
    ddsi_serdata* sd = m.data.size() < 4 ? nullptr
                                         : ddsi_serdata_from_ser_iov(o.type.type, SDK_DATA, 1, &iov,
                                                                     m.data.size());
    if (sd == nullptr) {
      ++o.result.refused;
      // The first few are named; a foreign or damaged file must not print a line per sample.
      if (result.refused.size() < kNamedRefusals) result.refused.push_back(file + ": " + c->topic + " sequence " + std::to_string(m.sequence) +
                               " (log time " + std::to_string(m.log_time_ns) + " ns, " +
                               std::to_string(m.data.size()) + " bytes): not a sample of its type");
      return;
    }
    // A keep-all writer blocks while a reader's cache is full (the preset's max blocking
    // time); a reader that takes nothing for that long gets more tries, with what is queued
    // sent first.
    dds_return_t rc = 0;
    for (int attempt = 0;; ++attempt) {
      rc = dds_writecdr(o.writer.get(), ddsi_serdata_ref(sd));  // takes one reference
      if (rc != DDS_RETCODE_TIMEOUT || attempt == 5) break;
      dds_write_flush(o.writer.get());
    }
    ddsi_serdata_unref(sd);
    dds::Check(rc, ("dds_writecdr " + c->topic).c_str());
    o.dirty = true;
    ++o.result.messages;
    ++result.messages;
    last_t_ns = std::max(last_t_ns, t_ns);
    if (++unflushed >= kFlushEvery) flush();
    last_write = Clock::now();
    if (hooks.on_progress && last_write >= next_progress) {
      next_progress += period;
      Progress p;
      p.messages = result.messages;
      p.recorded_s = static_cast<double>(last_t_ns - t0_ns) * 1e-9;
      p.wall_s = std::chrono::duration<double>(last_write - start).count();
      p.recorded_span_s = span_s;
      hooks.on_progress(p);
    }
  };
  mcap::Recording rec;
  try {
    if (hooks.stop_requested && hooks.stop_requested()) throw Stopped{};  // during the reader wait
    rec = mcap::ReadFile(options.file, ro);
    for (const auto& p : rec.problems) result.problems.push_back(rec.Describe(p));
  } catch (const Stopped&) {
    result.stopped = true;
  }
  flush();
  if (started) {
    result.wall_s = std::chrono::duration<double>(std::max(last_write, start) - start).count();
    result.recorded_span_s = static_cast<double>(last_t_ns - t0_ns) * 1e-9;
  }
  // Readers get what was written before the writers go (reliable: until acknowledged).
  const auto acks_until = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                             std::chrono::duration<double>(options.wait_for_acks_s));
  // In slices of 0.1 s: a stop request that comes during this wait ends it (one that stopped
  // the replay early still lets the readers have what was written); what is not acknowledged
  // by then is reported as such.
  const bool stop_seen = result.stopped;
  for (auto& o : outs) {
    dds_return_t rc = DDS_RETCODE_TIMEOUT;
    for (;;) {
      const auto left = std::max(Clock::duration::zero(), acks_until - Clock::now());
      rc = dds_wait_for_acks(o.writer.get(), std::chrono::duration_cast<std::chrono::nanoseconds>(
                                                 std::min<Clock::duration>(left, std::chrono::milliseconds(100)))
                                                 .count());
      if (rc != DDS_RETCODE_TIMEOUT || left <= std::chrono::milliseconds(100)) break;
      const bool stop_now = hooks.stop_requested && hooks.stop_requested();
      if (stop_now && !stop_seen) break;
    }
    if (rc != DDS_RETCODE_OK) result.acknowledged = false;
  }
  for (auto& o : outs) result.topics.push_back(o.result);
  return result;
}

}  // namespace derivlab::replay
