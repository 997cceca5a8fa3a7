// The `derivlab` tool as a user runs it: design's numbers against the paper's table, bad flags
// refused with the flag named, estimate on files and pipes with non-uniform timestamps and bad
// rows, chen's measured delays (Fig. 1/2), montecarlo's variance ratio.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "run_derivlab.h"

namespace {

namespace fs = std::filesystem;

using derivlab::cli_test::Derivlab;
using derivlab::cli_test::RunResult;
using derivlab::cli_test::Slurp;
using derivlab::cli_test::TempDir;

nlohmann::json Json(const RunResult& r) {
  EXPECT_EQ(r.rc, 0) << r.err;
  return nlohmann::json::parse(r.out);
}

double Round(double v, double unit) { return std::round(v / unit) * unit; }

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::stringstream ss(text);
  std::string l;
  while (std::getline(ss, l)) lines.push_back(l);
  return lines;
}

std::vector<std::string> Fields(const std::string& line) {
  std::vector<std::string> f;
  std::stringstream ss(line);
  std::string x;
  while (std::getline(ss, x, ',')) f.push_back(x);
  if (!line.empty() && line.back() == ',') f.push_back("");
  return f;
}

// ---------------------------------------------------------------------------------------------
// design

TEST(CliDesign, JsonReproducesThePapersGainTable) {
  // Section II-C and footnote 2: n = 250, Ts = 0.001, M = j = 1, 2, 3.
  struct Row {
    int m;
    double exact, approx, unit;
  };
  for (const Row& row : {Row{1, 0.76, 0.77, 0.01}, Row{2, 722.8, 737.3, 0.1},
                         Row{3, 1.61e6, 1.65e6, 0.01e6}}) {
    const std::string m = std::to_string(row.m);
    const auto j = Json(Derivlab("design --n 250 --ts 0.001 --deriv " + m + " --order " + m +
                                 " --json"));
    EXPECT_EQ(j["n"], 250);
    EXPECT_DOUBLE_EQ(j["ts"].get<double>(), 0.001);
    EXPECT_DOUBLE_EQ(j["window_s"].get<double>(), 0.25);
    EXPECT_EQ(j["deriv"], row.m);
    EXPECT_EQ(j["order"], row.m);
    EXPECT_NEAR(Round(j["noise_gain_exact"].get<double>(), row.unit), row.exact,
                1e-6 * row.exact) << "M = " << row.m;
    EXPECT_NEAR(Round(j["noise_gain_approx"].get<double>(), row.unit), row.approx,
                1e-6 * row.approx) << "M = " << row.m;
    // eq. (17) vs (7): the least-squares estimator lies on the CRB.
    EXPECT_NEAR(j["crb_gain"].get<double>(), j["noise_gain_exact"].get<double>(),
                1e-9 * j["noise_gain_exact"].get<double>());
    // Theorem 1: M = j at the newest sample lags T/2.
    EXPECT_NEAR(j["delay_s"].get<double>(), 0.125, 1e-12);
    EXPECT_FALSE(j.contains("weights"));
  }
}

TEST(CliDesign, WeightsAreOldestFirstAndDifferentiate) {
  const auto j = Json(Derivlab("design --window 0.05 --ts 0.001 --deriv 1 --order 2 --weights "
                               "--json --sigma 0.01"));
  ASSERT_EQ(j["n"], 50);
  const auto h = j["weights"].get<std::vector<double>>();
  ASSERT_EQ(h.size(), 51u);
  // h·y reproduces the derivative of 1, t and t² at the newest sample t = T = 0.05.
  double s0 = 0, s1 = 0, s2 = 0, sq = 0;
  for (std::size_t i = 0; i < h.size(); ++i) {
    const double t = i * 0.001;
    s0 += h[i];
    s1 += h[i] * t;
    s2 += h[i] * t * t;
    sq += h[i] * h[i];
  }
  EXPECT_NEAR(s0, 0.0, 1e-8);
  EXPECT_NEAR(s1, 1.0, 1e-9);
  EXPECT_NEAR(s2, 2 * 0.05, 1e-9);
  EXPECT_NEAR(j["noise_gain_exact"].get<double>(), sq, 1e-9 * sq);
  EXPECT_NEAR(j["predicted_std"].get<double>(), 0.01 * std::sqrt(sq), 1e-9);
  EXPECT_NEAR(j["delay_s"].get<double>(), 0.0, 1e-12);  // M = j + 1
}

TEST(CliDesign, EvaluationPointMovesTheDelay) {
  // M = j: delay = t_eval − T/2 (Section III); at the centre it vanishes.
  const auto centre = Json(Derivlab("design --n 100 --ts 0.001 --deriv 1 --order 1 --at center "
                                    "--json"));
  EXPECT_EQ(centre["at"], "center");
  EXPECT_NEAR(centre["delay_s"].get<double>(), 0.0, 1e-12);
  const auto at = Json(Derivlab("design --n 100 --ts 0.001 --deriv 1 --order 1 --at 0.08 --json"));
  EXPECT_NEAR(at["delay_s"].get<double>(), 0.08 - 0.05, 1e-12);
  // The centre is the variance minimum of a line fit: less noise than at the end.
  const auto end = Json(Derivlab("design --n 100 --ts 0.001 --deriv 0 --order 1 --json"));
  const auto mid = Json(Derivlab("design --n 100 --ts 0.001 --deriv 0 --order 1 --at center "
                                 "--json"));
  EXPECT_LT(mid["noise_gain_exact"].get<double>(), end["noise_gain_exact"].get<double>());
}

TEST(CliDesign, TextOutputNamesEveryQuantity) {
  const RunResult r = Derivlab("design --n 250 --ts 0.001 --deriv 2 --order 2 --sigma 0.001 --weights");
  ASSERT_EQ(r.rc, 0) << r.err;
  for (const char* s : {"noise gain exact", "noise gain approx", "CRB gain", "predicted delay",
                        "predicted std", "weights"}) {
    EXPECT_NE(r.out.find(s), std::string::npos) << s << "\n" << r.out;
  }
  EXPECT_NE(r.out.find("722.7"), std::string::npos) << r.out;
  EXPECT_GE(Lines(r.out).size(), 251u);
}

