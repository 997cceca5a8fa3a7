#include "derivlab/estimator/streaming.h"

#include <Eigen/Dense>
#include <Eigen/QR>
#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace derivlab::estimator {
namespace {

constexpr int kM1 = kMaxOrder + 1;

double FallingFactorial(int k, int j) {
  double f = 1.0;
  for (int i = 0; i < j; ++i) f *= k - i;
  return f;
}

// Binomial coefficients C(l, m) for l, m ≤ kMaxOrder.
struct BinomialTable {
  double c[kM1][kM1] = {};
  constexpr BinomialTable() {
    for (int l = 0; l < kM1; ++l) {
      c[l][0] = 1.0;
      for (int m = 1; m <= l; ++m) c[l][m] = c[l - 1][m - 1] + (m <= l - 1 ? c[l - 1][m] : 0.0);
    }
  }
};
constexpr BinomialTable kBinomial;

// μ_l += y_new·u_new^l − y_old·u_old^l for l = 0..M, unrolled for each order.
template <int M>
[[gnu::always_inline]] inline void SlideMoments(double* mu, double y_new, double u_new, double y_old, double u_old) {
  double p_new = y_new, p_old = y_old;
  #pragma GCC unroll 8
  for (int l = 0; l <= M; ++l) {
    mu[l] += p_new - p_old;
    p_new *= u_new;
    p_old *= u_old;
  }
}

// d = G·ν with ν_l = Σ_q C(l,q)(−δ)^{l−q} μ_q, unrolled for each order.
template <int M>
[[gnu::always_inline]] inline void CombineMoments(const double* g, const double* mu, double delta, double* d) {
  double neg_pow[M + 1];
  neg_pow[0] = 1.0;
  #pragma GCC unroll 8
  for (int l = 1; l <= M; ++l) neg_pow[l] = neg_pow[l - 1] * -delta;
  double nu[M + 1];
  #pragma GCC unroll 8
  for (int l = 0; l <= M; ++l) {
    double s = 0.0;
    #pragma GCC unroll 8
    for (int q = 0; q <= l; ++q) s += kBinomial.c[l][q] * neg_pow[l - q] * mu[q];
    nu[l] = s;
  }
  #pragma GCC unroll 8
  for (int k = 0; k <= M; ++k) {
    double s = 0.0;
    #pragma GCC unroll 8
    for (int l = 0; l <= M; ++l) s += g[k * kM1 + l] * nu[l];
    d[k] = s;
  }
}

// Row k of CombineMoments alone, the same operations in the same order (so the same bits).
template <int M>
[[gnu::always_inline]] inline double CombineMomentsRow(const double* g, const double* mu, double delta, int k) {
  double neg_pow[M + 1];
  neg_pow[0] = 1.0;
  #pragma GCC unroll 8
  for (int l = 1; l <= M; ++l) neg_pow[l] = neg_pow[l - 1] * -delta;
  double s = 0.0;
  #pragma GCC unroll 8
  for (int l = 0; l <= M; ++l) {
    double nu = 0.0;
    #pragma GCC unroll 8
    for (int q = 0; q <= l; ++q) nu += kBinomial.c[l][q] * neg_pow[l - q] * mu[q];
    s += g[k * kM1 + l] * nu;
  }
  return s;
}

// One switch per call picks the unrolled kernel for the order.
inline void SlideAny(int order, double* mu, double y_new, double u_new, double y_old,
                     double u_old) {
  switch (order) {
    case 0: SlideMoments<0>(mu, y_new, u_new, y_old, u_old); break;
    case 1: SlideMoments<1>(mu, y_new, u_new, y_old, u_old); break;
    case 2: SlideMoments<2>(mu, y_new, u_new, y_old, u_old); break;
    case 3: SlideMoments<3>(mu, y_new, u_new, y_old, u_old); break;
    case 4: SlideMoments<4>(mu, y_new, u_new, y_old, u_old); break;
    case 5: SlideMoments<5>(mu, y_new, u_new, y_old, u_old); break;
    default: SlideMoments<6>(mu, y_new, u_new, y_old, u_old); break;
  }
}
inline void CombineAny(int order, const double* g, const double* mu, double delta, double* d) {
  switch (order) {
    case 0: CombineMoments<0>(g, mu, delta, d); break;
    case 1: CombineMoments<1>(g, mu, delta, d); break;
    case 2: CombineMoments<2>(g, mu, delta, d); break;
    case 3: CombineMoments<3>(g, mu, delta, d); break;
    case 4: CombineMoments<4>(g, mu, delta, d); break;
    case 5: CombineMoments<5>(g, mu, delta, d); break;
    default: CombineMoments<6>(g, mu, delta, d); break;
  }
}
static_assert(kMaxOrder == 6, "SlideAny and CombineAny dispatch orders 0..6");

}  // namespace

