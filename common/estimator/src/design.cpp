#include "derivlab/estimator/design.h"

#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <Eigen/QR>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "derivlab/text/number.h"

namespace derivlab::estimator {
namespace {

std::string Num(double v) { return text::Num(v, 12); }

[[noreturn]] void Refuse(const std::string& what) { throw std::invalid_argument(what); }

/// k!/(k-j)!: the j-th derivative factor of t^k.
double FallingFactorial(int k, int j) {
  double f = 1.0;
  for (int i = 0; i < j; ++i) f *= k - i;
  return f;
}

double Binomial(int n, int k) {
  if (k < 0 || k > n) return 0.0;
  double b = 1.0;
  for (int i = 1; i <= k; ++i) b = b * (n - k + i) / i;
  return std::round(b);
}

/// Centre and half-span of the sample times: u = (t − centre)/half maps them onto [−1, 1].
struct Scaling {
  double centre;
  double half;
};

Scaling ScaleFor(std::span<const double> t) {
  const double half = 0.5 * (t.back() - t.front());
  return {0.5 * (t.front() + t.back()), half > 0.0 ? half : 1.0};
}

void CheckTimes(std::span<const double> times_s, int order, int max_deriv, double eval_time_s) {
  ValidateDerivOrder(max_deriv, order);
  if (times_s.size() < static_cast<std::size_t>(order) + 1) {
    Refuse("a fit of order " + std::to_string(order) + " needs at least " +
           std::to_string(order + 1) + " samples, got " + std::to_string(times_s.size()));
  }
  if (!std::isfinite(eval_time_s)) Refuse("evaluation time " + Num(eval_time_s) + " is not finite");
  for (std::size_t i = 0; i < times_s.size(); ++i) {
    if (!std::isfinite(times_s[i])) Refuse("sample time " + Num(times_s[i]) + " is not finite");
    if (i > 0 && !(times_s[i] > times_s[i - 1])) {
      Refuse("sample times must increase strictly: " + Num(times_s[i - 1]) + " then " +
             Num(times_s[i]));
    }
  }
}

/// Row vector e with e_l = d^k/dt^k (u^l) at u_e, in the scaled basis (chain rule 1/half^k).
Eigen::VectorXd DerivativeFunctional(int order, int k, double u_e, double half) {
  Eigen::VectorXd e = Eigen::VectorXd::Zero(order + 1);
  const double chain = std::pow(half, -k);
  for (int l = k; l <= order; ++l) e[l] = FallingFactorial(l, k) * std::pow(u_e, l - k) * chain;
  return e;
}

Eigen::MatrixXd ScaledVandermonde(std::span<const double> t, int order, const Scaling& sc) {
  const auto rows = static_cast<Eigen::Index>(t.size());
  Eigen::MatrixXd p(rows, order + 1);
  for (Eigen::Index i = 0; i < rows; ++i) {
    const double u = (t[i] - sc.centre) / sc.half;
    double pw = 1.0;
    for (int l = 0; l <= order; ++l) {
      p(i, l) = pw;
      pw *= u;
    }
  }
  return p;
}

}  // namespace

double EvalPoint::OffsetIn(double window_s) const {
  switch (kind) {
    case Kind::kEnd: return window_s;
    case Kind::kCenter: return 0.5 * window_s;
    case Kind::kTime: return offset_s;
  }
  return window_s;
}

std::string EvalPoint::ToString() const {
  switch (kind) {
    case Kind::kEnd: return "end";
    case Kind::kCenter: return "center";
    case Kind::kTime: return Num(offset_s);
  }
  return "end";
}

void ValidateDerivOrder(int deriv, int order) {
  const std::string max = std::to_string(kMaxOrder);
  if (deriv < 0) throw DesignError("deriv", std::to_string(deriv), "is negative");
  if (deriv > kMaxOrder) {
    throw DesignError("deriv", std::to_string(deriv), "is above the supported maximum " + max);
  }
  if (order < deriv) {
    throw DesignError("order", std::to_string(order), "is below", "deriv", std::to_string(deriv));
  }
  if (order > kMaxOrder) {
    throw DesignError("order", std::to_string(order), "is above the supported maximum " + max);
  }
}

void EvalPoint::CheckIn(double window_s) const {
  if (kind != Kind::kTime) return;
  const double t = window_s;
  if (!std::isfinite(offset_s) || offset_s < -1e-12 * t || offset_s > t * (1 + 1e-12)) {
    throw DesignError("at", Num(offset_s), "is outside the window [0, " + Num(t) + "] s");
  }
}

EvalPoint EvalPoint::Parse(const std::string& text) {
  if (text == "end" || text == "newest") return End();
  if (text == "center" || text == "centre") return Center();
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size() || !std::isfinite(v)) {
    throw DesignError("at", text, "is not end, center or a number of seconds");
  }
  return At(v);
}

