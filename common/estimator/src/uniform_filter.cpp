#include "derivlab/estimator/uniform_filter.h"

#include <Eigen/Dense>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>

namespace derivlab::estimator {
namespace {

// Four doubles in one vector register (AVX) or two (SSE2): GCC's vector extension, so the
// arithmetic is the same lane by lane, in the same order, whichever instructions carry it.
typedef double V4 __attribute__((vector_size(32)));
typedef double V4u __attribute__((vector_size(32), aligned(8)));  // unaligned loads

[[gnu::always_inline]] inline V4 Load(const double* p) { return *reinterpret_cast<const V4u*>(p); }
[[gnu::always_inline]] inline V4 Broadcast(double x) { return V4{x, x, x, x}; }

// out[k] = Σ_{i=0..n} h_i·y[k−n+i] for k = n..count−1, the sum from 0.0 in the order of i
// (Design::Apply's order), A·4 outputs at a time.
template <int A>
[[gnu::always_inline]] inline void DirectKernel(const double* h, int taps, const double* y,
                                                std::size_t count, double* out) {
  const std::size_t n = static_cast<std::size_t>(taps) - 1;
  std::size_t k = n;
  for (; k + 4 * A <= count; k += 4 * A) {
    V4 acc[A];
    for (int a = 0; a < A; ++a) acc[a] = Broadcast(0.0);
    const double* base = y + (k - n);
    for (int i = 0; i < taps; ++i) {
      const V4 w = Broadcast(h[i]);
      #pragma GCC unroll 8
      for (int a = 0; a < A; ++a) acc[a] += w * Load(base + i + 4 * a);
    }
    std::memcpy(out + k, acc, sizeof(acc));
  }
  for (; k < count; ++k) {
    const double* base = y + (k - n);
    double acc = 0.0;
    for (int i = 0; i < taps; ++i) acc += h[i] * base[i];
    out[k] = acc;
  }
}

// Moments of blocks of `block` windows (UniformFilter's comment), L doubles per table entry.
template <int L>
[[gnu::always_inline]] inline void MomentsKernel(const double* powers, const double* coeffs,
                                                 int taps, int block, bool add_ref,
                                                 const double* y, std::size_t count,
                                                 double* out) {
  constexpr int kV = L / 4;
  const std::size_t n = static_cast<std::size_t>(taps) - 1;
  auto u = [powers](std::size_t e) { return Load(powers + 4 * e); };
  auto c = [coeffs](std::size_t e) { return Load(coeffs + 4 * e); };
  for (std::size_t k0 = n; k0 < count; k0 += static_cast<std::size_t>(block)) {
    const double* s = y + (k0 - n);  // sample 0 of the block
    const double y_ref = y[k0];
    V4 mu[kV];
    for (int v = 0; v < kV; ++v) mu[v] = Broadcast(0.0);
    for (std::size_t i = 0; i <= n; ++i) {
      const V4 dy = Broadcast(s[i] - y_ref);
      for (int v = 0; v < kV; ++v) mu[v] += dy * u(i * kV + v);
    }
    const double ref = add_ref ? y_ref : 0.0;
    const std::size_t end = std::min(count - k0, static_cast<std::size_t>(block));
    for (std::size_t p = 0;;) {
      V4 dot = c(p * kV) * mu[0];
      for (int v = 1; v < kV; ++v) dot += c(p * kV + v) * mu[v];
      out[k0 + p] = ((dot[0] + dot[1]) + (dot[2] + dot[3])) + ref;
      if (++p == end) break;
      // Slide: the window of output p takes sample n+p and drops sample p−1.
      const V4 dn = Broadcast(s[n + p] - y_ref);
      const V4 dp = Broadcast(s[p - 1] - y_ref);
      for (int v = 0; v < kV; ++v) mu[v] += dn * u((n + p) * kV + v) - dp * u((p - 1) * kV + v);
    }
  }
}

[[gnu::target("avx2")]] void DirectAvx2(const double* h, int taps, const double* y,
                                        std::size_t count, double* out) {
  DirectKernel<8>(h, taps, y, count, out);
}
void DirectBase(const double* h, int taps, const double* y, std::size_t count, double* out) {
  DirectKernel<4>(h, taps, y, count, out);
}
template <int L>
[[gnu::target("avx2")]] void MomentsAvx2(const double* powers, const double* coeffs, int taps,
                                         int block, bool add_ref, const double* y,
                                         std::size_t count, double* out) {
  MomentsKernel<L>(powers, coeffs, taps, block, add_ref, y, count, out);
}
template <int L>
void MomentsBase(const double* powers, const double* coeffs, int taps, int block, bool add_ref,
                 const double* y, std::size_t count, double* out) {
  MomentsKernel<L>(powers, coeffs, taps, block, add_ref, y, count, out);
}

bool HasAvx2() {
  static const bool has = __builtin_cpu_supports("avx2");
  return has;
}

double Binomial(int n, int k) {
  double b = 1.0;
  for (int i = 1; i <= k; ++i) b = b * (n - k + i) / i;
  return std::round(b);
}

}  // namespace

const char* ToString(FirMethod m) { return m == FirMethod::kDirect ? "direct" : "moments"; }

FirMethod ChooseFirMethod(int taps, int order) {
  // Measured crossover (derivlab_bench BM_Uniform, AVX2): the direct FIR costs about
  // 0.06 ns per tap and sample, the moments 2.5 ns per sample for M ≤ 3 (one vector of four
  // moments) and about twice that for M ≥ 4 (two): equal near 40 and 64 taps.
  return taps <= (order <= 3 ? 40 : 64) ? FirMethod::kDirect : FirMethod::kMoments;
}

UniformFilter::UniformFilter(const Design& design, std::optional<FirMethod> method)
    : method_(method.value_or(ChooseFirMethod(design.spec().n + 1, design.spec().order))),
      deriv_(design.spec().deriv),
      weights_(design.weights()) {
  const int n = design.spec().n;
  const int m = design.spec().order;
  if (n == 0) method_ = FirMethod::kDirect;  // one sample: nothing slides
  if (method_ == FirMethod::kDirect) return;
  lanes_ = m <= 3 ? 4 : 8;
  const int taps = n + 1;
  block_ = taps;  // |u| ≤ 1 over a block of about two windows keeps the projection well conditioned
  // The weights are a polynomial of degree M in the window position: h_i = Σ_r a_r v_i^r with
  // v = (i − n/2)/(n/2) ∈ [−1, 1] (least squares on exact data, so to rounding).
  const double half = 0.5 * n;
  Eigen::MatrixXd p(taps, m + 1);
  for (int i = 0; i < taps; ++i) {
    const double v = (i - half) / half;
    double pw = 1.0;
    for (int r = 0; r <= m; ++r) {
      p(i, r) = pw;
      pw *= v;
    }
  }
  const Eigen::Map<const Eigen::VectorXd> h(weights_.data(), taps);
  const Eigen::VectorXd a = p.householderQr().solve(h);
  // Block samples s = 0..n+B−1 at u = (s − o)/o, o = (n+B−1)/2; the window of output p holds
  // samples p..p+n, where v = α·u + β_p with α = o/(n/2), β_p = (o − p − n/2)/(n/2), so
  // h(v) = Σ_q c_q(p)·u^q with c_q(p) = α^q·Σ_{r≥q} a_r·C(r,q)·β_p^{r−q}.
  const double o = 0.5 * (n + block_ - 1);
  powers_.assign(static_cast<std::size_t>(n + block_) * lanes_, 0.0);
  for (int s = 0; s < n + block_; ++s) {
    const double u = (s - o) / o;
    double pw = 1.0;
    for (int q = 0; q <= m; ++q) {
      powers_[static_cast<std::size_t>(s) * lanes_ + q] = pw;
      pw *= u;
    }
  }
  coeffs_.assign(static_cast<std::size_t>(block_) * lanes_, 0.0);
  const long double alpha = static_cast<long double>(o) / half;
  for (int pos = 0; pos < block_; ++pos) {
    const long double beta = (static_cast<long double>(o) - pos - half) / half;
    for (int q = 0; q <= m; ++q) {
      long double sum = 0.0L, bp = 1.0L;
      for (int r = q; r <= m; ++r) {
        sum += static_cast<long double>(a[r]) * Binomial(r, q) * bp;
        bp *= beta;
      }
      coeffs_[static_cast<std::size_t>(pos) * lanes_ + q] =
          static_cast<double>(sum * std::pow(alpha, static_cast<long double>(q)));
    }
  }
}

void UniformFilter::Apply(std::span<const double> y, std::span<double> out) const {
  if (y.size() != out.size()) {
    throw std::invalid_argument("UniformFilter: " + std::to_string(y.size()) + " samples but " +
                                std::to_string(out.size()) + " outputs");
  }
  const std::size_t taps = weights_.size();
  const std::size_t count = y.size();
  std::fill_n(out.begin(), std::min(count, taps - 1), std::numeric_limits<double>::quiet_NaN());
  if (count < taps) return;
  const bool avx2 = HasAvx2();
  const int t = static_cast<int>(taps);
  if (method_ == FirMethod::kDirect) {
    (avx2 ? DirectAvx2 : DirectBase)(weights_.data(), t, y.data(), count, out.data());
    return;
  }
  const bool add_ref = deriv_ == 0;  // Σh = 1 for j = 0, 0 otherwise
  if (lanes_ == 4) {
    (avx2 ? MomentsAvx2<4> : MomentsBase<4>)(powers_.data(), coeffs_.data(), t, block_, add_ref,
                                              y.data(), count, out.data());
  } else {
    (avx2 ? MomentsAvx2<8> : MomentsBase<8>)(powers_.data(), coeffs_.data(), t, block_, add_ref,
                                              y.data(), count, out.data());
  }
}

std::vector<double> UniformFilter::Apply(std::span<const double> y) const {
  std::vector<double> out(y.size());
  Apply(y, out);
  return out;
}

}  // namespace derivlab::estimator