const char* ToString(EstimateStatus s) {
  switch (s) {
    case EstimateStatus::kNotReady: return "not-ready";
    case EstimateStatus::kReady: return "ready";
    case EstimateStatus::kDegraded: return "degraded";
  }
  return "?";
}

const char* ToString(NotReady r) {
  switch (r) {
    case NotReady::kNone: return "none";
    case NotReady::kFilling: return "filling";
    case NotReady::kTooFewSamples: return "too-few-samples";
    case NotReady::kTooDense: return "too-dense";
    case NotReady::kPastTheEnd: return "past-the-end";
  }
  return "?";
}

void StreamConfig::Validate() const {
  AsDesign(0).Validate();
  if (history_samples < 0) {
    throw std::invalid_argument("history_samples " + std::to_string(history_samples) +
                                " is negative");
  }
  if (max_samples_held < 1) {
    throw std::invalid_argument("max_samples_held " + std::to_string(max_samples_held) +
                                " is below 1");
  }
  if (!(uniform_tolerance >= 0.0 && uniform_tolerance < 0.5)) {
    throw std::invalid_argument("uniform_tolerance " + std::to_string(uniform_tolerance) +
                                " is outside [0, 0.5)");
  }
  if (resync_interval < 0) {
    throw std::invalid_argument("resync_interval " + std::to_string(resync_interval) +
                                " is negative");
  }
}

inline const StreamingEstimator::Sample& StreamingEstimator::FromNewest(int k) const {
  const std::size_t mask = ring_.size() - 1;
  return ring_[(head_ + ring_.size() - 1 - static_cast<std::size_t>(k)) & mask];
}

inline bool StreamingEstimator::CoversWindow(std::size_t held, double newest_t_s) const {
  // The history covers the window when a sample lies at (or before) its start.
  const double oldest = FromNewest(static_cast<int>(held - 1)).t;
  return oldest <= newest_t_s - config_.n * config_.ts_s + 0.01 * config_.ts_s;
}

StreamingEstimator::StreamingEstimator(const StreamConfig& config) : config_(config) {
  config_.Validate();
  Rebuild();
}

void StreamingEstimator::Rebuild() {
  const int n = config_.n;
  window_ = n + 1;
  // Keep the window plus the sample that leaves it next, plus any requested history; a power of
  // two so the ring index is a mask.
  const std::size_t want =
      std::max<std::size_t>(static_cast<std::size_t>(window_) + 1,
                            static_cast<std::size_t>(config_.history_samples) + 1);
  // Never smaller than the ring already is: it may have grown to span a window of dense
  // samples, and shrinking would lose that history.
  const std::size_t cap = std::max(std::bit_ceil(want), ring_.size());
  if (cap != ring_.size()) Relayout(cap);
  max_ring_ = std::max(cap, std::bit_floor(static_cast<std::size_t>(config_.max_samples_held)));
  interval_ = config_.resync_interval > 0 ? config_.resync_interval : window_;
  tolerance_s_ = config_.uniform_tolerance * config_.ts_s;
  // Uniform window in index units: v = (i − n/2)/scale ∈ [−1, 1], scale = n/2.
  scale_ = n > 0 ? 0.5 * n : 1.0;
  inv_scale_ = 1.0 / scale_;
  const double t_eval = config_.at.OffsetIn(n * config_.ts_s);
  eval_from_newest_s_ = t_eval - n * config_.ts_s;
  eval_u_ = (t_eval / config_.ts_s - 0.5 * n) / scale_;
  Combination(config_, a_.data());
  moments_valid_ = false;
  current_valid_ = false;
}

