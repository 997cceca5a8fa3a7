#include "derivlab/estimator/jacobi.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace derivlab::estimator {
namespace {

constexpr double kUniformTolerance = 1e-6;  // of Ts, as StreamConfig's default

/// Samples held: the window's n+1 and two more, so that a jittered window still finds a sample
/// at or before its start.
std::size_t Capacity(const DifferentiatorSpec& spec) {
  return static_cast<std::size_t>(spec.n) + 3;
}

}  // namespace

double JacobiWeight(double tau, double alpha, double beta) {
  return std::pow(1.0 - tau, alpha) * std::pow(tau, beta);
}

std::vector<double> JacobiSampleWeights(int n, double alpha, double beta) {
  if (n < 0) throw std::invalid_argument("jacobi: n " + std::to_string(n) + " is negative");
  if (!(alpha > -1.0) || !(beta > -1.0) || !std::isfinite(alpha) || !std::isfinite(beta)) {
    throw std::invalid_argument("jacobi: alpha and beta must be finite and above -1");
  }
  std::vector<double> w(static_cast<std::size_t>(n) + 1);
  for (int i = 0; i <= n; ++i) w[i] = JacobiWeight((i + 0.5) / (n + 1.0), alpha, beta);
  return w;
}

std::vector<std::vector<double>> JacobiFirWeights(const DifferentiatorSpec& spec) {
  CheckedFor(Family::kJacobi, spec);
  std::vector<double> t(static_cast<std::size_t>(spec.n) + 1);
  for (int i = 0; i <= spec.n; ++i) t[i] = i * spec.ts_s;
  const std::vector<double> w = JacobiSampleWeights(spec.n, spec.alpha, spec.beta);
  return FitWeights(t, spec.order, spec.order, spec.n * spec.ts_s, w);
}

JacobiDifferentiator::JacobiDifferentiator(const DifferentiatorSpec& spec)
    : spec_(CheckedFor(Family::kJacobi, spec)), fir_(JacobiFirWeights(spec_)) {
  Resize(Capacity(spec_));
}

const JacobiDifferentiator::Sample& JacobiDifferentiator::FromNewest(std::size_t k) const {
  return ring_[(head_ + ring_.size() - 1 - k) % ring_.size()];
}

void JacobiDifferentiator::Resize(std::size_t capacity) {
  std::vector<Sample> fresh(capacity);
  const std::size_t keep = std::min(size_, capacity);
  for (std::size_t k = 0; k < keep; ++k) fresh[keep - 1 - k] = FromNewest(k);
  ring_ = std::move(fresh);
  size_ = keep;
  head_ = keep % capacity;
}

Refusal JacobiDifferentiator::Push(double t_s, double y) {
  const Refusal refusal = CheckSample(t_s, y, size_ > 0 ? std::optional(last_t_) : std::nullopt);
  if (CountRefusal(refusal, counters_)) return refusal;
  if (size_ > 0) {
    const double dt = t_s - last_t_;
    if (std::abs(dt - spec_.ts_s) <= kUniformTolerance * spec_.ts_s) {
      ++uniform_run_;
    } else {
      if (dt > 1.5 * spec_.ts_s) ++counters_.gaps;
      uniform_run_ = 1;
    }
  } else {
    uniform_run_ = 1;
  }
  ++counters_.accepted;
  last_t_ = t_s;
  ring_[head_] = {t_s, y};
  head_ = (head_ + 1) % ring_.size();
  if (size_ < ring_.size()) ++size_;
  current_valid_ = false;
  return Refusal::kNone;
}

void JacobiDifferentiator::ComputeUniform() {
  const std::size_t taps = static_cast<std::size_t>(spec_.n) + 1;
  for (int k = 0; k <= spec_.order; ++k) {
    double s = 0.0;
    for (std::size_t i = 0; i < taps; ++i) s += fir_[k][i] * FromNewest(taps - 1 - i).y;
    current_.d[k] = s;
  }
  current_.samples = static_cast<int>(taps);
  current_.status = EstimateStatus::kReady;
}

