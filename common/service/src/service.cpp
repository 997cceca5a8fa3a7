#include "derivlab/service/service.h"

#include <signal.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <utility>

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
  signal_thread_ = std::thread([this] { WatchSignals(); });
  logger_->info("{} {} started: pid {}, DDS domain {}", options_.kind, options_.name, getpid(),
                participant_.domain());
}

Service::~Service() {
  quit_watcher_ = true;
  if (signal_thread_.joinable()) signal_thread_.join();
  try {
    health_.state = derivlab_msg_SERVICE_STOPPING;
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

void Service::WatchReader(const dds::StatusCounters& counters, bool main) {
  readers_.push_back(&counters);
  if (main) main_reader_ = &counters;
}

void Service::WatchWriter(const dds::StatusCounters& counters, bool main) {
  writers_.push_back(&counters);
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
  for (const auto* r : readers_) {
    h.deadline_missed += r->deadline_missed;
    h.liveliness_lost += r->liveliness_lost;
    h.liveliness_regained += r->liveliness_regained();
    h.samples_lost += r->samples_lost;
    h.samples_rejected += r->samples_rejected;
  }
  for (const auto* w : writers_) h.deadline_missed_offered += w->offered_deadline_missed;
  if (main_reader_ != nullptr) h.matched_writers = main_reader_->matched;
  if (main_writer_ != nullptr) h.matched_readers = main_writer_->matched;
  h.pub_time_ns = dds::WallTimeNs();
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
  return ws.Run(duration_s, options_.health_period_s, [this] { PublishHealth(); });
}

double Service::uptime_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

}  // namespace derivlab::service