// ---------------------------------------------------------------------------------------------
// bad flags

TEST(CliFlags, EveryBadValueIsRefusedNamingTheFlagAndValue) {
  struct Case {
    std::string args, expect;
  };
  const std::vector<Case> cases = {
      {"design --order 0", "--order 0"},
      {"design --deriv -1", "--deriv -1"},
      {"design --order 7", "--order 7"},
      {"design --ts -1", "--ts -1"},
      {"design --ts 0", "--ts 0"},
      {"design --n abc", "--n"},
      {"design --n 1 --deriv 2 --order 2", "--n 1"},
      {"design --window 0.0505", "--window 0.0505"},
      {"design --window -2", "--window -2"},
      {"design --at middle", "--at middle"},
      {"design --at 0.3", "--at 0.3"},
      {"design --sigma -1", "--sigma -1"},
      {"design --n 10 --window 0.01", "--window"},
      {"design --auto --use online --sigma 0.01 --bound 2", "--bound 2"},
      {"design --auto --use online --sigma 0.01 --bound 3:x", "--bound 3:x"},
      {"design --auto --use online --sigma 0.01 --bound 1:5", "--bound 1:5"},
      {"design --auto --use online --sigma 0.01 --bound 3:-2", "--bound 3:-2"},
      {"design --auto --use sideways --sigma 0.01 --bound 3:1", "--use sideways"},
      {"design --auto --use online --sigma -1 --bound 3:1", "--sigma -1"},
      {"design --auto --use online --sigma 0.01", "--bound"},
      {"design --auto --use online --bound 3:1", "--sigma"},
      {"design --auto --sigma 0.01 --bound 3:1", "--use"},
      {"design --auto --use offline --max-delay 0.01 --sigma 0.01 --bound 3:1", "--max-delay 0.01"},
      {"design --auto --use online --max-delay -1 --sigma 0.01 --bound 3:1", "--max-delay -1"},
      {"design --auto --use online --sigma 0.01 --bound 3:1 --order 2", "--order"},
      {"design --use online", "--use needs --auto"},
      {"design --auto --use online --from /nonexistent/r.csv --ts 0.001", "--from /nonexistent/r.csv"},
      {"chen --orders 1,x", "--orders 1,x"},
      {"chen --orders 0", "--orders 0"},
      {"chen --deriv 4", "--deriv 4"},
      {"chen --ts 0", "--ts 0"},
      {"chen --window 0.0505", "--window 0.0505"},
      {"chen --duration 0.1", "--duration 0.1"},
      {"chen --noise -1", "--noise -1"},
      {"chen --duration 100000", "--duration 100000"},
      {"chen --duration 3.0005", "--duration 3.0005"},
      {"montecarlo --trials 1", "--trials 1"},
      {"montecarlo --sigma 0", "--sigma 0"},
      {"montecarlo --order 0", "--order 0"},
      {"montecarlo --progress sometimes", "--progress sometimes"},
      {"estimate --window 0.1", "--input"},
      {"estimate --input /nonexistent/x.csv --window 0.1", "--input /nonexistent/x.csv"},
      {"estimate --input - --window 0.1 --mode fast", "--mode fast"},
      {"estimate --input - --window -0.1", "--window -0.1"},
      {"tune --truth-column dy", "--input"},
      {"tune --input x.csv", "--truth-column"},
      {"tune --input x.csv --truth-column dy --family ls,spline", "--family ls,spline: 'spline'"},
      {"tune --input x.csv --truth-column dy --family ls,ls", "'ls' is listed twice"},
      {"tune --input x.csv --truth-column dy --budget 2", "--budget 2"},
      {"tune --input x.csv --truth-column dy --deriv 0", "--deriv 0"},
      {"tune --input x.csv --truth-column y", "--truth-column y"},
      {"tune --input x.csv --truth-column dy --warmup -1", "--warmup -1"},
      {"tune --input /nonexistent/x.csv --truth-column dy", "--input /nonexistent/x.csv"},
      {"compare", "--out"},
      {"compare --out d --signals sines,square", "'square'"},
      {"compare --out d --ts 0.001,x", "--ts 0.001,x: 'x'"},
      {"compare --out d --ts 0.1", "--ts 0.1"},
      {"compare --out d --noise 0.01,-1", "--noise 0.01,-1"},
      {"compare --out d --noise 0.01,", "--noise '0.01,'"},
      {"compare --out d --noise-kind uniform", "--noise-kind uniform"},
      {"compare --out d --seeds 0", "--seeds 0"},
      {"compare --out d --budget 3", "--budget 3"},
      {"compare --out d --deriv 3", "--deriv 3"},
      {"compare --out d --deriv 2 --signals triangle", "triangle"},
      {"compare --out d --family kalman,bessel", "'bessel'"},
  };
  for (const Case& c : cases) {
    const RunResult r = Derivlab(c.args);
    EXPECT_NE(r.rc, 0) << c.args;
    ASSERT_FALSE(r.err.empty()) << c.args;
    const std::string first = Lines(r.err).front();
    EXPECT_NE(first.find(c.expect), std::string::npos)
        << "`derivlab " << c.args << "` said: " << r.err;
    EXPECT_TRUE(r.out.empty()) << c.args << " printed " << r.out;
  }
}

TEST(CliFlags, EverySubcommandHasHelp) {
  for (const char* cmd : {"design", "estimate", "chen", "montecarlo", "tune", "compare"}) {
    const RunResult r = Derivlab(std::string(cmd) + " --help");
    EXPECT_EQ(r.rc, 0) << cmd;
    EXPECT_NE(r.out.find("--"), std::string::npos) << cmd;
    EXPECT_NE(r.out.find(cmd), std::string::npos) << cmd;
  }
}

// ---------------------------------------------------------------------------------------------
// design --auto

