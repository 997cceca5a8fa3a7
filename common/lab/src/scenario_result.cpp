#include "scenario_result.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "derivlab/pendulum/diagnosis.h"
#include "derivlab/pendulum/score.h"
#include "derivlab/service/end_reason.h"
#include "scenario_names.h"

namespace derivlab::lab {
namespace {

namespace pd = derivlab::pendulum;

/// The plant time of step k (s).
double StepTime(std::uint64_t k) { return static_cast<double>(k) * kTs + kTimeOffset; }

/// The traces of the contiguous run of observed steps; returns the last commanded mode (-1:
/// none).
int FillTraces(const pd::LabDesigns& designs, const std::vector<StepData>& steps, std::size_t n,
               pd::ScenarioResult& r) {
  int final_mode = -1;
  r.cart_min_m = r.cart_max_m = n > 0 ? steps[0].x : 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const StepData& s = steps[k];
    const double t = StepTime(k);
    pd::AppendTrace(r, {t, s.x, s.phi, s.x_m, s.phi_m, s.u, s.alpha, PhaseOfMode(s.mode)}, designs);
    r.alpha_hat[0].push_back(s.fig_pdd);
    r.alpha_hat[1].push_back(s.diag_pdd);
    if (s.cmd) final_mode = s.mode;
    r.cart_min_m = std::min(r.cart_min_m, s.x);
    r.cart_max_m = std::max(r.cart_max_m, s.x);
  }
  r.final_angle_rad = n > 0 ? pd::WrapAngle(steps[n - 1].phi) : 0.0;
  return final_mode;
}

/// Feeds `diag` with the joined steps below `n` whose estimates are all finite, as the
/// diagnosis service does.
void FeedDiagnosis(const std::vector<DiagnosisStep>& joined, std::size_t n, pd::SideStepDiagnosis& diag) {
  for (const DiagnosisStep& s : joined) {
    if (s.seq >= n) break;
    if (std::isfinite(s.xd) && std::isfinite(s.pd) && std::isfinite(s.pdd)) {
      diag.Add(StepTime(s.seq), s.x_m, s.phi_m, s.xd, s.pd, s.pdd);
    }
  }
}

/// The decision is the diagnosis process's (the controller acted on it); the statistics are
/// this process's recomputation from the same estimates, for the report's table.
void ApplyServiceReport(const derivlab_msg_FaultReport& report, const pd::FaultReport& local,
                        DistributedResult& out) {
  pd::ScenarioResult& r = out.result;
  out.have_report = true;
  pd::FaultReport& sr = out.service_report;
  sr.valid = true;
  sr.kind = KindOf(report.kind);
  sr.estimate = report.kind == derivlab_msg_FAULT_NONE ? 0.0 : report.estimate;
  sr.decided_at_s = report.decision_t_s;
  r.report.valid = true;
  r.report.kind = sr.kind;
  r.report.estimate = sr.estimate;
  r.report.decided_at_s = sr.decided_at_s;
  r.report.reason = std::string("derivlab-diagnosis: ") + pd::ToString(sr.kind) +
                    (local.valid && local.kind == sr.kind ? "; the recomputation here from the same estimates agrees"
                                                          : std::string("; the recomputation here says ") +
                                                                (local.valid ? pd::ToString(local.kind) : "undecided") +
                                                                " (" + local.reason + ")");
  r.report_received = true;
}

/// The events of `source` that `keep` accepts, in their order, each as "<source>: <text>".
template <class Keep>
void AppendEvents(const std::vector<HeardEvent>& heard, const std::string& source, Keep keep,
                  std::vector<std::string>& events) {
  std::vector<const HeardEvent*> of;
  for (const auto& e : heard) {
    if (e.source == source && keep(e.kind)) of.push_back(&e);
  }
  std::stable_sort(of.begin(), of.end(), [](const auto* a, const auto* b) { return a->seq < b->seq; });
  for (const auto* e : of) events.push_back(source + ": " + e->text);
}

/// The controller's timeline (phases, the fault report it acted on, backup switch, safe stop,
/// its finish; not the steps it skipped, nor its EVENT_ENDED: the exit code says that), then
/// the plant's rail hit.
void CollectEvents(const std::vector<HeardEvent>& heard, pd::ScenarioResult& r) {
  AppendEvents(heard, "controller", [](auto kind) {
    return kind != derivlab_msg_EVENT_ESTIMATES_SKIPPED && kind != derivlab_msg_EVENT_ENDED;
  }, r.events);
  const std::size_t before = r.events.size();
  AppendEvents(heard, "plant", [](auto kind) { return kind == derivlab_msg_EVENT_RAIL_HIT; }, r.events);
  r.rail_hit = r.events.size() > before;
}

const ServiceOutcome* FindOutcome(const DistributedResult& out, const std::string& name) {
  for (const auto& s : out.services) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

/// Why the run failed before its angle counts; "" when it did not.
std::string FailureOf(const DistributedResult& out, double t_end) {
  const pd::ScenarioResult& r = out.result;
  const ServiceOutcome* ctrl = FindOutcome(out, "controller");
  const double t_last = r.t_s.empty() ? -2.0 : r.t_s.back();
  std::ostringstream why;
  if (!out.failed_service.empty()) {
    why << "failure: " << out.failed_service;
  } else if (r.rail_hit) {
    why << "failure: the cart hit the rail";
  } else if (ctrl == nullptr || ctrl->exit_code == service::ExitCode(service::EndReason::kFailed)) {
    why << "failure: the controller ended in hold/safe stop (exit " << (ctrl ? ctrl->exit_code : -1)
        << ", see controller.log)";
  } else if (ctrl->exit_code != 0) {
    why << "failure: the controller ended: " << service::EndReasonName(ctrl->exit_code) << " (exit "
        << ctrl->exit_code << ", see controller.log)";
  } else if (t_last < t_end - 1e-6 - kTs) {
    why << "failure: stopped early at t = " << t_last << " s";
  }
  return why.str();
}

}  // namespace

void FillMonitored(const ScenarioListener& heard, DistributedResult& out) {
  bool final_heard = false;
  std::uint64_t report = 0;
  for (const auto& [id, v] : heard.summaries()) {  // a map: sorted by id
    MonitoredVariant m;
    m.id = id;
    m.channel = std::string(msg::GetName(v.channel));
    m.deriv = v.deriv;
    m.order = v.order;
    m.window_s = v.window_s;
    m.delay_measured_s = v.delay_measured_s;
    m.delay_predicted_s = v.delay_predicted_s;
    m.rmse = v.rmse;
    m.noise_std_measured = v.noise_std_measured;
    m.received = v.received;
    out.monitored.push_back(std::move(m));
    final_heard = final_heard || v.final_summary;
    report = std::max<std::uint64_t>(report, v.seq);
  }
  if (out.monitored.empty()) {
    const ServiceOutcome* monitor = FindOutcome(out, "monitor");
    out.monitor_note = std::string("no monitor table: derivlab-monitor published no summary on ") +
                       dds::TopicTraits<derivlab_msg_VariantSummary>::kName +
                       (monitor != nullptr && !monitor->description.empty() ? " (" + monitor->description + ")" : "");
  } else if (!final_heard) {
    out.monitor_note = "derivlab-monitor's final summaries did not arrive: the table holds its report " +
                       std::to_string(report) + ", taken while it ran";
  }
}

void BuildResult(const DistributedSpec& spec, const pd::LabDesigns& designs, const ScenarioListener& heard,
                 DistributedResult& out) {
  pd::ScenarioResult& r = out.result;
  const pd::PendulumParams params;
  pd::DiagnosisConfig dcfg;
  pd::SideStepDiagnosis diag(params, designs.side_step, pd::SensorSpec{}, dcfg);
  r.diagnosis = dcfg;
  r.figure_windows_s = {0.08, 0.16};
  r.alpha_hat.assign(2, {});
  r.side_step_summary = designs.side_step.report().Summary("side-step");
  r.swing_up_summary = designs.swing_up.report().Summary("swing-up");
  r.velocity_source = "vel-x/vel-phi (M = " + std::to_string(spec.velocity_order) + ", T = " +
                      Num(spec.velocity_window_s) + " s)";
  const auto& steps = heard.steps();
  std::size_t n = 0;
  while (n < steps.size() && steps[n].truth) ++n;  // the contiguous run of observed steps
  out.timing = heard.timing();
  out.steps = n;
  const int final_mode = FillTraces(designs, steps, n, r);
  FeedDiagnosis(heard.diagnosis_steps(), n, diag);
  r.residuals = diag.Residuals();
  const pd::FaultReport local = diag.Decide();
  r.report = local;
  if (heard.report()) {
    ApplyServiceReport(*heard.report(), local, out);
  } else {
    r.report.reason = "no fault report from derivlab-diagnosis; recomputation here: " + local.reason;
  }
  CollectEvents(heard.events(), r);
  r.final_phase = PhaseOfMode(final_mode);
  const double x_ref = designs.swing_up.X(designs.swing_up.end_s());
  pd::ScoreRun(spec.scenario, designs, x_ref, FailureOf(out, pd::ScenarioEnd_s(spec.scenario, designs)), r);
}

}  // namespace derivlab::lab
