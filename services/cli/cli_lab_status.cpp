// derivlab lab status: every service of the running lab as its health tells it.
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "cli_flags.h"
#include "cli_lab.h"
#include "command.h"
#include "derivlab/lab/lab_status.h"
#include "derivlab/process/environment.h"
#include "derivlab/text/number.h"

namespace derivlab::cli {
namespace {

struct StatusArgs {
  std::optional<int> domain;
  double wait_s = 3.0;
  double max_age_s = 5.0;
  bool json = false;
};

void RunStatus(const StatusArgs& a) {
  if (!(a.wait_s > 0.0)) throw UsageError("--wait " + text::Num(a.wait_s) + " is not a positive number of seconds");
  if (!(a.max_age_s > 0.0)) throw UsageError("--max-age " + text::Num(a.max_age_s) + " is not a positive number of seconds");
  process::EnsureLoopbackDds();
  lab::StatusOptions o;
  o.wait_s = a.wait_s;
  o.max_age_s = a.max_age_s;
  o.domain = flags::DomainOrEnv(a.domain);
  const std::vector<lab::ServiceStatus> services = lab::ReadLabStatus(o);
  bool any_lost = false;
  nlohmann::json array = nlohmann::json::array();
  for (const auto& s : services) {
    any_lost |= !s.alive;
    if (a.json) array.push_back(lab::ToJson(s));
    else std::cout << lab::ToText(s) << '\n';
  }
  if (a.json) std::cout << array.dump(2) << '\n';
  std::cout << std::flush;
  if (services.empty()) {
    std::cerr << "error: no derivlab service published health on DDS domain " << o.domain
              << " within " << text::Num(a.wait_s) << " s (is the lab up, on this domain?)\n";
    SetExitCode(1);
  } else if (any_lost) {
    SetExitCode(1);
  }
}

}  // namespace

void AddLabStatusCommand(CLI::App* lab) {
  auto a = std::make_shared<StatusArgs>();
  CLI::App* sub = lab->add_subcommand(
      "status", "one line per service heard on derivlab/health: alive or lost, state, uptime, counters; "
                "exit 1 if any is lost or none is heard");
  sub->add_option("--domain", a->domain, "DDS domain id (default: $DERIVLAB_DOMAIN, else 0)");
  sub->add_option("--wait", a->wait_s, "seconds to listen for health samples")->capture_default_str();
  sub->add_option("--max-age", a->max_age_s, "a health sample older than this (s) means lost")
      ->capture_default_str();
  sub->add_flag("--json", a->json, "a JSON array, one object per service");
  sub->callback([a] { RunStatus(*a); });
}

}  // namespace derivlab::cli
