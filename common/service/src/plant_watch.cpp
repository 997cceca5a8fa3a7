#include "derivlab/service/plant_watch.h"

#include <utility>

#include <spdlog/fmt/fmt.h>

#include "derivlab/dds/qos.h"

namespace derivlab::service {

PlantWatch::PlantWatch(Service& svc, std::string plant)
    : plant_(std::move(plant)),
      writer_(svc.participant(), "the plant's measurement writer"),
      events_(svc.participant(), dds::EventQos()) {}

void PlantWatch::Attach(dds::WaitSet& ws, std::function<void()> check) {
  ws.Attach(events_.condition(), check);
  ws.Attach(writer_.condition(), [this, check] {
    writer_.Reset();
    check();
  });
}

std::optional<PlantEnd> PlantWatch::Ended(const dds::StatusCounters& counters) {
  events_.Take([&](const derivlab_msg_LabEvent& e, const dds::SampleInfo& info) {
    if (!info.valid_data || ended_ || msg::GetName(e.source) != plant_) return;
    const char* what = e.kind == derivlab_msg_EVENT_RAIL_HIT ? "rail hit" :
                       e.kind == derivlab_msg_EVENT_FINISHED ? "finished" :
                       e.kind == derivlab_msg_EVENT_ENDED    ? "ended" : nullptr;
    if (what == nullptr) return;
    ended_ = PlantEnd{EndReason::kPeerEnded,
                      fmt::format("the plant {} ended the experiment ({}{}): {}", plant_, what,
                                  e.kind == derivlab_msg_EVENT_ENDED ? fmt::format(", code {}", e.code) : "",
                                  msg::GetName(e.text))};
  });
  if (ended_) return ended_;
  if (std::string lost = writer_.Lost(counters); !lost.empty()) return PlantEnd{EndReason::kPeerLost, std::move(lost)};
  return std::nullopt;
}

}  // namespace derivlab::service
