#include "derivlab/service/service.h"

#include <signal.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <utility>

#include <prometheus/collectable.h>
#include <prometheus/metric_family.h>
#include <spdlog/sinks/stdout_sinks.h>

#include "derivlab/service/end_reason.h"
#include "derivlab/config/textproto.h"
#include "derivlab/process/environment.h"
#include "derivlab/version.h"

namespace derivlab::service {

namespace {
sigset_t StopSignals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  return set;
}
bool BlockStopSignals() {
  const sigset_t set = StopSignals();
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  return true;
}
std::shared_ptr<spdlog::logger> MakeLogger(const std::string& name) {
  if (auto existing = spdlog::get(name)) return existing;
  // Plain stdout sink (no colour codes): the launcher prefixes and pipes these lines.
  auto logger = spdlog::stdout_logger_mt(name);
  logger->set_pattern("%H:%M:%S.%e [%n] %^%l%$: %v");
  logger->set_level(spdlog::default_logger()->level());
  logger->flush_on(spdlog::level::info);
  return logger;
}
}  // namespace

/// The health counters in /metrics: what the last ServiceHealth sample carried, so a scrape and
/// `derivlab lab status` tell the same numbers (and no scrape reads a reader being destroyed).
class Service::HealthCollectable final : public prometheus::Collectable {
 public:
  explicit HealthCollectable(const Service& svc) : svc_(svc) {}

  std::vector<prometheus::MetricFamily> Collect() const override {
    derivlab_msg_ServiceHealth h;
    std::vector<TopicStatus> topics;
    {
      std::lock_guard lock(svc_.snapshot_mu_);
      h = svc_.last_health_sample_;
      topics = svc_.topic_status_;
    }
    const std::string service = svc_.options_.name;
    std::vector<prometheus::MetricFamily> out;
    using Labels = std::vector<prometheus::ClientMetric::Label>;
    auto family = [&](const char* name, const char* help, prometheus::MetricType type) {
      out.push_back({name, help, type, {}});
    };
    auto sample = [&](double value, Labels labels = {}) {
      prometheus::ClientMetric m;
      m.label.push_back({"service", service});
      m.label.insert(m.label.end(), labels.begin(), labels.end());
      if (out.back().type == prometheus::MetricType::Counter) m.counter.value = value;
      else m.gauge.value = value;
      out.back().metric.push_back(std::move(m));
    };
    using prometheus::MetricType;
    family("derivlab_service_info", "1, labelled with the service's kind, version and state",
           MetricType::Gauge);
    sample(1, {{"kind", std::string(msg::GetName(h.kind))},
               {"version", std::string(msg::GetName(h.version))},
               {"state", msg::ServiceStateName(h.state)}});
    family("derivlab_uptime_seconds", "seconds since the service started", MetricType::Gauge);
    sample(h.uptime_s);
    family("derivlab_samples_in_total", "input samples received", MetricType::Counter);
    sample(static_cast<double>(h.samples_in));
    family("derivlab_samples_out_total", "samples published", MetricType::Counter);
    sample(static_cast<double>(h.samples_out));
    family("derivlab_samples_rejected_total", "input samples refused, by reason",
           MetricType::Counter);
    for (const auto& [reason, n] :
         {std::pair<const char*, std::uint64_t>{"non_finite", h.rejected_non_finite},
          {"bad_time", h.rejected_bad_time},
          {"out_of_range", h.rejected_out_of_range},
          {"unknown_id", h.rejected_unknown_id},
          {"duplicate", h.rejected_duplicate},
          {"out_of_order", h.rejected_out_of_order},
          {"other", h.rejected_other}})
      sample(static_cast<double>(n), {{"reason", reason}});
    family("derivlab_input_gaps_total", "missing input sequence numbers", MetricType::Counter);
    sample(static_cast<double>(h.gaps));
    family("derivlab_write_timeouts_total", "writes that blocked past their flow-control limit",
           MetricType::Counter);
    sample(static_cast<double>(h.write_timeouts));
    family("derivlab_startup_timeouts_total", "start-up timeouts: no input arrived in time",
           MetricType::Counter);
    sample(static_cast<double>(h.startup_timeouts));
    family("derivlab_matched_readers", "readers matched by the main writer", MetricType::Gauge);
    sample(h.matched_readers);
    family("derivlab_matched_writers", "writers matched by the main reader", MetricType::Gauge);
    sample(h.matched_writers);
    family("derivlab_variants", "estimator variants hosted (monitor: tracked)", MetricType::Gauge);
    sample(h.variants);
    family("derivlab_deadline_missed_total",
           "DDS deadline misses: requested (side reader) or offered (side writer), by topic",
           MetricType::Counter);
    for (const auto& t : topics)
      sample(static_cast<double>(t.deadline_missed),
             {{"side", t.reader ? "reader" : "writer"}, {"topic", t.topic}});
    family("derivlab_liveliness_changes_total",
           "remote writers of a read topic that were lost or regained", MetricType::Counter);
    for (const auto& t : topics) {
      if (!t.reader) continue;
      sample(static_cast<double>(t.liveliness_lost), {{"change", "lost"}, {"topic", t.topic}});
      sample(static_cast<double>(t.liveliness_regained), {{"change", "regained"}, {"topic", t.topic}});
    }
    family("derivlab_dds_samples_lost_total", "DDS sample-lost events, by read topic",
           MetricType::Counter);
    for (const auto& t : topics)
      if (t.reader) sample(static_cast<double>(t.samples_lost), {{"topic", t.topic}});
    family("derivlab_dds_samples_rejected_total",
           "DDS sample-rejected events (resource limits), by read topic", MetricType::Counter);
    for (const auto& t : topics)
      if (t.reader) sample(static_cast<double>(t.samples_rejected), {{"topic", t.topic}});
    return out;
  }

