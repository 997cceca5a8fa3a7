#include "recorder_node.h"

#include <dds/dds.h>
#include <dds/ddsi/ddsi_serdata.h>
#include <google/protobuf/text_format.h>
#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <ctime>
#include <system_error>

#include "derivlab/config/textproto.h"
#include "derivlab/mcap/sink.h"
#include "derivlab/version.h"
#include "lab_types_idl.h"

namespace derivlab::recorder_service {
namespace fs = std::filesystem;

RecorderSettings LoadRecorderSettings(const fs::path& file) {
  RecorderSettings s;
  s.proto = config::LoadTextProto<config::RecorderConfig>(file);
  const auto& c = s.proto;
  s.name = c.name();
  s.out = c.out();
  if (!(c.duration_s() >= 0) || !std::isfinite(c.duration_s()))
    config::FieldError(file, "duration_s", c.duration_s(), "is not a duration >= 0 s");
  s.duration_s = c.duration_s();
  if (c.has_health_period_s()) {
    if (!(c.health_period_s() > 0) || !std::isfinite(c.health_period_s()))
      config::FieldError(file, "health_period_s", c.health_period_s(), "is not a period > 0 s");
    s.health_period_s = c.health_period_s();
  }
  s.metrics = service::MetricsEndpointOf(file, c.metrics());
  if (c.has_flush_period_s()) {
    if (!(c.flush_period_s() > 0) || c.flush_period_s() > 1.0)
      config::FieldError(file, "flush_period_s", c.flush_period_s(), "is not in (0, 1] s");
    s.flush_period_s = c.flush_period_s();
  }
  if (c.has_compress()) s.compress = c.compress();
  s.keep_existing = c.keep_existing();
  return s;
}

std::filesystem::path RecordingPath(const std::filesystem::path& out, bool keep_existing) {
  if (!keep_existing || !std::filesystem::exists(out)) return out;
  for (int i = 2;; ++i) {
    std::filesystem::path p = out;
    p.replace_filename(out.stem().string() + "-" + std::to_string(i) + out.extension().string());
    if (!std::filesystem::exists(p)) return p;
  }
}

namespace {

std::uint64_t WallNs() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1000000000ull +
         static_cast<std::uint64_t>(ts.tv_nsec);
}

mcap::WriterOptions Options(const RecorderSettings& s) {
  mcap::WriterOptions o;
  o.compression = s.compress ? mcap::Compression::kZstd : mcap::Compression::kNone;
  // A chunk also ends after a flush period of log time when messages keep coming.
  o.max_chunk_duration_ns = static_cast<std::uint64_t>(s.flush_period_s * 1e9);
  return o;
}

fs::path CreateParent(const fs::path& out) {
  if (out.has_parent_path()) {
    std::error_code ec;
    fs::create_directories(out.parent_path(), ec);
    if (ec) throw mcap::WriteError(out.string() + ": cannot create its folder: " + ec.message());
  }
  return out;
}

/// Samples a stream reader of the recorder holds before it refuses more: about 1 s of 64
/// variants' estimates at 1 kHz (Cyclone keeps each as its CDR, a few hundred bytes).
constexpr int kStreamCacheSamples = 1 << 16;
/// Samples taken per dds_takecdr call.
constexpr int kTakeBatch = 256;

/// Returns the serialized samples of a dds_takecdr call, also when writing one throws.
struct SerdataBatch {
  ddsi_serdata* data[kTakeBatch] = {};
  int n = 0;
  ~SerdataBatch() {
    for (int i = 0; i < n; ++i) ddsi_serdata_unref(data[i]);
  }
};

}  // namespace

struct RecorderNode::Topic {
  std::string name;
  std::string type;
  std::shared_ptr<void> reader;  // the dds::Reader<T>
  dds_entity_t reader_entity = 0;
  dds_entity_t condition = 0;
  std::uint16_t channel = 0;
  std::uint32_t sequence = 0;
  std::uint64_t messages = 0;
};

