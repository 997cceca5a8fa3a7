// `derivlab scenario`: the inverted pendulum lab of Section V-B: diagnostic side-step, fault
// isolation and sizing, compensated swing-up and LQR stabilisation, with a report
// (lab::ScenarioReport), Fig. 3/4/5-style plots and an optional M = j vs M = j+1 closed-loop
// A/B run. This file checks the flags; cli_scenario_run.cpp runs the lab.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "cli_flags.h"
#include "cli_lab.h"
#include "cli_scenario.h"
#include "command.h"
#include "derivlab/estimator/design.h"

namespace derivlab::cli {
namespace {

namespace pd = derivlab::pendulum;

std::string Fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

void RunScenarioCommand(const ScenarioArgs& a) {
  pd::PendulumFaults faults;
  try {
    faults = pd::PendulumFaults::Parse(a.fault);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--fault: ") + e.what());
  }
  if (!(a.ab_window_s > 0.0) || !std::isfinite(a.ab_window_s)) {
    throw UsageError("--ab-window " + Fmt("%g", a.ab_window_s) + " must be a positive number of seconds");
  }
  int ab_n = 0;
  try {
    ab_n = estimator::DesignSpec::SamplesForWindow(a.ab_window_s, 1e-3);
  } catch (const std::invalid_argument& e) {
    throw UsageError("--ab-window " + Fmt("%g", a.ab_window_s) + ": " + e.what());
  }
  if (a.in_process && a.distributed) throw UsageError("--in-process and --distributed: choose one");
  if (a.in_process && !a.record.empty())
    throw UsageError("--record " + a.record + " needs the distributed run (not --in-process): it records the DDS topics");
  (void)flags::DomainOrEnv(a.domain);  // a bad --domain or DERIVLAB_DOMAIN fails before any run
  if (!std::isnan(a.kill_primary_at_s)) {
    if (a.in_process) throw UsageError("--kill-primary-at needs the distributed run (not --in-process)");
    if (!(a.kill_primary_at_s >= 0.0) || !std::isfinite(a.kill_primary_at_s)) {
      throw UsageError("--kill-primary-at " + Fmt("%g", a.kill_primary_at_s) + " is not a plant time >= 0 s");
    }
  }
  if (a.dashboard_port != 0) {
    if (a.in_process) throw UsageError("--dashboard needs the distributed run (not --in-process)");
    if (a.no_monitor) throw UsageError("--dashboard needs the monitor (not --no-monitor)");
    SetDashboardPort(a.dashboard_port);
  }
  const std::filesystem::path dir(a.out);
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw UsageError("--out " + a.out + ": cannot create the directory (" + ec.message() + ")");
  if (a.dashboard_port != 0) {
    // The monitor's own lines (with the token) go to its log in this folder.
    std::printf("dashboard: http://127.0.0.1:%d/ while the lab runs (control token in %s)\n", a.dashboard_port,
                (dir / "monitor" / "dashboard.token").string().c_str());
  }

  pd::LabDesigns designs;
  try {
    designs = pd::DesignLab(pd::PendulumParams{});
  } catch (const pd::DesignError& e) {
    std::fprintf(stderr, "error: trajectory design: %s\n", e.what());
    SetExitCode(1);
    return;
  }
  pd::ScenarioConfig cfg = pd::ScenarioConfig::Default();
  cfg.plant.faults = faults;
  cfg.plant.sensors.seed = a.seed;
  cfg.controller.compensate = !a.no_compensation;
  if (a.in_process) {
    RunScenarioInProcess(a, faults, designs, cfg, ab_n, dir);
  } else {
    RunScenarioDistributed(a, faults, designs, cfg, ab_n, dir);
  }
}

const bool kRegistered = RegisterCommand("scenario", [](CLI::App& app) {
  auto args = std::make_shared<ScenarioArgs>();
  auto* sub = app.add_subcommand(
      "scenario",
      "inverted pendulum lab (Section V-B): diagnostic side-step, fault isolation, compensated "
      "swing-up and LQR stabilisation, every part a process over DDS (or --in-process); exit 1 when "
      "the swing-up/stabilisation or a process fails");
  sub->add_option("--fault", args->fault, "none | actuator:F | x-offset:M | phi-offset:RAD")
      ->capture_default_str();
  sub->add_flag("--no-compensation", args->no_compensation, "diagnose but do not compensate");
  sub->add_option("--seed", args->seed, "sensor noise seed")->capture_default_str();
  sub->add_option("--out", args->out, "output directory (report, CSV, PNG)")->capture_default_str();
  sub->add_flag("--json", args->json_out, "print one JSON object instead of the text report");
  sub->add_flag("--realtime", args->realtime, "the plant at the lab's real time (REALTIME pacing, 1 ms steps) "
                "instead of lockstep");
  sub->add_flag("--ab", args->ab, "also run the M = j vs M = j+1 velocity-feedback A/B");
  sub->add_option("--ab-window", args->ab_window_s, "window T (s) of the A/B velocity variants")
      ->capture_default_str();
  sub->add_option("--ab-tap", args->ab_kick_rad_s,
                  "tap on the pole in the A/B run (rad/s; --in-process only: the plant process has no tap input)")
      ->capture_default_str();
  sub->add_flag("--no-plot", args->no_plot, "write CSV only");
  sub->add_flag("--distributed", args->distributed,
                "(the default) plant, estimators, diagnosis and controller as processes over DDS");
  sub->add_flag("--in-process", args->in_process,
                "run the whole lab in this process (the plain libraries, no DDS; fast, same report)");
  sub->add_option("--domain", args->domain, "DDS domain of the processes (default: $DERIVLAB_DOMAIN or 0)");
  sub->add_option("--kill-primary-at", args->kill_primary_at_s,
                  "SIGKILL the primary estimator process at this plant time (s from 0): the controller "
                  "must switch to the backup (or stop safely with --no-backup)");
  sub->add_flag("--no-backup", args->no_backup, "no backup velocity variants (no second estimator process)");
  sub->add_flag("--no-monitor", args->no_monitor, "do not run derivlab-monitor (the estimates' delay/noise table)");
  AddDashboardFlag(sub, args->dashboard_port);
  sub->add_option("--record", args->record,
                  "record every derivlab/* topic of the run into this MCAP file (derivlab-recorder, "
                  "as `lab up --record` does; not the --ab runs)");
  sub->callback([args] { RunScenarioCommand(*args); });
});

}  // namespace
}  // namespace derivlab::cli
