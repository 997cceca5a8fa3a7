// derivlab/plant/recorded_plant.h: a CSV log played back as a plant; its config errors name the
// file, line, column and value; bad rows are left out with their lines; the offline reference
// is what analysis::EstimateSignal (`derivlab estimate --mode offline`) gives on the same CSV.
#include "derivlab/plant/recorded_plant.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>
#include <unistd.h>

#include "derivlab/analysis/csv.h"
#include "derivlab/analysis/estimate_signal.h"
#include "derivlab/config/textproto.h"
#include "derivlab/estimator/variant_bank.h"
#include "plant.pb.h"
#include "plant_config.h"

namespace derivlab::plant {
namespace {
namespace fs = std::filesystem;
using testing::ParsePlantConfig;

class RecordedPlantTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("derivlab-recorded-" + std::to_string(::getpid()));
    fs::create_directories(dir_ / "cfg");
    config_ = (dir_ / "cfg" / "plant.textproto").string();
  }
  void TearDown() override { fs::remove_all(dir_); }
  void WriteCsv(const std::string& name, const std::string& text) {
    std::ofstream(dir_ / "cfg" / name) << text;
  }
  std::string ErrorOf(const std::string& config_text) {
    try {
      MakePlantModel(ParsePlantConfig(config_text), config_);
    } catch (const config::ConfigError& e) {
      return e.what();
    }
    return "no error";
  }
  fs::path dir_;
  std::string config_;
};

TEST_F(RecordedPlantTest, AMissingFileIsNamedWithTheConfig) {
  const std::string e = ErrorOf(R"(recorded { file: "nope.csv" channels: "x" })");
  EXPECT_NE(e.find(config_ + ": recorded.file: "), std::string::npos) << e;
  EXPECT_NE(e.find((dir_ / "cfg" / "nope.csv").string() + ": cannot open"), std::string::npos) << e;
}

TEST_F(RecordedPlantTest, AMissingColumnIsNamed) {
  WriteCsv("log.csv", "t,x\n0,1\n1,2\n");
  const std::string e = ErrorOf(R"(recorded { file: "log.csv" channels: "y" })");
  EXPECT_NE(e.find("log.csv"), std::string::npos) << e;
  EXPECT_NE(e.find("'y'"), std::string::npos) << e;
}

TEST_F(RecordedPlantTest, ANonNumericCellIsNamedWithItsLineColumnAndValue) {
  WriteCsv("log.csv", "# comment\nt,x\n0,1\n0.5,abc\n1,2\n");
  const std::string e = ErrorOf(R"(recorded { file: "log.csv" channels: "x" })");
  EXPECT_NE(e.find((dir_ / "cfg" / "log.csv").string() + ":4:"), std::string::npos) << e;
  EXPECT_NE(e.find("column 'x'"), std::string::npos) << e;
  EXPECT_NE(e.find("'abc'"), std::string::npos) << e;
}

TEST_F(RecordedPlantTest, ATruthColumnMustNameAChannel) {
  WriteCsv("log.csv", "t,x,dx\n0,1,0\n1,2,0\n");
  const std::string e =
      ErrorOf(R"(recorded { file: "log.csv" channels: "x" truth_columns { key: "z" value: "dx" } })");
  EXPECT_NE(e.find("recorded.truth_columns[\"z\"]"), std::string::npos) << e;
}

TEST_F(RecordedPlantTest, BadRowsAreLeftOutWithTheirLinesAndNonFiniteValuesKept) {
  WriteCsv("log.csv", "t,x,dx\n0,1,10\n0.1,nan,11\n0.1,3,12\nnan,4,13\n0.05,5,14\n0.3,6,15\n");
  auto model = MakePlantModel(
      ParsePlantConfig(R"(recorded { file: "log.csv" channels: "x" truth_columns { key: "x" value: "dx" } })"),
      config_);
  auto& rec = dynamic_cast<RecordedPlant&>(*model);
  ASSERT_EQ(rec.samples(), 3u);  // lines 2, 3, 7
  ASSERT_EQ(rec.bad_rows().size(), 3u);
  EXPECT_EQ(rec.bad_rows()[0].line, 4u);
  EXPECT_EQ(rec.bad_rows()[0].why, estimator::Refusal::kDuplicate);
  EXPECT_EQ(rec.bad_rows()[1].line, 5u);
  EXPECT_EQ(rec.bad_rows()[1].why, estimator::Refusal::kNonFinite);
  EXPECT_EQ(rec.bad_rows()[2].line, 6u);
  EXPECT_EQ(rec.bad_rows()[2].why, estimator::Refusal::kOutOfOrder);
  EXPECT_TRUE(rec.reference_channels().empty());
  EXPECT_EQ(rec.SampleTime(2, 0.0), 0.3);
  EXPECT_FALSE(rec.SampleTime(3, 0.0).has_value());  // no loop: the log ends
  double y = 0;
  TruthValue truth;
  rec.AdvanceTo(0.1);
  rec.Measure(std::span<double>(&y, 1));
  rec.Truth(std::span<TruthValue>(&truth, 1));
  EXPECT_TRUE(std::isnan(y));
  EXPECT_EQ(truth.count, 2);
  EXPECT_EQ(truth.d[1], 11.0);
  rec.AdvanceTo(0.3);
  rec.Measure(std::span<double>(&y, 1));
  EXPECT_EQ(y, 6.0);
}

