#pragma once
/// @file
/// The Prometheus /metrics endpoint every derivlab service shares (prometheus-cpp's registry and
/// its civetweb HTTP exposer, text exposition format). One registry per process; every metric
/// is named derivlab_* and carries the label `service`, plus `topic`, `reason`, `variant`,
/// `hop` where they apply. The Service (service.h) owns one and publishes its health counters
/// through it; nodes add their own counters and histograms with Counter() and Histogram().

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <prometheus/collectable.h>
#include <prometheus/counter.h>
#include <prometheus/histogram.h>
#include <prometheus/registry.h>

namespace prometheus {
class Exposer;
}

namespace derivlab::config {
class MetricsConfig;
}

namespace derivlab::service {

/// Where a service serves GET /metrics.
struct MetricsEndpoint {
  std::uint16_t port = 0;          ///< TCP port; 0 = no endpoint
  std::string bind = "127.0.0.1";  ///< address to listen on
  bool enabled() const noexcept { return port != 0; }
};

/// The endpoint a config's `metrics` field (metrics.proto) asks for, overridden by
/// $DERIVLAB_METRICS_PORT and $DERIVLAB_METRICS_BIND when set (`lab up --metrics`). Throws
/// config::ConfigError naming `file` (or the variable), the field and the value for a port above
/// 65535, a port variable that is not a number in 0..65535, or an empty bind address.
MetricsEndpoint MetricsEndpointOf(const std::filesystem::path& file, const config::MetricsConfig& cfg);
/// The same from the field's values (`port` = metrics.port, `bind` = metrics.bind).
MetricsEndpoint MetricsEndpointOf(const std::filesystem::path& file, std::uint32_t port,
                                  const std::string& bind);

/// Histogram buckets (s) for latencies and compute costs: 10 us .. ~5 s, factor 2.5.
std::vector<double> LatencyBucketsS();

/// A process's metric registry and, when enabled, its HTTP endpoint. Thread-safe: metrics may
/// be updated from any thread while the endpoint serves a scrape.
class Metrics {
 public:
  /// A registry whose metrics all carry service=`service`. Serves nothing until Serve().
  explicit Metrics(std::string service);
  ~Metrics();
  Metrics(const Metrics&) = delete;
  Metrics& operator=(const Metrics&) = delete;

  /// Starts serving GET /metrics on `endpoint` (no-op when !enabled()). Throws
  /// std::runtime_error naming the address when it cannot listen (port taken, bad address).
  void Serve(const MetricsEndpoint& endpoint);
  /// The port served on (0 = none).
  int port() const noexcept { return port_; }

  /// The counter `name` (derivlab_..._total) with labels service + `labels`; created on first
  /// use, the same object afterwards. Cache the reference in hot paths.
  prometheus::Counter& Counter(const std::string& name, const std::string& help,
                               const std::map<std::string, std::string>& labels = {});
  /// The histogram `name` (derivlab_..._seconds) with `buckets`, labels service + `labels`.
  prometheus::Histogram& Histogram(const std::string& name, const std::string& help,
                                   const std::map<std::string, std::string>& labels,
                                   const std::vector<double>& buckets = LatencyBucketsS());
  /// Adds a collectable read at each scrape (e.g. counters kept elsewhere). Kept alive here.
  void Add(std::shared_ptr<prometheus::Collectable> collectable);

 private:
  std::string service_;
  std::shared_ptr<prometheus::Registry> registry_;
  std::vector<std::shared_ptr<prometheus::Collectable>> extra_;
  std::unique_ptr<prometheus::Exposer> exposer_;
  int port_ = 0;
};

}  // namespace derivlab::service
