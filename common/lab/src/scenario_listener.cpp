#include "scenario_listener.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "derivlab/dds/qos.h"
#include "derivlab/msg/channels.h"
#include "scenario_names.h"

namespace derivlab::lab {
namespace {

// As derivlab-diagnosis joins (services/diagnosis): x, phi with x' of diag-x and phi', phi''
// of diag-phi; a step needs both; the join starts at the first step heard.
StepJoinerConfig DiagnosisJoin() {
  StepJoinerConfig c;
  c.channels = {"x", "phi"};
  c.variant_sets = {{"diag-x", "diag-phi"}};
  c.start_at_first_sample = true;
  return c;
}

}  // namespace

ScenarioListener::ScenarioListener(int domain, Say say)
    : say_(std::move(say)),
      participant_(static_cast<dds_domainid_t>(domain)),
      meas_(participant_, dds::SensorStreamQos(kTs, dds::Delivery::kLossless)),
      truth_(participant_, dds::SensorStreamQos(kTs, dds::Delivery::kLossless)),
      matched_(participant_),
      est_(participant_, dds::EstimateQos(kTs, dds::Delivery::kLossless), dds::TopicTraits<derivlab_msg_Estimate>::kName,
           dds::AlsoOnMatched({}, [this] { matched_.Trigger(); })),
      commands_(participant_, dds::CommandQos(10.0), dds::TopicTraits<derivlab_msg_ControlCommand>::kName,
                dds::AlsoOnMatched({}, [this] { matched_.Trigger(); })),
      reports_(participant_, dds::ControlQos(), dds::TopicTraits<derivlab_msg_FaultReport>::kName,
               dds::AlsoOnMatched({}, [this] { matched_.Trigger(); })),
      lab_events_(participant_, dds::EventQos()),
      variant_summaries_(participant_, dds::SummaryQos()),
      timing_stats_(participant_, dds::EventQos()),
      ws_(participant_),
      joiner_(DiagnosisJoin()),
      diag_x_(joiner_.VariantIndex("diag-x")),
      diag_phi_(joiner_.VariantIndex("diag-phi")) {
  ws_.Attach(matched_.get(), [this] {
    matched_.Reset();
    ++taken_;  // a wake-up the caller acts on (Unmatched() changed)
  });
  ws_.Attach(meas_.condition(), [this] { OnMeasurements(); });
  ws_.Attach(truth_.condition(), [this] { OnTruth(); });
  ws_.Attach(est_.condition(), [this] { OnEstimates(); });
  ws_.Attach(commands_.condition(), [this] { OnCommands(); });
  ws_.Attach(reports_.condition(), [this] { OnReports(); });
  ws_.Attach(lab_events_.condition(), [this] { OnEvents(); });
  ws_.Attach(variant_summaries_.condition(), [this] { OnSummaries(); });
  ws_.Attach(timing_stats_.condition(), [this] { OnTiming(); });
}

int ScenarioListener::Wait(double timeout_s) {
  taken_ = 0;
  ws_.WaitOnce(timeout_s);
  return taken_;
}

void ScenarioListener::Drain(double duration_s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(duration_s);
  for (auto now = std::chrono::steady_clock::now(); now < end; now = std::chrono::steady_clock::now()) {
    Wait(std::chrono::duration<double>(end - now).count());
  }
}

std::string ScenarioListener::Unmatched(std::uint32_t estimators) const {
  if (commands_.matched() >= 1 && est_.matched() >= estimators && reports_.matched() >= 1) return "";
  return "commands " + std::to_string(commands_.matched()) + "/1, estimators " + std::to_string(est_.matched()) +
         "/" + std::to_string(estimators) + ", diagnosis " + std::to_string(reports_.matched()) + "/1";
}

bool ScenarioListener::Finished(const std::string& source) const {
  return std::any_of(events_.begin(), events_.end(), [&](const HeardEvent& e) {
    return e.source == source && e.kind == derivlab_msg_EVENT_FINISHED;
  });
}

StepData& ScenarioListener::At(std::uint64_t k) {
  if (k >= steps_.size()) steps_.resize(k + 1);
  return steps_[k];
}

void ScenarioListener::OnMeasurements() {
  taken_ += meas_.Take([&](const derivlab_msg_Measurement& m, const dds::SampleInfo& i) {
    if (!i.valid_data) return;
    StepData& s = At(m.seq);
    s.meas = true;
    for (int c = 0; c < m.count && c < derivlab_msg_MAX_CHANNELS; ++c) {
      const auto name = msg::GetName(m.channels[c].name);
      if (name == "x") s.x_m = m.channels[c].value;
      if (name == "phi") s.phi_m = m.channels[c].value;
    }
    joiner_.AddMeasurement(m.seq, m.t_s, msg::ChannelValues(m));
  });
  FlushJoined();
}

void ScenarioListener::OnTruth() {
  taken_ += truth_.Take([&](const derivlab_msg_GroundTruth& g, const dds::SampleInfo& i) {
    if (!i.valid_data) return;
    StepData& s = At(g.seq);
    s.truth = true;
    last_truth_ = std::max(last_truth_, g.seq);
    for (int c = 0; c < g.count && c < derivlab_msg_MAX_CHANNELS; ++c) {
      const auto name = msg::GetName(g.channels[c].name);
      const auto& ch = g.channels[c];
      if (name == "x" && ch.count >= 1) s.x = ch.d[0];
      if (name == "phi" && ch.count >= 1) s.phi = ch.d[0];
      if (name == "phi" && ch.count >= 3) s.alpha = ch.d[2];
    }
  });
}

void ScenarioListener::OnEstimates() {
  taken_ += est_.Take([&](const derivlab_msg_Estimate& e, const dds::SampleInfo& i) {
    if (!i.valid_data) return;
    const bool ok = e.status == derivlab_msg_ESTIMATE_READY || e.status == derivlab_msg_ESTIMATE_DEGRADED;
    const auto id = msg::GetName(e.variant_id);
    if (id == "diag-x" || id == "diag-phi") {
      const std::size_t n = ok ? std::min<std::size_t>(e.order + 1u, std::size(e.d)) : 0;
      joiner_.AddEstimate(id, e.source_seq, std::span<const double>(e.d, n), ok);
    }
    if (!ok) return;
    if (id == "diag-phi") At(e.source_seq).diag_pdd = e.d[2];
    if (id == "fig4-phi") At(e.source_seq).fig_pdd = e.d[2];
  });
  FlushJoined();
}

void ScenarioListener::FlushJoined() {
  for (auto s = joiner_.Next(); s; s = joiner_.Next()) {
    const JoinedEstimate* x = s->estimate(diag_x_);
    const JoinedEstimate* phi = s->estimate(diag_phi_);
    diagnosis_steps_.push_back({s->seq, s->values[0], s->values[1], x->D(1), phi->D(1), phi->D(2)});
  }
}

void ScenarioListener::OnCommands() {
  taken_ += commands_.Take([&](const derivlab_msg_ControlCommand& c, const dds::SampleInfo& i) {
    if (!i.valid_data) return;
    StepData& s = At(c.step);
    s.cmd = true;
    s.u = c.u;
    s.mode = c.mode;
    if (c.mode != last_mode_) {
      say_("t = " + Num(std::round((c.step * kTs + kTimeOffset) * 1000) / 1000) + " s: phase " + ModeName(c.mode));
      last_mode_ = c.mode;
    }
  });
}

void ScenarioListener::OnReports() {
  reports_.Take([&](const derivlab_msg_FaultReport& f, const dds::SampleInfo& i) {
    if (!i.valid_data || report_) return;
    report_ = f;
    say_("fault report from " + std::string(msg::GetName(f.source)) + ": " + pendulum::ToString(KindOf(f.kind)) +
         (f.kind != derivlab_msg_FAULT_NONE ? " " + Num(f.estimate) : std::string()) + " (decided at t = " +
         Num(f.decision_t_s) + " s)");
  });
}

void ScenarioListener::OnEvents() {
  taken_ += lab_events_.Take([&](const derivlab_msg_LabEvent& e, const dds::SampleInfo& i) {
    if (!i.valid_data) return;
    events_.push_back(FromMsg(e));
  });
}

void ScenarioListener::OnSummaries() {
  taken_ += variant_summaries_.Take([&](const derivlab_msg_VariantSummary& v, const dds::SampleInfo& i) {
    if (!i.valid_data) return;
    const auto [it, first] = summaries_.try_emplace(std::string(msg::GetName(v.variant_id)), v);
    if (!first && v.seq >= it->second.seq) it->second = v;
  });
}

void ScenarioListener::OnTiming() {
  taken_ += timing_stats_.Take([&](const derivlab_msg_TimingStats& t, const dds::SampleInfo& i) {
    if (!i.valid_data) return;
    monitor::TimingFigures f;
    f.source = msg::GetName(t.source);
    f.quantity = msg::GetName(t.quantity);
    f.unit = msg::GetName(t.unit);
    f.count = t.count;
    f.p50 = t.p50;
    f.p90 = t.p90;
    f.p99 = t.p99;
    f.p999 = t.p999;
    f.max = t.max;
    f.steps = {t.steps_own, t.steps_planned, t.steps_held, t.steps_zero};
    timing_.push_back(std::move(f));
  });
}

}  // namespace derivlab::lab