TEST_F(RecordedPlantTest, LoopingRepeatsTheLogOnePeriodLater) {
  WriteCsv("log.csv", "t,x\n1,1\n1.5,2\n2,3\n");
  auto model = MakePlantModel(ParsePlantConfig(R"(recorded { file: "log.csv" channels: "x" loop: true })"), config_);
  EXPECT_EQ(dynamic_cast<RecordedPlant&>(*model).origin_s(), 0.0);  // the log's own times
  EXPECT_EQ(model->SampleTime(3, 0.0), 2.5);  // 1 + (2 - 1 + 0.5)
  model->AdvanceTo(3.5);
  double y = 0;
  model->Measure(std::span<double>(&y, 1));
  EXPECT_EQ(y, 3.0);
}

// Epoch timestamps with jitter: beyond the lab's times, so lab time 0 is the first usable row;
// each sample's lab time plus the origin is its row's own time, exactly (the log spans far less
// than its first time).
TEST_F(RecordedPlantTest, EpochTimesArePlayedFromTheFirstRowExactly) {
  std::string text = "t,x\nnan,1\n";  // a bad first row does not set the origin
  std::vector<double> times;
  char buf[64];
  for (int k = 0; k < 50; ++k) {
    const double t = 1735689600.123 + k * 0.002 * (1 + 1e-4) + ((k * 7) % 5 - 2) * 0.0001;
    std::snprintf(buf, sizeof buf, "%.17g,%d\n", t, k);
    text += buf;
    times.push_back(t);
  }
  WriteCsv("log.csv", text);
  auto model = MakePlantModel(ParsePlantConfig(R"(recorded { file: "log.csv" channels: "x" })"), config_);
  auto& rec = dynamic_cast<RecordedPlant&>(*model);
  ASSERT_EQ(rec.samples(), times.size());
  EXPECT_EQ(rec.origin_s(), times.front());
  for (std::uint64_t k = 0; k < times.size(); ++k) {
    const double t = *rec.SampleTime(k, rec.spacing_s());
    EXPECT_EQ(t + rec.origin_s(), times[k]) << k;
    EXPECT_EQ(t, times[k] - times.front()) << k;
  }
  EXPECT_EQ(rec.SampleTime(0, rec.spacing_s()), 0.0);
}

// The reference of a log without truth columns: per row, d_j of the offline estimate on the
// same CSV, the same doubles (same code path, same inputs).
TEST_F(RecordedPlantTest, TheReferenceIsTheOfflineEstimateOfTheSameCsv) {
  std::string text = "t,x\n";
  for (int k = 0; k < 200; ++k) {
    const double t = k * 0.01 + ((k % 7 == 3) ? 0.002 : 0.0);
    text += std::to_string(t) + "," + std::to_string(std::sin(3 * t) + 0.01 * ((k * 37) % 11 - 5)) + "\n";
    if (k == 50) text += std::to_string(t) + ",9\n";  // duplicate time: left out by both
  }
  WriteCsv("log.csv", text);
  auto model = MakePlantModel(
      ParsePlantConfig(R"(recorded { file: "log.csv" channels: "x" reference { order: 2 window_s: 0.2 } })"),
      config_);
  auto& rec = dynamic_cast<RecordedPlant&>(*model);
  ASSERT_EQ(rec.reference_channels().size(), 1u);
  EXPECT_EQ(rec.reference().n, 20);

  std::ifstream in(dir_ / "cfg" / "log.csv");
  const analysis::CsvColumns csv = analysis::ReadCsvColumns(in, "log.csv", {"t", "x"});
  analysis::SignalRows rows = analysis::SortSignalRows(csv, "t", "x");
  estimator::StreamConfig c;
  c.order = 2;
  c.ts_s = analysis::MedianSpacing(rows.used_t_s);
  c.n = *analysis::SamplesOnSpacing(0.2, c.ts_s);
  for (int j = 1; j <= 2; ++j) {
    auto fresh = MakePlantModel(
        ParsePlantConfig(R"(recorded { file: "log.csv" channels: "x" reference { order: 2 window_s: 0.2 } })"),
        config_);
    auto& rec = dynamic_cast<RecordedPlant&>(*fresh);
    const analysis::SignalEstimate e =
        analysis::EstimateSignal(rows, {.config = c, .deriv = j, .mode = estimator::BatchMode::kOffline});
    ASSERT_EQ(e.used.value.size(), rec.samples());
    std::size_t finite = 0;
    for (std::size_t k = 0; k < rec.samples(); ++k) {
      rec.AdvanceTo(*rec.SampleTime(k, 0.0));
      TruthValue truth;
      rec.Truth(std::span<TruthValue>(&truth, 1));
      ASSERT_EQ(truth.count, 3);
      const double want = e.used.value[k];
      if (std::isnan(want)) {
        EXPECT_TRUE(std::isnan(truth.d[j])) << k;
      } else {
        EXPECT_EQ(truth.d[j], want) << "row " << k << " d" << j;
        ++finite;
      }
    }
    EXPECT_GT(finite, 150u);
  }
}

