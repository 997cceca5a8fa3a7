// derivlab/plant/recorded_plant.h on a derivlab MCAP recording: its measurements of one source
// are the samples, its ground truth the truth (the offline reference where it has none, the
// same as `derivlab estimate --input RUN.mcap --mode offline` computes); bad recordings are
// named with the config, the file and what is wrong; a damaged one plays its complete chunks.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "derivlab/analysis/csv.h"
#include "derivlab/analysis/estimate_signal.h"
#include "derivlab/config/textproto.h"
#include "derivlab/mcap/cdr.h"
#include "derivlab/mcap/recorded_run.h"
#include "derivlab/mcap/writer.h"
#include "derivlab/plant/recorded_plant.h"
#include "plant.pb.h"
#include "lab_recording.h"
#include "plant_config.h"

namespace derivlab::plant {
namespace {
namespace fs = std::filesystem;
using testing::ParsePlantConfig;
using testing::EncodeGroundTruth;
using testing::EncodeMeasurement;

constexpr int kSamples = 400;
constexpr double kTs = 0.01;
constexpr std::uint64_t kFirstSeq = 3;  // a recorder that joined late missed samples 0..2
double T(int k) { return k * kTs + (k % 5 == 2 ? 0.002 : 0.0); }
double X1(int k) { return std::sin(1.3 * T(k)) + 1e-3 * (k % 7); }
double X2(int k) { return std::cos(0.7 * T(k)); }

struct Options {
  bool truth = true;
  bool measurements = true;
  bool second_source = false;
};

class RecordedMcapTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("derivlab-recorded-mcap-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    config_ = (dir_ / "plant.textproto").string();
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Source "chen" (x1, x2; truth of x1 with d0..d2, of x2 with d0 only); small chunks.
  fs::path Write(const std::string& name, const Options& o = {}) {
    const fs::path file = dir_ / name;
    mcap::WriterOptions options;
    options.chunk_size_bytes = 4096;
    mcap::Writer w(file, options);
    const auto schema = w.AddSchema("derivlab::msg::Measurement", "omgidl", "module derivlab { };\n");
    const auto meas = o.measurements ? w.AddChannel(schema, mcap::kMeasurementTopic, "cdr") : 0;
    const auto truth = w.AddChannel(schema, mcap::kGroundTruthTopic, "cdr");
    const auto health = w.AddChannel(schema, "derivlab/health", "cdr");
    std::uint32_t sequence = 0;
    for (int k = 0; k < kSamples; ++k) {
      const std::uint64_t log = 1'000'000'000ULL + static_cast<std::uint64_t>(k) * 10'000'000ULL;
      if (o.measurements) {
        const auto m = EncodeMeasurement("chen", k + kFirstSeq, T(k), {{"x1", X1(k)}, {"x2", X2(k)}});
        w.WriteMessage(meas, sequence++, log, log, m.data(), m.size());
      }
      if (o.second_source) {
        const auto m = EncodeMeasurement("other", k, T(k), {{"x1", 5.0}});
        w.WriteMessage(meas, sequence++, log + 1, log, m.data(), m.size());
      }
      if (o.truth) {
        const auto g = EncodeGroundTruth("chen", k + kFirstSeq, T(k), {{"x1", {X1(k) - 0.5, 10.0 + k, 20.0 + k}}, {"x2", {X2(k)}}});
        w.WriteMessage(truth, sequence++, log + 2, log, g.data(), g.size());
      }
      const auto h = EncodeMeasurement("noise", 0, 0, {});
      w.WriteMessage(health, sequence++, log + 3, log, h.data(), h.size());
    }
    w.Close();
    return file;
  }
  std::unique_ptr<PlantModel> Make(const std::string& text) { return MakePlantModel(ParsePlantConfig(text), config_); }
  std::string ErrorOf(const std::string& text) {
    try {
      Make(text);
    } catch (const config::ConfigError& e) {
      return e.what();
    }
    return "no error";
  }
  fs::path dir_;
  std::string config_;
};

TEST_F(RecordedMcapTest, PlaysTheMeasurementsOfTheSourceWithItsGroundTruth) {
  Write("run.mcap", {.second_source = true});
  auto model = Make(R"(recorded { file: "run.mcap" source: "chen" channels: "x1" })");
  auto& rec = dynamic_cast<RecordedPlant&>(*model);
  EXPECT_TRUE(rec.mcap());
  EXPECT_TRUE(rec.damage().empty());
  ASSERT_EQ(rec.samples(), static_cast<std::size_t>(kSamples));
  EXPECT_TRUE(rec.reference_channels().empty());
  EXPECT_EQ(rec.ReferenceText(), "");
  for (int k : {0, 1, 2, 199, kSamples - 1}) {
    ASSERT_EQ(rec.SampleTime(k, 0.0), T(k));
    EXPECT_EQ(rec.SampleSeq(k), k + kFirstSeq);  // published with the recorded numbers
    rec.AdvanceTo(T(k));
    double y = 0;
    TruthValue truth;
    rec.Measure(std::span<double>(&y, 1));
    rec.Truth(std::span<TruthValue>(&truth, 1));
    EXPECT_EQ(y, X1(k)) << k;
    ASSERT_EQ(truth.count, 3) << k;
    EXPECT_EQ(truth.d[0], X1(k) - 0.5) << k;  // the recorded truth, not the measurement
    EXPECT_EQ(truth.d[1], 10.0 + k) << k;
    EXPECT_EQ(truth.d[2], 20.0 + k) << k;
  }
  EXPECT_FALSE(rec.SampleTime(kSamples, 0.0).has_value());
}

// x2's truth has no derivative: the offline reference stands in, as
// `derivlab estimate --input run.mcap --channel x2 --mode offline` computes it.
TEST_F(RecordedMcapTest, AChannelWithoutTruthGetsTheOfflineReferenceOfTheRecording) {
  const fs::path file = Write("run.mcap");
  auto model = Make(R"(recorded { file: "run.mcap" channels: "x1" channels: "x2" reference { order: 2 window_s: 0.2 } })");
  auto& rec = dynamic_cast<RecordedPlant&>(*model);
  ASSERT_EQ(rec.reference_channels(), std::vector<std::string>{"x2"});
  EXPECT_EQ(rec.ReferenceText(), "offline estimate (M=2, T=0.2 s) of x2");

  const mcap::RecordedSignal s = mcap::ReadRecordedMeasurements(file, "x2", "chen");
  analysis::CsvColumns csv;
  csv.source = s.file;
  csv.names = {"t_s", "x2"};
  csv.values = {s.t_s, s.value};
  csv.lines = s.sample;
  const analysis::SignalRows rows = analysis::SortSignalRows(csv, "t_s", "x2");
  estimator::StreamConfig c;
  c.order = 2;
  c.ts_s = analysis::MedianSpacing(rows.used_t_s);
  c.n = *analysis::SamplesOnSpacing(0.2, c.ts_s);
  const analysis::SignalEstimate e =
      analysis::EstimateSignal(rows, {.config = c, .deriv = 1, .mode = estimator::BatchMode::kOffline});
  ASSERT_EQ(e.used.value.size(), rec.samples());
  std::size_t finite = 0;
  for (std::size_t k = 0; k < rec.samples(); ++k) {
    rec.AdvanceTo(*rec.SampleTime(k, 0.0));
    TruthValue truth[2];
    rec.Truth(std::span<TruthValue>(truth, 2));
    EXPECT_EQ(truth[0].count, 3);
    ASSERT_EQ(truth[1].count, 3);
    EXPECT_EQ(truth[1].d[0], X2(static_cast<int>(k)));
    if (std::isnan(e.used.value[k])) {
      EXPECT_TRUE(std::isnan(truth[1].d[1])) << k;
    } else {
      EXPECT_EQ(truth[1].d[1], e.used.value[k]) << k;
      ++finite;
    }
  }
  EXPECT_GT(finite, 300u);
}

TEST_F(RecordedMcapTest, ARecordingWithoutGroundTruthIsScoredAgainstTheReference) {
  Write("run.mcap", {.truth = false});
  auto model = Make(R"(recorded { file: "run.mcap" channels: "x1" })");
  auto& rec = dynamic_cast<RecordedPlant&>(*model);
  EXPECT_EQ(rec.reference_channels(), std::vector<std::string>{"x1"});
  EXPECT_EQ(rec.ReferenceText(), "offline estimate (M=1, T=0.5 s)");  // 50 median spacings
}

TEST_F(RecordedMcapTest, AFileThatIsNotAnMcapIsNamed) {
  std::ofstream(dir_ / "run.mcap") << "t,x1\n0,1\n0.01,2\n";
  const std::string e = ErrorOf(R"(recorded { file: "run.mcap" channels: "x1" })");
  EXPECT_NE(e.find(config_ + ": recorded.file: "), std::string::npos) << e;
  EXPECT_NE(e.find((dir_ / "run.mcap").string()), std::string::npos) << e;
  EXPECT_NE(e.find("not an MCAP file"), std::string::npos) << e;
}

TEST_F(RecordedMcapTest, AMissingRecordingIsNamed) {
  const std::string e = ErrorOf(R"(recorded { file: "gone.mcap" channels: "x1" })");
  EXPECT_NE(e.find((dir_ / "gone.mcap").string() + ": cannot open"), std::string::npos) << e;
}

TEST_F(RecordedMcapTest, ARecordingWithoutMeasurementsIsNamedWithItsTopics) {
  Write("run.mcap", {.measurements = false});
  const std::string e = ErrorOf(R"(recorded { file: "run.mcap" channels: "x1" })");
  EXPECT_NE(e.find((dir_ / "run.mcap").string() + ": no derivlab/measurement channel"), std::string::npos) << e;
  EXPECT_NE(e.find("derivlab/ground_truth"), std::string::npos) << e;  // the topics there
}

TEST_F(RecordedMcapTest, AMissingChannelOrAmbiguousSourceIsNamedWithWhatIsThere) {
  Write("run.mcap", {.second_source = true});
  std::string e = ErrorOf(R"(recorded { file: "run.mcap" channels: "x1" })");
  EXPECT_NE(e.find("2 sources"), std::string::npos) << e;
  EXPECT_NE(e.find("chen, other"), std::string::npos) << e;
  e = ErrorOf(R"(recorded { file: "run.mcap" source: "nope" channels: "x1" })");
  EXPECT_NE(e.find("no derivlab/measurement samples of source nope"), std::string::npos) << e;
  e = ErrorOf(R"(recorded { file: "run.mcap" source: "chen" channels: "x3" })");
  EXPECT_NE(e.find("source chen has no measurement channel x3 (channels: x1, x2)"), std::string::npos) << e;
}

TEST_F(RecordedMcapTest, CsvOnlyFieldsAreRefusedForARecording) {
  Write("run.mcap");
  std::string e = ErrorOf(R"(recorded { file: "run.mcap" time_column: "t" channels: "x1" })");
  EXPECT_NE(e.find("recorded.time_column"), std::string::npos) << e;
  e = ErrorOf(R"(recorded { file: "run.mcap" channels: "x1" truth_columns { key: "x1" value: "dx1" } })");
  EXPECT_NE(e.find("recorded.truth_columns"), std::string::npos) << e;
  std::ofstream(dir_ / "log.csv") << "t,x1\n0,1\n0.01,2\n";
  e = ErrorOf(R"(recorded { file: "log.csv" source: "chen" channels: "x1" })");
  EXPECT_NE(e.find("recorded.source"), std::string::npos) << e;
}

// A recorder killed mid-run leaves a file cut inside a chunk: the complete chunks play, the
// damage is named.
TEST_F(RecordedMcapTest, ADamagedRecordingPlaysItsCompleteChunksAndSaysWhatIsWrong) {
  const fs::path file = Write("run.mcap");
  fs::resize_file(file, fs::file_size(file) / 2);
  auto model = Make(R"(recorded { file: "run.mcap" channels: "x1" })");
  auto& rec = dynamic_cast<RecordedPlant&>(*model);
  ASSERT_GT(rec.samples(), 10u);
  EXPECT_LT(rec.samples(), static_cast<std::size_t>(kSamples));
  ASSERT_FALSE(rec.damage().empty());
  EXPECT_NE(rec.damage().front().find(file.string() + ": offset "), std::string::npos) << rec.damage().front();
  for (std::size_t k = 0; k < rec.samples(); ++k) {
    ASSERT_EQ(rec.SampleTime(k, 0.0), T(static_cast<int>(k)));  // the first samples, in order
  }
}

}  // namespace
}  // namespace derivlab::plant
