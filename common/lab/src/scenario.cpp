#include "derivlab/lab/scenario.h"

#include <chrono>
#include <cmath>
#include <cstdio>

#include "derivlab/lab/launcher.h"
#include "derivlab/lab/scenario_configs.h"
#include "derivlab/service/end_reason.h"
#include "scenario_listener.h"
#include "scenario_names.h"
#include "scenario_result.h"
#include "scenario_services.h"

namespace derivlab::lab {
namespace {

using Clock = std::chrono::steady_clock;
constexpr double kWakeS = 0.05;        // longest wait for data before the children are checked again
constexpr double kDiscoveryS = 60.0;   // the services must match within this
constexpr double kDrainS = 0.5;        // what is still on its way after the plant ended
constexpr double kLastEventsS = 2.0;   // the controller's last events after it exited

/// One run's progress lines and its shared state.
struct Run {
  const DistributedSpec& spec;
  ScenarioServices services;
  ScenarioListener heard;
  DistributedResult out;

  Run(const DistributedSpec& s, ScenarioListener::Say say) : spec(s), services(s), heard(s.domain, std::move(say)) {}

  void Failed(process::ChildProcess& c, const std::string& when) {
    out.failed_name = c.name();
    out.failed_service = c.name() + when + c.result()->Describe();
  }
};

ScenarioListener::Say SayFor(const DistributedSpec& spec) {
  return [label = spec.label, on = spec.progress](const std::string& line) {
    if (on) std::fprintf(stderr, "[%s] %s\n", label.c_str(), line.c_str());
  };
}

void StartServices(Run& run) {
  const DistributedSpec& spec = run.spec;
  if (!spec.record.empty()) {
    process::ProcessSpec rec = RecorderProcess(spec.record, spec.bin_dir);
    rec.name = kRecorderName;
    run.services.Start(std::move(rec));
  }
  if (spec.monitor) run.services.Start("monitor", "derivlab-monitor", "monitor.textproto");
  run.services.Start("est", "derivlab-estimator", "est.textproto");
  if (spec.backup) run.services.Start("est-backup", "derivlab-estimator", "est-backup.textproto");
  run.services.Start("diagnosis", "derivlab-diagnosis", "diagnosis.textproto");
  run.services.Start("controller", "derivlab-controller", "controller.textproto");
  SayFor(spec)("started " + std::to_string(run.services.size()) + " processes on DDS domain " +
               std::to_string(spec.domain) + " (logs in " + spec.dir.string() + "); waiting for discovery");
}

/// The controller offers its command writer once it matched the estimators: then the plant may
/// start (it waits for every measurement reader and the command writer itself). False when a
/// service ended or discovery timed out (out.failed_service says which).
bool AwaitDiscovery(Run& run) {
  const auto ready_by = Clock::now() + std::chrono::duration<double>(kDiscoveryS);
  const std::uint32_t estimators = run.spec.backup ? 2 : 1;
  for (std::string missing = run.heard.Unmatched(estimators); !missing.empty();
       missing = run.heard.Unmatched(estimators)) {
    if (process::ChildProcess* f = run.services.FirstFailure(true)) {
      run.Failed(*f, " ended during start-up: ");
      return false;
    }
    if (Clock::now() >= ready_by) {
      run.out.failed_service = "start-up: the services did not match within 60 s (" + missing + ")";
      return false;
    }
    run.heard.Wait(kWakeS);  // woken by data and by every change of the matches
  }
  return true;
}

void MaybeKillPrimary(Run& run) {
  const double plant_t = run.heard.last_truth() * kTs;
  if (run.services.killed_primary() || !std::isfinite(run.spec.kill_primary_at_s) ||
      plant_t < run.spec.kill_primary_at_s) {
    return;
  }
  run.services.KillPrimary();
  const std::string pid = std::to_string(run.services.Find("est")->pid());
  SayFor(run.spec)("killed the primary estimator process est (pid " + pid + ") with SIGKILL at plant time " +
                   Num(plant_t) + " s");
  run.out.result.events.push_back("t=" + Num(plant_t + kTimeOffset) +
                                  " SIGKILL to the primary estimator process est (pid " + pid + ")");
}

/// A progress line every second: plant and scenario time, phase, steps per second.
class ProgressLine {
 public:
  void Maybe(const Run& run) {
    const auto now = Clock::now();
    if (now - last_ < std::chrono::seconds(1)) return;
    const double dt = std::chrono::duration<double>(now - last_).count();
    const std::uint64_t k = run.heard.last_truth();
    SayFor(run.spec)("plant t = " + Num(std::round(k * kTs * 100) / 100) + " s (scenario t = " +
                     Num(std::round((k * kTs + kTimeOffset) * 100) / 100) + " s), phase " +
                     ModeName(run.heard.last_mode()) + ", " + std::to_string(static_cast<long>((k - steps_) / dt)) +
                     " steps/s");
    last_ = now;
    steps_ = k;
  }

