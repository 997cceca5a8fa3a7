#include "derivlab/analysis/tune.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <numeric>
#include <random>
#include <stdexcept>

#include "derivlab/analysis/delay.h"

namespace derivlab::analysis {
namespace {

using estimator::DifferentiatorSpec;
using estimator::Family;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kLowestHz = 0.05;   // lowest bandwidth / cutoff searched
constexpr double kNyquistFraction = 0.9;  // highest: 0.9 of Nyquist = 0.45 / Ts

double Std(std::span<const double> x) {
  if (x.empty()) return 0.0;
  const double mean = std::accumulate(x.begin(), x.end(), 0.0) / static_cast<double>(x.size());
  double s = 0.0;
  for (double v : x) s += (v - mean) * (v - mean);
  return std::sqrt(s / static_cast<double>(x.size()));
}

}  // namespace

void TruthSignal::Validate() const {
  if (!std::isfinite(ts_s) || ts_s <= 0.0) {
    throw std::invalid_argument("signal " + name + ": ts_s " + std::to_string(ts_s) +
                                " is not a positive number");
  }
  if (y.size() != t_s.size() || truth.size() != t_s.size()) {
    throw std::invalid_argument("signal " + name + ": t, y and truth differ in length (" +
                                std::to_string(t_s.size()) + ", " + std::to_string(y.size()) +
                                ", " + std::to_string(truth.size()) + ")");
  }
  if (first_scored >= t_s.size() || t_s.size() - first_scored < 16) {
    throw std::invalid_argument("signal " + name + ": " + std::to_string(t_s.size()) +
                                " samples leave fewer than 16 after a warm-up of " +
                                std::to_string(first_scored));
  }
}

double ErrorCorrelation(std::span<const double> truth, std::span<const double> estimate) {
  if (truth.size() != estimate.size() || truth.size() < 2) {
    throw std::invalid_argument("ErrorCorrelation: needs two series of the same length >= 2");
  }
  const std::size_t n = truth.size();
  long double mu = 0, me = 0;
  for (std::size_t k = 0; k < n; ++k) {
    mu += truth[k];
    me += estimate[k] - truth[k];
  }
  mu /= n;
  me /= n;
  long double suu = 0, see = 0, sue = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const long double du = truth[k] - mu;
    const long double de = (estimate[k] - truth[k]) - me;
    suu += du * du;
    see += de * de;
    sue += du * de;
  }
  if (suu <= 0 || see <= 0) return 0.0;
  return static_cast<double>(sue * sue / (suu * see));
}

double TotalVariation(std::span<const double> x) {
  if (x.empty()) throw std::invalid_argument("TotalVariation: empty series");
  double tv = 0.0;
  for (std::size_t k = 1; k < x.size(); ++k) tv += std::abs(x[k] - x[k - 1]);
  return tv / static_cast<double>(x.size());
}

std::vector<double> RunDifferentiator(const DifferentiatorSpec& spec, const TruthSignal& signal) {
  auto d = estimator::MakeDifferentiator(spec);
  std::vector<double> out(signal.y.size(), std::nan(""));
  for (std::size_t k = 0; k < signal.y.size(); ++k) {
    d->Push(signal.t_s[k], signal.y[k]);
    const estimator::Estimate& e = d->Current();
    if (e.ready()) out[k] = e.d[spec.deriv];
  }
  return out;
}

double ScoredRmse(const TruthSignal& signal, std::span<const double> estimate) {
  long double s = 0;
  for (std::size_t k = signal.first_scored; k < estimate.size(); ++k) {
    const double e = estimate[k] - signal.truth[k];
    if (!std::isfinite(e)) return kInf;
    s += static_cast<long double>(e) * e;
  }
  return std::sqrt(static_cast<double>(s / signal.scored()));
}

