#include "scenario_services.h"

#include <signal.h>

#include <cstdlib>

#include "derivlab/lab/launcher.h"
#include "derivlab/service/end_reason.h"

namespace derivlab::lab {
namespace fs = std::filesystem;

ScenarioServices::ScenarioServices(const DistributedSpec& spec) : spec_(spec) {
  const char* e = std::getenv("CYCLONEDDS_URI");
  dds_uri_ = e ? e : "";
}

void ScenarioServices::Start(const std::string& name, const std::string& exe, const std::string& config) {
  process::ProcessSpec ps;
  ps.name = name;
  ps.executable = (spec_.bin_dir / exe).string();
  ps.args = {"--config", (spec_.dir / config).string()};
  Start(std::move(ps));
}

void ScenarioServices::Start(process::ProcessSpec ps) {
  ps.env.push_back("DERIVLAB_DOMAIN=" + std::to_string(spec_.domain));
  if (!spec_.record.empty()) ps.env.push_back(RecordedLabEnv());
  const fs::path log = spec_.dir / (ps.name + ".log");
  children_.push_back(std::make_unique<process::ChildProcess>(ps, log, dds_uri_));
}

process::ChildProcess* ScenarioServices::Find(const std::string& name) const {
  for (const auto& c : children_) {
    if (c->name() == name) return c.get();
  }
  return nullptr;
}

process::ChildProcess* ScenarioServices::FirstFailure(bool startup) {
  for (auto& c : children_) {
    if (c->Running() || c->name() == kRecorderName) continue;  // its failure does not stop the run
    const auto& r = c->result();
    if (startup) return c.get();  // nothing may end before the plant even started
    // The controller's and the plant's ends of the experiment (hold, rail hit, a peer's end)
    // are outcomes; what caused them is the failure, if any.
    if ((c->name() == "controller" || c->name() == "plant") && service::IsExperimentEnd(r->exit_code)) continue;
    if (c->name() == "est" && killed_primary_) continue;  // killed on purpose
    if (r->failed) return c.get();
  }
  return nullptr;
}

void ScenarioServices::KillPrimary() {
  killed_primary_ = true;
  Find("est")->Signal(SIGKILL);
}

void ScenarioServices::Finish(bool failed_early) {
  // A plant that stopped with an error (rail hit, command timeout) leaves the controller waiting
  // for samples that will not come: do not wait long for it.
  for (const char* name : {"controller", "diagnosis"}) {
    if (process::ChildProcess* c = Find(name)) c->Wait(failed_early ? 1.0 : 10.0, 3.0);
  }
  // Estimators and the monitor run until stopped (the monitor writes its report then).
  // The recorder last, once it has seen all they published.
  for (auto& c : children_)
    if (c->name() != kRecorderName) c->Stop(c->name() == "monitor" ? 20.0 : 5.0);
  if (process::ChildProcess* r = Find(kRecorderName)) r->Stop(10.0);
}

std::vector<ServiceOutcome> ScenarioServices::Outcomes() const {
  std::vector<ServiceOutcome> out;
  for (const auto& c : children_) {
    ServiceOutcome o;
    o.name = c->name();
    if (const auto& r = c->result()) {
      o.exit_code = r->exit_code;
      o.term_signal = r->term_signal;
      o.failed = r->failed;
      o.description = r->Describe();
    }
    o.last_log_lines = c->TailLog(8);
    // An estimator stopped at the end (SIGTERM) is fine; the primary killed on purpose too.
    if (o.name == "est" && killed_primary_) o.failed = false;
    out.push_back(std::move(o));
  }
  return out;
}

}  // namespace derivlab::lab
