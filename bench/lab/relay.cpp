// derivlab_dds_relay: the floor of the lab's estimator hop on this machine (a benchmark tool,
// never a test). Three processes, as in the lab, with the lab's types and QoS presets but none
// of the services' work:
//   source: writes a Measurement every Ts (absolute clock_nanosleep, like the real-time plant);
//   relay:  takes each one in a data listener and writes an Estimate at once (like the
//           estimator, without the estimator);
//   sink:   stamps each Estimate's receipt in a data listener (like the monitor) and prints the
//           hop (measurement published -> estimate received) p50/p99/max at the end.
// bench/lab/latency.sh runs it beside derivlab, so derivlab's hop can be read against the same
// two deliveries with nothing else in them; and the relay role alone in derivlab-estimator's
// place (derivlab-plant -> relay -> derivlab-monitor), which tells the estimator's own cost
// apart from the rest of the lab's (the plant's ground truth, the monitor).
#include <time.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "derivlab/dds/entity.h"
#include "derivlab/dds/qos.h"
#include "derivlab/dds/topic.h"
#include "derivlab/msg/topics.h"
#include "derivlab/process/environment.h"

namespace {
using namespace derivlab;

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

void SleepUntil(const timespec& t) {
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, nullptr) == EINTR && !g_stop) {
  }
}

// Runs for `duration_s` (or until SIGINT/SIGTERM), polling the stop flag every 10 ms.
void WaitFor(double duration_s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(duration_s);
  while (!g_stop && std::chrono::steady_clock::now() < end)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
}

int RunSource(const dds::Participant& p, double ts_s, double duration_s, unsigned readers) {
  dds::Writer<derivlab_msg_Measurement> w(p, dds::SensorStreamQos(ts_s, dds::Delivery::kLatest));
  if (!w.WaitForReaders(readers, 30.0)) {
    std::fprintf(stderr, "source: no reader after 30 s\n");
    return 1;
  }
  derivlab_msg_Measurement m{};
  msg::SetName(m.source, "relay-bench");
  m.ts_s = ts_s;
  m.count = 1;
  msg::SetName(m.channels[0].name, "x1");
  const long long ts_ns = static_cast<long long>(ts_s * 1e9);
  timespec next{};
  clock_gettime(CLOCK_MONOTONIC, &next);
  const auto steps = static_cast<std::uint64_t>(duration_s / ts_s);
  for (std::uint64_t k = 0; k < steps && !g_stop; ++k) {
    next.tv_nsec += ts_ns;
    while (next.tv_nsec >= 1000000000L) {
      next.tv_nsec -= 1000000000L;
      ++next.tv_sec;
    }
    SleepUntil(next);
    m.seq = k;
    m.t_s = static_cast<double>(k) * ts_s;
    m.channels[0].value = m.t_s;
    m.pub_time_ns = dds::WallTimeNs();
    w.Write(m);
  }
  w.WaitForAcks(1.0);
  return 0;
}

// `batch`: the estimator's writer configuration (kBurstWriterConfig, batched writes, one flush
// per measurement), to tell its cost apart from the estimator's own work.
int RunRelay(const dds::Participant& p, double ts_s, double duration_s, bool batch) {
  dds::Reader<derivlab_msg_Measurement> r(p, dds::SensorStreamQos(ts_s, dds::Delivery::kLossless));
  dds::Writer<derivlab_msg_Estimate> w(p, dds::EstimateQos(ts_s, dds::Delivery::kLatest));
  w.SetBatching(batch);
  derivlab_msg_Estimate e{};
  msg::SetName(e.variant_id, "relay");
  msg::SetName(e.channel, "x1");
  // Valid for derivlab-monitor too (relay.sh's "relay in the lab": plant -> relay -> monitor).
  msg::SetName(e.estimator, "relay");
  e.deriv = e.order = 1;
  e.family = derivlab_msg_FAMILY_LS;
  e.status = derivlab_msg_ESTIMATE_READY;
  e.window_s = 0.05;
  const dds::Reader<derivlab_msg_Measurement>::ListenerScope scope(r);  // gone before e, w, r
  r.SetDataListener([&] {
    // Into a sample of our own, as derivlab-estimator takes them (returning a loan of 64
    // samples costs more than the rest of this handler).
    derivlab_msg_Measurement m{};
    void* buf[1] = {&m};
    for (;;) {
      dds_sample_info_t info;
      if (dds_take(r.get(), buf, &info, 1, 1) <= 0) return;
      if (!info.valid_data) continue;
      e.seq = m.seq + 1;
      e.source_seq = m.seq;
      e.sample_t_s = e.eval_t_s = m.t_s;
      e.source_pub_time_ns = m.pub_time_ns;
      std::memcpy(e.source, m.source, sizeof e.source);
      e.value = e.d[1] = m.channels[0].value;
      e.pub_time_ns = dds::WallTimeNs();
      w.Write(e);
      w.Flush();  // a no-op unless batching
    }
  });
  WaitFor(duration_s);
  return 0;
}