// The largest |value| of column `col` of a `derivlab chen` CSV (empty cells skipped).
double ColumnMax(const fs::path& csv, std::size_t col) {
  const auto lines = Lines(Slurp(csv));
  double m = 0.0;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const auto f = Fields(lines[i]);
    if (col < f.size() && !f[col].empty()) m = std::max(m, std::abs(std::stod(f[col])));
  }
  return m;
}

TEST(CliDesignAuto, ChenOnlineRecommendsTheMinimumOfItsOwnCurve) {
  // Bounds on |x1''| and |x1'''| from the simulator's truth column (`chen` writes t,x1,truth).
  const fs::path dir = TempDir() / "auto_chen";
  ASSERT_EQ(Derivlab("chen --deriv 2 --orders 2 --no-plot --out '" + dir.string() + "'").rc, 0);
  const double b2 = ColumnMax(dir / "chen_d2.csv", 2);
  ASSERT_EQ(Derivlab("chen --deriv 3 --orders 3 --no-plot --out '" + dir.string() + "'").rc, 0);
  const double b3 = ColumnMax(dir / "chen_d3.csv", 2);
  ASSERT_GT(b3, b2);
  char args[512];
  std::snprintf(args, sizeof args,
                "design --auto --json --deriv 1 --ts 0.001 --sigma 0.01 --use online "
                "--max-delay 0.025 --bound 2:%.17g --bound 3:%.17g --out '%s'",
                b2, b3, dir.string().c_str());
  const auto j = Json(Derivlab(args));
  const auto& rec = j["recommended"];
  // The minimum of the printed curves is the recommendation.
  double min_rms = INFINITY;
  for (const auto& c : j["candidates"]) {
    min_rms = std::min(min_rms, c["predicted_rms"].get<double>());
    EXPECT_NEAR(c["predicted_rms"].get<double>(),
                std::hypot(c["bias"].get<double>(), c["noise"].get<double>()), 1e-12);
    EXPECT_LE(c["delay_s"].get<double>(), 0.025 + 1e-12);
  }
  EXPECT_LE(rec["predicted_rms"].get<double>(), min_rms);
  // M = 1 wins online when its delay T/2 is tolerated (Section IV) and is late by T/2.
  EXPECT_EQ(rec["order"], 1);
  EXPECT_NEAR(rec["delay_s"].get<double>(), rec["window_s"].get<double>() / 2, 1e-12);
  EXPECT_NEAR(rec["window_s"].get<double>(), rec["n"].get<int>() * 0.001, 1e-12);
  EXPECT_EQ(j["inputs"]["use"], "online");
  EXPECT_NEAR(j["inputs"]["bounds"]["3"].get<double>(), b3, 1e-9 * b3);
  EXPECT_FALSE(j["why"].empty());
  bool mentions_theorem = false;
  for (const auto& w : j["why"]) {
    mentions_theorem |= w.get<std::string>().find("Theorem 1") != std::string::npos;
  }
  EXPECT_TRUE(mentions_theorem) << j["why"].dump();
  EXPECT_GT(fs::file_size(dir / "design_auto_d1.png"), 10000u);
  EXPECT_TRUE(fs::exists(dir / "design_auto_d1.csv"));

  // Closed-loop tolerates no delay: M = 2 at the newest sample.
  std::snprintf(args, sizeof args,
                "design --auto --json --ts 0.001 --sigma 0.01 --use closed-loop --bound 3:%.17g "
                "--no-plot --out '%s'",
                b3, (dir / "closed").string().c_str());
  const auto c = Json(Derivlab(args));
  EXPECT_EQ(c["recommended"]["order"], 2);
  EXPECT_EQ(c["recommended"]["delay_s"].get<double>(), 0.0);
  EXPECT_FALSE(fs::exists(dir / "closed" / "design_auto_d1.png"));

  // The text output names the recommendation, the table and the reasons.
  std::snprintf(args, sizeof args,
                "design --auto --ts 0.001 --sigma 0.01 --use online --max-delay 0.025 "
                "--bound 2:%.17g --bound 3:%.17g --no-plot --out '%s'",
                b2, b3, dir.string().c_str());
  const RunResult t = Derivlab(args);
  ASSERT_EQ(t.rc, 0) << t.err;
  for (const char* s : {"recommended: M = 1", "predicted RMS error against T", "why:", "M = 3 skipped"}) {
    EXPECT_NE(t.out.find(s), std::string::npos) << s << " in " << t.out;
  }
}

TEST(CliDesignAuto, FromARecordingEstimatesSigmaWithin20Percent) {
  // Two sines sampled at 1 kHz with white Gaussian noise of std 0.02 (Box-Muller, fixed seed).
  const fs::path csv = TempDir() / "auto_rec.csv";
  {
    std::ofstream f(csv);
    f << "t,label,y\n";
    std::uint64_t state = 12345;
    auto uniform = [&] {
      state = state * 6364136223846793005ULL + 1442695040888963407ULL;
      return (static_cast<double>(state >> 11) + 0.5) / 9007199254740992.0;
    };
    for (int k = 0; k < 5000; ++k) {
      const double t = k * 0.001;
      const double g = std::sqrt(-2 * std::log(uniform())) * std::cos(2 * M_PI * uniform());
      char line[96];
      std::snprintf(line, sizeof line, "%.17g,s,%.17g\n", t,
                    std::sin(2 * M_PI * t) + 0.3 * std::sin(6 * M_PI * t) + 0.02 * g);
      f << line;
    }
  }
  const fs::path dir = TempDir() / "auto_from";
  const auto j = Json(Derivlab("design --auto --json --use offline --from '" + csv.string() +
                               "' --column y --time-column t --no-plot --out '" + dir.string() + "'"));
  const double sigma = j["inputs"]["sigma"].get<double>();
  EXPECT_NEAR(sigma, 0.02, 0.2 * 0.02) << j["inputs"].dump(2);
  EXPECT_EQ(j["inputs"]["from"]["sigma"].get<double>(), sigma);
  EXPECT_NEAR(j["inputs"]["ts"].get<double>(), 0.001, 1e-9);
  // |x'''| of the signal peaks at (2 pi)^3 (1 + 0.3 * 27) = 2257: the estimated bound covers it.
  EXPECT_GE(j["inputs"]["bounds"]["3"].get<double>(), 2257.0);
  EXPECT_NEAR(j["recommended"]["delay_s"].get<double>(), 0.0, 1e-12);

  // --sigma given wins over the estimate.
  const auto k = Json(Derivlab("design --auto --json --use offline --sigma 0.5 --from '" +
                               csv.string() + "' --column y --time-column t --no-plot --out '" +
                               dir.string() + "'"));
  EXPECT_EQ(k["inputs"]["sigma"].get<double>(), 0.5);

  // A column the file does not have is named.
  const RunResult bad = Derivlab("design --auto --use offline --from '" + csv.string() +
                                 "' --column z --time-column t --no-plot --out '" + dir.string() + "'");
  EXPECT_EQ(bad.rc, 2);
  EXPECT_NE(bad.err.find("--column z"), std::string::npos) << bad.err;
  EXPECT_NE(bad.err.find("no column 'z'"), std::string::npos) << bad.err;
  EXPECT_TRUE(bad.out.empty());
}

