#pragma once
/// @file
/// The skeleton every derivlab service (derivlab-plant, derivlab-estimator, ...) shares, so each
/// main.cpp is a dozen lines:
///
///     int main(int argc, char** argv) {
///       return derivlab::service::RunMain("estimator", argc, argv, [](auto& flags) {
///         auto cfg = LoadEstimatorConfig(flags.config);          // throws ConfigError
///         derivlab::service::Service svc({flags.Name(cfg.name, "estimator"), "estimator"});
///         EstimatorNode node(svc, cfg);
///         return node.Run(flags.Duration(cfg.duration_s));
///       });
///     }
///
/// Service: an spdlog logger named after the service; SIGINT/SIGTERM (watched by a thread)
/// trigger a guard condition that ends the waitset loop; ServiceHealth is published every
/// health period with the node's counters and the DDS status counters of its readers/writers.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "derivlab/dds/qos.h"
#include "derivlab/dds/topic.h"
#include "derivlab/dds/waitset.h"
#include "derivlab/msg/topics.h"
#include "derivlab/msg/validate.h"
#include "derivlab/service/metrics.h"

namespace derivlab::service {

/// The flags every service takes.
struct CommonFlags {
  std::string config;      ///< --config FILE (required)
  std::string name;        ///< --name NAME, overrides the config's name
  double duration_s = -1;  ///< --duration S, overrides the config's duration (< 0: not given)
  /// --log-level trace|debug|info|warn|error, else $DERIVLAB_LOG_LEVEL, else info
  std::string log_level = "info";

  /// Service name: --name, else $DERIVLAB_SERVICE_NAME, else `config_name`, else `fallback`.
  std::string Name(const std::string& config_name, const std::string& fallback) const;
  /// Run duration: --duration when given, else `config_duration_s` (0 = until stopped).
  double Duration(double config_duration_s) const {
    return duration_s >= 0 ? duration_s : config_duration_s;
  }
};

/// The log levels a service accepts, as its error message lists them.
inline constexpr const char* kLogLevels = "trace, debug, info, warn or error";

/// The spdlog level named `name` (one of kLogLevels); nullopt for any other text, where
/// spdlog::level::from_str would silently answer "off".
std::optional<spdlog::level::level_enum> ParseLogLevel(std::string_view name);

/// Parses the common flags (plus `extra` ones the service adds) and runs `body`, catching
/// everything at the top: a config error prints "error: <message>" and returns
/// ExitCode(EndReason::kBadConfig) (2), any other exception "error: <what>" and returns
/// ExitCode(EndReason::kFailed) (1) (end_reason.h). The log level is --log-level, else
/// $DERIVLAB_LOG_LEVEL, else info; a value from either that is not in kLogLevels prints an error
/// naming the flag or the variable and the value, and returns ExitCode(EndReason::kBadConfig)
/// without running `body` (so before any DDS entity exists). `--help` prints the usage and returns 0;
/// `--version` prints "derivlab-<service_kind> <version>" and returns 0.
/// `description` is the first line of --help.
int RunMain(const std::string& service_kind, const std::string& description, int argc,
            char** argv, const std::function<int(const CommonFlags&)>& body,
            const std::function<void(CLI::App&)>& extra = {});

/// The lab output folder: $DERIVLAB_OUT, else "out" (created when missing).
std::string OutputDir();

/// Set to "1" by `derivlab lab up --record` (and `derivlab scenario --record`) for every
/// process of the lab: a recorder runs, and the streams' writers wait for it before their first
/// sample (Service::AwaitRecorder).
inline constexpr const char* kRecordedLabEnv = "DERIVLAB_RECORDED_LAB";
/// True when kRecordedLabEnv is "1".
bool LabIsRecorded();

/// Counters a node updates from any thread; published in ServiceHealth.
struct HealthCounters {
  std::atomic<std::uint64_t> samples_in{0};
  std::atomic<std::uint64_t> samples_out{0};
  std::atomic<std::uint64_t> rejected_non_finite{0};
  std::atomic<std::uint64_t> rejected_duplicate{0};
  std::atomic<std::uint64_t> rejected_out_of_order{0};
  std::atomic<std::uint64_t> rejected_other{0};
  std::atomic<std::uint64_t> rejected_bad_time{0};
  std::atomic<std::uint64_t> rejected_out_of_range{0};
  std::atomic<std::uint64_t> rejected_unknown_id{0};
  std::atomic<std::uint64_t> gaps{0};
  std::atomic<std::uint64_t> write_timeouts{0};
  std::atomic<std::uint32_t> startup_timeouts{0};
  std::atomic<std::uint32_t> variants{0};
  std::atomic<int> state{derivlab_msg_SERVICE_STARTING};

  /// Counts one input rejected for `fault` in its counter (kNone: nothing).
  void CountRejected(msg::SampleFault fault) noexcept;
  /// All rejected inputs, whatever the reason.
  std::uint64_t rejected_total() const noexcept;
};

/// What a Service is.
struct ServiceOptions {
  std::string name;               ///< service name: logger name and health key (<= 31 bytes)
  std::string kind;               ///< "plant", "estimator", "monitor", ...
  double health_period_s = 1.0;   ///< seconds between health samples (> 0)
  /// Cyclone configuration fragment added to CYCLONEDDS_URI's for this process, e.g.
  /// dds::kBurstWriterConfig for a service that writes bursts (the estimator).
  std::string dds_config_overlay;
  /// GET /metrics endpoint (metrics.h); off unless its port is set.
  MetricsEndpoint metrics;
};

/// One running service: logger, signal handling, participant, stop guard, health writer.
/// Construct it FIRST in main (before any other DDS entity or thread): it blocks SIGINT and
/// SIGTERM so that only its watcher thread receives them.
class Service {
 public:
  /// Throws dds::DdsError or std::invalid_argument (bad DERIVLAB_DOMAIN, empty name).
  explicit Service(ServiceOptions options);
  /// Publishes a last STOPPING health sample (DDS status totals as last read: the node owning the
  /// watched readers and writers is destroyed first), unregisters, stops the signal thread. Never throws.
  ~Service();
  Service(const Service&) = delete;
  Service& operator=(const Service&) = delete;

