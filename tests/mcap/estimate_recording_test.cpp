// `derivlab estimate --input RUN.mcap`: a recording's measurement channel estimated as the same
// rows in a CSV file are, the choice of channel and source, and a damaged recording.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "derivlab/mcap/cdr.h"
#include "derivlab/mcap/measurements.h"
#include "../cli/run_derivlab.h"
#include "derivlab/mcap/reader.h"
#include "derivlab/mcap/writer.h"

namespace derivlab::mcap {
namespace {

namespace fs = std::filesystem;

using cli_test::Derivlab;
using cli_test::RunResult;
using cli_test::Slurp;
using cli_test::TempDir;

// One Measurement as Cyclone serializes the final struct of idl/dds/lab_types.idl (XCDR1 LE):
// source, seq, t_s, ts_s, pub_time_ns, count, then all 8 entries of channels[{name, value}].
std::vector<std::uint8_t> EncodeMeasurement(
    const std::string& source, std::uint64_t seq, double t_s, double ts_s,
    const std::vector<std::pair<std::string, double>>& channels) {
  cdr::Writer w;
  w.WriteString(source);
  w.Write(seq);
  w.Write(t_s);
  w.Write(ts_s);
  w.Write(static_cast<std::int64_t>(1'700'000'000'000'000'000LL + seq));
  w.Write(static_cast<std::uint8_t>(channels.size()));
  for (int i = 0; i < kMaxMeasurementChannels; ++i) {
    const bool used = i < static_cast<int>(channels.size());
    w.WriteString(used ? channels[i].first : "");
    w.Write(used ? channels[i].second : 0.0);
  }
  return w.bytes();
}

constexpr int kSamples = 300;
constexpr double kTs = 0.01;
constexpr int kNanSample = 50;        // 0-based: x1 is NaN there
constexpr int kDuplicateSample = 80;  // 0-based: t_s repeats the sample before

double T(int k) { return k == kDuplicateSample ? (k - 1) * kTs : k * kTs; }
double X1(int k) { return k == kNanSample ? NAN : std::sin(1.3 * k * kTs) + 1e-3 * (k % 7); }
double X2(int k) { return std::cos(0.7 * k * kTs); }

// Source "chen" (x1, x2) and source "pend" (phi) interleaved on derivlab/measurement, plus a
// topic of another type; small chunks so that a cut leaves several complete ones.
fs::path WriteRecording(const std::string& name) {
  const fs::path file = TempDir() / name;
  WriterOptions options;
  options.chunk_size_bytes = 4096;
  Writer w(file, options);
  const auto schema = w.AddSchema("derivlab::msg::Measurement", "omgidl",
                                  "module derivlab { module msg { struct Measurement; }; };\n");
  const auto meas = w.AddChannel(schema, kMeasurementTopic, "cdr");
  const auto other = w.AddChannel(schema, "derivlab/ground_truth", "cdr");
  const std::uint64_t t0 = 1'800'000'000'000'000'000ULL;
  std::uint32_t sequence = 0;
  for (int k = 0; k < kSamples; ++k) {
    const std::uint64_t log = t0 + static_cast<std::uint64_t>(k) * 10'000'000ULL;
    const auto a = EncodeMeasurement("chen", k, T(k), kTs, {{"x1", X1(k)}, {"x2", X2(k)}});
    w.WriteMessage(meas, sequence++, log, log, a.data(), a.size());
    const auto b = EncodeMeasurement("pend", k, k * kTs, kTs, {{"phi", 0.1 * k}});
    w.WriteMessage(meas, sequence++, log + 1, log, b.data(), b.size());
    const auto g = EncodeMeasurement("chen", k, T(k), kTs, {{"x1", 1e9}});
    w.WriteMessage(other, k, log + 2, log, g.data(), g.size());
  }
  w.Close();
  return file;
}

// The same rows of source chen as a CSV: t_s,x1 (shortest exact round trip, NaN as "nan").
fs::path WriteCsv(const std::string& name) {
  const fs::path file = TempDir() / name;
  std::ofstream out(file);
  out << "t_s,x1\n";
  char buf[64];
  for (int k = 0; k < kSamples; ++k) {
    std::snprintf(buf, sizeof buf, "%.17g,%.17g\n", T(k), X1(k));
    out << buf;
  }
  return file;
}

std::string Q(const fs::path& p) { return "'" + p.string() + "'"; }

TEST(RecordedMeasurements, DecodesOneSourceAndChannelInLogTimeOrder) {
  const fs::path file = WriteRecording("decode.mcap");
  const RecordedSignal s = ReadRecordedMeasurements(file, "x2", "chen");
  EXPECT_TRUE(s.problems.empty());
  EXPECT_EQ(s.sources, (std::vector<std::string>{"chen", "pend"}));
  EXPECT_EQ(s.channels, (std::vector<std::string>{"x1", "x2"}));
  ASSERT_EQ(s.t_s.size(), static_cast<std::size_t>(kSamples));
  for (int k = 0; k < kSamples; ++k) {
    EXPECT_EQ(s.t_s[k], T(k));
    EXPECT_EQ(s.value[k], X2(k));
    EXPECT_EQ(s.sample[k], static_cast<std::size_t>(k + 1));
  }
  const RecordedSignal p = ReadRecordedMeasurements(file, "", "pend");
  EXPECT_EQ(p.channel, "phi");
  EXPECT_EQ(p.value[7], 0.1 * 7);
}

TEST(RecordedMeasurements, AShortSampleIsNamedAndCountIsBounded) {
  const auto bytes = EncodeMeasurement("chen", 3, 0.03, kTs, {{"x1", 1.0}});
  EXPECT_THROW(DecodeMeasurement(bytes.data(), bytes.size() - 3), std::runtime_error);
  auto bad = bytes;
  // count sits after source (4 + 5 bytes, padded to 16), seq, t_s, ts_s, pub_time_ns.
  bad[4 + 16 + 32] = 9;
  try {
    DecodeMeasurement(bad.data(), bad.size());
    FAIL() << "count 9 accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("count 9"), std::string::npos) << e.what();
  }
}

TEST(EstimateRecording, EqualsTheSameRowsAsACsvRowForRow) {
  const fs::path rec = WriteRecording("run.mcap");
  const fs::path csv = WriteCsv("run.csv");
  for (const std::string flags : {"--window 0.1", "--window 0.2 --deriv 2 --order 3 --all",
                                  "--window 0.1 --mode offline --all"}) {
    const RunResult m = Derivlab("estimate --input " + Q(rec) + " --channel x1 --source chen " +
                                 flags);
    const RunResult c =
        Derivlab("estimate --input " + Q(csv) + " --time-column t_s --column x1 " + flags);
    ASSERT_EQ(m.rc, 0) << flags << "\n" << m.err;
    ASSERT_EQ(c.rc, 0) << flags << "\n" << c.err;
    EXPECT_GT(m.out.size(), 1000u);
    EXPECT_EQ(m.out, c.out) << flags;
    EXPECT_NE(m.err.find("1 with a NaN/empty/infinite value: sample " +
                         std::to_string(kNanSample + 1)),
              std::string::npos)
        << m.err;
    EXPECT_NE(m.err.find("1 with a duplicate timestamp: sample " +
                         std::to_string(kDuplicateSample + 1)),
              std::string::npos)
        << m.err;
  }
  const fs::path json_out = TempDir() / "run-est.csv";
  const RunResult j = Derivlab("estimate --input " + Q(rec) + " --source chen --channel x1 " +
                               "--window 0.1 --json --output " + Q(json_out));
  ASSERT_EQ(j.rc, 0) << j.err;
  const auto summary = nlohmann::json::parse(j.out);
  EXPECT_EQ(summary["rows"], kSamples);
  EXPECT_EQ(summary["refused"], 2);
  EXPECT_EQ(summary["recording"]["source"], "chen");
  EXPECT_EQ(summary["recording"]["channel"], "x1");
  EXPECT_EQ(summary["columns"]["signal"], "x1");
}

TEST(EstimateRecording, AMissingOrAmbiguousChoiceListsWhatIsThere) {
  const fs::path rec = WriteRecording("choice.mcap");
  RunResult r = Derivlab("estimate --input " + Q(rec) + " --source chen --channel x9 --window 0.1");
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.err.find("no measurement channel x9 (channels: x1, x2)"), std::string::npos) << r.err;
  r = Derivlab("estimate --input " + Q(rec) + " --source chen --window 0.1");
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.err.find("pick one with --channel (channels: x1, x2)"), std::string::npos) << r.err;
  r = Derivlab("estimate --input " + Q(rec) + " --channel x1 --window 0.1");
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.err.find("--source (sources: chen, pend)"), std::string::npos) << r.err;
  r = Derivlab("estimate --input " + Q(rec) + " --source nope --channel x1 --window 0.1");
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.err.find("source nope (sources: chen, pend)"), std::string::npos) << r.err;
  r = Derivlab("estimate --input " + Q(rec) + " --column x1 --window 0.1");
  EXPECT_EQ(r.rc, 2) << r.err;
  r = Derivlab("estimate --input " + Q(TempDir() / "absent.mcap") + " --window 0.1");
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("absent.mcap"), std::string::npos) << r.err;
}