// ---------------------------------------------------------------------------------------------
// estimate

// A quadratic signal x(t) = 2 + 3t − 4t² on jittered (non-uniform) timestamps: an order-2 fit
// on the actual times reproduces it exactly, a fit that pretended the grid were uniform would
// not.
fs::path WriteNonUniformCsv(const std::string& name, int rows) {
  const fs::path p = TempDir() / name;
  std::ofstream f(p);
  f << "time,label,pos\n";
  double t = 0.0;
  for (int i = 0; i < rows; ++i) {
    t += 0.001 * (1.0 + 0.4 * std::sin(1.7 * i) * std::sin(0.31 * i));  // 0.6..1.4 ms
    char buf[128];
    std::snprintf(buf, sizeof buf, "%.17g,s%d,%.17g\n", t, i, 2 + 3 * t - 4 * t * t);
    f << buf;
  }
  return p;
}

TEST(CliEstimate, NonUniformTimestampsAreFittedOnTheActualTimes) {
  const fs::path in = WriteNonUniformCsv("nonuniform.csv", 300);
  const fs::path out = TempDir() / "nonuniform_d1.csv";
  const RunResult r = Derivlab("estimate --input '" + in.string() + "' --time-column time --column pos "
                         "--deriv 1 --order 2 --window 0.02 --ts 0.001 --output '" +
                         out.string() + "'");
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_TRUE(r.out.empty());
  const auto lines = Lines(Slurp(out));
  ASSERT_EQ(lines.size(), 301u);
  EXPECT_EQ(lines[0], "time,pos,t_eval,d1,status");
  int estimated = 0;
  double worst = 0.0;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const auto f = Fields(lines[i]);
    ASSERT_EQ(f.size(), 5u) << lines[i];
    if (f[4] == "not-ready") {
      EXPECT_TRUE(f[3].empty());
      continue;
    }
    ASSERT_TRUE(f[4] == "ready" || f[4] == "degraded") << lines[i];
    ++estimated;
    const double t_eval = std::stod(f[2]);
    EXPECT_DOUBLE_EQ(t_eval, std::stod(f[0]));  // --at end: the newest sample
    worst = std::max(worst, std::abs(std::stod(f[3]) - (3 - 8 * t_eval)));
  }
  EXPECT_GT(estimated, 250);
  EXPECT_LT(worst, 1e-6);
}

TEST(CliEstimate, ReadsStdinAndWritesStdout) {
  const fs::path in = WriteNonUniformCsv("pipe.csv", 200);
  const fs::path out = TempDir() / "pipe_file.csv";
  const std::string flags = " --time-column time --column pos --deriv 2 --order 2 --window 0.02 "
                            "--ts 0.001";
  const RunResult piped = Derivlab("estimate --input -" + flags, in.string());
  ASSERT_EQ(piped.rc, 0) << piped.err;
  const RunResult filed = Derivlab("estimate --input '" + in.string() + "' --output '" + out.string() +
                             "'" + flags);
  ASSERT_EQ(filed.rc, 0) << filed.err;
  EXPECT_EQ(piped.out, Slurp(out));
  const auto lines = Lines(piped.out);
  ASSERT_EQ(lines.size(), 201u);
  const auto last = Fields(lines.back());
  EXPECT_NEAR(std::stod(last[3]), -8.0, 1e-5);  // x'' of the quadratic
  EXPECT_NE(piped.err.find("stdin"), std::string::npos) << piped.err;
}

TEST(CliEstimate, OfflineModeRemovesTheDelayCausalModeHasIt) {
  // Uniform samples of x(t) = 2 + 3t − 4t², Ts from the median spacing (no --ts), M = j = 1,
  // T = 0.02 s. Causal: the slope of the fitted line is the true slope T/2 earlier (Theorem 1).
  // Offline: the window is centred on each sample, so the slope is the true one at the sample.
  const fs::path in = TempDir() / "quadratic.csv";
  {
    std::ofstream f(in);
    f << "t,y\n";
    for (int i = 0; i < 200; ++i) {
      const double t = i * 0.001;
      char buf[96];
      std::snprintf(buf, sizeof buf, "%.17g,%.17g\n", t, 2 + 3 * t - 4 * t * t);
      f << buf;
    }
  }
  const std::string common = "estimate --input '" + in.string() + "' --window 0.02";
  const RunResult causal = Derivlab(common);
  const RunResult offline = Derivlab(common + " --mode offline");
  ASSERT_EQ(causal.rc, 0) << causal.err;
  ASSERT_EQ(offline.rc, 0) << offline.err;
  EXPECT_NE(causal.err.find("median"), std::string::npos) << causal.err;
  const auto c = Lines(causal.out);
  const auto o = Lines(offline.out);
  ASSERT_EQ(c.size(), 201u);
  ASSERT_EQ(o.size(), 201u);
  int causal_n = 0, offline_n = 0;
  for (std::size_t i = 1; i < c.size(); ++i) {
    const auto fc = Fields(c[i]);
    if (fc[4] == "ready") {
      ++causal_n;
      const double t = std::stod(fc[0]);
      EXPECT_NEAR(std::stod(fc[3]), 3 - 8 * (t - 0.01), 1e-6) << c[i];
    }
    const auto fo = Fields(o[i]);
    if (fo[4] == "ready") {
      ++offline_n;
      const double t = std::stod(fo[0]);
      EXPECT_NEAR(std::stod(fo[2]), t, 1e-12) << o[i];  // refers to its own sample
      EXPECT_NEAR(std::stod(fo[3]), 3 - 8 * t, 1e-6) << o[i];
    }
  }
  EXPECT_EQ(causal_n, 180);   // rows 21..200
  EXPECT_EQ(offline_n, 180);  // rows 11..190
  EXPECT_TRUE(Fields(o[1])[3].empty());
  EXPECT_TRUE(Fields(o.back())[3].empty());  // no window centred on the last sample
}

