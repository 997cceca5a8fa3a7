#include "derivlab/pendulum/diagnosis.h"

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "derivlab/estimator/design.h"

namespace derivlab::pendulum {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct MeanVar {
  double mean = 0.0, var = 0.0;
  int n = 0;
};
MeanVar Stats(const std::vector<double>& v) {
  MeanVar r;
  double s = 0.0;
  for (double x : v)
    if (std::isfinite(x)) {
      s += x;
      ++r.n;
    }
  if (r.n == 0) return r;
  r.mean = s / r.n;
  double q = 0.0;
  for (double x : v)
    if (std::isfinite(x)) q += (x - r.mean) * (x - r.mean);
  r.var = r.n > 1 ? q / (r.n - 1) : 0.0;
  return r;
}

double SumSq(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x * x;
  return s;
}

void Finish(ResidualStats& s, const DiagnosisConfig& c, bool use_var) {
  s.predicted_var = s.predicted_signal_var + s.predicted_noise_var;
  s.mean_threshold =
      c.mean_multiple * s.predicted_mean_std + c.mean_floor_fraction * std::sqrt(s.predicted_var);
  s.var_threshold = use_var ? c.var_multiple * s.predicted_var : 0.0;
}

}  // namespace

void DiagnosisConfig::Validate() const {
  auto bad = [](const char* f, double v, const char* why) {
    std::ostringstream s;
    s << "diagnosis: " << f << " " << v << " " << why;
    throw std::invalid_argument(s.str());
  };
  if (!(window_s > 0.0) || !std::isfinite(window_s)) bad("window_s", window_s, "must be > 0");
  if (order < 2) bad("order", order, "must be >= 2 (φ̂'' is needed)");
  if (!(ts_s > 0.0)) bad("ts_s", ts_s, "must be > 0");
  if (!(t_end_s > t_begin_s)) bad("t_end_s", t_end_s, "must be after t_begin_s");
  if (!(var_multiple > 1.0)) bad("var_multiple", var_multiple, "must be > 1");
  if (!(mean_multiple > 0.0)) bad("mean_multiple", mean_multiple, "must be > 0");
  if (!(mean_floor_fraction >= 0.0)) bad("mean_floor_fraction", mean_floor_fraction, "must be >= 0");
  if (!(max_missing_fraction >= 0.0 && max_missing_fraction < 1.0)) {
    bad("max_missing_fraction", max_missing_fraction, "must be in [0, 1)");
  }
  const int n = estimator::DesignSpec::SamplesForWindow(window_s, ts_s);
  if (n % 2 != 0) bad("window_s", window_s, "must be an even number of sampling intervals (T/2 shift)");
}