template <class T>
void RecorderNode::AddTopic(const dds::Qos& qos, const char* idl_name) {
  auto t = std::make_unique<Topic>();
  t->name = dds::TopicTraits<T>::kName;
  t->type = idl_name;
  // Tagged, so that a recorded lab's writers wait for this reader before their first sample.
  dds::Qos tagged = qos;
  tagged.UserData(dds::kRecorderTag);
  // Writers going away is how a lab ends (its processes stop before the recorder): counted in
  // health, logged at info, never a warning.
  auto log = svc_.LogEvents(t->name + " reader");
  auto logger = svc_.logger();
  auto on_event = [log, logger, topic = t->name](dds::StatusEvent e, std::uint64_t total) {
    if (e == dds::StatusEvent::kLivelinessLost) {
      logger->info("{}: a writer went away (its service stopped or was lost; {} so far)", topic,
                   total);
      return;
    }
    log(e, total);
  };
  auto reader = std::make_shared<dds::Reader<T>>(svc_.participant(), tagged, t->name, on_event);
  svc_.WatchReader(reader->counters(), false, reader->topic_name());
  t->reader_entity = reader->get();
  t->condition = reader->condition();
  t->reader = reader;
  const std::uint16_t schema = writer_.AddSchema(idl_name, "omgidl", kLabTypesIdl);
  t->channel = writer_.AddChannel(schema, t->name, "cdr");
  topics_.push_back(std::move(t));
}

RecorderNode::RecorderNode(service::Service& svc, const RecorderSettings& settings,
                           const fs::path& out)
    : svc_(svc), settings_(settings), out_(out), writer_(CreateParent(out), Options(settings)) {
  // Each preset's reader side, keeping every sample: streams are keep-all already (kLossless),
  // the newest-per-key topics get keep-all so that no update is replaced before it is taken.
  auto keep_all = [](dds::Qos q) {
    q.KeepAll().ResourceLimits(dds::kReaderMaxSamples);
    return q;
  };
  // The streams' caches hold kStreamCacheSamples: a real-time (keep-last) writer cannot wait
  // for a recorder that the scheduler holds off for a while, and a sample its cache refuses is
  // lost once the writer's history moved on.
  auto big_cache = [](dds::Qos q) {
    q.ResourceLimits(kStreamCacheSamples);
    return q;
  };
  const dds::Qos stream = big_cache(dds::SensorStreamQos(0.0, dds::Delivery::kLossless));
  AddTopic<derivlab_msg_Measurement>(stream, "derivlab::msg::Measurement");
  AddTopic<derivlab_msg_GroundTruth>(stream, "derivlab::msg::GroundTruth");
  AddTopic<derivlab_msg_Estimate>(big_cache(dds::EstimateQos(0.0, dds::Delivery::kLossless)),
                                  "derivlab::msg::Estimate");
  AddTopic<derivlab_msg_EstimatorControl>(keep_all(dds::ControlQos()),
                                          "derivlab::msg::EstimatorControl");
  AddTopic<derivlab_msg_ControlCommand>(dds::CommandQos(-1.0), "derivlab::msg::ControlCommand");
  AddTopic<derivlab_msg_FaultReport>(keep_all(dds::ControlQos()), "derivlab::msg::FaultReport");
  AddTopic<derivlab_msg_ServiceHealth>(keep_all(dds::HealthQos(0.0)),
                                       "derivlab::msg::ServiceHealth");
  AddTopic<derivlab_msg_LabEvent>(dds::EventQos(), "derivlab::msg::LabEvent");
  AddTopic<derivlab_msg_VariantSummary>(keep_all(dds::SummaryQos()),
                                        "derivlab::msg::VariantSummary");
  AddTopic<derivlab_msg_EstimatorControlReply>(keep_all(dds::ControlQos()),
                                               "derivlab::msg::EstimatorControlReply");
  AddTopic<derivlab_msg_TimingStats>(dds::EventQos(), "derivlab::msg::TimingStats");
  AddTopic<derivlab_msg_EstimateBatch>(dds::EstimateBatchQos(0.0, dds::Delivery::kLossless),
                                       "derivlab::msg::EstimateBatch");

  std::string config_text;
  google::protobuf::TextFormat::PrintToString(settings_.proto, &config_text);
  mcap::Metadata meta;
  meta.name = "derivlab";
  meta.metadata = {{"version", kVersion},
                   {"service", svc_.name()},
                   {"recorder_config", config_text},
                   {"start_time_ns", std::to_string(WallNs())}};
  writer_.WriteMetadata(meta);
  writer_.Flush();
  svc_.log().info("recording {} topics into {}", topics_.size(), out_.string());
}