TEST(CliEstimate, BadRowsAreCountedAndReportedByLineNumber) {
  const fs::path in = TempDir() / "bad_rows.csv";
  {
    std::ofstream f(in);
    f << "t,y\n";
    for (int i = 0; i < 100; ++i) {
      const double t = i * 0.001;
      if (i == 40) f << t << ",nan\n";           // line 42
      else if (i == 60) f << t << ",\n";         // line 62: empty value
      else if (i == 70) f << 0.0685 << "," << 5 * 0.0685 << "\n";  // line 72: older than line 71
      else f << t << "," << 5 * t << "\n";
      if (i == 80) f << t << "," << 5 * t << "\n";  // line 83: duplicate of line 82
    }
  }
  const RunResult r = Derivlab("estimate --input '" + in.string() + "' --window 0.01 --ts 0.001");
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_NE(r.err.find("4 rows rejected"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("lines 42, 62"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("line 72"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("line 83"), std::string::npos) << r.err;
  const auto lines = Lines(r.out);
  ASSERT_EQ(lines.size(), 102u);  // every input row has an output row
  EXPECT_NE(lines[41].find("rejected-not-finite"), std::string::npos) << lines[41];
  EXPECT_NE(lines[71].find("rejected-out-of-order"), std::string::npos) << lines[71];
  EXPECT_NE(lines[82].find("rejected-duplicate-time"), std::string::npos) << lines[82];
  // The good rows still get the right slope (5) everywhere an estimate exists.
  int estimated = 0;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const auto f = Fields(lines[i]);
    if (f[4] != "ready" && f[4] != "degraded") continue;
    ++estimated;
    EXPECT_NEAR(std::stod(f[3]), 5.0, 1e-6) << lines[i];
  }
  EXPECT_GT(estimated, 80);
}

TEST(CliEstimate, NonNumericValueIsAnErrorNamingTheLine) {
  const fs::path in = TempDir() / "text.csv";
  {
    std::ofstream f(in);
    f << "t,y\n0,1\n0.001,2\n0.002,two\n0.003,4\n";
  }
  const RunResult r = Derivlab("estimate --input '" + in.string() + "' --window 0.002 --ts 0.001");
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.err.find("text.csv:4"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("two"), std::string::npos) << r.err;
  const RunResult missing = Derivlab("estimate --input '" + in.string() + "' --column pos --window 0.002");
  EXPECT_NE(missing.rc, 0);
  EXPECT_NE(missing.err.find("'pos'"), std::string::npos) << missing.err;
}

// Writes `text` to a scratch file and returns its path.
fs::path WriteFile(const std::string& name, const std::string& text) {
  const fs::path p = TempDir() / name;
  std::ofstream(p) << text;
  return p;
}

// Epoch timestamps to the microsecond, y = 5·(t − t0): rows as a user's logger writes them.
std::string EpochCsv(int rows, const std::string& header = "t,y", char delimiter = ',') {
  std::string s = header + "\n";
  for (int i = 0; i < rows; ++i) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "1735689600.%06d%c%.17g\n", 123456 + 1000 * i, delimiter,
                  5.0 * i * 0.001);
    s += buf;
  }
  return s;
}

TEST(CliEstimate, TimesAndEstimatesReadBackExactly) {
  const fs::path in = WriteFile("epoch.csv", EpochCsv(40));
  const RunResult r = Derivlab("estimate --input '" + in.string() + "' --window 0.01 --ts 0.001");
  ASSERT_EQ(r.rc, 0) << r.err;
  const auto input = Lines(Slurp(in));
  const auto lines = Lines(r.out);
  ASSERT_EQ(lines.size(), 41u);
  int ready = 0;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const auto f = Fields(lines[i]);
    const auto given = Fields(input[i]);
    EXPECT_EQ(f[0], given[0]) << "the time column is written as it was read";
    EXPECT_EQ(std::stod(f[1]), std::stod(given[1]));
    if (f[4] != "ready" && f[4] != "degraded") continue;
    ++ready;
    EXPECT_EQ(f[2], given[0]) << "--at end: t_eval is the newest sample's time";
    // The estimate, written and read back, is the double the estimator made: it prints again
    // as the same text, and it is the slope (5) up to the timestamps' rounding (2.4e-7 s).
    char again[40];
    std::snprintf(again, sizeof again, "%.17g", std::stod(f[3]));
    EXPECT_EQ(std::stod(again), std::stod(f[3]));
    EXPECT_NEAR(std::stod(f[3]), 5.0, 1e-3) << lines[i];
  }
  EXPECT_EQ(ready, 30);
  EXPECT_NE(r.out.find("\n1735689600.123456,0,,,not-ready\n"), std::string::npos) << r.out;
}