 private:
  const Service& svc_;
};

std::optional<spdlog::level::level_enum> ParseLogLevel(std::string_view name) {
  using spdlog::level::level_enum;
  for (const auto& [text, level] : {std::pair{"trace", level_enum::trace},
                                    {"debug", level_enum::debug}, {"info", level_enum::info},
                                    {"warn", level_enum::warn}, {"error", level_enum::err}}) {
    if (name == text) return level;
  }
  return std::nullopt;
}

std::string CommonFlags::Name(const std::string& config_name, const std::string& fallback) const {
  if (!name.empty()) return name;
  if (const char* env = std::getenv("DERIVLAB_SERVICE_NAME"); env != nullptr && *env != '\0')
    return env;
  if (!config_name.empty()) return config_name;
  return fallback;
}

int RunMain(const std::string& service_kind, const std::string& description, int argc,
            char** argv, const std::function<int(const CommonFlags&)>& body,
            const std::function<void(CLI::App&)>& extra) {
  CLI::App app{description, "derivlab-" + service_kind};
  CommonFlags flags;
  app.add_option("--config", flags.config, "config file (protobuf text format)")->required();
  app.add_option("--name", flags.name,
                 "service name (default: $DERIVLAB_SERVICE_NAME, else the config's name)");
  app.add_option("--duration", flags.duration_s,
                 "run for this many seconds, then exit (overrides the config's duration_s)")
      ->check(CLI::NonNegativeNumber);
  CLI::Option* log_level_flag = app.add_option(
      "--log-level", flags.log_level,
      "trace, debug, info, warn or error (default: $DERIVLAB_LOG_LEVEL, else info)");
  app.set_version_flag("--version", "derivlab-" + service_kind + " " + kVersion);
  app.footer(
      "Environment: DERIVLAB_DOMAIN (DDS domain id, default 0), CYCLONEDDS_URI (use the\n"
      "loopback profile deploy/cyclonedds/loopback.xml here), DERIVLAB_OUT (output folder),\n"
      "DERIVLAB_LOG_LEVEL (the log level when --log-level is not given).");
  if (extra) extra(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  // The flag wins over the variable; a misspelt level from either is refused here, before the
  // body creates any DDS entity.
  std::string level_source = "--log-level";
  if (log_level_flag->count() == 0) {
    if (const char* env = std::getenv("DERIVLAB_LOG_LEVEL"); env != nullptr && *env != '\0') {
      flags.log_level = env;
      level_source = "DERIVLAB_LOG_LEVEL";
    }
  }
  const std::optional<spdlog::level::level_enum> level = ParseLogLevel(flags.log_level);
  if (!level) {
    std::fprintf(stderr, "error: derivlab-%s: %s \"%s\" is not a log level (%s)\n",
                 service_kind.c_str(), level_source.c_str(), flags.log_level.c_str(),
                 kLogLevels);
    return ExitCode(EndReason::kBadConfig);
  }
  spdlog::set_level(*level);
  try {
    return body(flags);
  } catch (const config::ConfigError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return ExitCode(EndReason::kBadConfig);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: derivlab-%s: %s\n", service_kind.c_str(), e.what());
    return ExitCode(EndReason::kFailed);
  }
}

std::string OutputDir() {
  const char* env = std::getenv("DERIVLAB_OUT");
  std::string dir = (env != nullptr && *env != '\0') ? env : "out";
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  return dir;
}

Service::Service(ServiceOptions options)
    : options_(std::move(options)),
      logger_(MakeLogger(options_.name.empty() ? "service" : options_.name)),
      signals_blocked_(BlockStopSignals()),
      participant_(process::DomainFromEnv(), options_.dds_config_overlay),
      stop_(participant_),
      start_(std::chrono::steady_clock::now()),
      last_health_(start_) {
  if (options_.name.empty()) throw std::invalid_argument("service name is empty");
  if (options_.name.size() > msg::kMaxNameLength)
    throw std::invalid_argument("service name \"" + options_.name + "\" is longer than 31 bytes");
  if (!(options_.health_period_s > 0))
    throw std::invalid_argument("health period " + std::to_string(options_.health_period_s) +
                                " s is not positive");
  health_writer_.emplace(participant_, dds::HealthQos(options_.health_period_s));
  msg::SetName(last_health_sample_.service, options_.name);
  msg::SetName(last_health_sample_.kind, options_.kind);
  msg::SetName(last_health_sample_.version, kVersion);
  metrics_ = std::make_unique<Metrics>(options_.name);
  metrics_->Add(std::make_shared<HealthCollectable>(*this));
  metrics_->Serve(options_.metrics);  // before the signal thread: a throw here leaves none running
  signal_thread_ = std::thread([this] { WatchSignals(); });
  logger_->info("{} {} started: pid {}, DDS domain {}", options_.kind, options_.name, getpid(),
                participant_.domain());
  if (metrics_->port() != 0)
    logger_->info("metrics: http://{}:{}/metrics", options_.metrics.bind, metrics_->port());
}

Service::~Service() {
  quit_watcher_ = true;
  if (signal_thread_.joinable()) signal_thread_.join();
  try {
    health_.state = derivlab_msg_SERVICE_STOPPING;
    watched_gone_ = true;  // the node that owned them was destroyed before this service
    PublishHealth();
    derivlab_msg_ServiceHealth key{};
    msg::SetName(key.service, options_.name);
    health_writer_->WaitForAcks(0.5);
    health_writer_->Unregister(key);
  } catch (...) {
  }
  logger_->info("{} stopped after {:.1f} s", options_.name, uptime_s());
  logger_->flush();
}

void Service::WatchSignals() {
  const sigset_t set = StopSignals();
  int received = 0;
  while (!quit_watcher_) {
    timespec timeout{0, 200 * 1000 * 1000};
    const int sig = sigtimedwait(&set, nullptr, &timeout);
    if (sig < 0) continue;
    ++received;
    if (received == 1) {
      logger_->info("{} received: stopping", sig == SIGINT ? "SIGINT" : "SIGTERM");
      RequestStop();
    } else {
      logger_->warn("second stop signal: exiting at once");
      logger_->flush();
      std::_Exit(128 + sig);
    }
  }
}

void Service::RequestStop() noexcept {
  stop_requested_ = true;
  stop_.Trigger();
}

bool LabIsRecorded() {
  const char* env = std::getenv(kRecordedLabEnv);
  return env != nullptr && std::string_view(env) == "1";
}

bool Service::AwaitTagged(const std::function<bool(double)>& wait, const std::string& what,
                          double timeout_s) {
  if (wait(0.0)) return true;
  logger_->info("{}: waiting up to {} s for the recorder's reader", what, timeout_s);
  const double end = uptime_s() + timeout_s;
  // In slices, so that a stop is noticed within one.
  while (!stop_requested()) {
    const double left = end - uptime_s();
    if (left <= 0) {
      logger_->warn("{}: the recorder's reader did not match within {} s: the recording may "
                    "miss the first samples",
                    what, timeout_s);
      return false;
    }
    if (wait(std::min(left, 0.25))) {
      logger_->info("{}: the recorder's reader matched", what);
      return true;
    }
  }
  return false;
}

void Service::WatchReader(const dds::StatusCounters& counters, bool main, std::string topic) {
  readers_.push_back(&counters);
  reader_topics_.push_back(std::move(topic));
  if (main) main_reader_ = &counters;
}

void Service::WatchWriter(const dds::StatusCounters& counters, bool main, std::string topic) {
  writers_.push_back(&counters);
  writer_topics_.push_back(std::move(topic));
  if (main) main_writer_ = &counters;
}

dds::StatusCallback Service::LogEvents(const std::string& what) {
  auto logger = logger_;
  auto* last = &last_deadline_log_ns_;
  const auto* stopping = &stop_requested_;
  // Once this service stops, its peers stop too (a lab ends all at once): deadlines missed and
  // writers lost then are the stop itself, not a fault. They are still counted in health and
  // logged, at info level, so that a clean stop leaves no warning behind.
  return [logger, what, last, stopping](dds::StatusEvent e, std::uint64_t total) {
    const bool stop = stopping->load();  // once, so that level and wording agree
    const auto level = stop ? spdlog::level::info : spdlog::level::warn;
    const char* suffix = stop ? ", while stopping" : "";
    switch (e) {
      case dds::StatusEvent::kRequestedDeadlineMissed:
      case dds::StatusEvent::kOfferedDeadlineMissed: {
        const std::int64_t now = dds_time();
        std::int64_t prev = last->load();
        if (now - prev < DDS_SECS(1) || !last->compare_exchange_strong(prev, now)) return;
        logger->log(level, "{}: {} (total {}{})", what, dds::ToString(e), total, suffix);
        return;
      }
      case dds::StatusEvent::kMatched:
        logger->debug("{}: {} peers now", what, total);
        return;
      case dds::StatusEvent::kLivelinessRegained:  // good news, whenever it comes
        logger->info("{}: {} (total {})", what, dds::ToString(e), total);
        return;
      default:
        logger->log(level, "{}: {} (total {}{})", what, dds::ToString(e), total, suffix);
    }
  };
}

void Service::PublishHealth() {
  derivlab_msg_ServiceHealth h{};
  msg::SetName(h.service, options_.name);
  msg::SetName(h.kind, options_.kind);
  msg::SetName(h.version, kVersion);
  h.pid = static_cast<int32_t>(getpid());
  h.state = static_cast<derivlab_msg_ServiceState>(health_.state.load());
  h.uptime_s = uptime_s();
  h.samples_in = health_.samples_in;
  h.samples_out = health_.samples_out;
  h.rejected_non_finite = health_.rejected_non_finite;
  h.rejected_duplicate = health_.rejected_duplicate;
  h.rejected_out_of_order = health_.rejected_out_of_order;
  h.rejected_other = health_.rejected_other;
  h.gaps = health_.gaps;
  h.write_timeouts = health_.write_timeouts;
  h.startup_timeouts = health_.startup_timeouts;
  h.variants = health_.variants;
  h.rejected_bad_time = health_.rejected_bad_time;
  h.rejected_out_of_range = health_.rejected_out_of_range;
  h.rejected_unknown_id = health_.rejected_unknown_id;
  std::vector<TopicStatus> topics;
  if (watched_gone_) {
    // The node, and with it the readers and writers watched, is gone (~Service runs after it):
    // their totals are the last ones read.
    std::lock_guard lock(snapshot_mu_);
    const derivlab_msg_ServiceHealth& last = last_health_sample_;
    h.deadline_missed = last.deadline_missed;
    h.deadline_missed_offered = last.deadline_missed_offered;
    h.liveliness_lost = last.liveliness_lost;
    h.liveliness_regained = last.liveliness_regained;
    h.samples_lost = last.samples_lost;
    h.samples_rejected = last.samples_rejected;
    h.matched_readers = last.matched_readers;
    h.matched_writers = last.matched_writers;
    topics = topic_status_;
  }
  for (std::size_t i = 0; !watched_gone_ && i < readers_.size(); ++i) {
    const auto* r = readers_[i];
    TopicStatus t{reader_topics_[i], true, r->deadline_missed, r->liveliness_lost,
                  r->liveliness_regained(), r->samples_lost, r->samples_rejected};
    h.deadline_missed += t.deadline_missed;
    h.liveliness_lost += t.liveliness_lost;
    h.liveliness_regained += t.liveliness_regained;
    h.samples_lost += t.samples_lost;
    h.samples_rejected += t.samples_rejected;
    topics.push_back(std::move(t));
  }
  for (std::size_t i = 0; !watched_gone_ && i < writers_.size(); ++i) {
    TopicStatus t{writer_topics_[i], false, writers_[i]->offered_deadline_missed};
    h.deadline_missed_offered += t.deadline_missed;
    topics.push_back(std::move(t));
  }
  if (!watched_gone_ && main_reader_ != nullptr) h.matched_writers = main_reader_->matched;
  if (!watched_gone_ && main_writer_ != nullptr) h.matched_readers = main_writer_->matched;
  h.pub_time_ns = dds::WallTimeNs();
  {
    std::lock_guard lock(snapshot_mu_);
    last_health_sample_ = h;
    topic_status_ = std::move(topics);
  }
  health_writer_->Write(h);
  last_health_ = std::chrono::steady_clock::now();
}

void HealthCounters::CountRejected(msg::SampleFault fault) noexcept {
  switch (fault) {
    case msg::SampleFault::kNone: return;
    case msg::SampleFault::kNonFinite: ++rejected_non_finite; return;
    case msg::SampleFault::kBadTime: ++rejected_bad_time; return;
    case msg::SampleFault::kOutOfRange: ++rejected_out_of_range; return;
    case msg::SampleFault::kUnknownId: ++rejected_unknown_id; return;
  }
  ++rejected_other;
}

std::uint64_t HealthCounters::rejected_total() const noexcept {
  return rejected_non_finite + rejected_duplicate + rejected_out_of_order + rejected_other +
         rejected_bad_time + rejected_out_of_range + rejected_unknown_id;
}

bool Service::Accept(const msg::SampleCheck& check, std::string_view what) {
  if (check.ok()) return true;
  health_.CountRejected(check.fault);
  const auto n = ++faults_logged_[static_cast<std::size_t>(check.fault) % std::size(faults_logged_)];
  if (n <= 5 || n % 1000 == 0)
    logger_->warn("{} rejected: {} field {} ({} such so far)", what, msg::ToString(check.fault),
                  check.field, n);
  return false;
}

void Service::MaybePublishHealth() {
  const auto now = std::chrono::steady_clock::now();
  if (std::chrono::duration<double>(now - last_health_).count() >= options_.health_period_s)
    PublishHealth();
}

bool Service::Run(dds::WaitSet& ws, double duration_s) {
  ws.AttachStop(stop_);
  if (health_.state == derivlab_msg_SERVICE_STARTING) health_.state = derivlab_msg_SERVICE_RUNNING;
  PublishHealth();
  const bool ended_by_duration = ws.Run(duration_s, options_.health_period_s, [this] { PublishHealth(); });
  PublishHealth();  // the watched totals at the end, while the node that owns them still exists
  return ended_by_duration;
}

double Service::uptime_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

}  // namespace derivlab::service