RunScore ScoreRun(const DifferentiatorSpec& spec, const TruthSignal& signal) {
  signal.Validate();
  const auto start = std::chrono::steady_clock::now();
  const std::vector<double> est = RunDifferentiator(spec, signal);
  const auto stop = std::chrono::steady_clock::now();
  RunScore s;
  s.ns_per_sample = std::chrono::duration<double, std::nano>(stop - start).count() /
                    static_cast<double>(est.size());
  s.rmse = ScoredRmse(signal, est);
  const std::span<const double> truth(signal.truth.data() + signal.first_scored, signal.scored());
  const std::span<const double> scored(est.data() + signal.first_scored, signal.scored());
  if (!std::isfinite(s.rmse)) {
    s.delay_s = s.r2 = s.tv = std::nan("");
    return s;
  }
  s.r2 = ErrorCorrelation(truth, scored);
  s.tv = TotalVariation(scored);
  const int max_shift = std::max(
      1, std::min(static_cast<int>(std::lround(0.5 / signal.ts_s)),
                  static_cast<int>((signal.scored() - 3) / 4)));
  try {
    s.delay_s = MeasureDelay(truth, scored, signal.ts_s, max_shift).delay_s;
  } catch (const std::invalid_argument&) {
    s.delay_s = std::nan("");
  }
  return s;
}

double ParamAxis::At(double u) const {
  u = std::clamp(u, 0.0, 1.0);
  const double v = log ? lo * std::pow(hi / lo, u) : lo + (hi - lo) * u;
  return integer ? std::round(v) : v;
}

void TuneSpec::Validate() const {
  if (deriv < 0 || deriv > estimator::kMaxOrder) {
    throw std::invalid_argument("tune: deriv " + std::to_string(deriv) + " is outside 0.." +
                                std::to_string(estimator::kMaxOrder));
  }
  if (budget < 4) throw std::invalid_argument("tune: budget " + std::to_string(budget) + " is below 4");
  if (max_window < deriv + 3) {
    throw std::invalid_argument("tune: max_window " + std::to_string(max_window) +
                                " is below deriv + 3");
  }
}

double EstimateNoiseVariance(std::span<const double> y) {
  std::vector<double> d2;
  for (std::size_t k = 2; k < y.size(); ++k) d2.push_back(y[k] - 2 * y[k - 1] + y[k - 2]);
  const double v = Std(d2);
  const double sy = Std(y);
  return std::max(v * v / 6.0, 1e-24 * (1.0 + sy * sy));
}

ParamSpace::ParamSpace(const TuneSpec& spec, const TruthSignal& signal)
    : spec_(spec), ts_s_(signal.ts_s) {
  spec.Validate();
  signal.Validate();
  y_std_ = std::max(Std(signal.y), 1e-300);
  r_var_ = signal.noise_std > 0.0 ? signal.noise_std * signal.noise_std
                                  : EstimateNoiseVariance(signal.y);
  const int j = spec.deriv;
  const double w_lo = 2 * std::numbers::pi * kLowestHz;
  const double f_hi = kNyquistFraction * 0.5 / ts_s_;
  const double w_hi = 2 * std::numbers::pi * f_hi;
  const ParamAxis order{"M", double(j), double(std::min(j + 2, estimator::kMaxOrder)), true, false};
  const ParamAxis window{"n", double(j + 2), double(std::max(spec.max_window, j + 3)), true, true};
  switch (spec.family) {
    case Family::kLeastSquares:
      axes_ = {order, window};
      break;
    case Family::kJacobi:
      axes_ = {order, window, {"alpha", -0.9, 4.0, false, false}, {"beta", -0.9, 4.0, false, false}};
      break;
    case Family::kKalman:
      axes_ = {{"r", double(j + 1), double(std::min(j + 2, estimator::kMaxOrder + 1)), true, false},
               {"bandwidth_rad_s", w_lo, w_hi, false, true}};
      break;
    case Family::kLevant:
      axes_ = {{"n_L", double(j), double(std::min(j + 2, 5)), true, false},
               {"bandwidth_rad_s", w_lo, w_hi, false, true}};
      break;
    case Family::kButterworth:
      axes_ = {{"order", 1.0, 6.0, true, false}, {"cutoff_hz", kLowestHz, f_hi, false, true}};
      break;
  }
}

DifferentiatorSpec ParamSpace::Default() const {
  DifferentiatorSpec s;
  s.family = spec_.family;
  s.deriv = spec_.deriv;
  s.ts_s = ts_s_;
  s.order = std::max(s.order, s.deriv);
  s.n = std::max(s.n, s.order);
  s.chain_order = std::max(s.chain_order, s.deriv + 1);
  s.levant_order = std::max(s.levant_order, s.deriv);
  s.cutoff_hz = std::min(s.cutoff_hz, 0.4 / ts_s_);
  return s;
}