TEST(CliEstimate, AllWritesEveryDerivativeOfTheFit) {
  const fs::path in = WriteNonUniformCsv("all.csv", 100);
  const RunResult r = Derivlab("estimate --input '" + in.string() + "' --time-column time "
                               "--column pos --deriv 1 --order 2 --window 0.02 --ts 0.001 --all");
  ASSERT_EQ(r.rc, 0) << r.err;
  const auto lines = Lines(r.out);
  ASSERT_EQ(lines.size(), 101u);
  EXPECT_EQ(lines[0], "time,pos,t_eval,d0,d1,d2,status");
  int estimated = 0;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const auto f = Fields(lines[i]);
    ASSERT_EQ(f.size(), 7u) << lines[i];
    if (f[6] == "not-ready") {
      EXPECT_TRUE(f[3].empty() && f[4].empty() && f[5].empty()) << lines[i];
      continue;
    }
    ++estimated;
    const double t = std::stod(f[2]);
    EXPECT_NEAR(std::stod(f[3]), 2 + 3 * t - 4 * t * t, 1e-9) << lines[i];
    EXPECT_NEAR(std::stod(f[4]), 3 - 8 * t, 1e-6) << lines[i];
    EXPECT_NEAR(std::stod(f[5]), -8.0, 1e-3) << lines[i];
  }
  EXPECT_GT(estimated, 70);
}

TEST(CliEstimate, JsonSummaryOnStdoutCsvInTheFile) {
  std::string text = EpochCsv(50);
  text += "1735689600.173456,nan\n";   // line 52: not finite
  text += "1735689600.170456,1\n";     // line 53: older than line 51
  const fs::path in = WriteFile("summary.csv", text);
  const fs::path out = TempDir() / "summary_out.csv";
  const RunResult r = Derivlab("estimate --input '" + in.string() + "' --output '" + out.string() +
                               "' --window 0.01 --ts 0.001 --json");
  const auto j = Json(r);
  EXPECT_EQ(j["rows"], 52);
  EXPECT_EQ(j["ready"].get<int>() + j["degraded"].get<int>(), 40);
  EXPECT_EQ(j["estimated"], 40);
  EXPECT_EQ(j["not_ready"], 10);
  EXPECT_EQ(j["not_ready_by_reason"]["filling"], 10);
  EXPECT_EQ(j["refused"], 2);
  EXPECT_EQ(j["refused_by_reason"]["rejected-not-finite"]["count"], 1);
  EXPECT_EQ(j["refused_by_reason"]["rejected-not-finite"]["lines"][0], 52);
  EXPECT_EQ(j["refused_by_reason"]["rejected-out-of-order"]["lines"][0], 53);
  EXPECT_EQ(j["refused_by_reason"]["rejected-duplicate-time"]["count"], 0);
  EXPECT_EQ(j["design"]["n"], 10);
  EXPECT_EQ(j["design"]["order"], 1);
  EXPECT_DOUBLE_EQ(j["design"]["ts_s"].get<double>(), 0.001);
  EXPECT_EQ(j["design"]["ts_from"], "--ts");
  EXPECT_EQ(Lines(Slurp(out)).size(), 53u);  // the CSV still went to the file

  const RunResult to_stdout = Derivlab("estimate --input '" + in.string() +
                                       "' --window 0.01 --ts 0.001 --json");
  EXPECT_EQ(to_stdout.rc, 2);
  EXPECT_NE(to_stdout.err.find("--json"), std::string::npos) << to_stdout.err;
  EXPECT_NE(to_stdout.err.find("--output"), std::string::npos) << to_stdout.err;
}

TEST(CliEstimate, DelimiterAppliesToInputAndOutput) {
  const fs::path in = WriteFile("semicolon.csv", EpochCsv(30, "\"time; s\";y", ';'));
  const RunResult r = Derivlab("estimate --input '" + in.string() + "' --time-column 'time; s' "
                               "--window 0.01 --ts 0.001 --delimiter ';'");
  ASSERT_EQ(r.rc, 0) << r.err;
  const auto lines = Lines(r.out);
  ASSERT_EQ(lines.size(), 31u);
  EXPECT_EQ(lines[0], "\"time; s\";y;t_eval;d1;status");
  EXPECT_EQ(lines[1], "1735689600.123456;0;;;not-ready");
  EXPECT_EQ(lines.back().substr(lines.back().rfind(';') + 1), "ready");

  const fs::path tsv = WriteFile("tab.csv", EpochCsv(30, "t\ty", '\t'));
  const RunResult tab = Derivlab("estimate --input '" + tsv.string() +
                                 "' --window 0.01 --ts 0.001 --delimiter tab");
  ASSERT_EQ(tab.rc, 0) << tab.err;
  EXPECT_EQ(Lines(tab.out)[0], "t\ty\tt_eval\td1\tstatus");

  for (const auto& [flag, shown] : {std::pair{"';;'", "';;'"}, std::pair{"'\"'", "'\"'"},
                                    std::pair{"''", "''"}, std::pair{"'#'", "'#'"}}) {
    const RunResult bad = Derivlab("estimate --input '" + in.string() +
                                   "' --window 0.01 --delimiter " + flag);
    EXPECT_EQ(bad.rc, 2) << flag;
    EXPECT_NE(bad.err.find(std::string("--delimiter ") + shown), std::string::npos) << bad.err;
  }
  // A line break cannot be a delimiter (CLI11 trims one at either end of a value, leaving '').
  const RunResult newline = Derivlab("estimate --input '" + in.string() +
                                     "' --window 0.01 --delimiter \"$(printf 'a\\nb')\"");
  EXPECT_EQ(newline.rc, 2);
  EXPECT_NE(newline.err.find("--delimiter 'a\\nb'"), std::string::npos) << newline.err;
}

