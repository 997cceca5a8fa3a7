#pragma once
/// @file
/// `derivlab lab status`: every service of a running lab as its ServiceHealth samples on
/// derivlab/health tell it (alive or lost, state, uptime, counters), as text lines or JSON.

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "derivlab/msg/topics.h"

namespace derivlab::lab {

/// One service heard on derivlab/health.
struct ServiceStatus {
  derivlab_msg_ServiceHealth health{};  ///< its newest valid health sample
  bool alive = false;  ///< health fresh, instance alive and not STOPPING
  std::string lost_why;  ///< when !alive: "no writer", "stopping", "silent for 7.2 s"
  double age_s = 0.0;  ///< seconds since that sample was published (wall clock)
  std::uint64_t rejected_total() const noexcept;
};

/// How to listen.
struct StatusOptions {
  std::uint32_t domain = 0;  ///< DDS domain id
  double wait_s = 3.0;       ///< listen this long (> 0): discovery and a health period or two
  /// A health sample published longer ago than this (s) means the service is lost (> 0).
  double max_age_s = 5.0;
};

/// Joins `options.domain`, reads derivlab/health for `wait_s` seconds and returns every service
/// heard, sorted by name. Throws dds::DdsError when DDS fails, std::invalid_argument for
/// wait_s or max_age_s not > 0.
std::vector<ServiceStatus> ReadLabStatus(const StatusOptions& options);

/// "est-m1  estimator  alive  running  uptime 12.3 s  in 12000 out 12000  rejected 0 ..." (one line).
std::string ToText(const ServiceStatus& s);
/// {"service": ..., "kind": ..., "alive": true, "state": "running", "uptime_s": ..., counters}.
nlohmann::json ToJson(const ServiceStatus& s);

}  // namespace derivlab::lab