void StreamingEstimator::Combination(const StreamConfig& config, double* g_out) {
  const int n = config.n;
  const int m = config.order;
  const int window = n + 1;
  const double scale = n > 0 ? 0.5 * n : 1.0;
  const double eval_u = (config.at.OffsetIn(n * config.ts_s) / config.ts_s - 0.5 * n) / scale;
  Eigen::MatrixXd p(window, m + 1);
  for (int i = 0; i < window; ++i) {
    const double v = (i - 0.5 * n) / scale;
    double pw = 1.0;
    for (int l = 0; l <= m; ++l) {
      p(i, l) = pw;
      pw *= v;
    }
  }
  // G = E (PᵀP)⁻¹ = E R⁻¹ R⁻ᵀ from the QR of P, so d = G·(Pᵀy) is the least-squares fit.
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(p);
  const Eigen::MatrixXd r = qr.matrixQR().topRows(m + 1).triangularView<Eigen::Upper>();
  const Eigen::MatrixXd rinv =
      r.triangularView<Eigen::Upper>().solve(Eigen::MatrixXd::Identity(m + 1, m + 1));
  const Eigen::MatrixXd normal_inv = rinv * rinv.transpose();
  const double dv_dt = 1.0 / (scale * config.ts_s);
  std::fill_n(g_out, kM1 * kM1, 0.0);
  for (int k = 0; k <= m; ++k) {
    Eigen::VectorXd e = Eigen::VectorXd::Zero(m + 1);
    for (int l = k; l <= m; ++l) {
      e[l] = FallingFactorial(l, k) * std::pow(eval_u, l - k) * std::pow(dv_dt, k);
    }
    const Eigen::VectorXd g = normal_inv * e;  // symmetric: row k of G
    for (int l = 0; l <= m; ++l) g_out[k * kM1 + l] = g[l];
  }
}

void StreamingEstimator::Relayout(std::size_t capacity) {
  std::vector<Sample> fresh(capacity);
  const std::size_t keep = std::min(size_, capacity);
  for (std::size_t k = 0; k < keep; ++k) fresh[keep - 1 - k] = FromNewest(static_cast<int>(k));
  ring_ = std::move(fresh);
  size_ = keep;
  head_ = keep & (capacity - 1);
  mask_ = capacity - 1;
}

void StreamingEstimator::Reconfigure(const StreamConfig& config) {
  config.Validate();  // throws, leaving the old design in force
  const bool ts_changed = config.ts_s != config_.ts_s ||
                          config.uniform_tolerance != config_.uniform_tolerance;
  config_ = config;
  if (ts_changed) {
    // The uniform run was judged against the old sampling time: re-judge it on the history.
    uniform_run_ = size_ > 0 ? 1 : 0;
    for (std::size_t k = 1; k < size_; ++k) {
      const double dt = FromNewest(static_cast<int>(k - 1)).t - FromNewest(static_cast<int>(k)).t;
      if (std::abs(dt - config_.ts_s) > config_.uniform_tolerance * config_.ts_s) break;
      ++uniform_run_;
    }
  }
  Rebuild();
  // The new design is in force from the current sample on: when the history holds a full
  // uniform window, its moments are ready now.
  if (uniform_run_ >= window_ && size_ >= static_cast<std::size_t>(window_)) Resync();
  ++counters_.reconfigurations;
}

void StreamingEstimator::Reset() {
  size_ = 0;
  head_ = 0;
  uniform_run_ = 0;
  moments_valid_ = false;
  current_valid_ = false;
  warm_ = false;
  current_ = Estimate{};
}

