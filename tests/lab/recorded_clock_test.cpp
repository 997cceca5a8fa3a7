// A real sensor log's clock in the live lab: epoch timestamps (1.7e9 s), jitter of ±10 % of Ts
// and a clock drift of 100 ppm, played by derivlab-plant (rate 0: as fast as the readers take
// it, lossless) into derivlab-estimator (recorded_source: true) and scored by derivlab-monitor.
// Every good sample is accepted; each estimate is at its row's own time (lab time plus the log's
// first time, exactly) and equals, within rounding, what `derivlab estimate` prints for that row
// of the same CSV; the bad rows (a NaN value, a repeated and an older time, a gap) are counted as
// before. An estimator left on the simulated plants' grid clock refuses the log's times as bad
// and says which setting it lacks. DDS domain 170. No timing asserts.
#include <gtest/gtest.h>
#include <signal.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "derivlab/analysis/csv.h"
#include "derivlab/analysis/estimate_signal.h"
#include "lab_harness.h"

namespace derivlab::labtest {
namespace {
namespace fs = std::filesystem;

std::string Num(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

constexpr double kT0 = 1735689600.123;  // 2025-01-01T00:00:00.123Z
constexpr double kTs = 0.002;
constexpr int kRows = 6000;
constexpr int kNanRow = 1000, kDuplicateAfter = 2500, kOlderAfter = 4000, kGapFrom = 5000, kGapRows = 5;

// t_k = t0 + k Ts (1 + 100 ppm) + jitter, the jitter uniform in ±0.1 Ts (a fixed LCG): by the
// last row the clock is 0.6 Ts ahead of the nominal grid, and the median spacing (the lab's Ts)
// differs from both by its own sampling error. Bad rows: a NaN value, a time repeated, a time
// older than the one before, and kGapRows rows missing.
std::string LogCsv() {
  std::ostringstream o;
  o << "time,y\n";
  std::uint64_t state = 12345;
  const auto uniform = [&] {  // in [-1, 1)
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(state >> 11) / 4503599627370496.0 - 1.0;
  };
  for (int k = 0; k < kRows; ++k) {
    const double jitter = 0.1 * kTs * uniform();
    if (k >= kGapFrom && k < kGapFrom + kGapRows) continue;
    const double t = kT0 + k * kTs * (1 + 100e-6) + jitter;
    const double tau = k * kTs;
    const double y = std::sin(2.0 * tau) + 0.3 * std::cos(7.0 * tau) + 0.001 * ((k * 31) % 13 - 6);
    o << Num(t) << "," << (k == kNanRow ? std::string("nan") : Num(y)) << "\n";
    if (k == kDuplicateAfter) o << Num(t) << ",5\n";
    if (k == kOlderAfter) o << Num(t - 0.5 * kTs) << ",5\n";
  }
  return o.str();
}

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream s(line);
  std::string f;
  while (std::getline(s, f, ',')) out.push_back(f);
  return out;
}

// A number of `derivlab estimate`'s output; an empty field (no estimate) is NaN.
double Parse(const std::string& field) { return field.empty() ? std::nan("") : std::stod(field); }

// One row of `derivlab estimate`'s output: time,y,t_eval,d1,status.
struct CliRow {
  double t_eval, d1;
  std::string status;
};

int StatusOf(const std::string& cli) {
  if (cli == "ready") return derivlab_msg_ESTIMATE_READY;
  if (cli == "degraded") return derivlab_msg_ESTIMATE_DEGRADED;
  if (cli == "not-ready") return derivlab_msg_ESTIMATE_NOT_READY;
  return derivlab_msg_ESTIMATE_REJECTED;
}

TEST(RecordedClock, EpochJitterAndDriftPlayWithEverySampleAcceptedAtItsOwnTime) {
  UseDomain(170);
  const auto dir = ScratchDir("recorded-clock");
  const fs::path csv_path = WriteFile(dir, "log.csv", LogCsv());
  std::ifstream in(csv_path);
  const analysis::CsvColumns csv = analysis::ReadCsvColumns(in, csv_path.string(), {"time", "y"});
  const analysis::SignalRows rows = analysis::SortSignalRows(csv, "time", "y");
  const double ts_s = analysis::MedianSpacing(rows.used_t_s);  // what the plant announces
  const int n = 20;
  const double origin_s = rows.used_t_s.front();  // the first row's time: beyond the lab's range
  const std::size_t published = csv.rows() - 2;  // all rows but the repeated and the older time
  ASSERT_EQ(published, static_cast<std::size_t>(kRows - kGapRows));

  // The offline estimate of the same CSV, as a user runs it (Ts = the median spacing).
  const auto [cli_code, cli_out] =
      RunToEnd({Bin("derivlab"), "estimate", "--input", csv_path.string(), "--time-column", "time", "--column", "y",
                "--deriv", "1", "--order", "2", "--window", Num(n * ts_s), "--output", (dir / "d.csv").string()},
               120, dir / "estimate.log");
  ASSERT_EQ(cli_code, 0) << cli_out;
  std::map<double, CliRow> offline;  // by the row's own time; the first row of a time wins
  {
    std::ifstream d(dir / "d.csv");
    std::string line;
    std::getline(d, line);
    ASSERT_EQ(line, "time,y,t_eval,d1,status");
    while (std::getline(d, line)) {
      const auto f = Split(line);
      ASSERT_EQ(f.size(), 5u) << line;
      if (f[4] == "rejected-duplicate-time" || f[4] == "rejected-out-of-order") continue;
      offline.emplace(Parse(f[0]), CliRow{Parse(f[2]), Parse(f[3]), f[4]});
    }
  }
  ASSERT_EQ(offline.size(), published);

  const std::string variant = "variant { id: \"ls\" channel: \"y\" deriv: 1 order: 2 window_s: " + Num(n * ts_s) +
                              " at: \"end\" }\n";
  const auto estimator = [&](const std::string& name, bool recorded, const std::string& id) {
    std::string v = variant;
    v.replace(v.find("\"ls\""), 4, "\"" + id + "\"");
    return WriteFile(dir, name + ".textproto",
                     "name: \"" + name + "\"\nts_s: " + Num(ts_s) + "\nsigma: 0.001\nsource: \"log\"\nlossless: true\n"
                     "health_period_s: 0.5\n" + (recorded ? "recorded_source: true\n" : "") + v);
  };
  Collector col;
  Process monitor({Bin("derivlab-monitor"), "--config",
                   WriteFile(dir, "monitor.textproto",
                             "name: \"monitor\"\nts_s: " + Num(ts_s) + "\nsource: \"log\"\nout: \"" +
                                 (dir / "out").string() +
                                 "\"\nplots: false\ndelay_window_s: 1\ntable_period_s: 1\nhealth_period_s: 0.5\n")},
                  dir / "monitor.log");
  Process est({Bin("derivlab-estimator"), "--config", estimator("est", true, "ls")}, dir / "est.log");
  Process grid({Bin("derivlab-estimator"), "--config", estimator("est-grid", false, "grid")}, dir / "est-grid.log");
  ASSERT_TRUE(col.WaitForEstimators(2, 30));
  Process plant({Bin("derivlab-plant"), "--config",
                 WriteFile(dir, "plant.textproto",
                           "name: \"log\"\nwait_for_subscribers: 2\nwait_for_truth_subscribers: 2\n"
                           "start_timeout_s: 60\nhealth_period_s: 0.5\nrecorded { file: \"log.csv\" "
                           "time_column: \"time\" channels: \"y\" rate: 0 reference { order: 1 window_s: " +
                               Num(10 * ts_s) + " } }\n")},
                dir / "plant.log");
  ASSERT_TRUE(col.WaitFor([&] { return col.Count("ls") >= published; }, 240))
      << col.Count("ls") << " of " << published << "\nplant log:\n" << plant.Log() << "\nestimator log:\n" << est.Log();
  ASSERT_TRUE(plant.Wait(60));
  EXPECT_EQ(plant.exit_code(), 0) << plant.Log();
  {  // the plant says where lab time 0 is in the log's clock
    const std::string said = "lab time 0 is the log's first time ";
    const std::string log = plant.Log();
    const std::size_t at = log.find(said);
    ASSERT_NE(at, std::string::npos) << log;
    EXPECT_EQ(std::stod(log.substr(at + said.size(), 40)), origin_s) << log.substr(at, 120);
  }

  // Every published sample has its estimate, at its row's own time.
  const auto got = col.Estimates("ls");
  ASSERT_EQ(got.size(), published);
  std::size_t compared = 0, identical = 0, degraded = 0, rejected = 0, edge_ties = 0;
  const double edge_s = n * ts_s + 0.01 * ts_s;
  const auto AtWindowEdge = [&](double t) {  // a row lies within 1 us of the window's start
    for (auto it = offline.lower_bound(t - edge_s - 1e-6); it != offline.end() && it->first <= t - edge_s + 1e-6; ++it)
      if (std::abs((t - it->first) - edge_s) < 1e-6) return true;
    return false;
  };
  for (const Est& e : got) {
    const double t = e.sample_t_s + origin_s;
    const auto it = offline.find(t);
    ASSERT_NE(it, offline.end()) << "sample " << e.source_seq << ": lab time " << Num(e.sample_t_s)
                                 << " + origin is no row's time";
    const CliRow& w = it->second;
    EXPECT_EQ(e.status, StatusOf(w.status)) << "sample " << e.source_seq << " (" << w.status << ")";
    if (e.status == derivlab_msg_ESTIMATE_REJECTED) {
      EXPECT_EQ(e.reject, derivlab_msg_REJECT_NON_FINITE) << e.source_seq;
      ++rejected;
      continue;
    }
    if (std::isnan(w.d1)) {
      EXPECT_TRUE(std::isnan(e.value)) << "sample " << e.source_seq;
      continue;
    }
    // The same fit on the same distances between samples: equal within rounding, but where a
    // sample lies within the epoch clock's rounding of the window's start (newest - T - Ts/100,
    // streaming.cpp): the lab decides it on its exact lab times, `derivlab estimate` on
    // absolute times rounded to 2.4e-7 s, and the two windows may differ by that sample.
    if (std::abs(e.value - w.d1) > 1e-9 * (1 + std::abs(w.d1)) && AtWindowEdge(t)) {
      ++edge_ties;
      continue;
    }
    EXPECT_NEAR(e.value, w.d1, 1e-9 * (1 + std::abs(w.d1))) << "sample " << e.source_seq;
    EXPECT_NEAR(e.eval_t_s + origin_s, w.t_eval, 1e-6) << "sample " << e.source_seq;
    degraded += e.status == derivlab_msg_ESTIMATE_DEGRADED;
    identical += e.value == w.d1;
    ++compared;
  }
  EXPECT_EQ(rejected, 1u);  // the NaN value
  EXPECT_GT(degraded, 0u);  // the windows over the gap
  EXPECT_GT(compared, published - 3 * n);
  EXPECT_LE(edge_ties, 5u);  // about 1.4 expected: 2 x 2.4e-7 s of 2 ms per window
  std::printf("%zu estimates equal to derivlab estimate's (%zu bit for bit), %zu degraded, %zu at a window-edge tie\n",
              compared, identical, degraded, edge_ties);

  // Counted as before: the plant leaves out the repeated and the older time; the estimator
  // refuses the NaN value and no time.
  ASSERT_TRUE(col.WaitFor(
      [&] {
        const auto h = col.Health("est");
        return h && h->samples_in == published;
      },
      30));
  const auto est_health = *col.Health("est");
  EXPECT_EQ(est_health.rejected_bad_time, 0u);
  EXPECT_EQ(est_health.rejected_non_finite, 1u);
  EXPECT_EQ(est_health.gaps, 0u);  // every published sample arrived
  ASSERT_TRUE(col.WaitFor([&] { return col.Health("log").has_value(); }, 30));
  const auto plant_health = *col.Health("log");
  EXPECT_EQ(plant_health.rejected_duplicate, 1u);
  EXPECT_EQ(plant_health.rejected_out_of_order, 1u);

  // On the grid clock of the simulated plants the same log's times are refused, and the log says why.
  ASSERT_TRUE(col.WaitFor(
      [&] {
        const auto h = col.Health("est-grid");
        return h && h->samples_in == published;
      },
      30));
  EXPECT_GT(col.Health("est-grid")->rejected_bad_time, 0u);
  EXPECT_NE(grid.Log().find("set recorded_source: true"), std::string::npos) << grid.Log();

  for (Process* p : {&est, &grid, &monitor}) p->Signal(SIGTERM);
  for (Process* p : {&est, &grid, &monitor}) ASSERT_TRUE(p->Wait(60)) << p->Log();
  std::ifstream report_in(dir / "out" / "report.json");
  ASSERT_TRUE(report_in) << monitor.Log();
  const nlohmann::json report = nlohmann::json::parse(report_in);
  const nlohmann::json* ls = nullptr;
  for (const auto& v : report.at("variants"))
    if (v.at("id") == "ls") ls = &v;
  ASSERT_NE(ls, nullptr) << report.dump(2);
  EXPECT_EQ(ls->at("received").get<std::uint64_t>(), published) << ls->dump(2);
  EXPECT_EQ(ls->at("input_rejected").get<std::uint64_t>(), 1u) << ls->dump(2);
  EXPECT_GT(ls->at("matched").get<std::uint64_t>(), published - 3 * n) << ls->dump(2);
}

}  // namespace
}  // namespace derivlab::labtest