DifferentiatorSpec ParamSpace::At(std::span<const double> u) const {
  if (u.size() != axes_.size()) throw std::invalid_argument("ParamSpace::At: wrong dimension");
  DifferentiatorSpec s = Default();
  std::vector<double> v(u.size());
  for (std::size_t i = 0; i < u.size(); ++i) v[i] = axes_[i].At(u[i]);
  switch (spec_.family) {
    case Family::kLeastSquares:
    case Family::kJacobi:
      s.order = static_cast<int>(v[0]);
      s.n = std::max(static_cast<int>(v[1]), s.order);
      if (spec_.family == Family::kJacobi) {
        s.alpha = v[2];
        s.beta = v[3];
      }
      break;
    case Family::kKalman:
      s.chain_order = static_cast<int>(v[0]);
      s.r_var = r_var_;
      s.q = r_var_ * std::pow(v[1], 2.0 * s.chain_order);
      break;
    case Family::kLevant:
      s.levant_order = static_cast<int>(v[0]);
      s.lipschitz = y_std_ * std::pow(v[1], s.levant_order + 1.0);
      break;
    case Family::kButterworth:
      s.filter_order = static_cast<int>(v[0]);
      s.cutoff_hz = v[1];
      break;
  }
  return s;
}

TuneResult Tune(const TuneSpec& spec, const TruthSignal& signal) {
  const ParamSpace space(spec, signal);
  const std::size_t d = space.axes().size();
  std::mt19937_64 rng(spec.seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);

  TuneResult result;
  result.rmse = kInf;
  result.spec = space.Default();
  std::map<std::string, double> seen;  // ParamsText → cost: a rounded point runs once
  // The cost of point u: from `seen`, or one run (counted) while the budget lasts.
  auto cost = [&](const std::vector<double>& u) -> double {
    const DifferentiatorSpec s = space.At(u);
    const std::string key = s.ParamsText();
    if (const auto it = seen.find(key); it != seen.end()) return it->second;
    if (result.evaluations >= spec.budget) return kInf;
    double c = kInf;
    try {
      c = ScoredRmse(signal, RunDifferentiator(s, signal));
    } catch (const std::invalid_argument&) {
      c = kInf;
    }
    ++result.evaluations;
    result.history.push_back(c);
    seen.emplace(key, c);
    if (c < result.rmse || (result.evaluations == 1 && !std::isfinite(result.rmse))) {
      result.rmse = c;
      result.spec = s;
    }
    return c;
  };
  const auto budget_left = [&] { return result.evaluations < spec.budget; };

  // Latin hypercube start.
  const int starts = std::min(spec.budget, std::max<int>(static_cast<int>(d) + 1,
                                                          (spec.budget + 2) / 3));
  std::vector<std::vector<int>> strata(d, std::vector<int>(starts));
  for (auto& perm : strata) {
    std::iota(perm.begin(), perm.end(), 0);
    std::shuffle(perm.begin(), perm.end(), rng);
  }
  std::vector<double> best_u(d, 0.5);
  double best_c = kInf;
  for (int i = 0; i < starts && budget_left(); ++i) {
    std::vector<double> u(d);
    for (std::size_t a = 0; a < d; ++a) u[a] = (strata[a][i] + uniform(rng)) / starts;
    const double c = cost(u);
    if (c < best_c || i == 0) {
      best_c = c;
      best_u = u;
    }
  }

  // Coordinate pattern search from the best start; restarts from a uniform point when the
  // step is exhausted. `attempts` bounds the loop for a space with fewer distinct points
  // than the budget.
  std::vector<double> x = best_u;
  double fx = best_c;
  double h = 0.25;
  for (long attempts = 0; budget_left() && attempts < 200L * spec.budget; ++attempts) {
    bool improved = false;
    for (std::size_t a = 0; a < d && budget_left(); ++a) {
      for (const double sign : {1.0, -1.0}) {
        std::vector<double> c = x;
        c[a] = std::clamp(x[a] + sign * h, 0.0, 1.0);
        const double fc = cost(c);
        if (fc < fx) {
          x = std::move(c);
          fx = fc;
          improved = true;
          break;
        }
      }
    }
    if (improved) continue;
    h /= 2.0;
    if (h < 1.0 / 256.0) {
      for (double& v : x) v = uniform(rng);
      fx = cost(x);
      h = 0.25;
    }
  }
  return result;
}

}  // namespace derivlab::analysis
