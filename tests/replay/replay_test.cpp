// `derivlab replay`: a recorded Chen A/B run (`derivlab lab up --record`, DDS domain 183)
// replayed as fast as the readers take it into estimators started from the same configs, one
// per domain (184: m1, 187: m2), each from the sample its recorded counterpart started with:
// every estimate of the original run is the replayed one bit for bit, and the replayed
// measurements are the recorded CDR bytes. A damaged recording replays its complete chunks and
// exits 1 naming the offset; bad flags and unknown topics are refused (domain 185, no
// readers); Ctrl-C ends a wait for readers (domain 189, none). Real processes on loopback DDS;
// no timing asserts.
#include <gtest/gtest.h>
#include <google/protobuf/text_format.h>

#include <bit>
#include <cmath>
#include <csignal>
#include <cstring>
#include <fstream>
#include <map>
#include <set>
#include <thread>
#include <string>
#include <vector>

#include "derivlab/config/textproto.h"
#include "derivlab/mcap/cdr.h"
#include "derivlab/mcap/reader.h"
#include "derivlab/mcap/writer.h"
#include "estimator.pb.h"
#include "lab_harness.h"

namespace derivlab::labtest {
namespace {

namespace fs = std::filesystem;

fs::path Source(const std::string& rel) { return fs::path(DERIVLAB_SOURCE_DIR) / rel; }

std::vector<const mcap::Message*> On(const mcap::Recording& r, const std::string& topic) {
  std::vector<const mcap::Message*> out;
  for (const auto& m : r.messages) {
    const mcap::Channel* c = r.ChannelOf(m);
    if (c != nullptr && c->topic == topic) out.push_back(&m);
  }
  return out;
}

// One recorded derivlab::msg::Estimate (idl/dds/lab_types.idl, XCDR1), as Est holds it.
Est DecodeEstimate(const mcap::Message& m, std::string* variant) {
  mcap::cdr::Reader c(m.data.data(), m.data.size());
  *variant = c.ReadString();
  c.ReadString();  // channel
  c.ReadString();  // estimator
  c.ReadString();  // source
  Est e{};
  e.seq = c.Read<std::uint64_t>();
  e.source_seq = c.Read<std::uint64_t>();
  e.sample_t_s = c.Read<double>();
  c.Read<double>();        // eval_t_s
  c.Read<std::int64_t>();  // source_pub_time_ns
  c.Read<std::int64_t>();  // pub_time_ns
  e.deriv = c.Read<std::uint8_t>();
  e.order = c.Read<std::uint8_t>();
  e.window_s = c.Read<double>();
  c.Read<double>();  // eval_offset_s
  for (int k = 0; k <= 6; ++k) c.Read<double>();  // d[MAX_ORDER + 1]
  e.value = c.Read<double>();
  e.predicted_delay_s = c.Read<double>();
  e.predicted_std = c.Read<double>();
  e.status = c.Read<std::int32_t>();
  e.reject = c.Read<std::int32_t>();
  e.revision = c.Read<std::uint32_t>();
  return e;
}

std::uint64_t Bits(double v) { return std::bit_cast<std::uint64_t>(v); }

// What an estimator computes for one sample, bit for bit ("" when equal).
std::string Differs(const Est& a, const Est& b) {
  std::string d;
  auto num = [&](const char* name, double x, double y) {
    if (Bits(x) != Bits(y)) d += std::string(" ") + name + " " + std::to_string(x) + " vs " + std::to_string(y);
  };
  auto whole = [&](const char* name, long long x, long long y) {
    if (x != y) d += std::string(" ") + name + " " + std::to_string(x) + " vs " + std::to_string(y);
  };
  num("value", a.value, b.value);
  num("predicted_std", a.predicted_std, b.predicted_std);
  num("predicted_delay_s", a.predicted_delay_s, b.predicted_delay_s);
  num("window_s", a.window_s, b.window_s);
  whole("source_seq", static_cast<long long>(a.source_seq), static_cast<long long>(b.source_seq));
  whole("order", a.order, b.order);
  whole("deriv", a.deriv, b.deriv);
  whole("status", a.status, b.status);
  whole("reject", a.reject, b.reject);
  whole("revision", a.revision, b.revision);
  return d;
}

// The estimator config `file` as the replay runs it: the same variants and settings, lossless
// delivery (keep-all estimates with flow control, handled on the waitset thread) so that a run
// as fast as the readers take it drops nothing. Built as the config message, printed as text.
fs::path LosslessCopy(const fs::path& dir, const fs::path& file) {
  auto cfg = config::LoadTextProto<config::EstimatorConfig>(file);
  cfg.set_lossless(true);
  std::string text;
  google::protobuf::TextFormat::PrintToString(cfg, &text);
  return WriteFile(dir, file.filename().string(), text);
}

// Replays `run` from its measurement `first` (index in `measurements`) on `domain` into one
// estimator of `config` (made lossless), with a recorder of the replayed stream; checks that
// every recorded estimate of `variant` is the replayed one bit for bit, and that the replayed
// measurements are the recorded bytes.
void ReplayInto(const fs::path& dir, const fs::path& run, int domain, const std::string& variant,
                const std::string& config, const std::map<std::uint64_t, Est>& recorded,
                const std::vector<const mcap::Message*>& measurements, std::size_t first) {
  SCOPED_TRACE(variant);
  UseDomain(domain);
  Collector col;  // this test's reader of the estimates, matched before the first sample
  Process recorder({Bin("derivlab-recorder"), "--config", Source("deploy/config/recorder.textproto").string(),
                    "--out", (dir / (variant + ".mcap")).string()},
                   dir / (variant + "-recorder.log"));
  Process est({Bin("derivlab-estimator"), "--config", LosslessCopy(dir, Source(config)).string()},
              dir / (variant + "-est.log"));
  ASSERT_TRUE(col.WaitForEstimators(1, 60)) << est.Log();
  // The recorded run's estimator got its first measurement `first` samples after the
  // recording's first one (it matched the plant later than the recorder): the replay starts
  // there, half a sampling interval before it.
  const auto pub = [&](std::size_t k) { return static_cast<double>(measurements[k]->publish_time_ns); };
  const double start_s = first == 0 ? 0.0 : ((pub(first - 1) + pub(first)) / 2 - pub(0)) * 1e-9;
  char start[32];
  std::snprintf(start, sizeof start, "%.9f", start_s);
  // Two readers of the measurements: the estimator and the recorder.
  const auto [rc, out] = RunToEnd({Bin("derivlab"), "replay", run.string(), "--rate", "max",
                                   "--topics", "derivlab/measurement", "--domain", std::to_string(domain),
                                   "--readers", "2", "--wait-for-readers", "60", "--start", start},
                                  300, dir / (variant + "-replay.log"));
  ASSERT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("readers matched: derivlab/measurement 2"), std::string::npos) << out;
  const std::size_t sent = measurements.size() - first;
  EXPECT_NE(out.find("replayed " + std::to_string(sent) + " messages"), std::string::npos) << out;
  // One estimate per replayed measurement.
  ASSERT_TRUE(col.WaitFor([&] { return col.Count(variant) >= sent; }, 120))
      << col.Count(variant) << " of " << sent << "\n" << est.Log();
  recorder.Signal(SIGTERM);
  ASSERT_TRUE(recorder.Wait(60));
  EXPECT_EQ(recorder.exit_code(), 0) << recorder.Log();