double Percentile(std::vector<long long>& v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return static_cast<double>(v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))]) * 1e-3;
}

int RunSink(const dds::Participant& p, double ts_s, double duration_s) {
  dds::Reader<derivlab_msg_Estimate> r(p, dds::EstimateQos(ts_s, dds::Delivery::kLossless));
  std::mutex mu;
  std::vector<long long> hop, first;
  hop.reserve(static_cast<std::size_t>(duration_s / ts_s) + 16);
  first.reserve(hop.capacity());
  {
    const dds::Reader<derivlab_msg_Estimate>::ListenerScope scope(r);
    r.SetDataListener([&] {
      const long long rx = dds::WallTimeNs();
      std::lock_guard lock(mu);
      r.Take([&](const derivlab_msg_Estimate& e, const dds::SampleInfo& info) {
        if (!info.valid_data) return;
        hop.push_back(rx - e.source_pub_time_ns);
        first.push_back(e.pub_time_ns - e.source_pub_time_ns);
      });
    });
    WaitFor(duration_s);
  }
  std::lock_guard lock(mu);
  if (hop.empty()) {
    std::fprintf(stderr, "sink: no estimate received\n");
    return 1;
  }
  const double h50 = Percentile(hop, 0.5), h99 = Percentile(hop, 0.99), hmax = Percentile(hop, 1.0);
  const double f50 = Percentile(first, 0.5), f99 = Percentile(first, 0.99);
  std::printf("relay hop: %zu samples, p50 %.1f us, p99 %.1f us, max %.1f us; "
              "first delivery (published -> relayed) p50 %.1f us, p99 %.1f us\n",
              hop.size(), h50, h99, hmax, f50, f99);
  return 0;
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"derivlab_dds_relay: the lab's estimator hop with nothing but DDS in it "
               "(source -> relay -> sink, three processes; start sink and relay first)"};
  std::string role;
  double ts_s = 0.001, duration_s = 10;
  unsigned readers = 1;
  bool batch = false;
  app.add_option("role", role, "source, relay or sink")->required()->check(CLI::IsMember({"source", "relay", "sink"}));
  app.add_option("--ts", ts_s, "sampling period in seconds")->check(CLI::PositiveNumber)->capture_default_str();
  app.add_option("--duration", duration_s, "seconds to run (source: to write)")->check(CLI::PositiveNumber)->capture_default_str();
  app.add_option("--readers", readers, "source: relays to wait for before writing")->capture_default_str();
  app.add_flag("--batch", batch, "relay: the estimator's writer configuration (batched writes, a flush per sample)");
  CLI11_PARSE(app, argc, argv);
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  try {
    const dds::Participant p = batch ? dds::Participant(static_cast<dds_domainid_t>(process::DomainFromEnv()),
                                                        dds::kBurstWriterConfig)
                                     : dds::Participant();
    if (role == "source") return RunSource(p, ts_s, duration_s, readers);
    if (role == "relay") return RunRelay(p, ts_s, duration_s, batch);
    return RunSink(p, ts_s, duration_s);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "derivlab_dds_relay %s: %s\n", role.c_str(), e.what());
    return 1;
  }
}