Refusal StreamingEstimator::Push(double t_s, double y) {
  const Refusal refusal = CheckSample(t_s, y, size_ > 0 ? std::optional(last_t_) : std::nullopt);
  switch (refusal) {
    case Refusal::kNone: break;
    case Refusal::kNonFinite: ++counters_.rejected_non_finite; return refusal;
    case Refusal::kDuplicate: ++counters_.rejected_duplicate; return refusal;
    case Refusal::kOutOfOrder: ++counters_.rejected_out_of_order; return refusal;
    case Refusal::kNoChannel: return refusal;  // not a verdict on a (time, value) sample
  }
  if (size_ > 0) {
    const double dt = t_s - last_t_;
    if (std::abs(dt - config_.ts_s) <= tolerance_s_) {
      ++uniform_run_;
    } else {
      if (dt > 1.5 * config_.ts_s) ++counters_.gaps;
      uniform_run_ = 1;
    }
  } else {
    uniform_run_ = 1;
  }
  // A full ring overwrites its oldest sample. When the samples left would no longer reach back
  // a whole window (samples closer together than Ts), grow instead, up to max_ring_.
  if (size_ == ring_.size() && size_ >= 2 && ring_.size() < max_ring_ &&
      !CoversWindow(size_ - 1, t_s)) {
    Relayout(2 * ring_.size());
  }
  ++counters_.accepted;
  last_t_ = t_s;
  ring_[head_] = {t_s, y};
  head_ = (head_ + 1) & mask_;
  if (size_ <= mask_) ++size_;
  current_valid_ = false;

  if (uniform_run_ >= window_ && size_ >= static_cast<std::size_t>(window_)) {
    if (!moments_valid_ || ++since_resync_ >= interval_ || uniform_run_ == window_) {
      Resync();
    } else {
      // Slide the window by one sample: add the newest, remove the one that just left.
      ++abs_index_;
      const double u_new = (static_cast<double>(abs_index_) - origin_) * inv_scale_;
      const double u_old = u_new - window_ * inv_scale_;
      const double y_old = ring_[(head_ - 1 - static_cast<std::size_t>(window_)) & mask_].y;
      SlideAny(config_.order, mu_.data(), y - y_ref_, u_new, y_old - y_ref_, u_old);
    }
  } else {
    moments_valid_ = false;
  }
  return Refusal::kNone;
}

void StreamingEstimator::Resync() {
  // Exact moments of the current window about an origin that keeps |u| ≤ 2 until the next
  // resynchronisation, with the newest value subtracted so offsets cannot cost digits.
  abs_index_ = 0;
  origin_ = 0.5 * interval_ - 0.5 * config_.n;  // window centre at −interval/2 (index units)
  y_ref_ = FromNewest(0).y;
  mu_.fill(0.0);
  for (int k = 0; k < window_; ++k) {
    const double u = (static_cast<double>(-k) - origin_) * inv_scale_;
    SlideAny(config_.order, mu_.data(), FromNewest(k).y - y_ref_, u, 0.0, 0.0);
  }
  since_resync_ = 0;
  moments_valid_ = true;
}

void StreamingEstimator::ComputeUniform() {
  // The window centre is at index abs_index_ − n/2; with v = u − δ the window moments are
  // ν_l = Σ_q C(l,q)(−δ)^{l−q} μ_q, and d = G·ν.
  const double delta = (static_cast<double>(abs_index_) - 0.5 * config_.n - origin_) / scale_;
  CombineAny(config_.order, a_.data(), mu_.data(), delta, current_.d.data());
  current_.d[0] += y_ref_;
  current_.status = EstimateStatus::kReady;
  current_.why = NotReady::kNone;
  current_.samples = window_;
}

void StreamingEstimator::ComputeNonUniform() {
  ComputeNonUniformFor(config_.order, config_.at, warm_, current_, counters_.degraded_estimates);
}