SideStepDiagnosis::SideStepDiagnosis(const PendulumParams& params, const Trajectory& side,
                                     const SensorSpec& sensors, const DiagnosisConfig& config)
    : params_(params), side_(side), sensors_(sensors), config_(config) {
  params_.Validate();
  sensors_.Validate();
  config_.Validate();
  const double ts = config_.ts_s;
  const int n = estimator::DesignSpec::SamplesForWindow(config_.window_s, ts);
  half_ = n / 2;
  count_ = std::lround((config_.t_end_s - config_.t_begin_s) / ts) + 1;
  decision_time_s_ = config_.t_end_s + half_ * ts;
  slots_.assign(static_cast<std::size_t>(count_ + half_), Slot{});
  if (config_.t_begin_s - n * ts < side_.t0_s() - 1.0 || decision_time_s_ > side_.end_s() + 1e-9) {
    throw std::invalid_argument("diagnosis: the interval [t_begin − T, t_end + T/2] is not covered by "
                                "the side-step trajectory");
  }
  const estimator::Design d1(estimator::DesignSpec{1, config_.order, n, ts, estimator::EvalPoint::End()});
  const estimator::Design d2(estimator::DesignSpec{2, config_.order, n, ts, estimator::EvalPoint::End()});
  const auto& h1 = d1.weights();
  const auto& h2 = d2.weights();
  const double jm = params_.j_over_m_m2, l = params_.l_m, g = params_.g_m_s2, d = params_.d_per_s;
  auto t_of = [&](long k) { return config_.t_begin_s + static_cast<double>(k) * ts; };
  auto fir = [&](const std::vector<double>& h, auto&& f, long k) {  // window ending at k
    double s = 0.0;
    for (int i = 0; i <= n; ++i) s += h[static_cast<std::size_t>(i)] * f(t_of(k - n + i));
    return s;
  };
  auto x_star = [&](double t) { return side_.X(t); };
  auto phi_star = [&](double t) { return side_.Phi(t); };

  // Deterministic part: the noise-free nominal through the same estimator weights.
  std::vector<double> r1n(static_cast<std::size_t>(count_)), r2n(static_cast<std::size_t>(count_));
  xd_nominal_.resize(static_cast<std::size_t>(count_));
  // Noise part: coefficients of each residual on the noise samples.
  const double sx2 = sensors_.cart_noise_var_m2(), sp2 = sensors_.angle_noise_var_rad2();
  std::vector<double> mean_c1(static_cast<std::size_t>(count_ + n), 0.0);
  std::vector<double> mean_c2(static_cast<std::size_t>(count_ + n + half_), 0.0);
  double noise2 = 0.0;
  const double inv_k = 1.0 / static_cast<double>(count_);
  std::vector<double> c(static_cast<std::size_t>(n + half_ + 1));
  for (long k = 0; k < count_; ++k) {
    const double t = t_of(k);
    const double xd = fir(h1, x_star, k);
    xd_nominal_[static_cast<std::size_t>(k)] = xd;
    r1n[static_cast<std::size_t>(k)] = xd - side_.V(t);
    const double pdd = fir(h2, phi_star, k + half_);
    const double pd = fir(h1, phi_star, k);
    const double ph = side_.Phi(t), ua = side_.A(t);
    r2n[static_cast<std::size_t>(k)] =
        jm * pdd + jm * d * pd - (g * l * std::sin(ph) - l * ua * std::cos(ph));  // eq. (42)
    for (int i = 0; i <= n; ++i) mean_c1[static_cast<std::size_t>(k + i)] += h1[static_cast<std::size_t>(i)] * inv_k;
    // c over offsets −n … +half (position o + n).
    std::fill(c.begin(), c.end(), 0.0);
    for (int i = 0; i <= n; ++i) {
      c[static_cast<std::size_t>(half_ + i)] += jm * h2[static_cast<std::size_t>(i)];  // φ̂''(t+T/2)
      c[static_cast<std::size_t>(i)] += jm * d * h1[static_cast<std::size_t>(i)];      // φ̂'(t)
    }
    c[static_cast<std::size_t>(n)] -= g * l * std::cos(ph) + l * ua * std::sin(ph);  // sin φ_m term
    noise2 += SumSq(c) * inv_k;
    for (std::size_t o = 0; o < c.size(); ++o) mean_c2[static_cast<std::size_t>(k) + o] += c[o] * inv_k;
  }
  r2_nominal_ = r2n;
  const MeanVar s1 = Stats(r1n), s2 = Stats(r2n);
  pred_r1_.name = "r1";
  pred_r1_.predicted_mean = s1.mean;
  pred_r1_.predicted_signal_var = s1.var;
  pred_r1_.predicted_noise_var = sx2 * d1.NoiseGainExact();
  pred_r1_.predicted_mean_std = std::sqrt(sx2 * SumSq(mean_c1));
  Finish(pred_r1_, config_, true);
  pred_r2_.name = "r2";
  pred_r2_.predicted_mean = s2.mean;
  pred_r2_.predicted_signal_var = s2.var;
  pred_r2_.predicted_noise_var = sp2 * noise2;
  pred_r2_.predicted_mean_std = std::sqrt(sp2 * SumSq(mean_c2));
  Finish(pred_r2_, config_, true);
  pred_ex_.name = "x_m - x*";
  pred_ex_.predicted_noise_var = sx2;
  pred_ex_.predicted_mean_std = std::sqrt(sx2 * inv_k);
  Finish(pred_ex_, config_, false);
  pred_ephi_.name = "phi_m - phi*";
  pred_ephi_.predicted_noise_var = sp2;
  pred_ephi_.predicted_mean_std = std::sqrt(sp2 * inv_k);
  Finish(pred_ephi_, config_, false);
}

