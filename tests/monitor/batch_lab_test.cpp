// One derivlab-estimator hosting 256 variants of x1 publishing BATCH (one EstimateBatch per
// input sample on derivlab/estimate_batch), a Chen plant as fast as possible (reliable flow
// control: nothing may drop) and derivlab-monitor: every variant's estimates reach the
// monitor's trackers complete and in order, as they do per variant. DDS domain 190. No timing
// is asserted.

#include <set>
#include <string>

#include <gtest/gtest.h>

#include "lab_process.h"

namespace derivlab::monitor::testing {
namespace {

constexpr int kVariants = 256;
constexpr double kPlantS = 2.0;
constexpr std::uint64_t kSamples = 2001;  // t = 0 .. 2 s at Ts = 1 ms

std::string PlantConfig() {
  return "name: \"chen\"\nts_s: 0.001\npacing: AS_FAST_AS_POSSIBLE\nduration_s: " +
         std::to_string(kPlantS) +
         "\nwait_for_subscribers: 1\nwait_for_truth_subscribers: 1\nstart_timeout_s: 60\n"
         "noise { sigma: 0.01 seed: 7 }\nhealth_period_s: 0.5\nchen {}\n";
}

// 256 least-squares variants: orders 1..3, windows of 11..74 samples, at the end or the centre.
std::string EstimatorConfig() {
  std::string s = "name: \"est-batch\"\nts_s: 0.001\nsigma: 0.01\nsource: \"chen\"\nlossless: true\n"
                  "health_period_s: 0.5\npublish: BATCH\n";
  for (int i = 0; i < kVariants; ++i) {
    const int order = 1 + i % 3;
    const int n = 10 + (i / 3) % 64;
    s += "variant { id: \"v" + std::to_string(i) + "\" channel: \"x1\" deriv: 1 order: " +
         std::to_string(order) + " window_s: " + std::to_string(n * 0.001) + " at: \"" +
         (i % 2 ? "center" : "end") + "\" }\n";
  }
  return s;
}

TEST(MonitorBatchLab, EveryVariantOfABatchingEstimatorArrivesCompleteAndInOrder) {
  Lab lab("monitor-batch", 190);
  lab.Start("monitor", "derivlab-monitor",
            {"--config", lab.Write("monitor.textproto",
                                   "name: \"monitor\"\nts_s: 0.001\nsource: \"chen\"\n"
                                   "record_s: 1\nplots: false\n"
                                   "health_period_s: 1\nprint_table: false\n")});
  lab.Start("est-batch", "derivlab-estimator",
            {"--config", lab.Write("est-batch.textproto", EstimatorConfig())});
  Lab::Sleep(2.0);  // discovery: the plant waits for its readers anyway
  lab.Start("plant", "derivlab-plant", {"--config", lab.Write("plant.textproto", PlantConfig())});
  ASSERT_EQ(lab.Wait("plant", 240), 0) << lab.Logs();
  Lab::Sleep(2.0);  // the estimator's last batches reach the monitor
  lab.Stop("est-batch", 60);
  ASSERT_EQ(lab.Stop("monitor", 120), 0) << lab.Logs();
  const auto report = lab.Report();
  ASSERT_TRUE(report.contains("variants")) << lab.Logs();
  ASSERT_EQ(report["variants"].size(), static_cast<std::size_t>(kVariants)) << lab.Logs();
  std::set<std::string> ids;
  for (const auto& v : report["variants"]) {
    const std::string id = v["id"].get<std::string>();
    SCOPED_TRACE(id);
    ids.insert(id);
    // One estimate per plant sample, each once, in order: the span the plant produced.
    EXPECT_EQ(v["received"].get<std::uint64_t>(), kSamples) << v.dump(1);
    EXPECT_EQ(v["sequence_gaps"], 0);
    EXPECT_EQ(v["gap_events"], 0);
    EXPECT_EQ(v["duplicates"], 0);
    EXPECT_EQ(v["out_of_order"], 0);
    EXPECT_EQ(v["source_gaps"], 0);
    EXPECT_EQ(v["source_out_of_order"], 0);
    EXPECT_GT(v["matched"].get<std::uint64_t>(), 0u);
  }
  EXPECT_EQ(ids.size(), static_cast<std::size_t>(kVariants));
}

}  // namespace
}  // namespace derivlab::monitor::testing