// What derivlab-estimator computes on the samples the plant publishes (its VariantBank, fed
// each sample's time and value) is, sample for sample, what EstimateSignal computes on the CSV:
// the same doubles, as both push the same samples through the same StreamingEstimator.
TEST_F(RecordedPlantTest, TheEstimatorOnThePublishedSamplesGivesTheOfflineComputation) {
  std::string text = "t,x\n";
  for (int k = 0; k < 300; ++k) {
    const double t = k * 0.002 + ((k % 5 == 2) ? 0.0004 : 0.0);
    text += std::to_string(t) + ",";
    text += (k == 120 ? std::string("nan") : std::to_string(std::cos(4 * t) + 0.001 * ((k * 13) % 7))) + "\n";
    if (k == 80) text += std::to_string(t) + ",2\n";
  }
  WriteCsv("log.csv", text);
  auto model = MakePlantModel(ParsePlantConfig(R"(recorded { file: "log.csv" channels: "x" })"), config_);
  auto& rec = dynamic_cast<RecordedPlant&>(*model);
  ASSERT_EQ(rec.samples(), 300u);

  estimator::VariantSpec spec;
  spec.id = "ls";
  spec.channel = "x";
  spec.deriv = 1;
  spec.order = 2;
  spec.window_s = 20 * rec.spacing_s();
  estimator::VariantBank bank(rec.spacing_s(), 0.001, 0.2);
  bank.Add(spec);

  std::ifstream in(dir_ / "cfg" / "log.csv");
  const analysis::CsvColumns csv = analysis::ReadCsvColumns(in, "log.csv", {"t", "x"});
  const analysis::SignalRows rows = analysis::SortSignalRows(csv, "t", "x");
  estimator::StreamConfig c;
  c.order = 2;
  c.n = 20;
  c.ts_s = rec.spacing_s();
  const auto want = analysis::RowEstimates(analysis::EstimateSignal(rows, {.config = c, .deriv = 1}));
  std::vector<std::size_t> row_of;  // input row of each published sample
  for (std::size_t r = 0; r < rows.rows(); ++r)
    if (rows.fate[r] != estimator::Refusal::kDuplicate) row_of.push_back(r);
  ASSERT_EQ(row_of.size(), rec.samples());

  std::vector<estimator::VariantOutput> out;
  std::size_t same = 0;
  for (std::uint64_t k = 0; k < rec.samples(); ++k) {
    const double t = *rec.SampleTime(k, rec.spacing_s());
    rec.AdvanceTo(t);
    double y = 0;
    rec.Measure(std::span<double>(&y, 1));
    out.clear();
    bank.Feed(t, [&](const std::string&) -> std::optional<double> { return y; }, out);
    ASSERT_EQ(out.size(), 1u);
    const analysis::RowEstimate& w = want[row_of[k]];
    if (out[0].refusal != estimator::Refusal::kNone) {
      EXPECT_EQ(rows.fate[row_of[k]], out[0].refusal) << k;
      continue;
    }
    if (!out[0].estimate.ready()) {
      EXPECT_TRUE(std::isnan(w.value)) << k;
      continue;
    }
    EXPECT_EQ(out[0].estimate.d[1], w.value) << "sample " << k;
    EXPECT_EQ(out[0].estimate.t_s, w.t_eval_s) << "sample " << k;
    ++same;
  }
  EXPECT_GT(same, 200u);
}

}  // namespace
}  // namespace derivlab::plant