long SideStepDiagnosis::Index(double t_s) const {
  return std::lround((t_s - config_.t_begin_s) / config_.ts_s);
}

bool SideStepDiagnosis::Add(double t_s, double x_m, double phi_m, double xdot_hat, double phidot_hat,
                            double phiddot_hat) {
  if (!std::isfinite(t_s) || (last_t_ && t_s <= *last_t_)) {
    ++bad_;
    return false;
  }
  const long k = Index(t_s);
  if (std::abs(t_s - (config_.t_begin_s + static_cast<double>(k) * config_.ts_s)) > 1e-3 * config_.ts_s) {
    ++bad_;
    return false;
  }
  last_t_ = t_s;
  if (k < 0 || k >= static_cast<long>(slots_.size())) return true;  // outside the interval
  Slot& s = slots_[static_cast<std::size_t>(k)];
  const bool finite = std::isfinite(x_m) && std::isfinite(phi_m) && std::isfinite(xdot_hat) &&
                      std::isfinite(phidot_hat) && std::isfinite(phiddot_hat);
  if (!finite) {
    ++bad_;
    return false;
  }
  s = Slot{true, x_m, phi_m, xdot_hat, phidot_hat, phiddot_hat};
  return true;
}

bool SideStepDiagnosis::ReadyAt(double t_s) const { return t_s >= decision_time_s_ - 1e-9; }

SideStepDiagnosis::Series SideStepDiagnosis::Residuals() const {
  Series out;
  const double jm = params_.j_over_m_m2, l = params_.l_m, g = params_.g_m_s2, d = params_.d_per_s;
  for (long k = 0; k < count_; ++k) {
    const double t = config_.t_begin_s + static_cast<double>(k) * config_.ts_s;
    const Slot& s = slots_[static_cast<std::size_t>(k)];
    const Slot& late = slots_[static_cast<std::size_t>(k + half_)];
    out.t_s.push_back(t);
    out.r2_nominal.push_back(r2_nominal_[static_cast<std::size_t>(k)]);
    if (!s.have) {
      out.r1.push_back(kNaN);
      out.r2.push_back(kNaN);
      out.ex.push_back(kNaN);
      out.ephi.push_back(kNaN);
      continue;
    }
    out.r1.push_back(s.xd - side_.V(t));  // eq. (41)
    if (late.have) {
      const double ua = side_.A(t);
      out.r2.push_back(jm * late.pdd + jm * d * s.pd -
                       (g * l * std::sin(s.phi_m) - l * ua * std::cos(s.phi_m)));  // eq. (42)
    } else {
      out.r2.push_back(kNaN);
    }
    out.ex.push_back(s.x_m - side_.X(t));
    out.ephi.push_back(s.phi_m - side_.Phi(t));
  }
  return out;
}

