// The causal benchmark: the test signals' truths are their derivatives, the noise has the
// asked std, and a tiny grid gives one row per (signal, ts, noise, kind, family) in the CSV with
// the documented columns, and a Markdown table with one winner per line.
#include "derivlab/analysis/compare.h"

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "derivlab/analysis/csv.h"

namespace derivlab::analysis {
namespace {

TEST(CompareSignals, TheTruthIsTheDerivativeOfTheSignal) {
  for (const std::string& name : CompareSignalNames()) {
    const CleanSignal c = MakeCleanSignal(name, 0.001, 1);
    ASSERT_EQ(c.x.size(), c.truth.size()) << name;
    ASSERT_EQ(c.t_s.size(), c.x.size()) << name;
    EXPECT_NEAR(c.t_s[c.first_scored], 0.0, 1e-12) << name;
    EXPECT_GT(c.scored_std, 0.0) << name;
    // Central differences against the truth, away from the triangle's corners.
    double worst = 0.0, scale = 0.0;
    int compared = 0;
    for (std::size_t k = c.first_scored + 1; k + 1 < c.x.size(); ++k) {
      const double fd = (c.x[k + 1] - c.x[k - 1]) / 0.002;
      if (name == "triangle" && std::abs(c.truth[k + 1] - c.truth[k - 1]) > 1e-9) continue;
      worst = std::max(worst, std::abs(fd - c.truth[k]));
      scale = std::max(scale, std::abs(c.truth[k]));
      ++compared;
    }
    EXPECT_GT(compared, 2000) << name;
    EXPECT_LT(worst, 2e-3 * scale) << name << ": finite differences differ by " << worst;
  }
  // The second derivative where it is known.
  for (const char* name : {"sines", "logistic", "lorenz", "chen", "pendulum"}) {
    const CleanSignal c1 = MakeCleanSignal(name, 0.001, 1);
    const CleanSignal c2 = MakeCleanSignal(name, 0.001, 2);
    double worst = 0.0, scale = 0.0;
    for (std::size_t k = c1.first_scored + 1; k + 1 < c1.x.size(); ++k) {
      worst = std::max(worst, std::abs((c1.truth[k + 1] - c1.truth[k - 1]) / 0.002 - c2.truth[k]));
      scale = std::max(scale, std::abs(c2.truth[k]));
    }
    EXPECT_LT(worst, 1e-2 * scale) << name;
  }
  // Every signal at the longest Ts accepted (its lead is 30 s, longer than the chaotic ones'
  // usual start): made, finite, scored from t = 0.
  for (const std::string& name : CompareSignalNames()) {
    const CleanSignal c = MakeCleanSignal(name, 0.05, 1);
    EXPECT_NEAR(c.t_s[c.first_scored], 0.0, 1e-9) << name;
    for (std::size_t k = 0; k < c.x.size(); ++k) {
      ASSERT_TRUE(std::isfinite(c.x[k]) && std::isfinite(c.truth[k])) << name << " sample " << k;
    }
  }
  EXPECT_THROW(MakeCleanSignal("triangle", 0.001, 2), std::invalid_argument);
  EXPECT_THROW(MakeCleanSignal("square", 0.001, 1), std::invalid_argument);
  EXPECT_THROW(MakeCleanSignal("sines", 0.0, 1), std::invalid_argument);
}

TEST(CompareSignals, NoiseHasTheAskedStdAndQuantisedNoiseDependsOnTheSeed) {
  const CleanSignal c = MakeCleanSignal("sines", 0.001, 1);
  for (const NoiseKind kind : {NoiseKind::kGaussian, NoiseKind::kQuantised}) {
    const TruthSignal a = AddNoise(c, 0.05, kind, 1);
    const TruthSignal b = AddNoise(c, 0.05, kind, 2);
    double s2 = 0.0;
    for (std::size_t k = 0; k < c.x.size(); ++k) s2 += (a.y[k] - c.x[k]) * (a.y[k] - c.x[k]);
    const double std = std::sqrt(s2 / c.x.size());
    EXPECT_NEAR(std / (0.05 * c.scored_std), 1.0, 0.05) << ToString(kind);
    EXPECT_NE(a.y, b.y) << ToString(kind);
    EXPECT_EQ(AddNoise(c, 0.05, kind, 1).y, a.y) << ToString(kind);
  }
  // Quantised: the values lie on one grid of step σ√12.
  const TruthSignal q = AddNoise(c, 0.05, NoiseKind::kQuantised, 3);
  const double step = 0.05 * c.scored_std * std::sqrt(12.0);
  for (std::size_t k = 1; k < q.y.size(); ++k) {
    const double steps = (q.y[k] - q.y[0]) / step;
    EXPECT_NEAR(steps, std::round(steps), 1e-6);
  }
}

TEST(Compare, TinyGridGivesOneRowPerCellAndFamilyWithTheColumns) {
  CompareSpec spec;
  spec.signals = {"sines", "logistic"};
  spec.ts_s = {0.01};
  spec.noise = {0.01};
  spec.seeds = 2;
  spec.budget = 6;
  std::vector<std::string> progress;
  const std::vector<CompareRow> rows =
      RunCompare(spec, [&](const std::string& l) { progress.push_back(l); });
  ASSERT_EQ(rows.size(), 2u * 2u * 5u);
  EXPECT_EQ(progress.size(), 2u);
  std::set<std::string> keys;
  for (const CompareRow& r : rows) {
    keys.insert(r.signal + ToString(r.kind) + estimator::ToString(r.family));
    EXPECT_EQ(r.evaluations, 6);
    EXPECT_TRUE(std::isfinite(r.rmse)) << r.signal << " " << estimator::ToString(r.family);
    EXPECT_GT(r.ns_per_sample, 0.0);
  }
  EXPECT_EQ(keys.size(), rows.size());

  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("derivlab_compare_test_" + std::to_string(::getpid()));
  WriteCompareCsv(dir / "compare.csv", rows);
  std::ifstream in(dir / "compare.csv");
  CsvRecordReader reader(in, "compare.csv");
  std::vector<std::string> fields;
  ASSERT_TRUE(reader.Next(fields));
  std::string header;
  for (const auto& f : fields) header += (header.empty() ? "" : ",") + f;
  EXPECT_EQ(header, "signal,ts,noise,noise_kind,family,params,rmse,delay_s,r2,tv,ns_per_sample");
  std::size_t lines = 0;
  while (reader.Next(fields)) {
    ASSERT_EQ(fields.size(), 11u);
    EXPECT_TRUE(fields[3] == "gaussian" || fields[3] == "quantised");
    EXPECT_FALSE(fields[5].empty());
    ++lines;
  }
  EXPECT_EQ(lines, rows.size());
  std::filesystem::remove_all(dir);

  // One Markdown line per cell, each with exactly one bold winner.
  const std::string md = CompareMarkdown(rows);
  std::istringstream ss(md);
  std::string line;
  int table_rows = 0;
  while (std::getline(ss, line)) {
    if (line.rfind("| sines", 0) != 0 && line.rfind("| logistic", 0) != 0) continue;
    ++table_rows;
    std::size_t bold = 0;
    for (std::size_t p = line.find("**"); p != std::string::npos; p = line.find("**", p + 2)) ++bold;
    EXPECT_EQ(bold, 2u) << line;
  }
  EXPECT_EQ(table_rows, 4);
}

TEST(Compare, BadSpecIsRefusedNamingTheField) {
  CompareSpec spec;
  spec.signals = {"square"};
  EXPECT_THROW(spec.Validate(), std::invalid_argument);
  spec = CompareSpec{};
  spec.noise = {-0.1};
  try {
    spec.Validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("noise -0.1"), std::string::npos) << e.what();
  }
  spec = CompareSpec{};
  spec.deriv = 2;  // the triangle carries only the first derivative
  EXPECT_THROW(spec.Validate(), std::invalid_argument);
}

}  // namespace
}  // namespace derivlab::analysis