RecorderNode::~RecorderNode() = default;

void RecorderNode::Fail(const std::string& what) {
  if (!failed_) svc_.log().error("{}: the recording ends here", what);
  failed_ = true;
  svc_.RequestStop();
}

void RecorderNode::TakeAll(Topic& t) {
  if (failed_) return;
  for (;;) {
    SerdataBatch batch;
    dds_sample_info_t info[kTakeBatch];
    const dds_return_t n =
        dds_takecdr(t.reader_entity, batch.data, kTakeBatch, info, DDS_ANY_STATE);
    if (n < 0) throw dds::DdsError(n, "dds_takecdr " + t.name);
    batch.n = n;
    const std::uint64_t now = WallNs();
    for (int i = 0; i < n; ++i) {
      if (!info[i].valid_data) continue;  // an instance-state change, no sample
      const std::uint32_t size = ddsi_serdata_size(batch.data[i]);
      buffer_.resize(size);
      ddsi_serdata_to_ser(batch.data[i], 0, size, buffer_.data());
      try {
        writer_.WriteMessage(t.channel, t.sequence++, now,
                             static_cast<std::uint64_t>(info[i].source_timestamp), buffer_.data(),
                             buffer_.size());
      } catch (const mcap::WriteError& e) {
        Fail(e.what());
        return;
      }
      ++t.messages;
      ++svc_.health().samples_in;
    }
    if (n < kTakeBatch) return;
  }
}

void RecorderNode::Tick() {
  if (!failed_) {
    try {
      writer_.Flush();
    } catch (const mcap::WriteError& e) {
      Fail(e.what());
    }
  }
  svc_.MaybePublishHealth();
}

std::vector<TopicCount> RecorderNode::counts() const {
  std::vector<TopicCount> c;
  for (const auto& t : topics_) c.push_back({t->name, t->type, t->messages});
  return c;
}

int RecorderNode::Run() {
  dds::WaitSet ws(svc_.participant());
  for (auto& t : topics_) {
    Topic* topic = t.get();
    ws.Attach(topic->condition, [this, topic] { TakeAll(*topic); });
  }
  ws.AttachStop(svc_.stop_guard());
  svc_.health().state = derivlab_msg_SERVICE_RUNNING;
  svc_.PublishHealth();
  const double tick = std::min(settings_.flush_period_s, settings_.health_period_s);
  ws.Run(settings_.duration_s, tick, [this] { Tick(); });
  svc_.health().state = derivlab_msg_SERVICE_STOPPING;
  for (auto& t : topics_) TakeAll(*t);  // what arrived since the last wake-up

  std::uint64_t total = 0;
  mcap::Metadata counts;
  counts.name = "derivlab.counts";
  for (const auto& t : topics_) {
    counts.metadata[t->name] = std::to_string(t->messages);
    total += t->messages;
    svc_.log().info("{}: {} messages", t->name, t->messages);
  }
  if (!failed_) {
    try {
      writer_.WriteMetadata(counts);
      writer_.Close();
    } catch (const mcap::WriteError& e) {
      Fail(e.what());
    }
  }
  if (failed_) {
    svc_.log().error("{}: incomplete after a write error ({} messages taken)", out_.string(),
                     total);
    return 1;
  }
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  const double cpu_s = static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
                       1e-6 * static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
  const double wall_s = svc_.uptime_s();
  svc_.log().info(
      "recorded {} messages on {} topics into {} ({} bytes): {:.0f} messages/s over {:.1f} s, "
      "CPU {:.2f} s ({:.1f} %)",
      total, topics_.size(), out_.string(), writer_.bytes_written(), total / wall_s, wall_s, cpu_s,
      100.0 * cpu_s / wall_s);
  return 0;
}

}  // namespace derivlab::recorder_service
