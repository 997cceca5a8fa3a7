#include "derivlab/lab/lab_status.h"

#include <algorithm>
#include <map>
#include <stdexcept>

#include <fmt/format.h>

#include "derivlab/dds/entity.h"
#include "derivlab/dds/qos.h"
#include "derivlab/dds/topic.h"
#include "derivlab/dds/waitset.h"
#include "derivlab/msg/validate.h"

namespace derivlab::lab {

std::uint64_t ServiceStatus::rejected_total() const noexcept {
  const auto& h = health;
  return h.rejected_non_finite + h.rejected_duplicate + h.rejected_out_of_order +
         h.rejected_other + h.rejected_bad_time + h.rejected_out_of_range + h.rejected_unknown_id;
}

std::vector<ServiceStatus> ReadLabStatus(const StatusOptions& options) {
  if (!(options.wait_s > 0))
    throw std::invalid_argument(fmt::format("wait {} s is not positive", options.wait_s));
  if (!(options.max_age_s > 0))
    throw std::invalid_argument(fmt::format("max age {} s is not positive", options.max_age_s));
  dds::Participant participant(options.domain);
  // The weakest deadline matches every health period; transient-local hands over each
  // service's newest sample at once.
  dds::Reader<derivlab_msg_ServiceHealth> reader(participant, dds::HealthQos(3600.0));
  dds::WaitSet waitset(participant);
  struct Heard {
    derivlab_msg_ServiceHealth health{};
    bool valid = false;
    bool gone = false;
  };
  std::map<std::string, Heard> heard;
  waitset.Attach(reader.condition(), [&] {
    reader.Take([&](const derivlab_msg_ServiceHealth& h, const dds::SampleInfo& info) {
      Heard& entry = heard[std::string(msg::GetName(h.service))];
      if (info.valid_data && msg::Validate(h).ok()) {
        entry.health = h;
        entry.valid = true;
      }
      entry.gone = info.instance_gone();
    });
  });
  const dds_time_t end = dds_time() + dds::ToDuration(options.wait_s);
  for (;;) {
    const double left_s = static_cast<double>(end - dds_time()) * 1e-9;
    if (left_s <= 0) break;
    waitset.WaitOnce(left_s);
  }
  std::vector<ServiceStatus> out;
  const long long now_ns = dds::WallTimeNs();
  for (const auto& [name, e] : heard) {
    if (!e.valid) continue;  // only an instance-state notice or a bad sample: nothing to tell
    ServiceStatus s;
    s.health = e.health;
    s.age_s = static_cast<double>(now_ns - e.health.pub_time_ns) * 1e-9;
    if (e.gone) {
      s.lost_why = "no writer (the process is gone)";
    } else if (e.health.state == derivlab_msg_SERVICE_STOPPING) {
      s.lost_why = "stopping";
    } else if (s.age_s > options.max_age_s) {
      s.lost_why = fmt::format("silent for {:.1f} s", s.age_s);
    }
    s.alive = s.lost_why.empty();
    out.push_back(std::move(s));
  }
  return out;  // std::map order: by name
}

std::string ToText(const ServiceStatus& s) {
  const auto& h = s.health;
  std::string line = fmt::format(
      "{:<16} {:<10} {:<5} {:<9} uptime {:.1f} s  in {} out {}  rejected {} (non-finite {}, "
      "bad time {}, out of range {}, unknown id {}, duplicate {}, out of order {}, other {})  "
      "gaps {}  deadline missed {} (offered {})  liveliness lost {} regained {}  "
      "dds lost {} rejected {}  write timeouts {}  matched readers {} writers {}",
      msg::GetName(h.service), msg::GetName(h.kind), s.alive ? "alive" : "lost",
      msg::ServiceStateName(h.state), h.uptime_s, h.samples_in, h.samples_out, s.rejected_total(),
      h.rejected_non_finite, h.rejected_bad_time, h.rejected_out_of_range, h.rejected_unknown_id,
      h.rejected_duplicate, h.rejected_out_of_order, h.rejected_other, h.gaps, h.deadline_missed,
      h.deadline_missed_offered, h.liveliness_lost, h.liveliness_regained, h.samples_lost,
      h.samples_rejected, h.write_timeouts, h.matched_readers, h.matched_writers);
  if (h.variants > 0) line += fmt::format("  variants {}", h.variants);
  if (!s.alive) line += "  (" + s.lost_why + ")";
  return line;
}

nlohmann::json ToJson(const ServiceStatus& s) {
  const auto& h = s.health;
  return {
      {"service", std::string(msg::GetName(h.service))},
      {"kind", std::string(msg::GetName(h.kind))},
      {"version", std::string(msg::GetName(h.version))},
      {"pid", h.pid},
      {"alive", s.alive},
      {"lost_why", s.lost_why},
      {"state", msg::ServiceStateName(h.state)},
      {"uptime_s", h.uptime_s},
      {"health_age_s", s.age_s},
      {"samples_in", h.samples_in},
      {"samples_out", h.samples_out},
      {"rejected", s.rejected_total()},
      {"rejected_by_reason",
       {{"non_finite", h.rejected_non_finite},
        {"bad_time", h.rejected_bad_time},
        {"out_of_range", h.rejected_out_of_range},
        {"unknown_id", h.rejected_unknown_id},
        {"duplicate", h.rejected_duplicate},
        {"out_of_order", h.rejected_out_of_order},
        {"other", h.rejected_other}}},
      {"gaps", h.gaps},
      {"deadline_missed", h.deadline_missed},
      {"deadline_missed_offered", h.deadline_missed_offered},
      {"liveliness_lost", h.liveliness_lost},
      {"liveliness_regained", h.liveliness_regained},
      {"samples_lost", h.samples_lost},
      {"samples_rejected", h.samples_rejected},
      {"write_timeouts", h.write_timeouts},
      {"startup_timeouts", h.startup_timeouts},
      {"matched_readers", h.matched_readers},
      {"matched_writers", h.matched_writers},
      {"variants", h.variants},
  };
}

}  // namespace derivlab::lab
