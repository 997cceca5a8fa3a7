#include "derivlab/estimator/butterworth.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include "derivlab/text/number.h"

namespace derivlab::estimator {
namespace {

constexpr double kUniformTolerance = 1e-6;  // of Ts, as StreamConfig's default

double Binomial(int n, int k) {
  double b = 1.0;
  for (int i = 1; i <= k; ++i) b = b * (n - k + i) / i;
  return std::round(b);
}

}  // namespace

std::vector<SecondOrderSection> ButterworthSections(int order, double cutoff_hz, double ts_s) {
  // The same checks as DifferentiatorSpec::Validate, for a direct call.
  DifferentiatorSpec check;
  check.family = Family::kButterworth;
  check.deriv = 0;
  check.ts_s = ts_s;
  check.filter_order = order;
  check.cutoff_hz = cutoff_hz;
  check.Validate();

  using C = std::complex<double>;
  const int n = order;
  const double wn = 2.0 * cutoff_hz * ts_s;                         // relative to Nyquist
  const double warped = 4.0 * std::tan(std::numbers::pi * wn / 2.0);  // prewarped, fs = 2
  // Digital poles of the upper half plane (one of each conjugate pair) and the real pole.
  std::vector<C> pairs;
  std::optional<double> real_pole;
  for (int m = -n + 1; m <= n - 1; m += 2) {
    const C p = -std::exp(C(0.0, std::numbers::pi * m / (2.0 * n))) * warped;
    const C z = (4.0 + p) / (4.0 - p);  // bilinear transform, fs2 = 2·fs = 4
    if (m == 0) {
      real_pole = z.real();
    } else if (z.imag() > 0.0) {
      pairs.push_back(z);
    }
  }
  std::sort(pairs.begin(), pairs.end(),
            [](const C& a, const C& b) { return std::abs(a) < std::abs(b); });
  std::vector<SecondOrderSection> sos;
  if (real_pole) {
    SecondOrderSection s;
    s.a1 = -*real_pole;
    s.a2 = 0.0;
    if (n == 1) {
      s.b0 = 1.0, s.b1 = 1.0, s.b2 = 0.0;
    } else {
      s.b0 = 1.0, s.b1 = 2.0, s.b2 = 1.0;
    }
    sos.push_back(s);
  }
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    SecondOrderSection s;
    s.a1 = -2.0 * pairs[i].real();
    s.a2 = std::norm(pairs[i]);
    const bool single_zero = real_pole && i + 1 == pairs.size();
    s.b0 = 1.0, s.b1 = single_zero ? 1.0 : 2.0, s.b2 = single_zero ? 0.0 : 1.0;
    sos.push_back(s);
  }
  // The whole gain in the first section: DC gain 1.
  double dc = 1.0;
  for (const auto& s : sos) dc *= s.DcGain();
  sos.front().b0 /= dc;
  sos.front().b1 /= dc;
  sos.front().b2 /= dc;
  return sos;
}

ButterworthDifferentiator::ButterworthDifferentiator(const DifferentiatorSpec& spec)
    : spec_(CheckedFor(Family::kButterworth, spec)),
      sections_(ButterworthSections(spec_.filter_order, spec_.cutoff_hz, spec_.ts_s)),
      states_(sections_.size()) {}

double ButterworthDifferentiator::Filter(double x) {
  for (std::size_t i = 0; i < sections_.size(); ++i) {
    const SecondOrderSection& s = sections_[i];
    State& z = states_[i];
    const double y = s.b0 * x + z.z1;  // transposed direct form II
    z.z1 = s.b1 * x - s.a1 * y + z.z2;
    z.z2 = s.b2 * x - s.a2 * y;
    x = y;
  }
  return x;
}

void ButterworthDifferentiator::SteadyState(double x) {
  for (std::size_t i = 0; i < sections_.size(); ++i) {
    const SecondOrderSection& s = sections_[i];
    const double y = s.DcGain() * x;
    states_[i].z2 = s.b2 * x - s.a2 * y;
    states_[i].z1 = s.b1 * x - s.a1 * y + states_[i].z2;
    x = y;
  }
}

Refusal ButterworthDifferentiator::Push(double t_s, double y) {
  const bool any = accepted_ > 0;
  const Refusal refusal = CheckSample(t_s, y, any ? std::optional(t_[0]) : std::nullopt);
  if (CountRefusal(refusal, counters_)) return refusal;
  if (!any) {
    SteadyState(y);
  } else if (t_s - t_[0] > 1.5 * spec_.ts_s) {
    ++counters_.gaps;
    gap_seen_ = true;
    since_gap_ = 0;
  }
  const double f = Filter(y);
  for (int k = kMaxOrder; k > 0; --k) {
    f_[k] = f_[k - 1];
    t_[k] = t_[k - 1];
  }
  f_[0] = f;
  t_[0] = t_s;
  ++accepted_;
  ++since_gap_;
  ++counters_.accepted;
  current_valid_ = false;
  return Refusal::kNone;
}

