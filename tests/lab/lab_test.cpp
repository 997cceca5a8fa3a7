// The lab backbone with real processes on loopback DDS: derivlab-plant, derivlab-estimator and
// the derivlab CLI, observed by an in-process subscriber. Each test has its own DDS domain
// (10-39), so the tests can run in parallel. No test asserts a speed.
#include <gtest/gtest.h>
#include <signal.h>

#include <cmath>
#include <string>

#include "lab_harness.h"

namespace derivlab::labtest {
namespace {

std::string PlantConfig(const std::string& pacing, double duration_s, int subscribers,
                        double sigma = 0.01) {
  return "name: \"chen\"\nts_s: 0.001\npacing: " + pacing + "\nduration_s: " +
         std::to_string(duration_s) + "\nwait_for_subscribers: " + std::to_string(subscribers) +
         "\nwait_for_truth_subscribers: 1\nstart_timeout_s: 30\nnoise { sigma: " +
         std::to_string(sigma) + " seed: 7 }\nhealth_period_s: 0.5\nchen {}\n";
}

std::string EstimatorConfig(const std::string& name, const std::string& id, int order,
                            bool lossless) {
  return "name: \"" + name + "\"\nts_s: 0.001\nsigma: 0.01\nsource: \"chen\"\nlossless: " +
         (lossless ? "true" : "false") + "\nhealth_period_s: 0.5\nvariant { id: \"" + id +
         "\" channel: \"x1\" deriv: 1 order: " + std::to_string(order) +
         " window_s: 0.05 at: \"end\" }\n";
}

std::vector<std::uint64_t> Seqs(const std::vector<Est>& e) {
  std::vector<std::uint64_t> s;
  for (const auto& x : e) s.push_back(x.seq);
  return s;
}
std::vector<std::uint64_t> SourceSeqs(const std::vector<Est>& e) {
  std::vector<std::uint64_t> s;
  for (const auto& x : e) s.push_back(x.source_seq);
  return s;
}

// Plant + two estimator processes (M = j and M = j+1), as fast as possible: every variant's
// estimates arrive, all of them, in sequence, and they behave as their designs predict.
TEST(LabAB, BothVariantsEstimatesArriveInSequence) {
  UseDomain(15);
  const auto dir = ScratchDir("ab");
  Collector col;
  Process m1({Bin("derivlab-estimator"), "--config",
              WriteFile(dir, "m1.textproto", EstimatorConfig("est-m1", "m1", 1, true))},
             dir / "m1.log");
  Process m2({Bin("derivlab-estimator"), "--config",
              WriteFile(dir, "m2.textproto", EstimatorConfig("est-m2", "m2", 2, true))},
             dir / "m2.log");
  ASSERT_TRUE(col.WaitForEstimators(2, 30));
  // 2 estimators read measurements; the test reads ground truth.
  Process plant({Bin("derivlab-plant"), "--config",
                 WriteFile(dir, "plant.textproto", PlantConfig("AS_FAST_AS_POSSIBLE", 3.0, 2))},
                dir / "plant.log");
  const std::size_t kSamples = 3001;  // t = 0 .. 3 s
  ASSERT_TRUE(col.WaitFor([&] { return col.Count("m1") >= kSamples && col.Count("m2") >= kSamples; }, 50))
      << "m1 " << col.Count("m1") << ", m2 " << col.Count("m2") << " of " << kSamples
      << "\nplant log:\n" << plant.Log();
  ASSERT_TRUE(plant.Wait(20));
  EXPECT_EQ(plant.exit_code(), 0) << plant.Log();
  const auto truth = col.Truth(0, 1);  // x1' by sequence number
  ASSERT_EQ(truth.size(), kSamples);
  for (const char* id : {"m1", "m2"}) {
    SCOPED_TRACE(id);
    const auto est = col.Estimates(id);
    ASSERT_EQ(est.size(), kSamples);
    EXPECT_EQ(est.front().seq, 1u);
    EXPECT_EQ(CheckContiguous(Seqs(est)), "");
    EXPECT_EQ(est.front().source_seq, 0u);
    EXPECT_EQ(CheckContiguous(SourceSeqs(est)), "");
    // A 50-sample window needs 51 samples: not ready before, ready after.
    EXPECT_EQ(est[49].status, derivlab_msg_ESTIMATE_NOT_READY);
    for (std::size_t i = 50; i < est.size(); ++i) ASSERT_EQ(est[i].status, derivlab_msg_ESTIMATE_READY) << i;
  }
  const auto e1 = col.Estimates("m1");
  const auto e2 = col.Estimates("m2");
  EXPECT_NEAR(e1.back().predicted_delay_s, 0.025, 1e-12);  // T/2, Theorem 1
  EXPECT_NEAR(e2.back().predicted_delay_s, 0.0, 1e-12);
  EXPECT_GT(e2.back().predicted_std, e1.back().predicted_std);  // M = 2 is noisier
  // M = 1 lags by T/2 = 25 samples; M = 2 has (almost) none.
  EXPECT_NEAR(BestShift(e1, truth, 60), 25, 2);
  EXPECT_LT(BestShift(e2, truth, 60), 3);
  m1.Signal(SIGTERM);
  m2.Signal(SIGTERM);
  ASSERT_TRUE(m1.Wait(20));
  ASSERT_TRUE(m2.Wait(20));
  EXPECT_EQ(m1.exit_code(), 0) << m1.Log();
  EXPECT_EQ(m2.exit_code(), 0) << m2.Log();
}

// Hot swap M = 1 -> 2 -> 1 through the CLI while the plant runs in real time: the variant's
// output has no missing sequence numbers, and after each swap it follows the new design.
TEST(LabHotSwap, NoMissingSequenceNumbersAndTheNewDesignTakesOver) {
  UseDomain(16);
  const auto dir = ScratchDir("hotswap");
  Collector col;
  Process est({Bin("derivlab-estimator"), "--config",
               WriteFile(dir, "m1.textproto", EstimatorConfig("est-m1", "m1", 1, false))},
              dir / "est.log");
  ASSERT_TRUE(col.WaitForEstimators(1, 30));
  Process plant({Bin("derivlab-plant"), "--config",
                 WriteFile(dir, "plant.textproto", PlantConfig("REALTIME", 10.0, 1))},
                dir / "plant.log");
  auto swap = [&](int order, const std::string& log) {
    auto [code, out] = RunToEnd({Bin("derivlab"), "lab", "set-variant", "--id", "m1", "--order",
                                 std::to_string(order), "--timeout", "20"},
                                40, dir / log);
    EXPECT_EQ(code, 0) << out;
    EXPECT_NE(out.find("M=" + std::to_string(order)), std::string::npos) << out;
  };
  ASSERT_TRUE(col.WaitFor([&] { return col.Count("m1") >= 2000; }, 30)) << plant.Log();
  swap(2, "swap1.log");
  const std::size_t after_first = col.Count("m1");
  ASSERT_TRUE(col.WaitFor([&] { return col.Count("m1") >= after_first + 2000; }, 30));
  swap(1, "swap2.log");
  ASSERT_TRUE(plant.Wait(40)) << "plant did not finish";
  EXPECT_EQ(plant.exit_code(), 0) << plant.Log();
  ASSERT_TRUE(col.WaitFor([&] { return col.Count("m1") >= 10001; }, 10));

  const auto e = col.Estimates("m1");
  EXPECT_EQ(CheckContiguous(Seqs(e)), "");
  EXPECT_EQ(CheckContiguous(SourceSeqs(e)), "");
  // Segments by configuration revision: 0 (M=1), 1 (M=2), 2 (M=1 again).
  std::vector<Est> seg[3];
  for (const auto& x : e) {
    ASSERT_LE(x.revision, 2u);
    seg[x.revision].push_back(x);
    EXPECT_EQ(x.order, x.revision == 1 ? 2 : 1);
    if (x.revision > 0) {
      EXPECT_EQ(x.status, derivlab_msg_ESTIMATE_READY) << "gap at the swap, seq " << x.seq;
    }
  }
  ASSERT_GT(seg[1].size(), 1000u);
  ASSERT_GT(seg[2].size(), 500u);
  EXPECT_NEAR(seg[0].back().predicted_delay_s, 0.025, 1e-12);
  EXPECT_NEAR(seg[1].back().predicted_delay_s, 0.0, 1e-12);
  EXPECT_NEAR(seg[2].back().predicted_delay_s, 0.025, 1e-12);
  const auto truth = col.Truth(0, 1);
  EXPECT_NEAR(BestShift(seg[0], truth, 60), 25, 2);
  // M = 2 has no T/2 delay, but on Chen's x1 its bias (the third-derivative term) is best
  // matched by a shift of 1-4 samples, depending on which seconds of the orbit the segment holds
  // (offline, `derivlab chen --duration 10 --noise 0.01 --seed 7`, every 2000-sample segment: 2
  // or 3, once 4); where the swap falls is up to the real-time plant. Far from M = 1's 25.
  EXPECT_LE(BestShift(seg[1], truth, 60), 5);
  EXPECT_NEAR(BestShift(seg[2], truth, 60), 25, 2);
  est.Signal(SIGTERM);
  ASSERT_TRUE(est.Wait(20));
  EXPECT_EQ(est.exit_code(), 0);
}

// The plant stopped (SIGSTOP) for 1.5 s and continued: the estimator counts deadline misses
// during the stall, its output resumes by itself without a gap in sequence numbers, and the
// misses stop once the stream is back.
TEST(LabStall, PlantStoppedThenContinuedCountsDeadlineMissesAndRecovers) {
  UseDomain(17);
  const auto dir = ScratchDir("stall");
  Collector col;
  Process est({Bin("derivlab-estimator"), "--config",
               WriteFile(dir, "m1.textproto", EstimatorConfig("est-m1", "m1", 1, false))},
              dir / "est.log");
  ASSERT_TRUE(col.WaitForEstimators(1, 30));
  Process plant({Bin("derivlab-plant"), "--config",
                 WriteFile(dir, "plant.textproto", PlantConfig("REALTIME", 0, 1))},
                dir / "plant.log");
  ASSERT_TRUE(col.WaitFor([&] { return col.Count("m1") >= 1000; }, 30)) << plant.Log();
  auto misses = [&] {
    auto h = col.Health("est-m1");
    return h ? h->deadline_missed : 0ull;
  };
  const auto before = misses();
  plant.Signal(SIGSTOP);
  dds_sleepfor(DDS_MSECS(1500));
  const std::size_t during = col.Count("m1");
  plant.Signal(SIGCONT);
  // Health is published every 0.5 s: wait for one that shows the stall.
  ASSERT_TRUE(col.WaitFor([&] { return misses() > before; }, 10)) << est.Log();
  ASSERT_TRUE(col.WaitFor([&] { return col.Count("m1") >= during + 2000; }, 30))
      << "estimates did not resume";
  const auto after_recovery = misses();
  // A stall of 1.5 s with a 50 ms deadline is ~30 deadline periods; in 2 s of normal stream
  // afterwards, at most a few scheduling hiccups may count.
  const std::size_t mark = col.Count("m1");
  ASSERT_TRUE(col.WaitFor([&] { return col.Count("m1") >= mark + 2000; }, 30));
  dds_sleepfor(DDS_MSECS(700));  // one more health sample
  EXPECT_LT(misses() - after_recovery, (after_recovery - before) / 2 + 1)
      << "deadline misses kept growing after the stream was back";
  plant.Signal(SIGTERM);
  ASSERT_TRUE(plant.Wait(20));
  EXPECT_EQ(plant.exit_code(), 0) << plant.Log();
  const auto e = col.Estimates("m1");
  EXPECT_EQ(CheckContiguous(Seqs(e)), "");
  EXPECT_EQ(CheckContiguous(SourceSeqs(e)), "") << "the plant skipped samples after SIGCONT";
  const auto h = col.Health("est-m1");
  ASSERT_TRUE(h);
  EXPECT_EQ(h->gaps, 0u);
  est.Signal(SIGTERM);
  ASSERT_TRUE(est.Wait(20));
  EXPECT_EQ(est.exit_code(), 0);
}

// An estimator killed (SIGKILL): its writer's liveliness is lost for the subscribers, the
// other estimator goes on undisturbed; restarted, the variant's estimates come back.
TEST(LabLiveliness, KilledEstimatorIsLostAndComesBackWhenRestarted) {
  UseDomain(18);
  const auto dir = ScratchDir("liveliness");
  Collector col;
  const auto cfg_a = WriteFile(dir, "a.textproto", EstimatorConfig("est-a", "va", 1, false));
  auto a = std::make_unique<Process>(std::vector<std::string>{Bin("derivlab-estimator"), "--config", cfg_a}, dir / "a1.log");
  Process b({Bin("derivlab-estimator"), "--config",
             WriteFile(dir, "b.textproto", EstimatorConfig("est-b", "vb", 2, false))},
            dir / "b.log");
  ASSERT_TRUE(col.WaitForEstimators(2, 30));
  Process plant({Bin("derivlab-plant"), "--config",
                 WriteFile(dir, "plant.textproto", PlantConfig("REALTIME", 0, 2))},
                dir / "plant.log");
  ASSERT_TRUE(col.WaitFor([&] { return col.Count("va") >= 500 && col.Count("vb") >= 500; }, 30));
  const auto lost_before = col.estimate_status().liveliness_lost.load();
  a->Signal(SIGKILL);
  ASSERT_TRUE(a->Wait(10));
  ASSERT_TRUE(col.WaitFor([&] { return col.estimate_status().liveliness_lost.load() > lost_before; }, 20))
      << "no liveliness loss seen for the killed estimator";
  EXPECT_TRUE(col.WaitFor([&] { return col.Gone("va"); }, 20)) << "va's instance still alive";
  const std::size_t va_dead = col.Count("va");
  const std::size_t vb_mark = col.Count("vb");
  ASSERT_TRUE(col.WaitFor([&] { return col.Count("vb") >= vb_mark + 500; }, 20)) << "vb stopped too";
  EXPECT_FALSE(col.Gone("vb"));
  // Restart: the variant comes back with a fresh output counter.
  a = std::make_unique<Process>(std::vector<std::string>{Bin("derivlab-estimator"), "--config", cfg_a}, dir / "a2.log");
  ASSERT_TRUE(col.WaitFor([&] { return col.Count("va") >= va_dead + 500; }, 30)) << a->Log();
  EXPECT_FALSE(col.Gone("va"));
  const auto va = col.Estimates("va");
  // A new process, a new output counter (its first few estimates may precede discovery).
  EXPECT_LT(va[va_dead].seq, va[va_dead - 1].seq) << "the restarted estimator's counter did not restart";
  EXPECT_EQ(CheckContiguous(Seqs(std::vector<Est>(va.begin() + va_dead, va.end()))), "");
  EXPECT_EQ(CheckContiguous(Seqs(col.Estimates("vb"))), "") << "vb was disturbed";
  plant.Signal(SIGTERM);
  a->Signal(SIGTERM);
  b.Signal(SIGTERM);
  EXPECT_TRUE(plant.Wait(20));
  EXPECT_TRUE(a->Wait(20));
  EXPECT_TRUE(b.Wait(20));
  EXPECT_EQ(a->exit_code(), 0);
  EXPECT_EQ(b.exit_code(), 0);
}

}  // namespace
}  // namespace derivlab::labtest
