// derivlab lab events: the lab's LabEvents as they happen, until the named services ended.
#include <chrono>
#include <iostream>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "cli_lab.h"
#include "command.h"
#include "derivlab/lab/event_watch.h"
#include "derivlab/process/environment.h"
#include "derivlab/text/number.h"

namespace derivlab::cli {
namespace {

struct EventsArgs {
  std::vector<std::string> until_ended;
  double timeout_s = 0.0;
  bool json = false;
};

void RunEvents(const EventsArgs& a) {
  if (!(a.timeout_s >= 0.0)) throw UsageError("--timeout " + text::Num(a.timeout_s) + " is not >= 0");
  process::EnsureLoopbackDds();
  std::uint32_t domain = 0;
  try {
    domain = process::DomainFromEnv();
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  lab::EventWatch watch(domain);
  const std::set<std::string> waited(a.until_ended.begin(), a.until_ended.end());
  const auto start = std::chrono::steady_clock::now();
  const auto all_ended = [&] {
    for (const auto& s : waited) {
      if (watch.Ended(s) == nullptr) return false;
    }
    return !waited.empty();
  };
  while (!all_ended()) {
    const double waited_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (a.timeout_s > 0.0 && waited_s >= a.timeout_s) break;
    const double slice = a.timeout_s > 0.0 ? a.timeout_s - waited_s : 1.0;
    for (const lab::HeardEvent& e : watch.Wait(slice)) {
      std::cout << (a.json ? lab::ToJson(e).dump() : lab::ToText(e)) << std::endl;
    }
  }
  if (waited.empty()) return;  // --timeout without --until-ended: watched for that long
  std::ostringstream problems;
  for (const auto& s : waited) {
    const lab::HeardEvent* end = watch.Ended(s);
    if (end == nullptr) {
      problems << "\n  " << s << ": has not ended after " << text::Num(a.timeout_s, 6) << " s";
    } else if (end->code != 0) {
      problems << "\n  " << s << ": ended with code " << end->code << ": " << end->text;
    }
  }
  if (!problems.str().empty()) {
    std::cerr << "error: not every service ended cleanly (exit code 0) on DDS domain " << domain << ":"
              << problems.str() << "\n";
    SetExitCode(1);
  }
}

}  // namespace

void AddLabEventsCommand(CLI::App* lab) {
  auto a = std::make_shared<EventsArgs>();
  CLI::App* sub = lab->add_subcommand(
      "events", "print the lab's events (phase changes, fault decisions, backup switch, safe stop, rail hit, "
                "each service's end with its exit code and reason) as they happen");
  sub->add_option("--until-ended", a->until_ended,
                  "service names: return once each has published its end; exit 1 unless each ended with code 0")
      ->delimiter(',');
  sub->add_option("--timeout", a->timeout_s, "give up after this many seconds (0: never)")->capture_default_str();
  sub->add_flag("--json", a->json, "one JSON object per line (source, seq, kind, t_s, text, ...)");
  sub->footer(
      "Listens on DDS domain $DERIVLAB_DOMAIN (default 0). Events are kept while their service runs: started "
      "late, it still prints what running services published, but not the events of services that exited.");
  sub->callback([a] { RunEvents(*a); });
}

}  // namespace derivlab::cli
