#include "derivlab/lab/event_watch.h"

#include <cmath>

#include "derivlab/dds/qos.h"
#include "derivlab/text/number.h"
#include "scenario_names.h"

namespace derivlab::lab {

HeardEvent FromMsg(const derivlab_msg_LabEvent& e) {
  HeardEvent h;
  h.source = std::string(msg::GetName(e.source));
  h.seq = e.seq;
  h.kind = e.kind;
  h.t_s = e.t_s;
  h.step = e.step;
  h.mode = e.mode;
  h.fault = e.fault;
  h.value = e.value;
  h.code = e.code;
  h.text = std::string(msg::GetName(e.text));
  h.pub_time_ns = e.pub_time_ns;
  return h;
}

const char* EventKindName(derivlab_msg_LabEventKind kind) {
  switch (kind) {
    case derivlab_msg_EVENT_PHASE: return "phase";
    case derivlab_msg_EVENT_FAULT_REPORT: return "fault_report";
    case derivlab_msg_EVENT_BACKUP_SWITCH: return "backup_switch";
    case derivlab_msg_EVENT_SAFE_STOP: return "safe_stop";
    case derivlab_msg_EVENT_RAIL_HIT: return "rail_hit";
    case derivlab_msg_EVENT_ESTIMATES_SKIPPED: return "estimates_skipped";
    case derivlab_msg_EVENT_FINISHED: return "finished";
    case derivlab_msg_EVENT_ENDED: return "ended";
    case derivlab_msg_EVENT_REFERENCE: return "reference";
  }
  return "unknown";
}

namespace {
nlohmann::json Finite(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }
}  // namespace

nlohmann::json ToJson(const HeardEvent& e) {
  nlohmann::json j{{"source", e.source}, {"seq", e.seq}, {"kind", EventKindName(e.kind)},
                   {"t_s", Finite(e.t_s)}, {"text", e.text}};
  switch (e.kind) {
    case derivlab_msg_EVENT_PHASE:
      j["step"] = e.step;
      j["mode"] = ModeName(e.mode);
      break;
    case derivlab_msg_EVENT_FAULT_REPORT:
      j["fault"] = pendulum::ToString(KindOf(e.fault));
      j["value"] = Finite(e.value);
      break;
    case derivlab_msg_EVENT_ESTIMATES_SKIPPED:
      j["step"] = e.step;
      j["value"] = Finite(e.value);
      break;
    case derivlab_msg_EVENT_ENDED: j["code"] = e.code; break;
    default: j["value"] = Finite(e.value); break;
  }
  return j;
}

std::string ToText(const HeardEvent& e) {
  std::string s = e.source + " #" + std::to_string(e.seq) + " " + EventKindName(e.kind);
  if (e.kind == derivlab_msg_EVENT_ENDED) s += " (code " + std::to_string(e.code) + ")";
  if (std::isfinite(e.t_s)) s += " at t = " + text::Num(e.t_s, 6) + " s";
  return s + ": " + e.text;
}

EventWatch::EventWatch(std::uint32_t domain)
    : participant_(static_cast<dds_domainid_t>(domain)), reader_(participant_, dds::EventQos()), ws_(participant_) {
  ws_.Attach(reader_.condition(), [this] {
    reader_.Take([this](const derivlab_msg_LabEvent& e, const dds::SampleInfo& info) {
      if (info.valid_data) fresh_.push_back(FromMsg(e));
    });
  });
}

std::vector<HeardEvent> EventWatch::Wait(double timeout_s) {
  fresh_.clear();
  ws_.WaitOnce(timeout_s);
  events_.insert(events_.end(), fresh_.begin(), fresh_.end());
  return std::move(fresh_);
}

const HeardEvent* EventWatch::Ended(const std::string& source) const {
  for (const HeardEvent& e : events_) {
    if (e.source == source && e.kind == derivlab_msg_EVENT_ENDED) return &e;
  }
  return nullptr;
}

}  // namespace derivlab::lab
