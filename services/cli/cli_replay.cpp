// derivlab replay RUN.mcap [--rate 1|N|max] [--topics a,b] [--domain N]: a recording written
// back onto DDS (replay::Replay does the work): the recorded CDR bytes, with their recorded
// spacing, on the writer side of each topic's QoS preset. Progress every few seconds, a summary
// at the end. Exit 1 for a missing or damaged file (the complete chunks before the damage are
// replayed) or samples that do not deserialize, 2 for a bad flag.
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "cli_flags.h"
#include "command.h"
#include "derivlab/process/environment.h"
#include "derivlab/replay/replay.h"

namespace derivlab::cli {
namespace {

struct ReplayArgs {
  std::string file;
  std::string rate = "1";
  std::string topics;
  std::optional<int> domain;
  double wait_for_readers_s = 10.0;
  int readers = 1;
  double start_s = 0.0;
};

std::atomic<bool> g_stop{false};
extern "C" void OnStopSignal(int) { g_stop = true; }

// "max" -> 0, else a number > 0; UsageError naming --rate.
double ParseRate(const std::string& text) {
  if (text == "max") return 0.0;
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size() || !(v > 0.0) || !std::isfinite(v))
    throw UsageError("--rate " + text + " is not a positive speed-up (1 = real time) or max");
  return v;
}

std::string Fixed(double v, int digits) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

void RunReplay(const ReplayArgs& a) {
  replay::ReplayOptions o;
  o.file = a.file;
  o.rate = ParseRate(a.rate);
  if (!a.topics.empty()) o.topics = flags::ParseList("--topics", a.topics);
  o.domain = flags::DomainOrEnv(a.domain);
  if (!(a.wait_for_readers_s >= 0.0) || !std::isfinite(a.wait_for_readers_s))
    throw UsageError("--wait-for-readers " + Fixed(a.wait_for_readers_s, 3) +
                     " is not a time >= 0 s");
  if (!(a.start_s >= 0.0) || !std::isfinite(a.start_s))
    throw UsageError("--start " + Fixed(a.start_s, 3) + " is not a recorded time >= 0 s");
  o.start_s = a.start_s;
  if (a.readers < 1) throw UsageError("--readers " + std::to_string(a.readers) + " is below 1");
  o.wait_for_readers_s = a.wait_for_readers_s;
  o.readers = static_cast<std::uint32_t>(a.readers);

  replay::ReplayHooks hooks;
  hooks.on_note = [](const std::string& line) {
    std::printf("replay: %s\n", line.c_str());
    std::fflush(stdout);
  };
  hooks.on_progress = [](const replay::Progress& p) {
    std::printf("replay: %llu messages, recorded time %.1f of %.1f s reached after %.1f s\n",
                static_cast<unsigned long long>(p.messages), p.recorded_s, p.recorded_span_s,
                p.wall_s);
    std::fflush(stdout);
  };
  hooks.stop_requested = [] { return g_stop.load(); };
  g_stop = false;
  auto old_int = std::signal(SIGINT, OnStopSignal);
  auto old_term = std::signal(SIGTERM, OnStopSignal);
  replay::ReplayResult r;
  try {
    r = replay::Replay(o, hooks);  // ReplayError, ReadError: main prints them (exit 1)
  } catch (const std::invalid_argument& e) {  // a --start past the recording
    std::signal(SIGINT, old_int);
    std::signal(SIGTERM, old_term);
    throw UsageError(std::string("--start: ") + e.what());
  } catch (...) {
    std::signal(SIGINT, old_int);
    std::signal(SIGTERM, old_term);
    throw;
  }
  std::signal(SIGINT, old_int);
  std::signal(SIGTERM, old_term);

  const double rate = r.wall_s > 0 ? static_cast<double>(r.messages) / r.wall_s : 0.0;
  std::printf("replayed %llu messages (%.3f s recorded) in %.3f s: %.0f messages/s%s%s\n",
              static_cast<unsigned long long>(r.messages), r.recorded_span_s, r.wall_s, rate,
              r.stopped ? " (stopped early)" : "",
              r.acknowledged ? "" : " (not every reader acknowledged every sample)");
  for (const auto& t : r.topics) {
    std::printf("  %-32s %10llu messages  (%u reader(s) at the start%s)\n", t.topic.c_str(),
                static_cast<unsigned long long>(t.messages), t.readers,
                t.refused ? (", " + std::to_string(t.refused) + " refused").c_str() : "");
  }
  std::fflush(stdout);
  for (const auto& p : r.refused) std::fprintf(stderr, "error: %s\n", p.c_str());
  for (const auto& p : r.problems) std::fprintf(stderr, "error: %s\n", p.c_str());
  if (!r.ok()) SetExitCode(1);
}

const bool kRegistered = RegisterCommand("replay", [](CLI::App& app) {
  auto args = std::make_shared<ReplayArgs>();
  CLI::App* sub = app.add_subcommand(
      "replay",
      "Publish a recording (derivlab lab up --record, derivlab-recorder) on DDS again: the "
      "recorded CDR bytes of each sample, spaced as recorded (publish times), with the writer "
      "side of each topic's QoS preset (streams reliable keep-all: a slow reader pushes back, "
      "nothing is dropped). Waits for readers first, prints progress every 2 s and a summary. "
      "A damaged file: every complete chunk before the damage is replayed, then the problem "
      "is printed and the exit code is 1.");
  sub->add_option("file", args->file, "the .mcap file")->required();
  sub->add_option("--rate", args->rate,
                  "1 = real time, N = N times faster, max = as fast as the readers take them")
      ->capture_default_str();
  sub->add_option("--topics", args->topics,
                  "comma-separated topics to replay (default: derivlab/measurement,"
                  "derivlab/ground_truth)");
  sub->add_option("--domain", args->domain, "DDS domain (default: $DERIVLAB_DOMAIN or 0)");
  sub->add_option("--wait-for-readers", args->wait_for_readers_s,
                  "seconds to wait until each topic has --readers readers (0: do not wait; "
                  "after the wait it replays anyway)")
      ->capture_default_str();
  sub->add_option("--readers", args->readers, "readers to wait for on each topic")
      ->capture_default_str();
  sub->add_option("--start", args->start_s,
                  "recorded seconds to skip from the first sample (start where a reader of the "
                  "recorded run started)")
      ->capture_default_str();
  sub->callback([args] { RunReplay(*args); });
});

}  // namespace
}  // namespace derivlab::cli
