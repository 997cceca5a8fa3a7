// The two runs of `derivlab scenario`. By default every part runs as its own process over DDS
// (derivlab/lab/scenario.h): derivlab-plant (lockstep, or --realtime), two derivlab-estimator
// processes, derivlab-diagnosis and derivlab-controller; this process listens and reports.
// --in-process runs the same lab in one process (derivlab::pendulum::RunScenario,
// deterministic per seed). Both print the same lab::ScenarioReport.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <limits>
#include <memory>
#include <string>
#include <thread>

#include "cli_flags.h"
#include "cli_scenario.h"
#include "derivlab/lab/scenario.h"
#include "command.h"
#include "derivlab/lab/scenario_report.h"
#include "derivlab/process/environment.h"
#include "derivlab/plot/plot.h"

namespace derivlab::cli {
namespace {

namespace pd = derivlab::pendulum;

/// The report's inputs both runs share.
lab::ScenarioReportInputs Inputs(const ScenarioArgs& a, const pd::PendulumFaults& faults,
                                 const pd::LabDesigns& designs, const std::filesystem::path& dir) {
  lab::ScenarioReportInputs in;
  in.fault_spec = a.fault;
  in.faults = faults;
  in.seed = a.seed;
  in.compensation = !a.no_compensation;
  in.swing_up_end_s = designs.swing_up.end_s();
  in.ab_window_s = a.ab_window_s;
  in.ab_tap_rad_s = a.ab_kick_rad_s;
  in.dir = dir;
  in.plots = !a.no_plot;
  return in;
}

/// The report on stdout (text, or one JSON line with --json); exit 1 unless it passed.
void Print(const ScenarioArgs& a, const lab::ScenarioReport& report) {
  if (a.json_out) {
    std::cout << report.ToJson().dump() << "\n";
  } else {
    std::cout << report.ToText();
  }
  SetExitCode(report.Passed() ? 0 : 1);
}

/// Runs one distributed scenario, with progress on stderr; says which process failed.
lab::DistributedResult RunOne(const lab::DistributedSpec& spec, const pd::LabDesigns& designs) {
  lab::DistributedResult d = lab::RunDistributedScenario(spec, designs);
  if (!d.failed_service.empty()) {
    std::fprintf(stderr, "[%s] FAILED: %s\n", spec.label.c_str(), d.failed_service.c_str());
    for (const auto& s : d.services) {
      if (!s.failed && s.name != d.failed_name) continue;
      std::fprintf(stderr, "[%s] last lines of %s.log (%s):\n", spec.label.c_str(), s.name.c_str(), s.description.c_str());
      for (const auto& l : s.last_log_lines) std::fprintf(stderr, "  %s | %s\n", s.name.c_str(), l.c_str());
    }
  }
  return d;
}

}  // namespace

void RunScenarioDistributed(const ScenarioArgs& a, const pd::PendulumFaults& faults, const pd::LabDesigns& designs,
                            const pd::ScenarioConfig& cfg, int ab_n, const std::filesystem::path& dir) {
  process::EnsureLoopbackDds();
  lab::DistributedSpec spec;
  spec.scenario = cfg;
  spec.realtime = a.realtime;
  spec.domain = static_cast<int>(flags::DomainOrEnv(a.domain));
  spec.dir = std::filesystem::absolute(dir);
  spec.bin_dir = process::SelfDir();
  spec.backup = !a.no_backup;
  spec.kill_primary_at_s = a.kill_primary_at_s;
  spec.label = "scenario";
  spec.monitor = !a.no_monitor;
  spec.monitor_plots = !a.no_plot && plot::GnuplotAvailable();
  if (!a.record.empty()) spec.record = std::filesystem::absolute(a.record).lexically_normal();
  lab::DistributedResult d;
  std::unique_ptr<lab::DistributedResult> ab1, ab2;
  try {
    d = RunOne(spec, designs);
    if (a.ab) {
      // The same closed loop twice more, LQR velocities from M = j = 1 and M = j + 1 = 2 of
      // one window, each in its own folder; one report.
      for (int m : {1, 2}) {
        lab::DistributedSpec s = spec;
        s.velocity_order = m;
        s.velocity_window_s = ab_n * 1e-3;
        s.kill_primary_at_s = std::numeric_limits<double>::quiet_NaN();
        s.dir = spec.dir / (m == 1 ? "ab-M1" : "ab-M2");
        s.label = m == 1 ? "ab M=1" : "ab M=2";
        s.monitor = false;
        s.record.clear();
        std::filesystem::create_directories(s.dir);
        (m == 1 ? ab1 : ab2) = std::make_unique<lab::DistributedResult>(RunOne(s, designs));
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    SetExitCode(1);
    return;
  }
  // Fig. 3's fault-free curve and the fault-free variances: the in-process simulation with the
  // same seed (fast; the distributed run's own statistics are in the table).
  pd::ScenarioConfig h = cfg;
  h.plant.faults = pd::PendulumFaults{};
  const pd::ScenarioResult healthy = faults.kind() == pd::FaultKind::kNone ? d.result : pd::RunScenario(h, designs);
  lab::ScenarioReportInputs in = Inputs(a, faults, designs, dir);
  in.run = &d.result;
  in.fault_free = &healthy;
  if (ab1) {
    in.ab_m_j = &ab1->result;
    in.ab_m_j_plus_1 = &ab2->result;
  }
  in.processes = lab::ProcessRuns{&d, ab1.get(), ab2.get(), spec.domain, spec.realtime, spec.backup, spec.dir};
  Print(a, lab::WriteScenarioReport(in));
  if (!d.have_report && !a.json_out) std::cout << "note: no fault report arrived from derivlab-diagnosis\n";
  if (!spec.record.empty() && !a.json_out)
    std::cout << "recording: " << spec.record.string() << " (derivlab inspect " << spec.record.string() << ")\n";
}

void RunScenarioInProcess(const ScenarioArgs& a, const pd::PendulumFaults& faults, const pd::LabDesigns& designs,
                          pd::ScenarioConfig cfg, int ab_n, const std::filesystem::path& dir) {
  if (a.realtime) {
    auto start = std::make_shared<std::chrono::steady_clock::time_point>(std::chrono::steady_clock::now());
    const double t0 = cfg.plant.initial.t_s;
    cfg.on_step = [start, t0](double t) {
      std::this_thread::sleep_until(*start + std::chrono::duration<double>(t - t0));
    };
  }
  const pd::ScenarioResult r = pd::RunScenario(cfg, designs);
  std::unique_ptr<pd::ScenarioResult> healthy;
  {
    pd::ScenarioConfig h = cfg;
    h.plant.faults = pd::PendulumFaults{};
    h.on_step = nullptr;
    healthy = std::make_unique<pd::ScenarioResult>(
        faults.kind() == pd::FaultKind::kNone ? r : pd::RunScenario(h, designs));
  }
  // A/B: the same stabilisation (tap on the pole 1 s after the LQR starts), velocities from the
  // M = j = 1 and the M = j + 1 = 2 variant of the same window.
  std::unique_ptr<pd::ScenarioResult> ab_m1, ab_m2;
  if (a.ab) {
    pd::ScenarioConfig c = cfg;
    c.on_step = nullptr;
    c.kick_at_s = designs.swing_up.end_s() + 1.0;
    c.kick_omega_rad_s = a.ab_kick_rad_s;
    c.velocity.name = "M1";
    c.velocity.stream = estimator::StreamConfig{1, ab_n, 1e-3, estimator::EvalPoint::End()};
    ab_m1 = std::make_unique<pd::ScenarioResult>(pd::RunScenario(c, designs));
    c.velocity.name = "M2";
    c.velocity.stream = estimator::StreamConfig{2, ab_n, 1e-3, estimator::EvalPoint::End()};
    ab_m2 = std::make_unique<pd::ScenarioResult>(pd::RunScenario(c, designs));
  }

  lab::ScenarioReportInputs in = Inputs(a, faults, designs, dir);
  in.run = &r;
  in.fault_free = healthy.get();
  in.ab_m_j = ab_m1.get();
  in.ab_m_j_plus_1 = ab_m2.get();
  Print(a, lab::WriteScenarioReport(in));
}

}  // namespace derivlab::cli