TEST(EstimateRecording, ATruncatedRecordingEstimatesFromItsCompleteChunksAndWarns) {
  const fs::path file = WriteRecording("whole.mcap");
  const Recording whole = ReadFile(file);
  ASSERT_GE(whole.chunk_indexes.size(), 6u);
  const ChunkIndex& cut = whole.chunk_indexes[whole.chunk_indexes.size() / 2];
  // Without the .mcap suffix: recognized by its magic.
  const fs::path damaged = TempDir() / "cut.rec";
  std::ofstream(damaged, std::ios::binary) << Slurp(file).substr(0, cut.chunk_start_offset + 20);

  const std::string flags = " --source chen --channel x1 --window 0.1";
  const RunResult full = Derivlab("estimate --input " + Q(file) + flags);
  const RunResult part = Derivlab("estimate --input " + Q(damaged) + flags);
  ASSERT_EQ(full.rc, 0) << full.err;
  ASSERT_EQ(part.rc, 0) << part.err;
  EXPECT_NE(part.err.find("warning: " + damaged.string() + ": offset " +
                          std::to_string(cut.chunk_start_offset) + ": "),
            std::string::npos)
      << part.err;
  EXPECT_EQ(full.err.find("warning"), std::string::npos) << full.err;
  // Causal estimates use only the past: the complete chunks give the first rows unchanged.
  EXPECT_GT(part.out.size(), 1000u);
  EXPECT_LT(part.out.size(), full.out.size());
  EXPECT_EQ(full.out.compare(0, part.out.size(), part.out), 0);

  // Nothing usable left: the error of an unusable input, naming the damage.
  const fs::path stub = TempDir() / "stub.mcap";
  std::ofstream(stub, std::ios::binary) << Slurp(file).substr(0, 40);
  const RunResult none = Derivlab("estimate --input " + Q(stub) + flags);
  EXPECT_EQ(none.rc, 1);
  EXPECT_EQ(none.err.rfind("error: ", 0), 0u) << none.err;
  EXPECT_NE(none.err.find(stub.string() + ": offset "), std::string::npos) << none.err;
}

}  // namespace
}  // namespace derivlab::mcap