TEST(CliEstimate, QuotedFieldsAreReadOrRefusedWithTheLine) {
  const fs::path good = WriteFile("quoted.csv",
                                  "\"t\",\"y\",\"note, with comma\"\n"
                                  "0,\"0\",\"said \"\"start\"\"\"\n"
                                  "0.001,1,\"two\nlines\"\n"
                                  "0.002,2,\n"
                                  "0.003,3,x\n");
  const RunResult r = Derivlab("estimate --input '" + good.string() + "' --window 0.002 --ts 0.001");
  ASSERT_EQ(r.rc, 0) << r.err;
  const auto lines = Lines(r.out);
  ASSERT_EQ(lines.size(), 5u);
  const auto last = Fields(lines[4]);
  EXPECT_EQ(last[0], "0.003");
  EXPECT_EQ(last[2], "0.003");
  EXPECT_EQ(last[4], "ready");
  EXPECT_NEAR(std::stod(last[3]), 1000.0, 1e-9);

  const fs::path open = WriteFile("open_quote.csv", "t,y\n0,0\n0.001,\"1\n0.002,2\n");
  const RunResult o = Derivlab("estimate --input '" + open.string() + "' --window 0.002 --ts 0.001");
  EXPECT_EQ(o.rc, 1);
  EXPECT_NE(o.err.find("open_quote.csv:3"), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("never closed"), std::string::npos) << o.err;

  const fs::path junk = WriteFile("junk_quote.csv", "t,y\n0,0\n0.001,\"1\"5\n");
  const RunResult g = Derivlab("estimate --input '" + junk.string() + "' --window 0.002 --ts 0.001");
  EXPECT_EQ(g.rc, 1);
  EXPECT_NE(g.err.find("junk_quote.csv:3"), std::string::npos) << g.err;
  EXPECT_NE(g.err.find("after its closing double quote"), std::string::npos) << g.err;
}

TEST(CliEstimate, SamplesDenserThanTsAreEstimated) {
  // Samples every 1 ms with --ts 0.002: a window of 10·Ts = 20 ms holds 21 samples, not 11.
  std::string text = "t,y\n";
  for (int i = 0; i < 100; ++i) text += std::to_string(i * 0.001) + "," + std::to_string(7.0 * i * 0.001) + "\n";
  const fs::path in = WriteFile("dense.csv", text);
  const fs::path out = TempDir() / "dense_out.csv";
  const auto j = Json(Derivlab("estimate --input '" + in.string() + "' --output '" + out.string() +
                               "' --window 0.02 --ts 0.002 --json"));
  EXPECT_EQ(j["estimated"], 80);
  EXPECT_EQ(j["not_ready_by_reason"]["filling"], 20);
  for (const auto& line : Lines(Slurp(out))) {
    const auto f = Fields(line);
    if (f[4] == "ready") {
      EXPECT_NEAR(std::stod(f[3]), 7.0, 1e-6) << line;
    }
  }
}

// ---------------------------------------------------------------------------------------------
// chen

TEST(CliChen, DefaultsReproduceFigure1Delays) {
  const fs::path dir = TempDir() / "chen_fig1";
  const auto j = Json(Derivlab("chen --json --out '" + dir.string() + "'"));
  ASSERT_EQ(j["orders"].size(), 2u);
  const auto& m1 = j["orders"][0];
  const auto& m2 = j["orders"][1];
  EXPECT_EQ(m1["order"], 1);
  EXPECT_EQ(m2["order"], 2);
  // Theorem 1: M = j lags T/2 = 25 ms (± one sample of 1 ms); M = j+1 almost no delay.
  EXPECT_NEAR(m1["predicted_delay_s"].get<double>(), 0.025, 1e-12);
  EXPECT_NEAR(m1["measured_delay_s"].get<double>(), 0.025, 0.001);
  EXPECT_LT(std::abs(m2["measured_delay_s"].get<double>()), 0.003);
  EXPECT_FALSE(m1["delay_at_search_edge"].get<bool>());
  // Aligning removes most of M = 1's error (it is mostly delay).
  EXPECT_LT(m1["rms_error_aligned"].get<double>(), 0.2 * m1["rms_error"].get<double>());

  // The CSV: t,x1,truth,M1,M2; estimates empty until the window (51 samples) is full.
  const auto lines = Lines(Slurp(dir / "chen_d1.csv"));
  ASSERT_EQ(lines.size(), 3002u);
  EXPECT_EQ(lines[0], "t,x1,truth,M1,M2");
  const auto first = Fields(lines[1]);
  ASSERT_EQ(first.size(), 5u);
  EXPECT_EQ(std::stod(first[1]), -10.0);
  EXPECT_DOUBLE_EQ(std::stod(first[2]), 350.0);  // ẋ1(0) = a(x2 − x1)
  EXPECT_TRUE(first[3].empty() && first[4].empty());
  EXPECT_TRUE(Fields(lines[50])[3].empty());   // t = 0.049: 50 samples
  EXPECT_FALSE(Fields(lines[51])[3].empty());  // t = 0.050: 51 samples, window full
  EXPECT_TRUE(fs::exists(dir / "chen_d1.png"));
  EXPECT_GT(fs::file_size(dir / "chen_d1.png"), 10000u);
}