EvalPoint EvalPoint::Parse(const std::string& text, double window_s) {
  const EvalPoint at = Parse(text);
  at.CheckIn(window_s);
  return at;
}

void DesignSpec::Validate() const {
  ValidateDerivOrder(deriv, order);
  if (!std::isfinite(ts_s) || ts_s <= 0.0) throw DesignError("ts_s", Num(ts_s), "is not positive");
  if (n < order) {
    throw DesignError("n", std::to_string(n),
                      "gives " + std::to_string(n + 1) + " samples, fewer than the " +
                          std::to_string(order + 1) + " an order-" + std::to_string(order) +
                          " fit needs");
  }
  at.CheckIn(window_s());
}

int DesignSpec::SamplesForWindow(double window_s, double ts_s) {
  if (!std::isfinite(ts_s) || ts_s <= 0.0) throw DesignError("ts_s", Num(ts_s), "is not positive");
  if (!std::isfinite(window_s) || window_s <= 0.0) {
    throw DesignError("window_s", Num(window_s), "is not positive");
  }
  const double ratio = window_s / ts_s;
  const double n = std::round(ratio);
  if (std::abs(ratio - n) > 1e-9 * std::max(1.0, ratio) || n < 1) {
    throw DesignError("window_s", Num(window_s),
                      "is not a whole number of sampling intervals of " + Num(ts_s) + " s (" +
                          Num(ratio) + ")");
  }
  if (n > 1e7) throw DesignError("window_s", Num(window_s), "is more than 10^7 samples");
  return static_cast<int>(n);
}

std::vector<std::vector<double>> FitWeights(std::span<const double> times_s, int order,
                                            int max_deriv, double eval_time_s,
                                            std::span<const double> sample_weights) {
  CheckTimes(times_s, order, max_deriv, eval_time_s);
  const bool weighted = !sample_weights.empty();
  if (weighted && sample_weights.size() != times_s.size()) {
    Refuse(std::to_string(sample_weights.size()) + " sample weights for " +
           std::to_string(times_s.size()) + " samples");
  }
  Eigen::VectorXd root_w;
  if (weighted) {
    root_w.resize(static_cast<Eigen::Index>(times_s.size()));
    for (std::size_t i = 0; i < sample_weights.size(); ++i) {
      const double w = sample_weights[i];
      if (!std::isfinite(w) || w <= 0.0) Refuse("sample weight " + Num(w) + " is not positive");
      root_w[static_cast<Eigen::Index>(i)] = std::sqrt(w);
    }
  }
  const Scaling sc = ScaleFor(times_s);
  Eigen::MatrixXd p = ScaledVandermonde(times_s, order, sc);
  if (weighted) p = root_w.asDiagonal() * p;
  // P = QR with Householder reflections; the weights of a linear functional e on the fitted
  // coefficients are h = P (PᵀP)⁻¹ e = Q R⁻ᵀ e, with no normal equations formed.
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(p);
  const auto m = order + 1;
  const Eigen::MatrixXd r = qr.matrixQR().topRows(m).triangularView<Eigen::Upper>();
  const Eigen::MatrixXd q = qr.householderQ() * Eigen::MatrixXd::Identity(p.rows(), m);
  const double u_e = (eval_time_s - sc.centre) / sc.half;
  std::vector<std::vector<double>> rows;
  rows.reserve(max_deriv + 1);
  for (int k = 0; k <= max_deriv; ++k) {
    const Eigen::VectorXd e = DerivativeFunctional(order, k, u_e, sc.half);
    const Eigen::VectorXd z = r.transpose().triangularView<Eigen::Lower>().solve(e);
    Eigen::VectorXd h = q * z;
    if (weighted) h = root_w.cwiseProduct(h);
    rows.emplace_back(h.data(), h.data() + h.size());
  }
  return rows;
}