  const std::string& name() const noexcept { return options_.name; }
  spdlog::logger& log() const noexcept { return *logger_; }
  const std::shared_ptr<spdlog::logger>& logger() const noexcept { return logger_; }
  dds::Participant& participant() noexcept { return participant_; }
  /// Triggered by SIGINT/SIGTERM or RequestStop(); attach it to waitsets with AttachStop.
  dds::GuardCondition& stop_guard() noexcept { return stop_; }
  bool stop_requested() const noexcept { return stop_requested_.load(); }
  /// Ends Run() (thread-safe).
  void RequestStop() noexcept;

  HealthCounters& health() noexcept { return health_; }
  /// The gate of every reader callback: true when `check` is ok; otherwise counts the sample
  /// in health by its reason and logs it (`what`, e.g. "measurement 12 from chen", the reason
  /// and the field; the first 5 per reason, then every 1000th), and returns false: the caller
  /// drops the sample. Thread-safe.
  bool Accept(const msg::SampleCheck& check, std::string_view what);
  /// Adds a reader's DDS status counters (deadline misses, liveliness, lost/rejected) to the
  /// health totals; `main` makes its matched count the health's matched_writers. `topic` labels
  /// its counters in /metrics.
  void WatchReader(const dds::StatusCounters& counters, bool main = false, std::string topic = "");
  /// Adds a writer's counters (offered deadline misses); `main` -> matched_readers.
  void WatchWriter(const dds::StatusCounters& counters, bool main = false, std::string topic = "");
  /// This process's metric registry (and /metrics endpoint when configured).
  Metrics& metrics() noexcept { return *metrics_; }
  /// A StatusCallback that logs each event of `what` (e.g. "measurement reader") with this
  /// service's logger (deadline misses rate-limited to one line per second): warnings while the
  /// service runs, info once a stop was requested (the lab's peers stop with it).
  dds::StatusCallback LogEvents(const std::string& what);

  /// In a recorded lab (LabIsRecorded), waits up to `timeout_s` until `writer` (`what`, e.g.
  /// "measurement writer") matched the recorder's reader (dds::kRecorderTag), so that the
  /// recording holds the writer's first sample; returns at once in a lab without a recorder.
  /// A stop ends the wait; a timeout is logged as a warning (the recording may then miss the
  /// first samples) and the service goes on. True when it need not or no longer has to wait.
  template <class T>
  bool AwaitRecorder(const dds::Writer<T>& writer, const std::string& what, double timeout_s) {
    if (!LabIsRecorded()) return true;
    return AwaitTagged([&](double s) { return writer.WaitForTaggedReader(dds::kRecorderTag, s); },
                       what, timeout_s);
  }

  /// Publishes one health sample now (loop thread).
  void PublishHealth();
  /// Publishes health when the health period elapsed since the last one (loop thread).
  void MaybePublishHealth();
  /// Runs `ws` (with the stop guard attached by this call) until the stop guard triggers or
  /// `duration_s` (> 0) seconds passed, publishing health every period. Returns true when the
  /// duration ended it.
  bool Run(dds::WaitSet& ws, double duration_s);
  /// Seconds since construction.
  double uptime_s() const;

 private:
  class HealthCollectable;
  /// DDS status totals of one watched reader or writer, as of the last health sample.
  struct TopicStatus {
    std::string topic;
    bool reader = true;
    std::uint64_t deadline_missed = 0;  // requested (reader) or offered (writer)
    std::uint64_t liveliness_lost = 0;
    std::uint64_t liveliness_regained = 0;
    std::uint64_t samples_lost = 0;
    std::uint64_t samples_rejected = 0;
  };
  void WatchSignals();
  bool AwaitTagged(const std::function<bool(double)>& wait, const std::string& what,
                   double timeout_s);

  ServiceOptions options_;
  std::shared_ptr<spdlog::logger> logger_;
  std::atomic<bool> stop_requested_{false};
  std::atomic<bool> quit_watcher_{false};
  bool signals_blocked_;  // initialised (signals blocked) before the participant's threads exist
  std::thread signal_thread_;
  dds::Participant participant_;
  dds::GuardCondition stop_;
  std::optional<dds::Writer<derivlab_msg_ServiceHealth>> health_writer_;
  HealthCounters health_;
  std::vector<const dds::StatusCounters*> readers_;
  std::vector<const dds::StatusCounters*> writers_;
  std::vector<std::string> reader_topics_;
  std::vector<std::string> writer_topics_;
  mutable std::mutex snapshot_mu_;  // guards the two below (loop thread writes, scrapes read)
  derivlab_msg_ServiceHealth last_health_sample_{};
  std::vector<TopicStatus> topic_status_;
  bool watched_gone_ = false;  // ~Service: the watched readers/writers no longer exist
  const dds::StatusCounters* main_reader_ = nullptr;
  const dds::StatusCounters* main_writer_ = nullptr;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_health_;
  std::atomic<std::int64_t> last_deadline_log_ns_{0};
  std::atomic<std::uint64_t> faults_logged_[5] = {};  // per msg::SampleFault
  std::unique_ptr<Metrics> metrics_;  // last: its endpoint stops first
};

}  // namespace derivlab::service