  std::map<std::uint64_t, Est> replayed;
  for (const Est& e : col.Estimates(variant)) replayed[Bits(e.sample_t_s)] = e;
  std::size_t missing = 0, different = 0;
  std::string first_problem;
  for (const auto& [t, e] : recorded) {
    const auto it = replayed.find(t);
    if (it == replayed.end()) {
      if (missing++ == 0 && first_problem.empty())
        first_problem = "missing at t = " + std::to_string(e.sample_t_s);
      continue;
    }
    const std::string d = Differs(e, it->second);
    if (!d.empty() && different++ == 0 && first_problem.empty())
      first_problem = "at t = " + std::to_string(e.sample_t_s) + ":" + d;
  }
  EXPECT_EQ(missing, 0u) << first_problem;
  EXPECT_EQ(different, 0u) << "of " << recorded.size() << ": " << first_problem;

  // The replayed measurements are the recorded bytes, in the recorded order; the replayed
  // run's estimates are of the same variant only.
  const mcap::Recording again = mcap::ReadFile(dir / (variant + ".mcap"));
  std::set<std::string> variants;
  for (const auto* m : On(again, "derivlab/estimate")) {
    std::string v;
    DecodeEstimate(*m, &v);
    variants.insert(v);
  }
  EXPECT_EQ(variants, (std::set<std::string>{variant}));
  const auto replayed_measurements = On(again, "derivlab/measurement");
  ASSERT_EQ(replayed_measurements.size(), sent);
  for (std::size_t k = 0; k < sent; ++k)
    ASSERT_EQ(replayed_measurements[k]->data, measurements[first + k]->data) << "measurement " << k;
}

// One recorded Chen A/B run: its measurements, per variant its estimates by sample time, and
// per variant the index of the recorded measurement its estimator started with
// (measurements.size() when the recording lacks it).
struct RecordedRun {
  mcap::Recording recording;
  std::vector<const mcap::Message*> measurements;
  std::map<std::string, std::map<std::uint64_t, Est>> estimates;
  std::map<std::string, std::size_t> first;
};

RecordedRun Record(const fs::path& dir, const fs::path& run) {
  RecordedRun r;
  const auto [lab_rc, lab_out] =
      RunToEnd({Bin("derivlab"), "lab", "up", Source("deploy/lab/chen-ab.textproto").string(),
                "--duration", "3", "--out", (dir / "lab").string(), "--record", run.string()},
               180, dir / "lab.log");
  EXPECT_EQ(lab_rc, 0) << lab_out;
  r.recording = mcap::ReadFile(run);
  EXPECT_TRUE(r.recording.ok()) << r.recording.Describe(r.recording.problems.front());
  r.measurements = On(r.recording, "derivlab/measurement");
  std::map<std::string, std::uint64_t> first_seq;  // variant -> its first input's Measurement.seq
  for (const auto* m : On(r.recording, "derivlab/estimate")) {
    std::string variant;
    const Est e = DecodeEstimate(*m, &variant);
    r.estimates[variant][Bits(e.sample_t_s)] = e;
    if (!first_seq.count(variant) || e.source_seq < first_seq[variant]) first_seq[variant] = e.source_seq;
  }
  for (const auto& [variant, seq] : first_seq) {
    r.first[variant] = r.measurements.size();
    for (std::size_t k = 0; k < r.measurements.size(); ++k) {
      mcap::cdr::Reader c(r.measurements[k]->data.data(), r.measurements[k]->data.size());
      c.ReadString();
      if (c.Read<std::uint64_t>() == seq) r.first[variant] = k;
    }
  }
  return r;
}

TEST(Replay, EstimatorsOnAReplayedRunComputeTheRecordedEstimatesBitForBit) {
  const auto dir = ScratchDir("replay_estimates");
  const fs::path run = dir / "run.mcap";
  UseDomain(183);
  // The estimators' streaming fit keeps running moments, so its bits depend on the first sample
  // it had: a bit-for-bit replay needs every input the recorded estimators had. The plant does
  // not wait for its readers, and the recorder may match it a few samples after an estimator
  // did (discovery on a loaded machine); such a run lacks inputs and is recorded again (at
  // most 4 runs).
  RecordedRun r;
  bool complete = false;
  for (int attempt = 0; attempt < 4 && !complete; ++attempt) {
    r = Record(dir, run);
    complete = r.first.size() == 2 && r.first.count("m1") && r.first.count("m2") &&
               r.first["m1"] < r.measurements.size() && r.first["m2"] < r.measurements.size();
  }
  ASSERT_TRUE(complete) << "in 4 runs the recorder always missed an input an estimator had";
  ASSERT_GT(r.measurements.size(), 500u);
  ASSERT_GT(r.estimates["m1"].size(), 500u);
  ASSERT_GT(r.estimates["m2"].size(), 500u);
  // One replay per estimator, each on its own domain, from the sample it started with.
  ReplayInto(dir, run, 184, "m1", "deploy/config/estimator-chen-m1.textproto", r.estimates["m1"],
             r.measurements, r.first["m1"]);
  ReplayInto(dir, run, 187, "m2", "deploy/config/estimator-chen-m2.textproto", r.estimates["m2"],
             r.measurements, r.first["m2"]);
}

// A recording of `n` measurements of source "synthetic" (Ts 1 ms) in small chunks, as the
// recorder stores them (CDR_LE, idl/dds/lab_types.idl), plus `garbage` samples that are no
// Measurement (a string length past the end).
fs::path SyntheticRecording(const fs::path& path, int n, int garbage = 0) {
  mcap::WriterOptions o;
  o.chunk_size_bytes = 8192;
  mcap::Writer w(path, o);
  const auto schema = w.AddSchema("derivlab::msg::Measurement", "omgidl", "");
  const auto ch = w.AddChannel(schema, "derivlab/measurement", "cdr");
  w.AddChannel(schema, "derivlab/lab_event", "cdr");  // a recorded topic without messages
  const std::uint64_t t0 = 1'700'000'000'000'000'000ULL;
  for (int k = 0; k < n; ++k) {
    mcap::cdr::Writer c;
    c.WriteString("synthetic");
    c.Write<std::uint64_t>(k);
    c.Write<double>(k * 1e-3);
    c.Write<double>(1e-3);
    c.Write<std::int64_t>(static_cast<std::int64_t>(t0 + k * 1'000'000ULL));
    c.Write<std::uint8_t>(1);
    for (int i = 0; i < 8; ++i) {
      c.WriteString(i == 0 ? "x" : "");
      c.Write<double>(i == 0 ? std::sin(k * 1e-2) : 0.0);
    }
    const std::uint64_t t = t0 + k * 1'000'000ULL;
    w.WriteMessage(ch, k, t, t, c.bytes().data(), c.bytes().size());
  }
  const std::uint8_t bad[] = {0x00, 0x01, 0x00, 0x00, 0xff, 0xff, 0xff, 0x7f};
  for (int g = 0; g < garbage; ++g) w.WriteMessage(ch, n + g, t0 + n * 1'000'000ULL, 0, bad, sizeof bad);
  w.Close();
  return path;
}

std::uint64_t Count(const fs::path& path, const std::string& topic) {
  mcap::ReadOptions ro;
  ro.keep_messages = false;
  const mcap::Recording r = mcap::ReadFile(path, ro);
  for (const auto& [id, c] : r.channels)
    if (c.topic == topic) return r.statistics.channel_message_counts.count(id) ? r.statistics.channel_message_counts.at(id) : 0;
  return 0;
}

TEST(Replay, CtrlCWhileWaitingForReadersStopsTheWait) {
  const auto dir = ScratchDir("replay_interrupted");
  const fs::path file = SyntheticRecording(dir / "run.mcap", 100);
  // Domain 189 has no reader: the replay would wait the full 300 s for one.
  Process replay({Bin("derivlab"), "replay", file.string(), "--domain", "189", "--wait-for-readers", "300"},
                 dir / "replay.log");
  for (int i = 0; i < 600 && replay.Log().find("waiting up to 300.0 s") == std::string::npos; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  ASSERT_NE(replay.Log().find("waiting up to 300.0 s"), std::string::npos) << replay.Log();
  replay.Signal(SIGINT);
  ASSERT_TRUE(replay.Wait(120)) << "still waiting after SIGINT:\n" << replay.Log();
  EXPECT_EQ(replay.exit_code(), 0) << replay.Log();
  const std::string log = replay.Log();
  EXPECT_NE(log.find("stopped while waiting for readers"), std::string::npos) << log;
  EXPECT_NE(log.find("replayed 0 messages"), std::string::npos) << log;
  EXPECT_NE(log.find("(stopped early)"), std::string::npos) << log;
  EXPECT_EQ(log.find("not enough readers after"), std::string::npos) << log;
}

TEST(Replay, ADamagedRecordingReplaysItsCompleteChunksThenNamesTheDamage) {
  const auto dir = ScratchDir("replay_damaged");
  const fs::path sound = SyntheticRecording(dir / "sound.mcap", 3000);
  const std::vector<std::string> flags = {"--rate", "max", "--domain", "185", "--wait-for-readers", "0"};
  auto replay = [&](const fs::path& file, std::vector<std::string> extra) {
    std::vector<std::string> argv = {Bin("derivlab"), "replay", file.string()};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return RunToEnd(argv, 120, dir / (file.stem().string() + ".log"));
  };
  {
    const auto [rc, out] = replay(sound, flags);
    EXPECT_EQ(rc, 0) << out;
    EXPECT_NE(out.find("replayed 3000 messages"), std::string::npos) << out;
    // Only derivlab/measurement of the defaults is recorded; not waiting is said.
    EXPECT_EQ(out.find("derivlab/ground_truth"), std::string::npos) << out;
    EXPECT_NE(out.find("not waiting for readers"), std::string::npos) << out;
  }
  // --start skips the recorded seconds before it: samples 1001..2999 (1 ms apart).
  {
    std::vector<std::string> from = flags;
    from.insert(from.end(), {"--start", "1.0005"});
    const auto [rc, out] = replay(sound, from);
    EXPECT_EQ(rc, 0) << out;
    EXPECT_NE(out.find("replayed 1999 messages"), std::string::npos) << out;
  }
  // Cut in the middle of the data: the chunks before the cut are replayed, then exit 1.
  std::ifstream in(sound, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const fs::path cut = dir / "cut.mcap";
  std::ofstream(cut, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size() * 6 / 10));
  const std::uint64_t complete = Count(cut, "derivlab/measurement");
  ASSERT_GT(complete, 0u);
  ASSERT_LT(complete, 3000u);
  {
    const auto [rc, out] = replay(cut, flags);
    EXPECT_EQ(rc, 1) << out;
    EXPECT_NE(out.find("replayed " + std::to_string(complete) + " messages"), std::string::npos) << out;
    EXPECT_NE(out.find("error: " + cut.string() + ": offset "), std::string::npos) << out;
  }
  // A sample whose bytes are no Measurement is not sent, and named.
  {
    const fs::path bad = SyntheticRecording(dir / "bad.mcap", 10, 1);
    const auto [rc, out] = replay(bad, flags);
    EXPECT_EQ(rc, 1) << out;
    EXPECT_NE(out.find("replayed 10 messages"), std::string::npos) << out;
    EXPECT_NE(out.find("derivlab/measurement sequence 10"), std::string::npos) << out;
    EXPECT_NE(out.find("not a sample of its type"), std::string::npos) << out;
  }
}

TEST(Replay, BadFlagsAndUnknownTopicsAreRefusedNamingTheValue) {
  const auto dir = ScratchDir("replay_flags");
  const fs::path file = SyntheticRecording(dir / "small.mcap", 10);
  auto run = [&](std::vector<std::string> extra) {
    std::vector<std::string> argv = {Bin("derivlab"), "replay", file.string()};
    if (extra.front() != "--domain") argv.insert(argv.end(), {"--domain", "185"});
    argv.insert(argv.end(), extra.begin(), extra.end());
    return RunToEnd(argv, 60, dir / "flags.log");
  };
  const auto expect_usage = [&](std::vector<std::string> extra, const std::string& message) {
    const auto [rc, out] = run(extra);
    EXPECT_EQ(rc, 2) << out;
    EXPECT_NE(out.find(message), std::string::npos) << out;
  };
  expect_usage({"--rate", "0"}, "--rate 0 is not a positive speed-up (1 = real time) or max");
  expect_usage({"--rate", "fast"}, "--rate fast is not a positive speed-up");
  expect_usage({"--rate", "-2"}, "--rate -2 is not a positive speed-up");
  expect_usage({"--domain", "300"}, "--domain 300 is not a DDS domain id 0..232");
  expect_usage({"--wait-for-readers", "-1"}, "--wait-for-readers -1.000 is not a time >= 0 s");
  expect_usage({"--readers", "0"}, "--readers 0 is below 1");
  expect_usage({"--start", "-1"}, "--start -1.000 is not a recorded time >= 0 s");
  expect_usage({"--topics", "derivlab/measurement,"}, "--topics 'derivlab/measurement,' has an empty item");
  {
    const auto [rc, out] = run({"--topics", "derivlab/estimate"});
    EXPECT_EQ(rc, 1) << out;
    EXPECT_NE(out.find(file.string() + ": topic \"derivlab/estimate\" is not recorded; recorded "
                                       "topics: derivlab/lab_event, derivlab/measurement"),
              std::string::npos)
        << out;
  }
  {
    const auto [rc, out] = RunToEnd({Bin("derivlab"), "replay", (dir / "none.mcap").string()}, 60,
                                    dir / "none.log");
    EXPECT_EQ(rc, 1) << out;
    EXPECT_NE(out.find("none.mcap: cannot open"), std::string::npos) << out;
  }
}

}  // namespace
}  // namespace derivlab::labtest
