// derivlab-recorder end to end: real lab processes on loopback DDS, the recording read back
// with derivlab::mcap and its CDR decoded with mcap::cdr.
#include <gtest/gtest.h>
#include <signal.h>

#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <thread>

#include "derivlab/dds/qos.h"
#include "derivlab/dds/topic.h"
#include "derivlab/mcap/cdr.h"
#include "derivlab/mcap/reader.h"
#include "derivlab/msg/topics.h"
#include "lab_harness.h"

namespace derivlab {
namespace {
namespace fs = std::filesystem;

/// Messages per topic.
std::map<std::string, std::uint64_t> Counts(const mcap::Recording& r) {
  std::map<std::string, std::uint64_t> c;
  for (const auto& m : r.messages) {
    const auto* ch = r.ChannelOf(m);
    if (ch) ++c[ch->topic];
  }
  return c;
}

std::vector<const mcap::Message*> On(const mcap::Recording& r, const std::string& topic) {
  std::vector<const mcap::Message*> out;
  for (const auto& m : r.messages) {
    const auto* ch = r.ChannelOf(m);
    if (ch && ch->topic == topic) out.push_back(&m);
  }
  return out;
}

const mcap::Metadata* FindMetadata(const mcap::Recording& r, const std::string& name) {
  for (const auto& m : r.metadata)
    if (m.name == name) return &m;
  return nullptr;
}

fs::path RecorderConfig(const fs::path& dir, const std::string& extra = "") {
  return labtest::WriteFile(dir, "recorder.textproto", "name: \"recorder\"\n" + extra);
}

TEST(Recorder, RecordsAChenLabRunThatTheMonitorSaw) {
  labtest::UseDomain(110);
  const auto dir = labtest::ScratchDir("recorder-chen");
  const fs::path run = dir / "run.mcap";
  auto [code, out] = labtest::RunToEnd(
      {labtest::Bin("derivlab"), "lab", "up", DERIVLAB_SOURCE_DIR "/deploy/lab/chen-ab.textproto",
       "--duration", "6", "--out", (dir / "out").string(), "--record", run.string()},
      240, dir / "lab.log");
  ASSERT_EQ(code, 0) << out;
  EXPECT_NE(out.find("lab | recording: " + run.string()), std::string::npos) << out;

  const mcap::Recording r = mcap::ReadFile(run);
  for (const auto& p : r.problems) ADD_FAILURE() << r.Describe(p);
  EXPECT_TRUE(r.summary_intact);
  EXPECT_TRUE(r.data_end_found);
  const auto* meta = FindMetadata(r, "derivlab");
  ASSERT_NE(meta, nullptr);
  EXPECT_FALSE(meta->metadata.at("version").empty());
  EXPECT_NE(meta->metadata.at("recorder_config").find("out: \"" + run.string() + "\""),
            std::string::npos);

  // One channel per derivlab/* topic, CDR with the type's omgidl schema.
  std::map<std::string, const mcap::Channel*> channels;
  for (const auto& [id, ch] : r.channels) channels[ch.topic] = &ch;
  for (const auto& [topic, type] :
       std::map<std::string, std::string>{{"derivlab/measurement", "derivlab::msg::Measurement"},
                                          {"derivlab/ground_truth", "derivlab::msg::GroundTruth"},
                                          {"derivlab/estimate", "derivlab::msg::Estimate"},
                                          {"derivlab/health", "derivlab::msg::ServiceHealth"}}) {
    ASSERT_TRUE(channels.count(topic)) << topic;
    EXPECT_EQ(channels[topic]->message_encoding, "cdr");
    const auto* schema = r.SchemaOf(*channels[topic]);
    ASSERT_NE(schema, nullptr) << topic;
    EXPECT_EQ(schema->name, type);
    EXPECT_EQ(schema->encoding, "omgidl");
    EXPECT_NE(std::string(schema->data.begin(), schema->data.end()).find("struct Measurement"),
              std::string::npos);
  }

  // What the monitor received the recorder received too: in a recorded lab the plant and the
  // estimators wait for the recorder's readers before their first sample, so the recording
  // holds every sample any reader got (the measurements below start at the plant's first).
  // The per-topic counts are in the metadata and the summary.
  std::ifstream rf(dir / "out" / "report.json");
  ASSERT_TRUE(rf) << "no report.json";
  const auto report = nlohmann::json::parse(rf);
  std::uint64_t monitor_estimates = 0;
  for (const auto& v : report.at("variants"))
    monitor_estimates += v.at("received").get<std::uint64_t>();
  const auto counts = Counts(r);
  EXPECT_GT(monitor_estimates, 0u);
  EXPECT_GE(counts.at("derivlab/estimate"), monitor_estimates);
  ASSERT_TRUE(report.contains("truth_samples"));
  EXPECT_GE(counts.at("derivlab/ground_truth"), report.at("truth_samples").get<std::uint64_t>());
  EXPECT_EQ(counts.at("derivlab/ground_truth"), counts.at("derivlab/measurement"))
      << "the plant writes one ground truth per measurement";
  // A normal end is not a fault: the lab's writers going away is logged without a warning.
  for (std::size_t pos = out.find("recorder"); pos != std::string::npos;
       pos = out.find("recorder", pos + 1)) {
    const std::string line = out.substr(pos, out.find('\n', pos) - pos);
    EXPECT_EQ(line.find("liveliness lost"), std::string::npos) << line;
  }
  const auto* final_counts = FindMetadata(r, "derivlab.counts");
  ASSERT_NE(final_counts, nullptr);
  EXPECT_EQ(final_counts->metadata.at("derivlab/measurement"),
            std::to_string(counts.at("derivlab/measurement")));
  ASSERT_TRUE(r.summary_statistics);
  EXPECT_EQ(r.summary_statistics->message_count, r.messages.size());

  // Every measurement decodes from its CDR: the plant's samples without a gap, t = k Ts.
  const auto measurements = On(r, "derivlab/measurement");
  ASSERT_GT(measurements.size(), 100u);
  std::uint64_t expect_seq = 0;  // from the plant's first sample
  std::uint32_t expect_sequence = 0;
  for (const auto* m : measurements) {
    mcap::cdr::Reader cdr(m->data.data(), m->data.size());
    const std::string source = cdr.ReadString();
    const auto seq = cdr.Read<std::uint64_t>();
    const auto t_s = cdr.Read<double>();
    const auto ts_s = cdr.Read<double>();
    const auto pub_ns = cdr.Read<std::int64_t>();
    const auto count = cdr.Read<std::uint8_t>();
    ASSERT_GE(count, 1);
    const std::string channel = cdr.ReadString();
    const double value = cdr.Read<double>();
    EXPECT_EQ(source, "chen");
    ASSERT_EQ(seq, expect_seq) << "a measurement is missing";
    expect_seq = seq + 1;
    EXPECT_NEAR(t_s, static_cast<double>(seq) * ts_s, 1e-9);
    EXPECT_DOUBLE_EQ(ts_s, 0.001);
    EXPECT_EQ(channel, "x1");
    EXPECT_TRUE(std::isfinite(value));
    EXPECT_GT(pub_ns, 0);
    EXPECT_EQ(m->sequence, expect_sequence++);
    EXPECT_GE(m->log_time_ns + 1000000000ull, m->publish_time_ns)
        << "receive time before publication";
  }
}

TEST(Recorder, ScenarioRecordHoldsThePendulumRunFromItsFirstStep) {
  labtest::UseDomain(112);
  const auto dir = labtest::ScratchDir("recorder-scenario");
  const fs::path run = dir / "scenario.mcap";
  auto [code, out] = labtest::RunToEnd(
      {labtest::Bin("derivlab"), "scenario", "--no-plot", "--no-backup", "--out",
       (dir / "out").string(), "--record", run.string()},
      400, dir / "scenario.log");
  ASSERT_EQ(code, 0) << out;
  EXPECT_NE(out.find("recording: " + run.string()), std::string::npos) << out;
  const mcap::Recording r = mcap::ReadFile(run);
  for (const auto& p : r.problems) ADD_FAILURE() << r.Describe(p);
  EXPECT_TRUE(r.summary_intact);
  auto counts = Counts(r);
  // The lockstep plant waits for the recorder: every step from the first, each with its
  // ground truth, and the controller's commands.
  const auto measurements = On(r, "derivlab/measurement");
  ASSERT_GT(measurements.size(), 100u);
  for (std::size_t k = 0; k < measurements.size(); ++k) {
    mcap::cdr::Reader cdr(measurements[k]->data.data(), measurements[k]->data.size());
    cdr.ReadString();
    ASSERT_EQ(cdr.Read<std::uint64_t>(), k) << "a step is missing";
  }
  EXPECT_EQ(counts["derivlab/ground_truth"], measurements.size());
  EXPECT_GE(counts["derivlab/control_command"] + 1, measurements.size());
  EXPECT_GT(counts["derivlab/estimate"], 0u);
  EXPECT_GT(counts["derivlab/health"], 0u);
  EXPECT_GT(counts["derivlab/lab_event"], 0u);
}

TEST(Recorder, ALateRecorderGetsTheTransientLocalTopicsAndAKillLeavesTheFlushedChunks) {
  labtest::UseDomain(111);
  const auto dir = labtest::ScratchDir("recorder-late");
  dds::Participant p;
  dds::Writer<derivlab_msg_EstimatorControl> control(p, dds::ControlQos());
  dds::Writer<derivlab_msg_LabEvent> events(p, dds::EventQos());
  dds::Writer<derivlab_msg_Measurement> meas(p,
                                             dds::SensorStreamQos(0.001, dds::Delivery::kLossless));
  derivlab_msg_EstimatorControl c{};
  msg::SetName(c.variant_id, "late-m3");
  msg::SetName(c.estimator, "est-x");
  c.action = derivlab_msg_CONTROL_ADD;
  c.order = 3;
  ASSERT_TRUE(control.Write(c));
  derivlab_msg_LabEvent e{};
  msg::SetName(e.source, "tester");
  e.seq = 1;
  e.kind = derivlab_msg_EVENT_FINISHED;
  ASSERT_TRUE(events.Write(e));

  // Started after the samples were written: durability hands it both.
  const fs::path run = dir / "late.mcap";
  labtest::Process rec({labtest::Bin("derivlab-recorder"), "--config", RecorderConfig(dir).string(),
                        "--out", run.string()},
                       dir / "recorder.log");
  ASSERT_TRUE(meas.WaitForReaders(1, 30)) << rec.Log();
  constexpr int kSamples = 200;
  for (int k = 0; k < kSamples; ++k) {
    derivlab_msg_Measurement m{};
    msg::SetName(m.source, "plant-x");
    m.seq = static_cast<std::uint64_t>(k);
    m.ts_s = 0.001;
    m.t_s = k * 0.001;
    m.count = 1;
    msg::SetName(m.channels[0].name, "x1");
    m.channels[0].value = 0.5 * k;
    ASSERT_TRUE(meas.Write(m));
  }
  // No message follows: only the flush timer puts the open chunk into the file.
  auto read_all = [&] { return mcap::ReadFile(run); };
  bool complete = false;
  for (int i = 0; i < 300 && !complete; ++i) {
    const auto r = read_all();
    auto c = Counts(r);
    complete = c["derivlab/measurement"] == kSamples && c["derivlab/estimator_control"] >= 1 &&
               c["derivlab/lab_event"] >= 1;
    if (!complete) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_TRUE(complete) << rec.Log();
  rec.Signal(SIGKILL);
  ASSERT_TRUE(rec.Wait(30));

  const auto r = read_all();
  EXPECT_FALSE(r.summary_intact) << "killed: no summary";
  const auto counts = Counts(r);
  EXPECT_EQ(counts.at("derivlab/measurement"), static_cast<std::uint64_t>(kSamples));
  ASSERT_NE(FindMetadata(r, "derivlab"), nullptr);
  const auto controls = On(r, "derivlab/estimator_control");
  ASSERT_EQ(controls.size(), 1u);
  mcap::cdr::Reader cc(controls[0]->data.data(), controls[0]->data.size());
  EXPECT_EQ(cc.ReadString(), "late-m3");
  const auto ev = On(r, "derivlab/lab_event");
  ASSERT_EQ(ev.size(), 1u);
  mcap::cdr::Reader ec(ev[0]->data.data(), ev[0]->data.size());
  EXPECT_EQ(ec.ReadString(), "tester");
  EXPECT_EQ(ec.Read<std::uint64_t>(), 1u);
  const auto ms = On(r, "derivlab/measurement");
  for (int k = 0; k < kSamples; ++k) {
    mcap::cdr::Reader mc(ms[k]->data.data(), ms[k]->data.size());
    EXPECT_EQ(mc.ReadString(), "plant-x");
    EXPECT_EQ(mc.Read<std::uint64_t>(), static_cast<std::uint64_t>(k));
  }
}

TEST(Recorder, AWriteErrorEndsItWithAClearErrorAndBadConfigIsRefused) {
  labtest::UseDomain(113);
  const auto dir = labtest::ScratchDir("recorder-errors");
  auto [code, out] =
      labtest::RunToEnd({labtest::Bin("derivlab-recorder"), "--config",
                         RecorderConfig(dir).string(), "--out", "/dev/full", "--duration", "5"},
                        60, dir / "full.log");
  EXPECT_EQ(code, 1) << out;
  EXPECT_NE(out.find("/dev/full"), std::string::npos) << out;
  EXPECT_NE(out.find("No space left on device"), std::string::npos) << out;

  const auto bad = labtest::WriteFile(dir, "bad.textproto", "flush_period_s: 2\n");
  std::tie(code, out) = labtest::RunToEnd(
      {labtest::Bin("derivlab-recorder"), "--config", bad.string()}, 60, dir / "bad.log");
  EXPECT_EQ(code, 2) << out;
  EXPECT_NE(out.find(bad.string() + ": field \"flush_period_s\": value 2"), std::string::npos)
      << out;
}

TEST(Recorder, KeepExistingAddsARecordingInsteadOfReplacingOne) {
  labtest::UseDomain(186);
  const auto dir = labtest::ScratchDir("recorder-keep");
  const auto cfg = RecorderConfig(dir, "keep_existing: true\nduration_s: 1\n");
  const fs::path run = dir / "run.mcap";
  for (int i = 0; i < 2; ++i) {
    auto [code, out] = labtest::RunToEnd(
        {labtest::Bin("derivlab-recorder"), "--config", cfg.string(), "--out", run.string()}, 60,
        dir / ("keep" + std::to_string(i) + ".log"));
    ASSERT_EQ(code, 0) << out;
  }
  const auto first = mcap::ReadFile(run);
  const auto second = mcap::ReadFile(dir / "run-2.mcap");
  // Both are whole recordings (closed, with the recorder's metadata).
  EXPECT_TRUE(first.ok()) << first.problems.size() << " problem(s) in " << run;
  EXPECT_TRUE(second.ok()) << second.problems.size() << " problem(s) in run-2.mcap";
  EXPECT_NE(FindMetadata(first, "derivlab"), nullptr);
  EXPECT_NE(FindMetadata(second, "derivlab"), nullptr);
  EXPECT_FALSE(fs::exists(dir / "run-3.mcap"));
}

}  // namespace
}  // namespace derivlab