const Estimate& ButterworthDifferentiator::Current() {
  if (current_valid_) return current_;
  const int j = spec_.deriv;
  current_.order = j;
  current_.t_s = t_[0];
  current_.newest_t_s = t_[0];
  current_.samples = static_cast<int>(std::min<std::uint64_t>(accepted_, j + 1));
  current_.d.fill(std::numeric_limits<double>::quiet_NaN());
  const std::uint64_t need = static_cast<std::uint64_t>(spec_.filter_order + j);
  if (accepted_ < need) {
    current_.status = EstimateStatus::kNotReady;
    current_valid_ = true;
    return current_;
  }
  const double ts = spec_.ts_s;
  bool uniform = true;
  for (int k = 0; k < j; ++k) {
    uniform = uniform && std::abs(t_[k] - t_[k + 1] - ts) <= kUniformTolerance * ts;
  }
  // dd[i] holds the current order's difference ending at sample i (0 newest).
  std::array<double, kMaxOrder + 1> dd = f_;
  current_.d[0] = f_[0];
  double factorial = 1.0;
  for (int k = 1; k <= j; ++k) {
    factorial *= k;
    for (int i = 0; i + k <= j; ++i) {
      // Uniform: ∇^k f / Ts^k built as (∇^{k−1}/Ts^{k−1} differences)/Ts; otherwise the divided
      // difference f[t_i, ..., t_{i+k}] on the actual times.
      const double span = uniform ? ts : (t_[i] - t_[i + k]);
      dd[i] = (dd[i] - dd[i + 1]) / span;
    }
    current_.d[k] = uniform ? dd[0] : factorial * dd[0];
  }
  const bool degraded = gap_seen_ && since_gap_ < need;
  current_.status = degraded ? EstimateStatus::kDegraded : EstimateStatus::kReady;
  if (degraded) ++counters_.degraded_estimates;
  current_valid_ = true;
  return current_;
}

void ButterworthDifferentiator::Reconfigure(const DifferentiatorSpec& spec) {
  CheckedFor(Family::kButterworth, spec);
  auto sections = ButterworthSections(spec.filter_order, spec.cutoff_hz, spec.ts_s);
  spec_ = spec;
  sections_ = std::move(sections);
  states_.assign(sections_.size(), State{});
  if (accepted_ > 0) SteadyState(f_[0]);
  ++counters_.reconfigurations;
  current_valid_ = false;
}

void ButterworthDifferentiator::Reset() {
  states_.assign(sections_.size(), State{});
  f_.fill(0.0);
  t_.fill(0.0);
  accepted_ = 0;
  since_gap_ = 0;
  gap_seen_ = false;
  current_ = Estimate{};
  current_valid_ = false;
}

std::optional<std::vector<double>> ButterworthDifferentiator::ImpulseResponse(int max_taps) const {
  ButterworthDifferentiator probe(spec_);  // zero state
  const int j = spec_.deriv;
  std::vector<double> coeff(j + 1);
  for (int m = 0; m <= j; ++m) {
    coeff[m] = ((m % 2) ? -1.0 : 1.0) * Binomial(j, m) / std::pow(spec_.ts_s, j);
  }
  std::vector<double> g, h;
  double peak = 0.0;
  int quiet = 0;  // consecutive taps whose weighted output and states are below 1e-12 of the peak
  for (int k = 0; k < max_taps; ++k) {
    const double gk = probe.Filter(k == 0 ? 1.0 : 0.0);
    g.push_back(gk);
    double hk = 0.0;
    for (int m = 0; m <= j && m <= k; ++m) hk += coeff[m] * g[k - m];
    h.push_back(hk);
    peak = std::max(peak, std::abs(gk));
    double state = std::abs(gk);
    for (const State& z : probe.states_) state = std::max({state, std::abs(z.z1), std::abs(z.z2)});
    // Weighted by k^{j+1}: the tail must not matter to the moments up to order j+1.
    const double weight = std::pow(std::max(1.0, static_cast<double>(k)), j + 1);
    quiet = state * weight < 1e-12 * peak ? quiet + 1 : 0;
    if (quiet > j) break;  // the differences of the last j+1 taps have decayed too
  }
  return h;
}

std::unique_ptr<Differentiator> MakeButterworth(const DifferentiatorSpec& spec) {
  return std::make_unique<ButterworthDifferentiator>(spec);
}

}  // namespace derivlab::estimator
