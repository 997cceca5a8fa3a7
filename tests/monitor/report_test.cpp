#include "derivlab/monitor/report.h"

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <unistd.h>

#include <gtest/gtest.h>

#include "derivlab/plot/plot.h"
#include "derivlab/version.h"
#include "synthetic.h"

namespace derivlab::monitor {
namespace {
using testing::NoisyTone;
using testing::ToneEstimator;
using testing::ToneTruth;

Monitor RunAB() {
  MonitorConfig c;
  c.tracker.record_s = 2.0;
  Monitor m(c);
  const auto y = NoisyTone(4000, 1e-3, 0.01, 4);
  const ToneEstimator lin{1, 1, 40, 1e-3, 0.01};
  const ToneEstimator quad{1, 2, 40, 1e-3, 0.01};
  for (std::uint64_t k = 0; k < 4000; ++k) {
    m.OnTruth("x1", ToneTruth(k, 1e-3));
    m.OnEstimate("chen-m1", "x1", lin.At(y, k));
    if (k % 2 == 0) m.OnEstimate("chen-m2", "x1", quad.At(y, k));  // every other one missing
  }
  m.Find("chen-m1")->SetAlive(true);
  return m;
}

TEST(Report, JsonCarriesEveryRequiredFieldWithNullForUnknown) {
  Monitor m = RunAB();
  // A variant without any truth on its channel: figures unknown.
  EstimateSample e;
  e.source_seq = 1;
  e.window_s = 0.01;
  e.eval_offset_s = 0.01;
  m.OnEstimate("orphan", "nothing", e);
  const auto j = ReportJson(m.Summaries(), {{"duration_s", 4.0}});
  EXPECT_EQ(j.at("duration_s"), 4.0);
  EXPECT_EQ(j.at("derivlab_version"), kVersion);  // which derivlab wrote it
  ASSERT_EQ(j.at("variants").size(), 3u);
  for (const char* key :
       {"id", "deriv", "order", "window_s", "received", "rmse", "delay_measured_s",
        "delay_predicted_s", "noise_std_measured", "noise_std_predicted", "deadline_misses",
        "latency_p50_s", "latency_p99_s", "latency_max_s", "estimator_latency_p50_s",
        "sequence_gaps", "liveliness_lost",
        "segments"}) {
    EXPECT_TRUE(j["variants"][0].contains(key)) << key;
  }
  const auto& a = j["variants"][0];
  EXPECT_EQ(a["id"], "chen-m1");
  EXPECT_EQ(a["order"], 1);
  EXPECT_NEAR(a["window_s"].get<double>(), 0.04, 1e-12);
  EXPECT_EQ(a["received"], 4000);
  EXPECT_NEAR(a["delay_measured_s"].get<double>(), 0.020, 1e-3);
  EXPECT_EQ(a["liveliness"], "alive");
  EXPECT_EQ(j["variants"][1]["sequence_gaps"], 1999);
  EXPECT_TRUE(j["variants"][2]["rmse"].is_null());
  EXPECT_TRUE(j["variants"][2]["delay_measured_s"].is_null());
}

TEST(Report, EachVariantNamesItsFamilyAndParamsAndANonlinearOneHasNoPrediction) {
  Monitor m = RunAB();
  for (std::uint64_t k = 0; k < 200; ++k) {
    EstimateSample e;
    e.source_seq = k;
    e.family = estimator::Family::kLevant;
    e.params.lipschitz = 300.0;
    e.order = 2;
    e.value = testing::Tone(k * 1e-3, 1);
    e.predicted_std = NAN;
    e.predicted_delay_s = NAN;
    m.OnEstimate("lev", "x1", e);
  }
  const auto j = ReportJson(m.Summaries(), {});
  const auto& a = j["variants"][0];
  EXPECT_EQ(a["family"], "ls");
  EXPECT_EQ(a["params"], "M=1 T=0.04s at=end");
  EXPECT_EQ(a["segments"][0]["family"], "ls");
  EXPECT_TRUE(a["noise_std_predicted"].is_number());
  const auto& l = j["variants"][2];
  EXPECT_EQ(l["id"], "lev");
  EXPECT_EQ(l["family"], "levant");
  EXPECT_EQ(l["params"], "order=2 L=300");
  EXPECT_TRUE(l["noise_std_predicted"].is_null()) << l.dump(1);
  EXPECT_TRUE(l["delay_predicted_s"].is_null());
  EXPECT_TRUE(l["segments"][0]["noise_std_predicted"].is_null());
  // The table: the family column, "-" for the prediction and for M and T.
  const std::string t = FormatTable(m.Summaries());
  const std::string line = t.substr(t.find("\nlev "));
  EXPECT_NE(line.find("levant"), std::string::npos) << t;
  EXPECT_NE(line.find("order=2 L=300"), std::string::npos) << t;
  EXPECT_NE(line.find("/ -"), std::string::npos) << t;
}

TEST(Report, TableHasOneLinePerVariantWithReadableColumns) {
  const Monitor m = RunAB();
  const std::string t = FormatTable(m.Summaries());
  std::istringstream in(t);
  std::string header, l1, l2, extra;
  std::getline(in, header);
  std::getline(in, l1);
  std::getline(in, l2);
  EXPECT_FALSE(std::getline(in, extra));
  EXPECT_NE(header.find("variant"), std::string::npos);
  EXPECT_NE(header.find("delay meas/pred"), std::string::npos);
  EXPECT_NE(header.find("latency p50/p99/max"), std::string::npos);
  EXPECT_EQ(l1.rfind("chen-m1", 0), 0u);
  EXPECT_NE(l1.find("20.00"), std::string::npos);  // predicted delay T/2 = 20 ms
  EXPECT_NE(l1.find("alive"), std::string::npos);
  EXPECT_EQ(l2.rfind("chen-m2", 0), 0u);
}

TEST(Report, WritesReportCsvAndPlots) {
  const Monitor m = RunAB();
  const auto dir = std::filesystem::temp_directory_path() /
                   ("derivlab-monitor-report-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  const OutputFiles f = WriteOutputs(dir, m, m.Summaries(), {}, plot::GnuplotAvailable(), 0.5);
  ASSERT_TRUE(std::filesystem::exists(dir / "report.json"));
  std::ifstream rj(dir / "report.json");
  const auto j = nlohmann::json::parse(rj);
  EXPECT_EQ(j["variants"].size(), 2u);
  // CSV: header + one row per recorded sequence number (record_s = 2 s at 1 kHz).
  std::ifstream csv(dir / "aligned.csv");
  std::string header, line;
  std::getline(csv, header);
  EXPECT_EQ(header,
            "seq,t_s,chen-m1_estimate,chen-m1_truth,chen-m1_error,chen-m2_estimate,chen-m2_truth,"
            "chen-m2_error");
  int rows = 0;
  while (std::getline(csv, line)) ++rows;
  EXPECT_GE(rows, 1999);
  EXPECT_LE(rows, 2002);
  if (plot::GnuplotAvailable()) {
    EXPECT_EQ(f.plots.size(), 2u) << (f.warnings.empty() ? "" : f.warnings.front());
    for (const auto& p : f.plots) EXPECT_GT(std::filesystem::file_size(p), 1000u) << p;
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace derivlab::monitor

namespace derivlab::monitor {
namespace {

std::vector<VariantSummary> ManyVariants(int n) {
  std::vector<VariantSummary> v(n);
  for (int i = 0; i < n; ++i) {
    v[i].id = "v" + std::to_string(i);
    v[i].channel = "x1";
    v[i].design.deriv = 1;
    v[i].design.order = 1;
    v[i].design.window_s = 0.05;
    v[i].received = 100 + i;
    // RMSE grows with i except every 7th, whose RMSE is unknown.
    v[i].rmse = i % 7 == 3 ? std::numeric_limits<double>::quiet_NaN() : 0.01 * i;
  }
  return v;
}

TEST(MonitorReport, ALongTableShowsTheLargestRmsesAndSaysHowManyMore) {
  const auto v = ManyVariants(100);
  const std::string t = FormatTable(v, 5);
  // The five largest RMSEs, largest first: v99 .. v95 (v94's is unknown: it sorts last).
  std::vector<std::size_t> at;
  for (const char* id : {"v99 ", "v98 ", "v97 ", "v96 ", "v95 "}) {
    at.push_back(t.find(std::string("\n") + id));
    EXPECT_NE(at.back(), std::string::npos) << id << "\n" << t;
  }
  for (std::size_t i = 1; i < at.size(); ++i) EXPECT_LT(at[i - 1], at[i]) << t;
  EXPECT_EQ(t.find("\nv94 "), std::string::npos) << t;
  EXPECT_NE(t.find("... and 95 more variant(s)"), std::string::npos) << t;
  // Short tables are whole, in their own order, without the note.
  const std::string whole = FormatTable(ManyVariants(5), 5);
  EXPECT_EQ(whole.find("more variant"), std::string::npos);
  EXPECT_LT(whole.find("\nv0 "), whole.find("\nv4 "));
  EXPECT_EQ(FormatTable(v), FormatTable(v, 0));
  EXPECT_NE(FormatTable(v).find("\nv3 "), std::string::npos);  // no limit: every row
}

TEST(MonitorReport, VariantsCsvHasEveryVariant) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("derivlab-variants-csv-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  Monitor m{MonitorConfig{}};
  const auto v = ManyVariants(60);
  const OutputFiles f = WriteOutputs(dir, m, v, {}, false, 1.0);
  std::ifstream in(f.variants_csv);
  ASSERT_TRUE(in) << f.variants_csv;
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line.rfind("id,channel,deriv,order,window_s,family,received,matched,rmse,", 0), 0u) << line;
  int rows = 0;
  while (std::getline(in, line)) {
    const std::string id = "v" + std::to_string(rows);
    EXPECT_EQ(line.rfind(id + ",x1,1,1,0.05,ls," + std::to_string(100 + rows) + ",0,", 0), 0u) << line;
    if (rows % 7 == 3) EXPECT_NE(line.find(",0,,"), std::string::npos) << line;  // unknown RMSE empty
    ++rows;
  }
  EXPECT_EQ(rows, 60);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace derivlab::monitor
