// Multi-process tests of the live A/B monitor: real derivlab-plant, derivlab-estimator and
// derivlab-monitor processes on loopback DDS (each test its own domain, 40-59), judged from the
// monitor's report.json and its summaries on derivlab/variant_summary. Tolerances are in samples or percent and hold on a loaded machine;
// nothing here asserts a speed.
//
// Choice of noise and window: Chen's x1 with Ts = 1 ms, T = 50 ms, sensor sigma = 1. The
// monitor's noise figure (x̂ minus the same FIR on the noiseless truth) contains no model bias
// at all; sigma = 1 is chosen so that the noise also dominates the bias in the plain residual
// after the delay is taken out (error_std_aligned): the fit's model bias on Chen's x1' is
// ~1.8 (M = 1) and ~6 (M = 2) in RMS, against predicted noise stds of 9.5 and 37, so bias adds
// under 2 % to that residual and both figures can be held to 10 % of the prediction. Over 15 s
// (15 000 correlated estimates, window 51 samples) the std estimate itself scatters by ~2 %.

#include <cmath>
#include <map>
#include <string>

#include <gtest/gtest.h>

#include "derivlab/dds/topic.h"
#include "derivlab/dds/waitset.h"
#include "derivlab/version.h"
#include "derivlab/msg/topics.h"
#include "lab_process.h"