double CrbGainAt(std::span<const double> times_s, int order, int deriv, double eval_time_s) {
  CheckTimes(times_s, order, deriv, eval_time_s);
  const Scaling sc = ScaleFor(times_s);
  // Fisher information of the polynomial coefficients for unit noise power, eq. (14):
  // I = VᵀV in the centred, scaled basis; the bound of eq. (16)-(17) is e ᵀ I⁻¹ e.
  // Sized at most kMaxOrder + 1 at compile time: no allocation per sample (a window of 10^6
  // samples spent most of its time in the allocator), the same sums as with VectorXd.
  using Phi = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxOrder + 1, 1>;
  using Fisher = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxOrder + 1, kMaxOrder + 1>;
  Fisher fisher = Fisher::Zero(order + 1, order + 1);
  Phi phi(order + 1);
  for (double t : times_s) {
    const double u = (t - sc.centre) / sc.half;
    double pw = 1.0;
    for (int l = 0; l <= order; ++l) {
      phi[l] = pw;
      pw *= u;
    }
    fisher.noalias() += phi * phi.transpose();
  }
  const Eigen::VectorXd e =
      DerivativeFunctional(order, deriv, (eval_time_s - sc.centre) / sc.half, sc.half);
  const Eigen::LDLT<Eigen::MatrixXd> ldlt{Eigen::MatrixXd(fisher)};
  return e.dot(ldlt.solve(e));
}

double HilbertInverseEntry(int m, int i, int j) {
  const int big_m = m - 1;  // the paper's M for H_{M+1}
  const double sign = ((i + j) % 2 == 0) ? 1.0 : -1.0;
  const double b = Binomial(i + j - 2, i - 1);
  // eq. (26)
  return sign * (i + j - 1) * Binomial(big_m + i, big_m + 1 - j) *
         Binomial(big_m + j, big_m + 1 - i) * b * b;
}

double ApproxGain(int n, double ts_s, int order, int deriv, double offset_s) {
  // eq. (27)-(29): (ṼᵀṼ)⁻¹ = n·Ts²·D⁻¹H⁻¹D⁻¹ with D = diag(T, T², …). For c of eq. (6) taken at
  // τ = offset_s, D⁻¹c = w / T^{j+1} with w_k = k!/(k−j)!·(τ/T)^{k−j}, so the gain is
  // Ts/T^{2j+1}·wᵀH⁻¹w, summed with the exact integer entries of H⁻¹.
  const double window = n * ts_s;
  const double s = offset_s / window;
  const int m = order + 1;
  std::vector<long double> w(m, 0.0L);
  for (int k = deriv; k <= order; ++k) {
    w[k] = FallingFactorial(k, deriv) * std::pow(static_cast<long double>(s), k - deriv);
  }
  long double quad = 0.0L;
  for (int a = 0; a < m; ++a) {
    for (int b = 0; b < m; ++b) {
      quad += w[a] * static_cast<long double>(HilbertInverseEntry(m, a + 1, b + 1)) * w[b];
    }
  }
  return static_cast<double>(quad * ts_s / std::pow(static_cast<long double>(window),
                                                    2 * deriv + 1));
}