void StreamingEstimator::ComputeNonUniformFor(int m, const EvalPoint& at, bool warm,
                                              Estimate& current,
                                              std::uint64_t& degraded_estimates) const {
  const double newest = FromNewest(0).t;
  const double window_s = config_.n * config_.ts_s;
  const double start = newest - window_s - 0.01 * config_.ts_s;
  // The history covers the window when a sample lies at (or before) its start. Checked first:
  // while a stream fills up, nothing else needs computing.
  const bool covered = CoversWindow(size_, newest);
  if (!covered && !warm) {
    current.status = EstimateStatus::kNotReady;
    current.why = size_ == ring_.size() && ring_.size() >= max_ring_ ? NotReady::kTooDense
                                                                      : NotReady::kFilling;
    current.samples = static_cast<int>(size_);
    return;
  }
  std::vector<double> t, y;
  for (std::size_t k = 0; k < size_; ++k) {
    const Sample& s = FromNewest(static_cast<int>(k));
    if (s.t < start) break;
    t.push_back(s.t - newest);
    y.push_back(s.y);
  }
  std::reverse(t.begin(), t.end());
  std::reverse(y.begin(), y.end());
  if (t.size() < static_cast<std::size_t>(m) + 1) {
    current.status = EstimateStatus::kNotReady;
    current.why = NotReady::kTooFewSamples;
    current.samples = static_cast<int>(t.size());
    return;
  }
  double max_gap = 0.0;
  for (std::size_t i = 1; i < t.size(); ++i) max_gap = std::max(max_gap, t[i] - t[i - 1]);
  const double eval = at.OffsetIn(window_s) - window_s;  // relative to the newest
  const auto rows = FitWeights(t, m, m, eval);
  for (int k = 0; k <= m; ++k) {
    double s = 0.0;
    for (std::size_t i = 0; i < t.size(); ++i) s += rows[k][i] * y[i];
    current.d[k] = s;
  }
  current.samples = static_cast<int>(t.size());
  // Degraded: samples are missing inside the window, or at its start (the window opens inside
  // a gap: its first sample is late and far from the one before it).
  bool leading_gap = false;
  if (covered && t.size() < size_) {
    const double before = FromNewest(static_cast<int>(t.size())).t - newest;
    leading_gap = t.front() + window_s > 0.5 * config_.ts_s &&
                  t.front() - before > 1.5 * config_.ts_s;
  }
  const bool degraded = !covered || max_gap > 1.5 * config_.ts_s || leading_gap;
  current.status = degraded ? EstimateStatus::kDegraded : EstimateStatus::kReady;
  current.why = NotReady::kNone;
  if (degraded) ++degraded_estimates;
}

const Estimate& StreamingEstimator::Current() {
  if (current_valid_) return current_;
  current_.order = config_.order;
  if (size_ == 0) {
    current_.status = EstimateStatus::kNotReady;
    current_.why = NotReady::kFilling;
    current_.samples = 0;
  } else {
    current_.newest_t_s = last_t_;
    current_.t_s = last_t_ + eval_from_newest_s_;
    if (moments_valid_) {
      ComputeUniform();
    } else {
      ComputeNonUniform();
    }
    if (current_.status == EstimateStatus::kNotReady) {
      current_.d.fill(std::numeric_limits<double>::quiet_NaN());
    } else {
      warm_ = true;
    }
  }
  current_valid_ = true;
  return current_;
}

const Estimate& StreamingEstimator::Update(double t_s, double y, Refusal* refusal) {
  const Refusal r = Push(t_s, y);
  if (refusal != nullptr) *refusal = r;
  return Current();
}

void StreamingEstimator::PushMany(std::span<const double> t_s, std::span<const double> y,
                                  const PushManyOutput& out) {
  if (t_s.size() != y.size()) {
    throw std::invalid_argument("PushMany: " + std::to_string(t_s.size()) + " times and " +
                                std::to_string(y.size()) + " values");
  }
  if (!(0 <= out.first && out.first <= out.last && out.last <= config_.order)) {
    throw std::invalid_argument("PushMany: derivatives " + std::to_string(out.first) + ".." +
                                std::to_string(out.last) + " are not within 0.." +
                                std::to_string(config_.order));
  }
  switch (config_.order) {
    case 0: PushManyOfOrder<0>(t_s.data(), y.data(), t_s.size(), out); break;
    case 1: PushManyOfOrder<1>(t_s.data(), y.data(), t_s.size(), out); break;
    case 2: PushManyOfOrder<2>(t_s.data(), y.data(), t_s.size(), out); break;
    case 3: PushManyOfOrder<3>(t_s.data(), y.data(), t_s.size(), out); break;
    case 4: PushManyOfOrder<4>(t_s.data(), y.data(), t_s.size(), out); break;
    case 5: PushManyOfOrder<5>(t_s.data(), y.data(), t_s.size(), out); break;
    default: PushManyOfOrder<6>(t_s.data(), y.data(), t_s.size(), out); break;
  }
}