TEST(CliChen, Figure2SettingsAndTheTable) {
  const fs::path dir = TempDir() / "chen_fig2";
  const RunResult r = Derivlab("chen --deriv 2 --orders 2,3 --ts 0.0005 --window 0.03 --no-plot --out '" +
                         dir.string() + "'");
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_NE(r.out.find("measured delay"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("M = 2"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("M = 3"), std::string::npos) << r.out;
  EXPECT_EQ(Lines(Slurp(dir / "chen_d2.csv")).front(), "t,x1,truth,M2,M3");
  EXPECT_FALSE(fs::exists(dir / "chen_d2.png"));
  const auto j = Json(Derivlab("chen --deriv 2 --orders 2,3 --ts 0.0005 --window 0.03 --no-plot "
                               "--json --out '" + dir.string() + "'"));
  EXPECT_NEAR(j["orders"][0]["measured_delay_s"].get<double>(), 0.015, 0.0005);
  EXPECT_LT(std::abs(j["orders"][1]["measured_delay_s"].get<double>()), 0.003);
}

// ---------------------------------------------------------------------------------------------
// montecarlo

TEST(CliMonteCarlo, VarianceRatioWithin3PercentWith20000Trials) {
  for (const char* design : {"--deriv 1 --order 1", "--deriv 1 --order 2", "--deriv 2 --order 2"}) {
    const auto j = Json(Derivlab(std::string("montecarlo --n 250 --ts 0.001 ") + design +
                                 " --sigma 0.01 --trials 20000 --json"));
    EXPECT_NEAR(j["ratio"].get<double>(), 1.0, 0.03) << design;
    EXPECT_NEAR(j["ratio"].get<double>(),
                j["empirical_variance"].get<double>() / j["predicted_variance"].get<double>(),
                1e-12);
    EXPECT_NEAR(j["crb_variance"].get<double>(), j["predicted_variance"].get<double>(),
                1e-9 * j["predicted_variance"].get<double>());
    EXPECT_EQ(j["trials"], 20000);
  }
}

TEST(CliMonteCarlo, SeedMakesRunsReproducibleAndLogsStayClean) {
  const std::string args = "montecarlo --n 50 --sigma 0.1 --trials 2000 --json --seed ";
  const RunResult a = Derivlab(args + "7");
  const RunResult b = Derivlab(args + "7");
  const RunResult c = Derivlab(args + "8");
  ASSERT_EQ(a.rc, 0) << a.err;
  EXPECT_EQ(a.out, b.out);
  EXPECT_NE(a.out, c.out);
  EXPECT_TRUE(a.err.empty()) << "progress output in a short non-TTY run: " << a.err;
}

// ---------------------------------------------------------------------------------------------
// tune and compare

// x = sin(2π·t) + noise at 1 ms, its derivative as the truth column.
fs::path WriteSineCsv(const std::string& name, int rows, double noise) {
  const fs::path p = TempDir() / name;
  std::ofstream f(p);
  f << "t,y,dy\n";
  unsigned state = 12345;
  for (int i = 0; i < rows; ++i) {
    const double t = i * 0.001;
    state = state * 1103515245u + 12345u;
    const double u = ((state >> 8) & 0xFFFF) / 65536.0 - 0.5;  // uniform, std 0.29
    char buf[128];
    std::snprintf(buf, sizeof buf, "%.17g,%.17g,%.17g\n", t,
                  std::sin(2 * M_PI * t) + noise * u, 2 * M_PI * std::cos(2 * M_PI * t));
    f << buf;
  }
  return p;
}

TEST(CliTune, EveryFamilyIsTunedWithTheSameBudget) {
  const fs::path csv = WriteSineCsv("tune_sine.csv", 1500, 0.01);
  const auto j = Json(Derivlab("tune --input '" + csv.string() +
                               "' --column y --truth-column dy --deriv 1 --budget 8 --json"));
  ASSERT_EQ(j["families"].size(), 5u);
  for (const auto& f : j["families"]) {
    EXPECT_EQ(f["evaluations"], 8) << f;
    EXPECT_FALSE(f["params"].get<std::string>().empty()) << f;
    // The derivative's amplitude is 2π; every tuned family is well below it.
    EXPECT_LT(f["rmse"].get<double>(), 1.0) << f;
    // The delay is measured (a number, not null for NaN) and small against the 1 s period.
    ASSERT_TRUE(f["delay_s"].is_number()) << f;
    EXPECT_LT(std::abs(f["delay_s"].get<double>()), 0.05) << f;
  }
  EXPECT_EQ(j["families"][0]["family"], "ls");
  EXPECT_EQ(j["rows"], 1500);
  EXPECT_NEAR(j["ts_s"].get<double>(), 0.001, 1e-12);

  const RunResult text = Derivlab("tune --input '" + csv.string() +
                                  "' --truth-column dy --family kalman,ls --budget 6");
  ASSERT_EQ(text.rc, 0) << text.err;
  EXPECT_NE(text.out.find("kalman"), std::string::npos) << text.out;
  EXPECT_LT(text.out.find("kalman"), text.out.find("ls "));
  EXPECT_EQ(text.out.find("levant"), std::string::npos) << text.out;
}

TEST(CliTune, ABadFileNamesTheFileLineAndColumn) {
  const fs::path missing_col = TempDir() / "tune_nocol.csv";
  std::ofstream(missing_col) << "t,y\n0,1\n";
  RunResult r = Derivlab("tune --input '" + missing_col.string() + "' --truth-column dy");
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.err.find("dy"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("tune_nocol.csv"), std::string::npos) << r.err;

  const fs::path nan_row = TempDir() / "tune_nan.csv";
  {
    std::ofstream f(nan_row);
    f << "t,y,dy\n";
    for (int i = 0; i < 100; ++i) f << i * 0.001 << "," << (i == 40 ? "nan" : "1") << ",0\n";
  }
  r = Derivlab("tune --input '" + nan_row.string() + "' --truth-column dy");
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.err.find("tune_nan.csv:42: column y"), std::string::npos) << r.err;
}

TEST(CliCompare, TinyGridWritesTheCsvTheTableAndTheMap) {
  const fs::path dir = TempDir() / "compare";
  const RunResult r = Derivlab("compare --out '" + dir.string() +
                               "' --signals sines,pendulum --ts 0.01 --noise 0.01 "
                               "--noise-kind gaussian --seeds 1 --budget 5");
  ASSERT_EQ(r.rc, 0) << r.err;
  // Progress: one line per signal/ts/noise, with the elapsed time.
  EXPECT_NE(r.err.find("compare: sines ts=0.01 noise=0.01 done"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("compare: pendulum ts=0.01 noise=0.01 done"), std::string::npos) << r.err;
  const auto lines = Lines(Slurp(dir / "compare.csv"));
  ASSERT_EQ(lines.size(), 1u + 2u * 5u);
  EXPECT_EQ(lines[0], "signal,ts,noise,noise_kind,family,params,rmse,delay_s,r2,tv,ns_per_sample");
  EXPECT_EQ(lines[1].rfind("sines,0.01,0.01,gaussian,ls,", 0), 0u) << lines[1];
  const std::string md = Slurp(dir / "compare.md");
  EXPECT_NE(md.find("| signal | Ts (s) | noise | kind | ls | jacobi | kalman | levant | butterworth |"),
            std::string::npos) << md;
  EXPECT_NE(md.find("**"), std::string::npos) << md;
  EXPECT_NE(r.out.find("compare took"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(dir / "winner.png"));
  EXPECT_GT(fs::file_size(dir / "winner.png"), 2000u);
}

}  // namespace
