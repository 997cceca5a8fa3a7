#include "health_check.h"

#include <cmath>
#include <optional>
#include <stdexcept>

#include <fmt/format.h>

#include "derivlab/dds/entity.h"
#include "derivlab/dds/qos.h"
#include "derivlab/dds/topic.h"
#include "derivlab/dds/waitset.h"
#include "derivlab/msg/topics.h"
#include "derivlab/msg/validate.h"

namespace derivlab::health {
namespace {

std::string Describe(const derivlab_msg_ServiceHealth& h, double age_s) {
  return fmt::format(
      "{} ({}): {}, uptime {:.1f} s, samples in {} out {}, rejected {}, deadline misses {}, "
      "liveliness lost {}, health {:.1f} s old",
      msg::GetName(h.service), msg::GetName(h.kind), msg::ServiceStateName(h.state), h.uptime_s,
      h.samples_in, h.samples_out,
      h.rejected_non_finite + h.rejected_duplicate + h.rejected_out_of_order + h.rejected_other +
          h.rejected_bad_time + h.rejected_out_of_range + h.rejected_unknown_id,
      h.deadline_missed, h.liveliness_lost, age_s);
}

}  // namespace

HealthCheckResult CheckHealth(const HealthCheckOptions& options) {
  if (options.service.empty() || options.service.size() > msg::kMaxNameLength) {
    throw std::invalid_argument(
        fmt::format("service name \"{}\" is not 1..{} bytes", options.service,
                    msg::kMaxNameLength));
  }
  if (!(options.timeout_s > 0) || !(options.max_age_s > 0)) {
    throw std::invalid_argument(fmt::format("timeout {} s and max age {} s must be positive",
                                            options.timeout_s, options.max_age_s));
  }
  dds::Participant participant;
  // A very long health period requests the weakest deadline, so the reader matches whatever
  // health period the service publishes with; transient-local gives its newest sample at once.
  dds::Reader<derivlab_msg_ServiceHealth> reader(participant, dds::HealthQos(3600.0));
  dds::WaitSet waitset(participant);

  std::optional<derivlab_msg_ServiceHealth> newest;
  bool gone = false;
  waitset.Attach(reader.condition(), [&] {
    reader.Take([&](const derivlab_msg_ServiceHealth& h, const dds::SampleInfo& info) {
      if (msg::GetName(h.service) != options.service) return;
      if (info.valid_data && msg::Validate(h).ok()) newest = h;  // a bad sample says nothing
      gone = info.instance_gone();
    });
  });

  auto age_s = [](const derivlab_msg_ServiceHealth& h) {
    return static_cast<double>(dds::WallTimeNs() - h.pub_time_ns) * 1e-9;
  };
  const dds_time_t end = dds_time() + dds::ToDuration(options.timeout_s);
  for (;;) {
    if (newest && !gone && newest->state == derivlab_msg_SERVICE_RUNNING &&
        age_s(*newest) <= options.max_age_s) {
      return {true, Describe(*newest, age_s(*newest))};
    }
    const double left_s = static_cast<double>(end - dds_time()) * 1e-9;
    if (left_s <= 0) break;
    waitset.WaitOnce(std::min(left_s, 0.5));
  }

  const dds_domainid_t domain = participant.domain();
  if (!newest) {
    return {false, fmt::format("{}: no health sample in {} s on DDS domain {}", options.service,
                               options.timeout_s, domain)};
  }
  if (gone) {
    return {false, fmt::format("{}: its health instance is not alive (service gone); last: {}",
                               options.service, Describe(*newest, age_s(*newest)))};
  }
  return {false, Describe(*newest, age_s(*newest)) +
                     (newest->state == derivlab_msg_SERVICE_RUNNING
                          ? fmt::format(" (older than {} s)", options.max_age_s)
                          : std::string(" (not running)"))};
}

}  // namespace derivlab::health