 private:
  Clock::time_point last_ = Clock::now();
  std::uint64_t steps_ = 0;
};

/// Listens while the plant runs; stops at its end or at the first service that failed.
void SupervisePlant(Run& run) {
  process::ChildProcess* plant = run.services.Find("plant");
  ProgressLine progress;
  for (;;) {
    run.heard.Wait(kWakeS);
    if (!plant->Running()) return;
    if (process::ChildProcess* f = run.services.FirstFailure()) {
      run.Failed(*f, " failed while the plant ran: ");
      return;
    }
    MaybeKillPrimary(run);
    progress.Maybe(run);
  }
}

/// Ends the run: what is still on its way, the services' exits, and the controller's last
/// events (it waits for their acknowledgement before it exits, so they are here once it ended).
void FinishServices(Run& run) {
  run.heard.Drain(kDrainS);
  const process::ChildProcess* plant = run.services.Find("plant");
  const bool failed_early =
      !run.out.failed_service.empty() || (plant != nullptr && plant->result() && plant->result()->exit_code != 0);
  run.services.Finish(failed_early);
  const process::ChildProcess* ctrl = run.services.Find("controller");
  const bool ctrl_finishes = ctrl != nullptr && ctrl->result() && ctrl->result()->term_signal == 0 &&
                             service::IsExperimentEnd(ctrl->result()->exit_code);
  const auto until = Clock::now() + std::chrono::duration<double>(kLastEventsS);
  while (ctrl_finishes && !run.heard.Finished("controller") && Clock::now() < until) run.heard.Wait(kWakeS);
  while (run.heard.Wait(0.0) > 0) {
  }
}

/// The first service that failed at the end, unless one failed before (an end of the
/// experiment by the controller or the plant, service::IsExperimentEnd, is an outcome, not a
/// failure).
void FindFailedService(DistributedResult& out) {
  if (!out.failed_service.empty()) return;
  for (const auto& s : out.services) {
    const bool outcome_exit = (s.name == "controller" || s.name == "plant") && service::IsExperimentEnd(s.exit_code);
    if (s.failed && !outcome_exit) {
      out.failed_name = s.name;
      out.failed_service = s.name + ": " + s.description;
      return;
    }
  }
}

}  // namespace

DistributedResult RunDistributedScenario(const DistributedSpec& spec, const pendulum::LabDesigns& designs) {
  WriteScenarioConfigs(spec);
  Run run(spec, SayFor(spec));
  const auto t_start = Clock::now();
  StartServices(run);
  if (AwaitDiscovery(run)) {
    run.services.Start("plant", "derivlab-plant", "plant.textproto");
    SupervisePlant(run);
  }
  FinishServices(run);
  DistributedResult& out = run.out;
  out.wall_s = std::chrono::duration<double>(Clock::now() - t_start).count();
  out.services = run.services.Outcomes();
  FindFailedService(out);
  if (spec.monitor) FillMonitored(run.heard, out);
  BuildResult(spec, designs, run.heard, out);
  return std::move(out);
}

}  // namespace derivlab::lab