template <int M>
void StreamingEstimator::PushManyOfOrder(const double* t_s, const double* y, std::size_t count,
                                         const PushManyOutput& out) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  const int first = out.first, last = out.last;
  auto write = [&](std::size_t i, const double* d, double t_eval, Refusal r, EstimateStatus st) {
    if (out.d != nullptr) {
      double* row = out.d + i * out.stride;
      for (int k = first; k <= last; ++k) row[k - first] = d == nullptr ? kNaN : d[k];
    }
    if (out.t_eval != nullptr) out.t_eval[i] = t_eval;
    if (out.refusal != nullptr) out.refusal[i] = r;
    if (out.status != nullptr) out.status[i] = st;
  };
  std::size_t i = 0;
  while (i < count) {
    // The steady state, as Push then Current compute it, with the moments and the newest time
    // in locals (a store into ring_ could otherwise alias them, forcing a reload per sample).
    // It holds while the moments are valid, the sample is finite and Ts apart within the
    // tolerance (so newer: the tolerance is below Ts/2), and the ring need not grow.
    if (moments_valid_ && uniform_run_ >= window_ && size_ > 0) {
      std::array<double, M + 1> mu;
      std::copy_n(mu_.begin(), M + 1, mu.begin());
      double newest = last_t_;
      const std::size_t start = i;
      while (i < count && std::isfinite(y[i]) &&
             std::abs((t_s[i] - newest) - config_.ts_s) <= tolerance_s_ &&
             !(size_ == ring_.size() && ring_.size() < max_ring_ &&
               !CoversWindow(size_ - 1, t_s[i]))) {
        newest = t_s[i];
        ring_[head_] = {newest, y[i]};
        head_ = (head_ + 1) & mask_;
        if (size_ <= mask_) ++size_;
        ++uniform_run_;
        if (++since_resync_ >= interval_) {
          // Resync, inline: the exact moments of the window that ends at this sample.
          abs_index_ = 0;
          origin_ = 0.5 * interval_ - 0.5 * config_.n;
          y_ref_ = y[i];
          mu.fill(0.0);
          for (int k = 0; k < window_; ++k) {
            const double u = (static_cast<double>(-k) - origin_) * inv_scale_;
            SlideMoments<M>(mu.data(), FromNewest(k).y - y_ref_, u, 0.0, 0.0);
          }
          since_resync_ = 0;
        } else {
          ++abs_index_;
          const double u_new = (static_cast<double>(abs_index_) - origin_) * inv_scale_;
          const double u_old = u_new - window_ * inv_scale_;
          const double y_old = ring_[(head_ - 1 - static_cast<std::size_t>(window_)) & mask_].y;
          SlideMoments<M>(mu.data(), y[i] - y_ref_, u_new, y_old - y_ref_, u_old);
        }
        const double delta =
            (static_cast<double>(abs_index_) - 0.5 * config_.n - origin_) / scale_;
        std::array<double, kM1> d;
        if (first == last) {
          d[first] = CombineMomentsRow<M>(a_.data(), mu.data(), delta, first);
        } else {
          CombineMoments<M>(a_.data(), mu.data(), delta, d.data());
        }
        if (first == 0) d[0] += y_ref_;  // d[0] is not computed (nor read) otherwise
        write(i, d.data(), newest + eval_from_newest_s_, Refusal::kNone, EstimateStatus::kReady);
        ++i;
      }
      std::copy_n(mu.begin(), M + 1, mu_.begin());
      if (i > start) {
        counters_.accepted += i - start;
        last_t_ = newest;
        warm_ = true;
        current_valid_ = false;
      }
      if (i == count) break;
    }
    const Refusal r = Push(t_s[i], y[i]);
    const Estimate& e = Current();
    const bool ok = r == Refusal::kNone && e.ready();
    write(i, ok ? e.d.data() : nullptr, ok ? e.t_s : kNaN, r, e.status);
    ++i;
  }
}

