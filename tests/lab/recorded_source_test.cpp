// The recorded plant in the live lab on its two kinds of input, scored by derivlab-monitor:
// a recording of a real Chen run (derivlab lab up --record) played back is scored against the
// recording's ground truth, as the live run was; a CSV log without truth is scored against the
// offline reference, which the monitor names without a hand-set `reference` (a hand-set one
// wins); bad recordings stop derivlab-plant at its start naming the file, and a damaged one
// plays its complete chunks and says so. DDS domains 143-145. No timing asserts.
#include <gtest/gtest.h>
#include <signal.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <tuple>
#include <string>

#include "../plant/lab_recording.h"
#include "derivlab/mcap/writer.h"
#include "lab_harness.h"

namespace derivlab::labtest {
namespace {
namespace fs = std::filesystem;

nlohmann::json ReadJson(const fs::path& file) {
  std::ifstream in(file);
  if (!in) return nullptr;
  return nlohmann::json::parse(in);
}

const nlohmann::json* Variant(const nlohmann::json& report, const std::string& id) {
  for (const auto& v : report.at("variants"))
    if (v.at("id") == id) return &v;
  return nullptr;
}

std::string Estimator(const std::string& name, double ts_s, const std::string& source, const std::string& channel) {
  return "name: \"" + name + "\"\nts_s: " + std::to_string(ts_s) + "\nsigma: 0.01\nsource: \"" + source +
         "\"\nlossless: true\nhistory_s: 0.2\nhealth_period_s: 0.5\n"
         "variant { id: \"m1\" channel: \"" + channel + "\" deriv: 1 order: 1 window_s: 0.05 at: \"end\" }\n";
}

std::string Monitor(const std::string& name, double ts_s, const std::string& source, const fs::path& out,
                    const std::string& extra = "") {
  return "name: \"" + name + "\"\nts_s: " + std::to_string(ts_s) + "\nsource: \"" + source + "\"\nout: \"" +
         out.string() + "\"\nplots: false\ndelay_window_s: 1\ntable_period_s: 1\nhealth_period_s: 0.5\n" + extra;
}

// Stops the consumers once the plant has ended, and waits for the monitors' reports.
void StopAll(std::vector<Process*> procs) {
  for (Process* p : procs) p->Signal(SIGTERM);
  for (Process* p : procs) ASSERT_TRUE(p->Wait(60)) << p->Log();
}

TEST(RecordedSource, AChenRecordingPlaysBackWithItsGroundTruthAsTheTruth) {
  UseDomain(143);
  const auto dir = ScratchDir("recorded-source-mcap");
  const fs::path run = dir / "run.mcap";
  auto [code, out] = RunToEnd({Bin("derivlab"), "lab", "up", DERIVLAB_SOURCE_DIR "/deploy/lab/chen-ab.textproto",
                               "--duration", "4", "--out", (dir / "live").string(), "--record", run.string()},
                              240, dir / "live.log");
  ASSERT_EQ(code, 0) << out;
  const nlohmann::json live = ReadJson(dir / "live" / "report.json");
  ASSERT_FALSE(live.is_null()) << out;
  ASSERT_NE(Variant(live, "m1"), nullptr) << live.dump(2);

  Process monitor({Bin("derivlab-monitor"), "--config",
                   WriteFile(dir, "monitor.textproto", Monitor("monitor", 0.001, "chen", dir / "replay"))},
                  dir / "monitor.log");
  Process est({Bin("derivlab-estimator"), "--config",
               WriteFile(dir, "est.textproto", Estimator("est-m1", 0.001, "chen", "x1"))},
              dir / "est.log");
  Process plant({Bin("derivlab-plant"), "--config",
                 WriteFile(dir, "plant.textproto",
                           "name: \"chen\"\nwait_for_subscribers: 1\nwait_for_truth_subscribers: 1\n"
                           "start_timeout_s: 60\nhealth_period_s: 0.5\n"
                           "recorded { file: \"run.mcap\" channels: \"x1\" channels: \"x2\" rate: 0 }\n")},
                dir / "plant.log");
  ASSERT_TRUE(plant.Wait(180)) << plant.Log();
  EXPECT_EQ(plant.exit_code(), 0) << plant.Log();
  EXPECT_EQ(plant.Log().find("not the truth"), std::string::npos) << plant.Log();
  StopAll({&est, &monitor});

  const nlohmann::json replay = ReadJson(dir / "replay" / "report.json");
  ASSERT_FALSE(replay.is_null()) << monitor.Log();
  EXPECT_FALSE(replay.contains("reference")) << replay.dump(2);
  EXPECT_EQ(monitor.Log().find("reference:"), std::string::npos) << monitor.Log();
  const nlohmann::json* m1 = Variant(replay, "m1");
  ASSERT_NE(m1, nullptr) << replay.dump(2);
  EXPECT_GT(m1->at("matched").get<double>(), 1000) << m1->dump(2);
  // The same measurements through the same design, scored against the same truth: the replay's
  // error is the live run's (but for the few first samples the recorder may have missed).
  const double live_rmse = Variant(live, "m1")->at("rmse").get<double>();
  const double replay_rmse = m1->at("rmse").get<double>();
  EXPECT_GT(replay_rmse, 0.8 * live_rmse) << replay_rmse << " vs " << live_rmse;
  EXPECT_LT(replay_rmse, 1.25 * live_rmse) << replay_rmse << " vs " << live_rmse;
}

TEST(RecordedSource, ALogWithoutTruthIsScoredAgainstTheReferenceTheMonitorNames) {
  UseDomain(144);
  const auto dir = ScratchDir("recorded-source-reference");
  Process automatic({Bin("derivlab-monitor"), "--config",
                     WriteFile(dir, "auto.textproto", Monitor("mon-auto", 0.002, "log", dir / "auto"))},
                    dir / "auto.log");
  Process hand({Bin("derivlab-monitor"), "--config",
                WriteFile(dir, "hand.textproto",
                          Monitor("mon-hand", 0.002, "log", dir / "hand", "reference: \"my own estimate\"\n"))},
               dir / "hand.log");
  Process est({Bin("derivlab-estimator"), "--config", WriteFile(dir, "est.textproto", Estimator("est", 0.002, "log", "x"))},
              dir / "est.log");
  Process plant({Bin("derivlab-plant"), "--config",
                 WriteFile(dir, "plant.textproto",
                           "name: \"log\"\nwait_for_subscribers: 1\nwait_for_truth_subscribers: 2\n"
                           "start_timeout_s: 60\nhealth_period_s: 0.5\nrecorded { file: \"" DERIVLAB_SOURCE_DIR
                           "/deploy/data/sine-jitter.csv\" channels: \"x\" rate: 0 reference { order: 2 window_s: 0.05 } }\n")},
                dir / "plant.log");
  ASSERT_TRUE(plant.Wait(180)) << plant.Log();
  EXPECT_EQ(plant.exit_code(), 0) << plant.Log();
  StopAll({&est, &automatic, &hand});

  const std::string want = "offline estimate (M=2, T=0.05 s)";
  const nlohmann::json a = ReadJson(dir / "auto" / "report.json");
  ASSERT_FALSE(a.is_null()) << automatic.Log();
  EXPECT_EQ(a.value("reference", ""), want) << a.dump(2);
  EXPECT_NE(automatic.Log().find("reference: " + want + ", not the truth"), std::string::npos) << automatic.Log();
  ASSERT_NE(Variant(a, "m1"), nullptr) << a.dump(2);
  EXPECT_GT(Variant(a, "m1")->at("matched").get<double>(), 1000);
  // The configured reference wins over the plant's.
  const nlohmann::json h = ReadJson(dir / "hand" / "report.json");
  ASSERT_FALSE(h.is_null()) << hand.Log();
  EXPECT_EQ(h.value("reference", ""), "my own estimate") << h.dump(2);
  EXPECT_NE(hand.Log().find("reference: my own estimate, not the truth"), std::string::npos) << hand.Log();
}

// A recording written here: source "log", channel x, no ground truth; small chunks.
fs::path WriteRecording(const fs::path& file, bool with_measurements) {
  mcap::WriterOptions options;
  options.chunk_size_bytes = 4096;
  mcap::Writer w(file, options);
  const auto schema = w.AddSchema("derivlab::msg::Measurement", "omgidl", "module derivlab { };\n");
  const auto channel = w.AddChannel(schema, with_measurements ? "derivlab/measurement" : "derivlab/health", "cdr");
  for (int k = 0; k < 2000; ++k) {
    const auto m = plant::testing::EncodeMeasurement("log", k, 0.002 * k, {{"x", std::sin(0.002 * k)}});
    w.WriteMessage(channel, k, 1000 + k, 1000 + k, m.data(), m.size());
  }
  w.Close();
  return file;
}

TEST(RecordedSource, BadRecordingsStopThePlantAtItsStartNamingTheFile) {
  UseDomain(145);
  const auto dir = ScratchDir("recorded-source-bad");
  const auto run_plant = [&](const std::string& file, const std::string& log) {
    return RunToEnd({Bin("derivlab-plant"), "--config",
                     WriteFile(dir, log + ".textproto", "name: \"log\"\nrecorded { file: \"" + file +
                                                            "\" channels: \"x\" rate: 0 }\n")},
                    120, dir / (log + ".log"));
  };
  WriteFile(dir, "text.mcap", "t,x\n0,1\n0.002,2\n");
  auto [code, out] = run_plant("text.mcap", "not-mcap");
  EXPECT_NE(code, 0) << out;
  EXPECT_NE(out.find((dir / "text.mcap").string()), std::string::npos) << out;
  EXPECT_NE(out.find("not an MCAP file"), std::string::npos) << out;

  WriteRecording(dir / "health.mcap", false);
  std::tie(code, out) = run_plant("health.mcap", "no-measurements");
  EXPECT_NE(code, 0) << out;
  EXPECT_NE(out.find((dir / "health.mcap").string() + ": no derivlab/measurement channel"), std::string::npos) << out;

  // Cut in the middle (a recorder killed mid-run): the complete chunks play, the end says so.
  const fs::path cut = WriteRecording(dir / "cut.mcap", true);
  fs::resize_file(cut, fs::file_size(cut) / 2);
  std::tie(code, out) = run_plant("cut.mcap", "damaged");
  EXPECT_EQ(code, 0) << out;
  EXPECT_NE(out.find("the recording is damaged: " + cut.string() + ": offset "), std::string::npos) << out;
}

}  // namespace
}  // namespace derivlab::labtest
