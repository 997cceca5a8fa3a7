#pragma once
/// @file
/// The container healthcheck of a derivlab service: is the service publishing fresh health
/// samples in the state "running"? Used by docker/docker-compose.yaml's healthchecks through
/// `derivlab-health`, and usable against any running lab.

#include <string>

namespace derivlab::health {

/// What a health check found.
struct HealthCheckResult {
  bool healthy = false;  ///< a fresh sample with state RUNNING arrived in time
  std::string message;   ///< one line: the service's state and counters, or why it is unhealthy
};

/// What to check.
struct HealthCheckOptions {
  std::string service;       ///< service name, the key of its ServiceHealth samples
  double timeout_s = 5.0;    ///< how long to wait for a fresh sample (> 0)
  double max_age_s = 5.0;    ///< a sample published longer ago than this is stale (> 0)
};

/// Joins the DDS domain of $DERIVLAB_DOMAIN, reads topic derivlab/health and waits up to
/// `timeout_s` for a sample of `service` published within the last `max_age_s` seconds
/// (wall clock) whose state is RUNNING. A service that is starting, degraded, stopping, gone
/// (instance not alive) or silent is unhealthy. Throws dds::DdsError when DDS itself fails and
/// std::invalid_argument for bad options or a bad DERIVLAB_DOMAIN.
HealthCheckResult CheckHealth(const HealthCheckOptions& options);

}  // namespace derivlab::health