BatchResult EstimateBatch(std::span<const double> t_s, std::span<const double> y,
                          const StreamConfig& config, int deriv, BatchMode mode,
                          bool all_derivatives) {
  if (t_s.size() != y.size()) {
    throw std::invalid_argument("batch: " + std::to_string(t_s.size()) + " timestamps but " +
                                std::to_string(y.size()) + " values");
  }
  ValidateDerivOrder(deriv, config.order);
  StreamConfig cfg = config;
  int lead = 0;  // samples the window reaches past the instant it is stamped at
  if (mode == BatchMode::kOffline) {
    // Section IV: offline, the delay is removed by evaluating the fit in the middle of a
    // window that reaches ⌈n/2⌉ samples past the instant (for M = j the delay is then zero).
    lead = (config.n + 1) / 2;
    cfg.at = EvalPoint::At((config.n - lead) * config.ts_s);
  }
  StreamingEstimator stream(cfg);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::size_t count = t_s.size();
  BatchResult out;
  out.t_s.assign(t_s.begin(), t_s.end());
  out.value.assign(count, nan);
  out.status.assign(count, EstimateStatus::kNotReady);
  out.why.assign(count, NotReady::kNone);
  out.order = config.order;
  const std::size_t width = static_cast<std::size_t>(config.order) + 1;
  if (all_derivatives) out.all.assign(count * width, nan);
  auto put = [&](std::size_t k, const Estimate& e) {
    if (!e.ready()) {
      out.why[k] = e.why;
      return;
    }
    out.t_s[k] = e.t_s;
    out.value[k] = e.d[deriv];
    out.status[k] = e.status;
    out.why[k] = NotReady::kNone;
    if (all_derivatives) std::copy_n(e.d.begin(), width, out.all.begin() + k * width);
  };
  if (mode == BatchMode::kCausal) {
    for (std::size_t k = 0; k < count; ++k) {
      if (stream.Push(t_s[k], y[k]) != Refusal::kNone) continue;
      put(k, stream.Current());
    }
    return out;
  }
  // Offline: the estimate made when sample k arrives is centred on the accepted sample `lead`
  // places earlier; a ring of the last lead+1 accepted indices finds it. The last `lead`
  // accepted samples have no window centred on them.
  std::vector<std::size_t> recent(static_cast<std::size_t>(lead) + 1);
  std::size_t accepted = 0;
  for (std::size_t k = 0; k < count; ++k) {
    if (stream.Push(t_s[k], y[k]) != Refusal::kNone) continue;
    out.why[k] = NotReady::kPastTheEnd;
    recent[accepted % recent.size()] = k;
    ++accepted;
    if (accepted <= static_cast<std::size_t>(lead)) continue;
    put(recent[(accepted - 1 - lead) % recent.size()], stream.Current());
  }
  return out;
}

std::vector<double> FilterUniform(const Design& design, std::span<const double> y) {
  const auto& h = design.weights();
  const std::size_t taps = h.size();
  std::vector<double> out(y.size(), std::numeric_limits<double>::quiet_NaN());
  if (y.size() < taps) return out;
  const Eigen::Map<const Eigen::VectorXd> w(h.data(), static_cast<Eigen::Index>(taps));
  for (std::size_t k = taps - 1; k < y.size(); ++k) {
    const Eigen::Map<const Eigen::VectorXd> seg(y.data() + k + 1 - taps,
                                                 static_cast<Eigen::Index>(taps));
    out[k] = w.dot(seg);
  }
  return out;
}

}  // namespace derivlab::estimator