Design::Design(const DesignSpec& spec) : spec_(spec) {
  spec_.Validate();
  const int n = spec_.n;
  const int j = spec_.deriv;
  const int m = spec_.order;
  std::vector<double> t(n + 1);
  for (int i = 0; i <= n; ++i) t[i] = i * spec_.ts_s;
  const double t_e = spec_.at.OffsetIn(spec_.window_s());
  all_weights_ = FitWeights(t, m, m, t_e);
  weights_ = all_weights_[j];

  long double sum_sq = 0.0L;
  for (double h : weights_) sum_sq += static_cast<long double>(h) * h;
  gain_exact_ = static_cast<double>(sum_sq);  // eq. (7) with C = σ²(VᵀV)⁻¹, eq. (14)
  gain_approx_ = ApproxGain(n, spec_.ts_s, m, j, t_e);
  crb_gain_ = CrbGainAt(t, m, j, t_e);

  // Section III: for x(t) = (t − t_e)^{j+1}/(j+1)!, x^(j)(t) = t − t_e, so the estimate h·x
  // equals x^(j)(t_e − τ) with τ = −h·x. The fit reproduces any polynomial of degree ≤ M, so
  // τ = 0 exactly for M ≥ j+1 (Theorem 1 gives T/2 for M = j at the newest sample).
  delay_s_ = (m >= j + 1) ? 0.0 : -Moment(j + 1);
  bias_per_unit_ = Moment(m + 1);
}

double Design::Moment(int m) const {
  if (m < 0) Refuse("moment order " + std::to_string(m) + " is negative");
  double fact = 1.0;
  for (int k = 2; k <= m; ++k) fact *= k;
  const double t_e = spec_.at.OffsetIn(spec_.window_s());
  long double sum = 0.0L;  // h · (t − t_e)^m/m!
  for (int i = 0; i <= spec_.n; ++i) {
    const long double dt = i * spec_.ts_s - t_e;
    sum += weights_[i] * std::pow(dt, m) / fact;
  }
  return static_cast<double>(sum);
}

double Design::PredictedStd(double sigma) const { return std::abs(sigma) * std::sqrt(gain_exact_); }

FrequencyResponse Design::Response(double freq_hz) const {
  if (!std::isfinite(freq_hz) || freq_hz < 0.0) {
    Refuse("frequency " + Num(freq_hz) + " Hz is negative or not finite");
  }
  const double omega = 2.0 * std::numbers::pi * freq_hz;
  const double t_e = spec_.at.OffsetIn(spec_.window_s());
  std::complex<double> h{0.0, 0.0};
  for (std::size_t i = 0; i < weights_.size(); ++i) {
    const double dt = i * spec_.ts_s - t_e;  // ≤ 0 at the newest sample
    h += weights_[i] * std::polar(1.0, omega * dt);
  }
  FrequencyResponse r;
  r.freq_hz = freq_hz;
  r.response = h;
  r.gain = std::abs(h);
  r.phase_rad = std::arg(h);
  r.ideal_gain = std::pow(omega, spec_.deriv);
  r.ideal_phase_rad = spec_.deriv * std::numbers::pi / 2.0;
  if (omega > 0.0) {
    // Lag behind (jω)^j, wrapped to (−π, π], per unit of ω.
    const double lag = std::remainder(r.ideal_phase_rad - r.phase_rad, 2.0 * std::numbers::pi);
    r.phase_delay_s = lag / omega;
  }
  return r;
}

double Design::Apply(std::span<const double> window) const {
  if (window.size() != weights_.size()) {
    Refuse("window of " + std::to_string(window.size()) + " samples given to a design of " +
           std::to_string(weights_.size()));
  }
  double acc = 0.0;
  for (std::size_t i = 0; i < window.size(); ++i) acc += weights_[i] * window[i];
  return acc;
}

}  // namespace derivlab::estimator
