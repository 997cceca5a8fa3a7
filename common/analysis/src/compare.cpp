#include "derivlab/analysis/compare.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <random>
#include <sstream>
#include <stdexcept>

#include "derivlab/analysis/csv.h"
#include "derivlab/chen/chen.h"
#include "derivlab/pendulum/model.h"
#include "derivlab/pendulum/trajectory.h"
#include "derivlab/plot/plot.h"

namespace derivlab::analysis {
namespace {

using estimator::Family;
constexpr double kPi = std::numbers::pi;
constexpr double kLongestLeadS = 6.0;  // lead of the chaotic signals, whatever the ts

std::string Num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

// The lead (warm-up) in samples for `ts_s`: max(1 s, 600 samples).
std::size_t LeadSamples(double ts_s) {
  return static_cast<std::size_t>(std::max(600.0, std::ceil(1.0 / ts_s - 1e-9)));
}

// How long before t = 0 the chaotic signals start: kLongestLeadS, or the whole lead when that is
// longer (Ts above 10 ms), so that every sample lies after their start.
double ChaoticStartS(double ts_s) {
  return std::max(kLongestLeadS, static_cast<double>(LeadSamples(ts_s)) * ts_s);
}

int MaxDeriv(const std::string& name) { return name == "triangle" ? 1 : 2; }

double DurationS(const std::string& name) { return name == "pendulum" ? 2.5 : 4.0; }

// The triangle's corners for s ≥ 0: (0, 0) then the extrema of sin(s²), s_k = √(π/2 + kπ).
struct Triangle {
  std::vector<double> s{0.0}, v{0.0};
  Triangle() {
    for (int k = 0; k < 64; ++k) {
      s.push_back(std::sqrt(kPi / 2 + k * kPi));
      v.push_back(k % 2 == 0 ? 1.0 : -1.0);
    }
  }
  // x(t) and ẋ(t), mirrored (even) for t < 0.
  std::pair<double, double> At(double t) const {
    const double a = std::abs(t);
    const auto it = std::upper_bound(s.begin(), s.end(), a);
    const std::size_t i = std::min<std::size_t>(std::max<std::ptrdiff_t>(it - s.begin(), 1), s.size() - 1);
    const double slope = (v[i] - v[i - 1]) / (s[i] - s[i - 1]);
    return {v[i - 1] + slope * (a - s[i - 1]), t < 0 ? -slope : slope};
  }
};

// Lorenz (σ = 10, ρ = 45, β = 8/3) from (5, 1, 3) at t = −start_s, x/20 and its derivatives
// at the sample times (none before −start_s).
void Lorenz(const std::vector<double>& t, double start_s, int deriv, std::vector<double>& x,
            std::vector<double>& truth) {
  constexpr double sigma = 10.0, rho = 45.0, beta = 8.0 / 3.0;
  using V = std::array<double, 3>;
  const auto f = [&](const V& s) {
    return V{sigma * (s[1] - s[0]), s[0] * (rho - s[2]) - s[1], s[0] * s[1] - beta * s[2]};
  };
  V s{5.0, 1.0, 3.0};
  double now = -start_s;
  x.clear();
  truth.clear();
  for (const double target : t) {
    const int steps = static_cast<int>(std::ceil((target - now) / 1e-4 - 1e-9));
    const double h = steps > 0 ? (target - now) / steps : 0.0;
    for (int k = 0; k < steps; ++k) {
      const V k1 = f(s);
      V tmp;
      for (int i = 0; i < 3; ++i) tmp[i] = s[i] + 0.5 * h * k1[i];
      const V k2 = f(tmp);
      for (int i = 0; i < 3; ++i) tmp[i] = s[i] + 0.5 * h * k2[i];
      const V k3 = f(tmp);
      for (int i = 0; i < 3; ++i) tmp[i] = s[i] + h * k3[i];
      const V k4 = f(tmp);
      for (int i = 0; i < 3; ++i) s[i] += h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
    }
    now = target;
    const V d = f(s);
    x.push_back(s[0] / 20);
    if (deriv == 1) {
      truth.push_back(d[0] / 20);
    } else {
      truth.push_back(sigma * (d[1] - d[0]) / 20);  // ẍ = σ(ẏ − ẋ)
    }
  }
}

const pendulum::Trajectory& SideStep() {
  static const pendulum::Trajectory traj =
      pendulum::DesignTrajectory(pendulum::PendulumParams{}, pendulum::SideStepSpec());
  return traj;
}

std::uint64_t Mix(std::uint64_t h, std::uint64_t v) {
  h ^= v + 0x9E3779B97F4A7C15ULL + (h << 6) + (h >> 2);
  return h;
}
std::uint64_t Hash(const std::string& s) {
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ULL;
  return h;
}

}  // namespace

const std::vector<std::string>& CompareSignalNames() {
  static const std::vector<std::string> names = {"sines", "triangle", "logistic",
                                                 "lorenz", "chen",     "pendulum"};
  return names;
}

const char* ToString(NoiseKind k) { return k == NoiseKind::kGaussian ? "gaussian" : "quantised"; }

CleanSignal MakeCleanSignal(const std::string& name, double ts_s, int deriv) {
  const auto& names = CompareSignalNames();
  if (std::find(names.begin(), names.end(), name) == names.end()) {
    throw std::invalid_argument("signal '" + name + "' is not one of sines, triangle, logistic, "
                                "lorenz, chen, pendulum");
  }
  if (!std::isfinite(ts_s) || ts_s <= 0.0 || ts_s > 0.05) {
    throw std::invalid_argument("signal " + name + ": ts " + Num(ts_s) + " is outside (0, 0.05] s");
  }
  if (deriv < 1 || deriv > MaxDeriv(name)) {
    throw std::invalid_argument("signal " + name + ": derivative " + std::to_string(deriv) +
                                " is not known exactly (1.." + std::to_string(MaxDeriv(name)) + ")");
  }
  CleanSignal c;
  c.name = name;
  c.ts_s = ts_s;
  const std::size_t lead = LeadSamples(ts_s);
  const std::size_t scored = static_cast<std::size_t>(std::llround(DurationS(name) / ts_s));
  c.first_scored = lead;
  for (std::size_t k = 0; k < lead + scored; ++k) {
    c.t_s.push_back((static_cast<double>(k) - static_cast<double>(lead)) * ts_s);
  }
  if (name == "sines") {
    for (const double t : c.t_s) {
      const double w1 = 2 * kPi, w2 = 2 * kPi * 1.7;
      c.x.push_back(1 + 0.5 * std::sin(w1 * t) + 0.5 * std::sin(w2 * t));
      c.truth.push_back(deriv == 1 ? 0.5 * w1 * std::cos(w1 * t) + 0.5 * w2 * std::cos(w2 * t)
                                   : -0.5 * w1 * w1 * std::sin(w1 * t) -
                                         0.5 * w2 * w2 * std::sin(w2 * t));
    }
  } else if (name == "triangle") {
    static const Triangle tri;
    for (const double t : c.t_s) {
      const auto [x, dx] = tri.At(t);
      c.x.push_back(x);
      c.truth.push_back(dx);
    }
  } else if (name == "logistic") {
    constexpr double K = 2.0, r = 4.0, x0 = 0.1;
    for (const double t : c.t_s) {
      const double x = K / (1 + (K / x0 - 1) * std::exp(-r * t));
      const double dx = r * x * (1 - x / K);
      c.x.push_back(x);
      c.truth.push_back(deriv == 1 ? dx : r * dx * (1 - 2 * x / K));
    }
  } else if (name == "lorenz") {
    Lorenz(c.t_s, ChaoticStartS(ts_s), deriv, c.x, c.truth);
  } else if (name == "chen") {
    ChenStepper chen{ChenParams{}};
    for (const double t : c.t_s) {
      const ChenSample s = chen.AdvanceTo(t + ChaoticStartS(ts_s));
      c.x.push_back(s.x1);
      c.truth.push_back(s.Derivative(deriv));
    }
  } else {  // pendulum: the side-step starts at t = 0
    const pendulum::Trajectory& traj = SideStep();
    for (const double t : c.t_s) {
      const double tt = t + traj.t0_s();
      c.x.push_back(traj.Phi(tt));
      c.truth.push_back(deriv == 1 ? traj.Omega(tt) : traj.Alpha(tt));
    }
  }
  double mean = 0.0;
  for (std::size_t k = lead; k < c.x.size(); ++k) mean += c.x[k];
  mean /= static_cast<double>(scored);
  double var = 0.0;
  for (std::size_t k = lead; k < c.x.size(); ++k) var += (c.x[k] - mean) * (c.x[k] - mean);
  c.scored_std = std::sqrt(var / static_cast<double>(scored));
  return c;
}

TruthSignal AddNoise(const CleanSignal& clean, double fraction, NoiseKind kind,
                     std::uint64_t seed) {
  TruthSignal s;
  s.name = clean.name;
  s.ts_s = clean.ts_s;
  s.t_s = clean.t_s;
  s.truth = clean.truth;
  s.first_scored = clean.first_scored;
  const double sigma = fraction * clean.scored_std;
  s.noise_std = sigma;
  std::mt19937_64 rng(Mix(Mix(Hash(clean.name), static_cast<std::uint64_t>(kind)), seed));
  s.y.resize(clean.x.size());
  if (kind == NoiseKind::kGaussian) {
    std::normal_distribution<double> normal(0.0, 1.0);
    for (std::size_t k = 0; k < clean.x.size(); ++k) s.y[k] = clean.x[k] + sigma * normal(rng);
  } else {
    const double step = sigma * std::sqrt(12.0);
    const double offset = std::uniform_real_distribution<double>(0.0, step)(rng);
    for (std::size_t k = 0; k < clean.x.size(); ++k) {
      s.y[k] = step > 0 ? step * std::round((clean.x[k] + offset) / step) - offset : clean.x[k];
    }
  }
  return s;
}

void CompareSpec::Validate() const {
  if (signals.empty()) throw std::invalid_argument("signals: the list is empty");
  if (ts_s.empty()) throw std::invalid_argument("ts: the list is empty");
  if (noise.empty()) throw std::invalid_argument("noise: the list is empty");
  if (kinds.empty()) throw std::invalid_argument("noise kinds: the list is empty");
  if (families.empty()) throw std::invalid_argument("families: the list is empty");
  const auto& names = CompareSignalNames();
  for (const auto& s : signals) {
    if (std::find(names.begin(), names.end(), s) == names.end()) {
      throw std::invalid_argument("signals: '" + s + "' is not one of sines, triangle, logistic, "
                                  "lorenz, chen, pendulum");
    }
    if (deriv >= 1 && deriv > MaxDeriv(s)) {
      throw std::invalid_argument("deriv " + std::to_string(deriv) + ": signal " + s +
                                  " carries derivatives up to " + std::to_string(MaxDeriv(s)));
    }
  }
  for (double t : ts_s) {
    if (!std::isfinite(t) || t <= 0.0 || t > 0.05) {
      throw std::invalid_argument("ts " + Num(t) + " is outside (0, 0.05] s");
    }
  }
  for (double n : noise) {
    if (!std::isfinite(n) || n <= 0.0) {
      throw std::invalid_argument("noise " + Num(n) + " is not a positive fraction");
    }
  }
  if (seeds < 1) throw std::invalid_argument("seeds " + std::to_string(seeds) + " is below 1");
  if (budget < 4) throw std::invalid_argument("budget " + std::to_string(budget) + " is below 4");
  if (deriv < 1 || deriv > 2) {
    throw std::invalid_argument("deriv " + std::to_string(deriv) + " is outside 1..2");
  }
}

std::vector<CompareRow> RunCompare(const CompareSpec& spec, const CompareProgress& progress) {
  spec.Validate();
  std::vector<CompareRow> rows;
  const auto start = std::chrono::steady_clock::now();
  for (const std::string& name : spec.signals) {
    for (const double ts : spec.ts_s) {
      const CleanSignal clean = MakeCleanSignal(name, ts, spec.deriv);
      for (const double noise : spec.noise) {
        const auto cell_start = std::chrono::steady_clock::now();
        for (const NoiseKind kind : spec.kinds) {
          const TruthSignal tuning = AddNoise(clean, noise, kind, 0);
          std::vector<TruthSignal> scoring;
          for (int s = 1; s <= spec.seeds; ++s) scoring.push_back(AddNoise(clean, noise, kind, s));
          for (const Family family : spec.families) {
            TuneSpec ts_spec;
            ts_spec.family = family;
            ts_spec.deriv = spec.deriv;
            ts_spec.budget = spec.budget;
            ts_spec.seed = 0;
            ts_spec.max_window = static_cast<int>(LeadSamples(ts));
            const TuneResult tuned = Tune(ts_spec, tuning);
            CompareRow row;
            row.signal = name;
            row.ts_s = ts;
            row.noise = noise;
            row.kind = kind;
            row.family = family;
            row.params = tuned.spec.ParamsText();
            row.evaluations = tuned.evaluations;
            std::vector<double> ns;
            for (const TruthSignal& sig : scoring) {
              const RunScore sc = ScoreRun(tuned.spec, sig);
              row.rmse += sc.rmse / spec.seeds;
              row.delay_s += sc.delay_s / spec.seeds;
              row.r2 += sc.r2 / spec.seeds;
              row.tv += sc.tv / spec.seeds;
              ns.push_back(sc.ns_per_sample);
            }
            std::sort(ns.begin(), ns.end());
            row.ns_per_sample = ns[ns.size() / 2];
            rows.push_back(std::move(row));
          }
        }
        if (progress) {
          const auto now = std::chrono::steady_clock::now();
          const double cell = std::chrono::duration<double>(now - cell_start).count();
          const double total = std::chrono::duration<double>(now - start).count();
          char line[256];
          std::snprintf(line, sizeof line, "compare: %s ts=%s noise=%s done in %.1f s (%.1f s elapsed)",
                        name.c_str(), Num(ts).c_str(), Num(noise).c_str(), cell, total);
          progress(line);
        }
      }
    }
  }
  return rows;
}

void WriteCompareCsv(const std::filesystem::path& csv, const std::vector<CompareRow>& rows) {
  if (!csv.parent_path().empty()) std::filesystem::create_directories(csv.parent_path());
  std::ofstream f(csv);
  if (!f) throw std::runtime_error("cannot write " + csv.string());
  f << kCompareCsvHeader << "\n";
  for (const CompareRow& r : rows) {
    f << CsvField(r.signal) << ',' << Num(r.ts_s) << ',' << Num(r.noise) << ',' << ToString(r.kind)
      << ',' << estimator::ToString(r.family) << ',' << CsvField(r.params) << ',' << Num(r.rmse)
      << ',' << Num(r.delay_s) << ',' << Num(r.r2) << ',' << Num(r.tv) << ','
      << Num(r.ns_per_sample) << "\n";
  }
  if (!f) throw std::runtime_error("writing " + csv.string() + " failed");
}

namespace {

// The rows grouped by (signal, ts, noise, kind) in first-seen order.
struct Cell {
  std::string signal;
  double ts = 0, noise = 0;
  NoiseKind kind = NoiseKind::kGaussian;
  std::vector<const CompareRow*> rows;
  const CompareRow* Winner() const {
    const CompareRow* best = nullptr;
    for (const CompareRow* r : rows) {
      if (std::isfinite(r->rmse) && (best == nullptr || r->rmse < best->rmse)) best = r;
    }
    return best;
  }
};

std::vector<Cell> Cells(const std::vector<CompareRow>& rows) {
  std::vector<Cell> cells;
  for (const CompareRow& r : rows) {
    auto it = std::find_if(cells.begin(), cells.end(), [&](const Cell& c) {
      return c.signal == r.signal && c.ts == r.ts_s && c.noise == r.noise && c.kind == r.kind;
    });
    if (it == cells.end()) {
      cells.push_back({r.signal, r.ts_s, r.noise, r.kind, {}});
      it = cells.end() - 1;
    }
    it->rows.push_back(&r);
  }
  return cells;
}

std::vector<Family> FamiliesOf(const std::vector<CompareRow>& rows) {
  std::vector<Family> fams;
  for (const CompareRow& r : rows) {
    if (std::find(fams.begin(), fams.end(), r.family) == fams.end()) fams.push_back(r.family);
  }
  return fams;
}

std::string Percent(double fraction) { return Num(fraction * 100) + " %"; }

}  // namespace

std::string CompareMarkdown(const std::vector<CompareRow>& rows) {
  const std::vector<Family> fams = FamiliesOf(rows);
  std::ostringstream md;
  md << "| signal | Ts (s) | noise | kind |";
  for (Family f : fams) md << ' ' << estimator::ToString(f) << " |";
  md << "\n|---|---|---|---|";
  for (std::size_t i = 0; i < fams.size(); ++i) md << "---|";
  md << "\n";
  for (const Cell& c : Cells(rows)) {
    const CompareRow* win = c.Winner();
    md << "| " << c.signal << " | " << Num(c.ts) << " | " << Percent(c.noise) << " | "
       << ToString(c.kind) << " |";
    for (Family f : fams) {
      const auto it = std::find_if(c.rows.begin(), c.rows.end(),
                                   [&](const CompareRow* r) { return r->family == f; });
      if (it == c.rows.end()) {
        md << " |";
        continue;
      }
      const std::string v = std::isfinite((*it)->rmse) ? Num((*it)->rmse) : "not ready";
      md << ' ' << (*it == win ? "**" + v + "**" : v) << " |";
    }
    md << "\n";
  }
  return md.str();
}

void WriteWinnerPng(const std::filesystem::path& png, const std::vector<CompareRow>& rows) {
  const std::vector<Family> fams = FamiliesOf(rows);
  plot::CategoryGrid grid;
  grid.title = "winning family (smallest RMSE of the tuned, causal estimate)";
  for (Family f : fams) grid.categories.push_back(estimator::ToString(f));
  const std::vector<Cell> cells = Cells(rows);
  std::map<std::string, std::size_t> col_of;
  std::vector<std::string> signals;
  for (const Cell& c : cells) {
    if (std::find(signals.begin(), signals.end(), c.signal) == signals.end()) {
      signals.push_back(c.signal);
    }
    const std::string col = "Ts " + Num(c.ts) + " " + ToString(c.kind) + " " + Percent(c.noise);
    if (col_of.emplace(col, grid.columns.size()).second) grid.columns.push_back(col);
  }
  grid.rows = signals;
  grid.cells.assign(signals.size(), std::vector<int>(grid.columns.size(), -1));
  for (const Cell& c : cells) {
    const std::size_t r = std::find(signals.begin(), signals.end(), c.signal) - signals.begin();
    const std::size_t col =
        col_of.at("Ts " + Num(c.ts) + " " + ToString(c.kind) + " " + Percent(c.noise));
    if (const CompareRow* w = c.Winner()) {
      grid.cells[r][col] =
          static_cast<int>(std::find(fams.begin(), fams.end(), w->family) - fams.begin());
    }
  }
  plot::WriteCategoryPng(png, grid);
}

}  // namespace derivlab::analysis
