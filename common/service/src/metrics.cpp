#include "derivlab/service/metrics.h"

#include <cstdlib>
#include <stdexcept>
#include <utility>

#include <prometheus/exposer.h>

#include "derivlab/config/textproto.h"
#include "metrics.pb.h"

namespace derivlab::service {

MetricsEndpoint MetricsEndpointOf(const std::filesystem::path& file, const config::MetricsConfig& cfg) {
  return MetricsEndpointOf(file, cfg.port(), cfg.bind());
}

MetricsEndpoint MetricsEndpointOf(const std::filesystem::path& file, std::uint32_t port,
                                  const std::string& bind) {
  MetricsEndpoint e;
  if (port > 65535) config::FieldError(file, "metrics.port", port, "is above 65535");
  e.port = static_cast<std::uint16_t>(port);
  if (!bind.empty()) e.bind = bind;
  if (const char* env = std::getenv("DERIVLAB_METRICS_PORT"); env != nullptr && *env != '\0') {
    char* end = nullptr;
    const unsigned long port = std::strtoul(env, &end, 10);
    if (*end != '\0' || port > 65535 || *env == '-')
      throw config::ConfigError(std::string("DERIVLAB_METRICS_PORT \"") + env +
                                "\" is not a port number (0..65535)");
    e.port = static_cast<std::uint16_t>(port);
  }
  if (const char* env = std::getenv("DERIVLAB_METRICS_BIND"); env != nullptr && *env != '\0')
    e.bind = env;
  return e;
}

std::vector<double> LatencyBucketsS() {
  std::vector<double> b;
  for (double v = 1e-5; v < 6.0; v *= 2.5) b.push_back(v);
  return b;
}

Metrics::Metrics(std::string service)
    : service_(std::move(service)), registry_(std::make_shared<prometheus::Registry>()) {}

Metrics::~Metrics() = default;

void Metrics::Serve(const MetricsEndpoint& endpoint) {
  if (!endpoint.enabled() || exposer_) return;
  const std::string host =
      endpoint.bind.find(':') != std::string::npos ? "[" + endpoint.bind + "]" : endpoint.bind;
  const std::string address = host + ":" + std::to_string(endpoint.port);
  try {
    exposer_ = std::make_unique<prometheus::Exposer>(address, 2);
  } catch (const std::exception& e) {
    throw std::runtime_error("metrics endpoint " + address + ": cannot listen (" + e.what() + ")");
  }
  exposer_->RegisterCollectable(registry_);
  for (const auto& c : extra_) exposer_->RegisterCollectable(c);
  const auto ports = exposer_->GetListeningPorts();
  port_ = ports.empty() ? endpoint.port : ports.front();
}

prometheus::Counter& Metrics::Counter(const std::string& name, const std::string& help,
                                      const std::map<std::string, std::string>& labels) {
  auto& family = prometheus::BuildCounter().Name(name).Help(help).Register(*registry_);
  prometheus::Labels all(labels.begin(), labels.end());
  all["service"] = service_;
  return family.Add(all);
}

prometheus::Histogram& Metrics::Histogram(const std::string& name, const std::string& help,
                                          const std::map<std::string, std::string>& labels,
                                          const std::vector<double>& buckets) {
  auto& family = prometheus::BuildHistogram().Name(name).Help(help).Register(*registry_);
  prometheus::Labels all(labels.begin(), labels.end());
  all["service"] = service_;
  return family.Add(all, buckets);
}

void Metrics::Add(std::shared_ptr<prometheus::Collectable> collectable) {
  if (exposer_) exposer_->RegisterCollectable(collectable);
  extra_.push_back(std::move(collectable));
}

}  // namespace derivlab::service
