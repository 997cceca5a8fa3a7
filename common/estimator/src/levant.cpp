#include "derivlab/estimator/levant.h"

#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace derivlab::estimator {
namespace {

constexpr int kMaxLevantOrder = 5;

std::vector<double> LambdasFor(const DifferentiatorSpec& spec) {
  if (!spec.lambdas.empty()) return spec.lambdas;
  return {kLevantLambdas, kLevantLambdas + spec.levant_order + 1};
}

double Sign(double v) { return v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0); }

}  // namespace

int LevantWarmupSamples(const DifferentiatorSpec& spec) { return 100 * (spec.levant_order + 1); }

std::unique_ptr<Differentiator> MakeLevant(const DifferentiatorSpec& spec) {
  return std::make_unique<LevantDifferentiator>(spec);
}

LevantDifferentiator::LevantDifferentiator(const DifferentiatorSpec& spec) : spec_(spec) {
  CheckedFor(Family::kLevant, spec_);
  lambdas_ = LambdasFor(spec_);
  z_.assign(spec_.levant_order + 1, 0.0);
}

void LevantDifferentiator::Reset() {
  z_.assign(spec_.levant_order + 1, 0.0);
  last_t_.reset();
  warm_ = 0;
  samples_ = 0;
  current_ = Estimate{};
  current_valid_ = false;
}

void LevantDifferentiator::Reconfigure(const DifferentiatorSpec& spec) {
  CheckedFor(Family::kLevant, spec);  // throws, leaving the old spec in force
  if (spec.levant_order != spec_.levant_order) {
    z_.resize(spec.levant_order + 1, 0.0);
    warm_ = 0;
  }
  spec_ = spec;
  lambdas_ = LambdasFor(spec_);
  ++counters_.reconfigurations;
  current_valid_ = false;
}

Refusal LevantDifferentiator::Push(double t_s, double y) {
  const Refusal refusal = CheckSample(t_s, y, last_t_);
  if (CountRefusal(refusal, counters_)) return refusal;
  if (!last_t_) {
    std::fill(z_.begin(), z_.end(), 0.0);
    z_[0] = y;
  } else {
    const double tau = t_s - *last_t_;
    if (tau > 1.5 * spec_.ts_s) ++counters_.gaps;
    Step(tau);
  }
  last_t_ = t_s;
  last_y_ = y;
  ++counters_.accepted;
  ++warm_;
  ++samples_;
  current_valid_ = false;
  return Refusal::kNone;
}

void LevantDifferentiator::Step(double tau) {
  const int n = spec_.levant_order;
  const double l = spec_.lipschitz;
  // The recursive form's v_i on z(t_(k−1)) and f(t_(k−1)).
  std::array<double, kMaxLevantOrder + 1> v{};
  double prev = last_y_;  // f for i = 0, then v_(i−1)
  for (int i = 0; i <= n; ++i) {
    const double s = z_[i] - prev;
    const int m = n + 1 - i;  // the exponent's denominator
    const double lam = lambdas_[n - i];
    double corr;
    if (i == n) {
      corr = -lam * l * Sign(s);
    } else {
      corr = -lam * std::pow(l, 1.0 / m) * std::pow(std::abs(s), static_cast<double>(m - 1) / m) *
             Sign(s);
    }
    v[i] = corr + (i < n ? z_[i + 1] : 0.0);
    prev = v[i];
  }
  // z_i += τ v_i + Σ_(l=2)^(n−i) τ^l/l! z_(i+l), all on the old z (Livne & Levant 2014).
  std::array<double, kMaxLevantOrder + 1> next{};
  for (int i = 0; i <= n; ++i) {
    double s = z_[i] + tau * v[i];
    double c = tau;
    for (int k = 2; i + k <= n; ++k) {
      c *= tau / k;
      s += c * z_[i + k];
    }
    next[i] = s;
  }
  std::copy(next.begin(), next.begin() + n + 1, z_.begin());
}

const Estimate& LevantDifferentiator::Current() {
  if (current_valid_) return current_;
  const int n = spec_.levant_order;
  current_.order = n;
  current_.samples = static_cast<int>(std::min<long long>(samples_, INT_MAX));
  current_.t_s = current_.newest_t_s = last_t_.value_or(0.0);
  current_.d.fill(std::numeric_limits<double>::quiet_NaN());
  if (!last_t_ || warm_ < LevantWarmupSamples(spec_)) {
    current_.status = EstimateStatus::kNotReady;
  } else {
    current_.status = EstimateStatus::kReady;
    for (int i = 0; i <= n; ++i) current_.d[i] = z_[i];
  }
  current_valid_ = true;
  return current_;
}

std::optional<std::vector<double>> LevantDifferentiator::ImpulseResponse(int) const {
  return std::nullopt;
}

}  // namespace derivlab::estimator