void JacobiDifferentiator::ComputeNonUniform() {
  const double ts = spec_.ts_s;
  const double window_s = spec_.n * ts;
  const double newest = last_t_;
  const double start = newest - window_s;  // nominal start of the window
  const double oldest = FromNewest(size_ - 1).t;
  const bool covered = oldest <= start + 0.01 * ts;
  if (!covered && !warm_) {
    current_.status = EstimateStatus::kNotReady;
    current_.samples = static_cast<int>(size_);
    return;
  }
  std::vector<double> t, y, w;
  for (std::size_t k = 0; k < size_; ++k) {
    const Sample& s = FromNewest(k);
    if (s.t < start - 0.01 * ts) break;
    t.push_back(s.t - newest);
    y.push_back(s.y);
    // τ on the actual times, the uniform rule τ_i = (i + ½)/(n+1) at t = start + i·Ts.
    w.push_back(JacobiWeight((s.t - start + 0.5 * ts) / (window_s + ts), spec_.alpha, spec_.beta));
  }
  std::reverse(t.begin(), t.end());
  std::reverse(y.begin(), y.end());
  std::reverse(w.begin(), w.end());
  current_.samples = static_cast<int>(t.size());
  if (t.size() < static_cast<std::size_t>(spec_.order) + 1) {
    current_.status = EstimateStatus::kNotReady;
    return;
  }
  const auto rows = FitWeights(t, spec_.order, spec_.order, 0.0, w);
  for (int k = 0; k <= spec_.order; ++k) {
    double s = 0.0;
    for (std::size_t i = 0; i < t.size(); ++i) s += rows[k][i] * y[i];
    current_.d[k] = s;
  }
  double max_gap = 0.0;
  for (std::size_t i = 1; i < t.size(); ++i) max_gap = std::max(max_gap, t[i] - t[i - 1]);
  // A gap at the start: the first sample in the window is late and far from the one before.
  bool leading_gap = false;
  if (t.size() < size_) {
    const double before = FromNewest(t.size()).t - newest;
    leading_gap = t.front() + window_s > 0.5 * ts && t.front() - before > 1.5 * ts;
  }
  const bool degraded = !covered || max_gap > 1.5 * ts || leading_gap;
  current_.status = degraded ? EstimateStatus::kDegraded : EstimateStatus::kReady;
  if (degraded) ++counters_.degraded_estimates;
}

const Estimate& JacobiDifferentiator::Current() {
  if (current_valid_) return current_;
  current_.order = spec_.order;
  current_.d.fill(0.0);
  if (size_ == 0) {
    current_.status = EstimateStatus::kNotReady;
    current_.samples = 0;
  } else {
    current_.t_s = last_t_;
    current_.newest_t_s = last_t_;
    const std::size_t window = static_cast<std::size_t>(spec_.n) + 1;
    if (uniform_run_ >= window && size_ >= window) {
      ComputeUniform();
    } else {
      ComputeNonUniform();
    }
  }
  if (current_.status == EstimateStatus::kNotReady) {
    current_.d.fill(std::numeric_limits<double>::quiet_NaN());
  } else {
    warm_ = true;
  }
  current_valid_ = true;
  return current_;
}

void JacobiDifferentiator::Reconfigure(const DifferentiatorSpec& spec) {
  CheckedFor(Family::kJacobi, spec);
  auto fir = JacobiFirWeights(spec);
  const bool ts_changed = spec.ts_s != spec_.ts_s;
  spec_ = spec;
  fir_ = std::move(fir);
  Resize(Capacity(spec_));
  if (ts_changed) {
    // The run was judged against the old sampling time: re-judge it on the samples held.
    uniform_run_ = size_ > 0 ? 1 : 0;
    for (std::size_t k = 1; k < size_; ++k) {
      const double dt = FromNewest(k - 1).t - FromNewest(k).t;
      if (std::abs(dt - spec_.ts_s) > kUniformTolerance * spec_.ts_s) break;
      ++uniform_run_;
    }
  }
  ++counters_.reconfigurations;
  current_valid_ = false;
}

void JacobiDifferentiator::Reset() {
  size_ = 0;
  head_ = 0;
  uniform_run_ = 0;
  warm_ = false;
  current_ = Estimate{};
  current_valid_ = false;
}

std::optional<std::vector<double>> JacobiDifferentiator::ImpulseResponse(int max_taps) const {
  const auto& row = fir_[spec_.deriv];
  std::vector<double> h(row.rbegin(), row.rend());
  if (max_taps >= 0 && h.size() > static_cast<std::size_t>(max_taps)) h.resize(max_taps);
  return h;
}

std::unique_ptr<Differentiator> MakeJacobi(const DifferentiatorSpec& spec) {
  return std::make_unique<JacobiDifferentiator>(spec);
}

}  // namespace derivlab::estimator