namespace derivlab::monitor::testing {
namespace {

constexpr double kTs = 1e-3;
constexpr double kSigma = 2.0;
constexpr double kWindow = 0.05;

std::string PlantConfig(double duration_s) {
  return "name: \"chen\"\nts_s: 0.001\nduration_s: " + std::to_string(duration_s) +
         "\npacing: REALTIME\nnoise { sigma: " + std::to_string(kSigma) +
         " seed: 7 }\nhealth_period_s: 1\nchen {}\n";
}

std::string EstimatorConfig(const std::string& name, const std::string& id, int order) {
  return "name: \"" + name + "\"\nts_s: 0.001\nsigma: " + std::to_string(kSigma) +
         "\nsource: \"chen\"\nhistory_s: 0.2\nhealth_period_s: 1\n"
         "variant { id: \"" + id + "\" channel: \"x1\" deriv: 1 order: " + std::to_string(order) +
         " window_s: 0.05 at: \"end\" }\n";
}

std::string MonitorConfig() {
  return "name: \"monitor\"\nts_s: 0.001\nsource: \"chen\"\ndelay_window_s: 4\n"
         "record_s: 5\nplots: false\nhealth_period_s: 1\n";
}

/// Starts the monitor and the estimators, waits for discovery, runs the plant for `plant_s`
/// (calling `during(lab)` right after the plant started), then stops the monitor and returns
/// its report.
template <class During>
nlohmann::json RunLab(Lab& lab, const std::vector<std::pair<std::string, std::string>>& estimators,
                      double plant_s, During during) {
  lab.Start("monitor", "derivlab-monitor", {"--config", lab.Write("monitor.textproto", MonitorConfig())});
  for (const auto& [name, cfg] : estimators) {
    lab.Start(name, "derivlab-estimator", {"--config", lab.Write(name + ".textproto", cfg)});
  }
  Lab::Sleep(2.0);  // discovery, so the readers see the stream from its first sample
  lab.Start("plant", "derivlab-plant", {"--config", lab.Write("plant.textproto", PlantConfig(plant_s))});
  during(lab);
  EXPECT_EQ(lab.Wait("plant", plant_s + 60), 0) << lab.Logs();
  Lab::Sleep(1.0);
  EXPECT_EQ(lab.Stop("monitor", 60), 0) << lab.Logs();
  for (const auto& [name, cfg] : estimators) lab.Stop(name);
  return lab.Report();
}

void ExpectInSequence(const nlohmann::json& v) {
  EXPECT_EQ(v["sequence_gaps"], 0) << v.dump(1);
  EXPECT_EQ(v["duplicates"], 0);
  EXPECT_EQ(v["out_of_order"], 0);
}

void ExpectNoiseNearPrediction(const nlohmann::json& v) {
  const double pred = v["noise_std_predicted"].get<double>();
  EXPECT_NEAR(v["noise_std_measured"].get<double>() / pred, 1.0, 0.10) << v.dump(1);
  EXPECT_NEAR(v["error_std_aligned"].get<double>() / pred, 1.0, 0.10) << v.dump(1);
}

TEST(MonitorLab, ABDelayAndNoiseMatchTheTheory) {
  Lab lab("monitor-ab", 40);
  const double plant_s = 15;
  const auto report = RunLab(lab,
                             {{"est-m1", EstimatorConfig("est-m1", "m1", 1)},
                              {"est-m2", EstimatorConfig("est-m2", "m2", 2)}},
                             plant_s, [](Lab&) {});
  ASSERT_TRUE(report.contains("variants")) << lab.Logs();
  const auto m1 = Variant(report, "m1");
  const auto m2 = Variant(report, "m2");
  ASSERT_FALSE(m1.is_null()) << report.dump(1) << lab.Logs();
  ASSERT_FALSE(m2.is_null()) << report.dump(1) << lab.Logs();
  for (const auto* v : {&m1, &m2}) {
    // Every measurement of the run gave an estimate (a few may precede discovery).
    EXPECT_GE((*v)["received"].get<double>(), 0.95 * plant_s / kTs) << v->dump(1);
    EXPECT_GE((*v)["matched"].get<double>(), 0.95 * plant_s / kTs);
    ExpectInSequence(*v);
    EXPECT_EQ((*v)["source_gaps"], 0);
    EXPECT_EQ((*v)["liveliness_lost"], 0);
    EXPECT_GT((*v)["latency_p50_s"].get<double>(), 0.0);
    EXPECT_GE((*v)["latency_p99_s"].get<double>(), (*v)["latency_p50_s"].get<double>());
    EXPECT_NEAR((*v)["window_s"].get<double>(), kWindow, 1e-12);
    ExpectNoiseNearPrediction(*v);
  }
  // Theorem 1: M = j lags by T/2 (within 2 samples); M = j+1 under 3 samples.
  EXPECT_NEAR(m1["delay_predicted_s"].get<double>(), kWindow / 2, 1e-9);
  EXPECT_NEAR(m1["delay_measured_s"].get<double>(), kWindow / 2, 2 * kTs) << m1.dump(1);
  EXPECT_LT(std::abs(m2["delay_measured_s"].get<double>()), 3 * kTs) << m2.dump(1);
  // M = j+1 trades its delay for noise.
  EXPECT_GT(m2["noise_std_predicted"].get<double>(), 2 * m1["noise_std_predicted"].get<double>());
}

TEST(MonitorLab, HotSwapDelayFollowsTheNewDesign) {
  Lab lab("monitor-swap", 41);
  const double plant_s = 22;
  const auto report =
      RunLab(lab, {{"est-a", EstimatorConfig("est-a", "a", 1)}}, plant_s, [](Lab& l) {
        Lab::Sleep(7.0);
        EXPECT_EQ(l.RunToEnd("swap-up", "derivlab", {"lab", "set-variant", "--id", "a", "--order", "2"}), 0)
            << l.Logs();
        Lab::Sleep(7.0);
        EXPECT_EQ(l.RunToEnd("swap-down", "derivlab", {"lab", "set-variant", "--id", "a", "--order", "1"}), 0)
            << l.Logs();
        Lab::Sleep(6.0);
        EXPECT_EQ(l.RunToEnd("remove", "derivlab", {"lab", "remove-variant", "--id", "a"}), 0) << l.Logs();
      });
  const auto a = Variant(report, "a");
  ASSERT_FALSE(a.is_null()) << report.dump(1) << lab.Logs();
  // Removed on purpose at the end: reported as such, not as a lost writer.
  EXPECT_EQ(a["liveliness"], "removed") << a.dump(1);
  EXPECT_EQ(a["liveliness_lost"], 0);
  // No missing output and no skipped input across both swaps.
  ExpectInSequence(a);
  EXPECT_EQ(a["source_gaps"], 0);
  const auto& seg = a["segments"];
  ASSERT_EQ(seg.size(), 3u) << a.dump(1) << lab.Logs();
  EXPECT_EQ(seg[0]["order"], 1);
  EXPECT_EQ(seg[1]["order"], 2);
  EXPECT_EQ(seg[2]["order"], 1);
  EXPECT_EQ(seg[1]["first_seq"].get<long>(), seg[0]["last_seq"].get<long>() + 1);
  EXPECT_EQ(seg[2]["first_seq"].get<long>(), seg[1]["last_seq"].get<long>() + 1);
  // The delay measured after each swap is the new design's.
  EXPECT_NEAR(seg[0]["delay_measured_s"].get<double>(), kWindow / 2, 2 * kTs) << seg.dump(1);
  EXPECT_LT(std::abs(seg[1]["delay_measured_s"].get<double>()), 3 * kTs) << seg.dump(1);
  EXPECT_NEAR(seg[1]["delay_predicted_s"].get<double>(), 0.0, 1e-9);
  EXPECT_NEAR(seg[2]["delay_measured_s"].get<double>(), kWindow / 2, 2 * kTs) << seg.dump(1);
  for (const auto& s : seg) {
    EXPECT_NEAR(s["noise_std_measured"].get<double>() / s["noise_std_predicted"].get<double>(), 1.0, 0.10)
        << s.dump(1);
  }
}

// Hot swap across families under a running lab, LS (M = 1) -> Kalman -> LS, through the CLI:
// the variant's output has no gap, and the report has the three segments, each with its own
// family, parameters, delay and noise (the Kalman one from its impulse response). Between the
// swaps, two bad requests change nothing: one the CLI refuses itself, one only the estimator
// can refuse (a cut-off above its Nyquist frequency), answered with the reason.
TEST(MonitorLab, HotSwapAcrossFamiliesKeepsTheStreamAndMeasuresEachSegment) {
  Lab lab("monitor-families", 46);
  // An upper bound: the body stops the plant 7 s after the last swap, however long the CLI
  // runs took (each waits for discovery and a reply: seconds on a slow machine).
  const double plant_s = 90;
  // q / r_var = 1e7: a Kalman filter of about 3.5 ms delay, so the two are told apart.
  const std::vector<std::string> to_kalman{"lab", "set-variant", "--id", "a", "--family", "kalman",
                                           "--q", "4e7", "--r-var", "4"};
  const auto report =
      RunLab(lab, {{"est-a", EstimatorConfig("est-a", "a", 1)}}, plant_s, [&](Lab& l) {
        Lab::Sleep(7.0);
        EXPECT_EQ(l.RunToEnd("to-kalman", "derivlab", to_kalman), 0) << l.Logs();
        EXPECT_NE(l.RunToEnd("bad-cli", "derivlab",
                             {"lab", "set-variant", "--id", "a", "--family", "kalman", "--q", "-1"}),
                  0);
        EXPECT_NE(l.RunToEnd("bad-estimator", "derivlab",
                             {"lab", "set-variant", "--id", "a", "--family", "butterworth",
                              "--cutoff-hz", "600"}),
                  0);
        Lab::Sleep(7.0);
        EXPECT_EQ(l.RunToEnd("to-ls", "derivlab", {"lab", "set-variant", "--id", "a", "--family", "ls"}), 0)
            << l.Logs();
        Lab::Sleep(7.0);
        EXPECT_EQ(l.Stop("plant", 60), 0) << l.Logs();
      });
  const std::string bad_cli = lab.Log("bad-cli");
  EXPECT_NE(bad_cli.find("--q -1 is not positive"), std::string::npos) << bad_cli;
  const std::string bad_est = lab.Log("bad-estimator");
  EXPECT_NE(bad_est.find("refused variant a"), std::string::npos) << bad_est;
  EXPECT_NE(bad_est.find("cutoff_hz 600 is not below the Nyquist frequency"), std::string::npos) << bad_est;

  const auto a = Variant(report, "a");
  ASSERT_FALSE(a.is_null()) << report.dump(1) << lab.Logs();
  ExpectInSequence(a);
  EXPECT_EQ(a["source_gaps"], 0);
  // No estimate after the first ready one lacks a value: the swaps left no gap.
  EXPECT_LE(a["not_ready"].get<double>(), 60.0) << a.dump(1);
  const auto& seg = a["segments"];
  ASSERT_EQ(seg.size(), 3u) << "the refused requests changed nothing\n" << a.dump(1) << lab.Logs();
  EXPECT_EQ(seg[0]["family"], "ls");
  EXPECT_EQ(seg[1]["family"], "kalman");
  EXPECT_EQ(seg[2]["family"], "ls");
  EXPECT_EQ(seg[1]["params"], "r=2 q=40000000 r_var=4") << seg.dump(1);
  EXPECT_EQ(seg[0]["params"], "M=1 T=0.05s at=end") << seg.dump(1);
  EXPECT_EQ(seg[1]["first_seq"].get<long>(), seg[0]["last_seq"].get<long>() + 1);
  EXPECT_EQ(seg[2]["first_seq"].get<long>(), seg[1]["last_seq"].get<long>() + 1);
  for (const auto& s : seg) {
    SCOPED_TRACE(s.dump(1));
    ASSERT_TRUE(s["delay_measured_s"].is_number());
    ASSERT_TRUE(s["noise_std_measured"].is_number());
    ASSERT_TRUE(s["noise_std_predicted"].is_number());
    EXPECT_NEAR(s["noise_std_measured"].get<double>() / s["noise_std_predicted"].get<double>(), 1.0, 0.10);
  }
  EXPECT_NEAR(seg[0]["delay_measured_s"].get<double>(), kWindow / 2, 2 * kTs) << seg.dump(1);
  EXPECT_NEAR(seg[2]["delay_measured_s"].get<double>(), kWindow / 2, 2 * kTs) << seg.dump(1);
  // The Kalman segment has its own, much shorter delay, and its own (larger) noise.
  EXPECT_LT(seg[1]["delay_measured_s"].get<double>(), kWindow / 2 - 10 * kTs) << seg.dump(1);
  EXPECT_GT(seg[1]["noise_std_predicted"].get<double>(), 2 * seg[0]["noise_std_predicted"].get<double>());
  EXPECT_EQ(a["family"], "ls");
  EXPECT_EQ(a["params"], "M=1 T=0.05s at=end");
}

TEST(MonitorLab, KilledEstimatorIsLostThenBackWithoutTouchingTheOther) {
  Lab lab("monitor-kill", 42);
  const double plant_s = 18;
  const std::string cfg_b = EstimatorConfig("est-b", "b", 2);
  const auto report = RunLab(lab,
                             {{"est-a", EstimatorConfig("est-a", "a", 1)}, {"est-b", cfg_b}},
                             plant_s, [&](Lab& l) {
                               Lab::Sleep(5.0);
                               l.Signal("est-b", SIGKILL);
                               l.Wait("est-b", 10);
                               Lab::Sleep(5.0);
                               l.Start("est-b", "derivlab-estimator",
                                       {"--config", l.Write("est-b.textproto", cfg_b)});
                             });
  const auto a = Variant(report, "a");
  const auto b = Variant(report, "b");
  ASSERT_FALSE(a.is_null()) << report.dump(1) << lab.Logs();
  ASSERT_FALSE(b.is_null()) << report.dump(1) << lab.Logs();
  EXPECT_GE(b["liveliness_lost"].get<int>(), 1) << b.dump(1) << lab.Logs();
  EXPECT_EQ(b["liveliness"], "back") << b.dump(1);
  EXPECT_EQ(b["writer_changes"], 1);
  EXPECT_GT(b["source_gaps"].get<int>(), 1000);  // the ~5 s it was dead
  ExpectInSequence(b);  // each of its two writers counted 1, 2, 3, ... without a hole
  // The restarted variant is measured again (M = j+1: nowhere near M = j's T/2).
  EXPECT_LT(std::abs(b["delay_measured_s"].get<double>()), 5 * kTs) << b.dump(1);
  // The other variant did not notice.
  EXPECT_EQ(a["liveliness_lost"], 0) << a.dump(1);
  EXPECT_EQ(a["liveliness"], "alive");
  ExpectInSequence(a);
  EXPECT_EQ(a["source_gaps"], 0);
  EXPECT_GE(a["received"].get<double>(), 0.95 * plant_s / kTs);
}

TEST(MonitorLab, StoppedPlantCountsDeadlineMissesAndRecovers) {
  Lab lab("monitor-stop", 43);
  const double plant_s = 14;
  const auto report = RunLab(lab, {{"est-a", EstimatorConfig("est-a", "a", 1)}}, plant_s, [](Lab& l) {
    Lab::Sleep(5.0);
    l.Signal("plant", SIGSTOP);
    Lab::Sleep(2.0);
    l.Signal("plant", SIGCONT);
  });
  const auto a = Variant(report, "a");
  ASSERT_FALSE(a.is_null()) << report.dump(1) << lab.Logs();
  // 2 s without estimates at a 50 ms deadline is ~40 misses; at least half of them, whatever
  // the scheduling.
  const double deadline_s = report["deadline_s"].get<double>();
  EXPECT_GE(a["deadline_misses"].get<double>(), 0.5 * 2.0 / deadline_s) << a.dump(1);
  // The reader's DDS deadline (per instance of the estimate topic) saw the stall as well.
  EXPECT_GT(report["estimate_reader"]["deadline_missed"].get<int>(), 0) << report.dump(1);
  // The estimator counted them too (its measurement reader's DDS deadline).
  const auto est = Service(report, "est-a");
  ASSERT_FALSE(est.is_null()) << report.dump(1);
  EXPECT_GT(est["deadline_missed"].get<int>(), 0) << est.dump(1);
  // Its writer stayed alive (only the plant stalled), and the stream recovered by itself.
  EXPECT_EQ(a["liveliness_lost"], 0) << a.dump(1);
  ExpectInSequence(a);
  EXPECT_NEAR(a["delay_measured_s"].get<double>(), kWindow / 2, 2 * kTs) << a.dump(1);
  EXPECT_GE(a["received"].get<double>(), 0.95 * plant_s / kTs);
}

// The monitor's results on DDS: while it runs, a summary per variant each time it prints its
// table; at its end the final one per variant, with the very figures of report.json, delivered
// before the process exited.
TEST(MonitorLab, EveryVariantsSummaryIsPublishedWhileRunningAndFinallyAsInTheReport) {
  Lab lab("monitor-summary", 45);
  dds::Participant p(45);
  dds::Reader<derivlab_msg_VariantSummary> reader(p, dds::SummaryQos());  // before the monitor starts
  dds::WaitSet ws(p);
  std::map<std::string, derivlab_msg_VariantSummary> newest;
  std::map<std::string, int> running;  // summaries heard with final_summary false
  ws.Attach(reader.condition(), [&] {
    reader.Take([&](const derivlab_msg_VariantSummary& v, const dds::SampleInfo& info) {
      if (!info.valid_data) return;
      const std::string id(msg::GetName(v.variant_id));
      if (newest.count(id)) {
        EXPECT_GE(v.seq, newest[id].seq) << id;
      }
      newest[id] = v;
      if (!v.final_summary) ++running[id];
    });
  });
  const double plant_s = 6;
  const auto report = RunLab(lab,
                             {{"est-m1", EstimatorConfig("est-m1", "m1", 1)},
                              {"est-m2", EstimatorConfig("est-m2", "m2", 2)}},
                             plant_s, [&](Lab&) {
                               const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(60);
                               while ((running["m1"] == 0 || running["m2"] == 0) &&
                                      std::chrono::steady_clock::now() < end) {
                                 ws.WaitOnce(1.0);
                               }
                             });
  // What arrived up to the monitor's exit: it waited for this reader's acknowledgement.
  ws.WaitOnce(0.5);
  EXPECT_GE(running["m1"], 1) << lab.Logs();
  EXPECT_GE(running["m2"], 1) << lab.Logs();
  ASSERT_TRUE(report.contains("variants")) << lab.Logs();
  ASSERT_EQ(newest.size(), 2u) << lab.Logs();
  // Which derivlab wrote the report, and which each service runs (from its health messages).
  EXPECT_EQ(report["derivlab_version"], kVersion);
  ASSERT_FALSE(report["services"].empty()) << report.dump(1);
  for (const auto& s : report["services"]) EXPECT_EQ(s["version"], kVersion) << s.dump();
  for (const char* id : {"m1", "m2"}) {
    SCOPED_TRACE(id);
    const derivlab_msg_VariantSummary& v = newest.at(id);
    const auto r = Variant(report, id);
    ASSERT_FALSE(r.is_null()) << report.dump(1);
    EXPECT_TRUE(v.final_summary);
    EXPECT_EQ(v.seq, newest.begin()->second.seq);  // one report: every variant's final summary
    EXPECT_EQ(msg::GetName(v.estimator), std::string("est-") + id);
    EXPECT_EQ(msg::GetName(v.monitor), "monitor");
    EXPECT_EQ(msg::GetName(v.channel), "x1");
    EXPECT_GT(v.pub_time_ns, 0);
    EXPECT_EQ(v.liveliness, derivlab_msg_LIVELINESS_ALIVE);
    EXPECT_EQ(v.segments, 1u);
    // The final summary holds report.json's numbers to the last digit.
    EXPECT_EQ(v.deriv, r["deriv"].get<int>());
    EXPECT_EQ(v.order, r["order"].get<int>());
    EXPECT_EQ(v.window_s, r["window_s"].get<double>());
    EXPECT_EQ(v.received, r["received"].get<std::uint64_t>());
    EXPECT_EQ(v.matched, r["matched"].get<std::uint64_t>());
    EXPECT_GE(v.received, 0.95 * plant_s / kTs);
    EXPECT_EQ(v.rmse, r["rmse"].get<double>());
    EXPECT_EQ(v.delay_measured_s, r["delay_measured_s"].get<double>());
    EXPECT_EQ(v.delay_predicted_s, r["delay_predicted_s"].get<double>());
    EXPECT_EQ(v.noise_std_measured, r["noise_std_measured"].get<double>());
    EXPECT_EQ(v.noise_std_predicted, r["noise_std_predicted"].get<double>());
    EXPECT_EQ(v.latency_p50_s, r["latency_p50_s"].get<double>());
    EXPECT_EQ(v.sequence_gaps, r["sequence_gaps"].get<std::uint64_t>());
  }
  EXPECT_EQ(newest.at("m1").order, 1);
  EXPECT_EQ(newest.at("m2").order, 2);
}

TEST(MonitorService, BadConfigIsOneClearErrorNamingFileFieldAndValue) {
  Lab lab("monitor-badcfg", 44);
  const std::string bad = lab.Write("bad.textproto", "ts_s: 0.001\ndelay_search_max_s: -0.5\n");
  EXPECT_EQ(lab.RunToEnd("bad", "derivlab-monitor", {"--config", bad}), 2);
  const std::string log = lab.Logs();
  EXPECT_NE(log.find("bad.textproto: field \"delay_search_max_s\": value -0.5"), std::string::npos)
      << log;
  const std::string typo = lab.Write("typo.textproto", "ts_s: 0.001\nrecord: 3\n");
  EXPECT_EQ(lab.RunToEnd("typo", "derivlab-monitor", {"--config", typo}), 2);
  EXPECT_NE(lab.Logs().find("typo.textproto:2:"), std::string::npos) << lab.Logs();
  EXPECT_NE(lab.RunToEnd("noflag", "derivlab-monitor", {"--config", bad, "--duration", "x"}), 0)
      << lab.Logs();
}

}  // namespace
}  // namespace derivlab::monitor::testing
