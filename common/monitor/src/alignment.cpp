#include "derivlab/monitor/alignment.h"

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace derivlab::monitor {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}

std::vector<double> LsFirWeights(int n, double ts_s, int order, int deriv, double offset_s) {
  if (deriv < 0 || order < deriv || order > 10) {
    throw std::invalid_argument("LsFirWeights: need 0 <= deriv <= order <= 10, got deriv " +
                                std::to_string(deriv) + ", order " + std::to_string(order));
  }
  if (n < order) {
    throw std::invalid_argument("LsFirWeights: window of n = " + std::to_string(n) +
                                " intervals is too short for order " + std::to_string(order));
  }
  if (!(ts_s > 0.0) || !std::isfinite(ts_s)) {
    throw std::invalid_argument("LsFirWeights: ts_s " + std::to_string(ts_s) + " is not > 0");
  }
  const double window_s = n * ts_s;
  if (!(offset_s >= -1e-9 * window_s && offset_s <= window_s * (1 + 1e-9))) {
    throw std::invalid_argument("LsFirWeights: offset_s " + std::to_string(offset_s) +
                                " is outside the window [0, " + std::to_string(window_s) + "]");
  }
  // Basis u = (t − T/2)/(T/2) in [−1, 1]: the Vandermonde matrix stays well conditioned.
  const double half = n > 0 ? 0.5 * n : 1.0;
  Eigen::MatrixXd v(n + 1, order + 1);
  for (int i = 0; i <= n; ++i) {
    const double u = (i - 0.5 * n) / half;
    double p = 1.0;
    for (int k = 0; k <= order; ++k) {
      v(i, k) = p;
      p *= u;
    }
  }
  // Coefficients b = pinv(V)·y, so d^j/du^j at u_e is c·b with c_k = k!/(k−j)! u_e^{k−j};
  // per second: divide by (half·Ts)^j.
  const double ue = (offset_s / ts_s - 0.5 * n) / half;
  Eigen::VectorXd c = Eigen::VectorXd::Zero(order + 1);
  for (int k = deriv; k <= order; ++k) {
    double f = 1.0;
    for (int m = k - deriv + 1; m <= k; ++m) f *= m;
    c(k) = f * std::pow(ue, k - deriv);
  }
  // h = c·(VᵀV)⁻¹Vᵀ = (V·R⁻¹·R⁻ᵀ·c)ᵀ with V = QR.
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(v);
  const Eigen::MatrixXd r =
      qr.matrixQR().topRows(order + 1).triangularView<Eigen::Upper>();
  const Eigen::VectorXd z = r.transpose().triangularView<Eigen::Lower>().solve(c);
  const Eigen::VectorXd w = r.triangularView<Eigen::Upper>().solve(z);
  const Eigen::VectorXd h = v * w;
  const double scale = std::pow(half * ts_s, -deriv);
  std::vector<double> out(n + 1);
  for (int i = 0; i <= n; ++i) out[i] = h(i) * scale;
  return out;
}

ShiftFit MeasureShift(std::span<const double> est, std::int64_t est_first_seq,
                      std::span<const double> truth, std::int64_t truth_first_seq,
                      int min_shift, int max_shift, int min_pairs, int coarse_step) {
  ShiftFit fit;
  if (min_shift > max_shift || est.empty() || truth.empty()) return fit;
  // est index i has seq e0+i; its partner at shift s has truth index e0+i−s−t0. Keep only the i
  // whose partner exists for every s in range, so every shift is judged on the same estimates.
  const std::int64_t e0 = est_first_seq, t0 = truth_first_seq;
  const std::int64_t nt = static_cast<std::int64_t>(truth.size());
  const std::int64_t i_lo = std::max<std::int64_t>(0, t0 - e0 + max_shift);
  const std::int64_t i_hi =
      std::min<std::int64_t>(static_cast<std::int64_t>(est.size()) - 1, t0 + nt - 1 - e0 + min_shift);
  if (i_hi - i_lo + 1 < min_pairs) return fit;
  const int count = max_shift - min_shift + 1;
  std::vector<double> cost(count, kNaN);
  std::vector<bool> done(count, false);
  int used_pairs = 0;
  auto eval = [&](int si) {
    if (si < 0 || si >= count || done[si]) return;
    done[si] = true;
    const int s = min_shift + si;
    double sum = 0.0;
    int pairs = 0;
    for (std::int64_t i = i_lo; i <= i_hi; ++i) {
      const double a = est[i];
      const double b = truth[e0 + i - s - t0];
      if (std::isnan(a) || std::isnan(b)) continue;
      const double d = a - b;
      sum += d * d;
      ++pairs;
    }
    if (pairs >= min_pairs) cost[si] = sum / pairs;
    used_pairs = std::max(used_pairs, pairs);
  };
  auto best_of = [&]() {
    int best = -1;
    for (int si = 0; si < count; ++si) {
      if (std::isnan(cost[si])) continue;
      if (best < 0 || cost[si] < cost[best]) best = si;
    }
    return best;
  };
  const int step = std::max(1, coarse_step);
  for (int si = 0; si < count; si += step) eval(si);
  eval(count - 1);
  int best = best_of();
  if (step > 1 && best >= 0) {
    for (int si = best - step; si <= best + step; ++si) eval(si);
    best = best_of();
  }
  fit.pairs = used_pairs;
  if (best < 0) return fit;
  eval(best - 1);
  eval(best + 1);
  fit.cost_min = cost[best];
  fit.shift_samples = min_shift + best;
  if (best == 0 || best == count - 1 || std::isnan(cost[best - 1]) || std::isnan(cost[best + 1])) {
    fit.at_boundary = true;
    return fit;
  }
  // Parabola through (−1, c−), (0, c0), (1, c+): vertex at (c− − c+) / (2 (c− − 2c0 + c+)).
  const double cm = cost[best - 1], c0 = cost[best], cp = cost[best + 1];
  const double curv = cm - 2.0 * c0 + cp;
  if (curv > 0.0) fit.shift_samples += 0.5 * (cm - cp) / curv;
  fit.ok = true;
  return fit;
}

void RunningStats::Add(double x) noexcept {
  ++n_;
  const double d = x - mean_;
  mean_ += d / static_cast<double>(n_);
  m2_ += d * (x - mean_);
  sumsq_ += x * x;
}
double RunningStats::mean() const noexcept { return n_ ? mean_ : kNaN; }
double RunningStats::stddev() const noexcept {
  return n_ ? std::sqrt(m2_ / static_cast<double>(n_)) : kNaN;
}
double RunningStats::rms() const noexcept {
  return n_ ? std::sqrt(sumsq_ / static_cast<double>(n_)) : kNaN;
}

}  // namespace derivlab::monitor