FaultReport SideStepDiagnosis::Decide() const {
  FaultReport rep;
  rep.bad_samples = bad_;
  const Series s = Residuals();
  std::uint64_t missing = 0;
  for (std::size_t k = 0; k < s.r2.size(); ++k) missing += std::isfinite(s.r2[k]) ? 0 : 1;
  rep.missing_samples = missing;
  rep.decided_at_s = last_t_.value_or(kNaN);
  rep.r1 = pred_r1_;
  rep.r2 = pred_r2_;
  rep.ex = pred_ex_;
  rep.ephi = pred_ephi_;
  auto fill = [](ResidualStats& st, const std::vector<double>& v) {
    const MeanVar m = Stats(v);
    st.samples = m.n;
    st.mean = m.mean;
    st.var = m.var;
    st.mean_deviates = std::abs(m.mean - st.predicted_mean) > st.mean_threshold;
    st.var_deviates = st.var_threshold > 0.0 && m.var > st.var_threshold;
  };
  fill(rep.r1, s.r1);
  fill(rep.r2, s.r2);
  fill(rep.ex, s.ex);
  fill(rep.ephi, s.ephi);
  if (static_cast<double>(missing) > config_.max_missing_fraction * static_cast<double>(count_)) {
    std::ostringstream m;
    m << "no decision: " << missing << " of " << count_ << " samples of the interval missing or bad";
    rep.reason = m.str();
    rep.valid = false;
    return rep;
  }
  // Fault sizes, eq. (43)-(45): means over the interval (the integral over 1.4 s divided by 1.4).
  // eq. (43) literally (x̂'/u*) and, for the compensation, with u* replaced by the same
  // estimator's response to x* (x̂'*): that removes the M = 2 estimator's own bias on the
  // side-step (x̂' = f_a·x̂'* exactly for an open-loop actuator fault).
  double sa = 0.0, sb = 0.0;
  int na = 0;
  for (std::size_t k = 0; k < s.t_s.size(); ++k) {
    const Slot& sl = slots_[k];
    const double u = side_.V(s.t_s[k]);
    const double un = xd_nominal_[k];
    if (!sl.have || std::abs(u) < 1e-6 || std::abs(un) < 1e-6) continue;
    sa += sl.xd / u;   // eq. (43)
    sb += sl.xd / un;  // eq. (43), bias-corrected
    ++na;
  }
  rep.fa_hat_paper = na > 0 ? sa / na : 1.0;
  rep.fa_hat = na > 0 ? sb / na : 1.0;
  rep.fx_hat_m = rep.ex.mean;      // eq. (44)
  rep.fphi_hat_rad = rep.ephi.mean;  // eq. (45)
  rep.valid = true;
  std::ostringstream why;
  if (rep.r1.mean_deviates || rep.r1.var_deviates) {
    rep.kind = FaultKind::kActuator;
    rep.estimate = rep.fa_hat;
    why << "r1 " << (rep.r1.mean_deviates ? "mean" : "variance") << " deviates (mean " << rep.r1.mean
        << " vs threshold ±" << rep.r1.mean_threshold << ", var " << rep.r1.var << " vs "
        << rep.r1.var_threshold << "); r2 variance " << rep.r2.var
        << (rep.r2.var_deviates ? " also deviates" : " within its threshold")
        << " -> actuator, f_a = " << rep.fa_hat << " (eq. 43)";
  } else if (rep.r2.mean_deviates) {
    rep.kind = FaultKind::kPhiOffset;
    rep.estimate = rep.fphi_hat_rad;
    why << "r1 fine, r2 mean " << rep.r2.mean << " deviates from " << rep.r2.predicted_mean
        << " by more than " << rep.r2.mean_threshold << " -> phi-offset, f_phi = " << rep.fphi_hat_rad
        << " rad (eq. 45)";
  } else if (rep.ex.mean_deviates) {
    rep.kind = FaultKind::kXOffset;
    rep.estimate = rep.fx_hat_m;
    why << "r1, r2 fine, mean of x_m - x* " << rep.ex.mean << " beyond ±" << rep.ex.mean_threshold
        << " -> x-offset, f_x = " << rep.fx_hat_m << " m (eq. 44)";
  } else {
    rep.kind = FaultKind::kNone;
    why << "r1, r2 and x_m - x* within their thresholds -> no fault";
    if (rep.r2.var_deviates) why << " (warning: r2 variance " << rep.r2.var << " above threshold alone)";
  }
  rep.reason = why.str();
  return rep;
}

}  // namespace derivlab::pendulum
