// The Kalman differentiator: exact discretisation, the Riccati prediction against Monte Carlo,
// its impulse response against the steady state, exact tracking, gaps and refused samples.
#include "derivlab/estimator/kalman.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

namespace derivlab::estimator {
namespace {

constexpr double kTs = 1e-3;

// A spec whose tracking index λ = q·Ts^(2r−1)/r_var is `lambda` (bandwidth ≈ λ^(1/2r)/Ts).
DifferentiatorSpec Spec(int r, int j, double lambda, double r_var = 1e-4) {
  DifferentiatorSpec s;
  s.family = Family::kKalman;
  s.deriv = j;
  s.ts_s = kTs;
  s.chain_order = r;
  s.r_var = r_var;
  s.q = lambda * r_var / std::pow(kTs, 2 * r - 1);
  return s;
}

double RelDiff(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).cwiseAbs().maxCoeff() / b.cwiseAbs().maxCoeff();
}

TEST(Kalman, DiscretisationIsExact) {
  for (int r = 1; r <= 5; ++r) {
    const double q = 3.7;
    // Semigroup: Φ(2dt) = Φ(dt)², Q(2dt) = Φ(dt) Q(dt) Φ(dt)ᵀ + Q(dt).
    const Eigen::MatrixXd phi = KalmanTransition(r, kTs);
    const Eigen::MatrixXd q1 = KalmanProcessNoise(r, q, kTs);
    EXPECT_LT(RelDiff(phi * phi, KalmanTransition(r, 2 * kTs)), 1e-13) << r;
    EXPECT_LT(RelDiff(phi * q1 * phi.transpose() + q1, KalmanProcessNoise(r, q, 2 * kTs)), 1e-12)
        << r;
    // Q(dt) = ∫₀^dt Φ(s) e q eᵀ Φ(s)ᵀ ds by the midpoint rule, entrywise relative.
    const double dt = 0.3;
    const int steps = 20000;
    Eigen::MatrixXd num = Eigen::MatrixXd::Zero(r, r);
    for (int i = 0; i < steps; ++i) {
      const Eigen::VectorXd g = KalmanTransition(r, (i + 0.5) * dt / steps).col(r - 1);
      num += q * g * g.transpose() * (dt / steps);
    }
    const Eigen::MatrixXd exact = KalmanProcessNoise(r, q, dt);
    for (int a = 0; a < r; ++a) {
      for (int b = 0; b < r; ++b) EXPECT_NEAR(num(a, b) / exact(a, b), 1.0, 1e-6) << r;
    }
  }
}

TEST(Kalman, SteadyStateSolvesTheRiccatiEquation) {
  for (int r = 1; r <= kMaxOrder + 1; ++r) {
    const DifferentiatorSpec s = Spec(r, 0, 1e-6);
    const KalmanSteady st = KalmanSteadyState(s);
    const Eigen::MatrixXd phi = KalmanTransition(r, kTs);
    const Eigen::MatrixXd q = KalmanProcessNoise(r, s.q, kTs);
    // One filter cycle from the steady state returns to it.
    const Eigen::MatrixXd& pm = st.p_predicted;
    const Eigen::VectorXd k = pm.col(0) / (pm(0, 0) + s.r_var);
    EXPECT_LT((k - st.gain).cwiseAbs().maxCoeff() / st.gain.cwiseAbs().maxCoeff(), 1e-9) << r;
    const Eigen::MatrixXd pp = pm - k * pm.row(0);
    EXPECT_LT(RelDiff(pp, st.p_filtered), 1e-9) << r;
    // Relative per entry: the entries span many decades in physical units.
    const Eigen::MatrixXd again = phi * pp * phi.transpose() + q;
    for (int a = 0; a < r; ++a) {
      for (int b = 0; b < r; ++b) EXPECT_NEAR(again(a, b) / pm(a, b), 1.0, 1e-8) << r;
    }
  }
}

// P⁺ = F P⁺ Fᵀ + (I−KH)Q(I−KH)ᵀ + K r_var Kᵀ: the measurement-noise part is r_var·Σh² of the
// impulse response, and the two parts add up to the Riccati solution.
TEST(Kalman, ImpulseResponseNoiseGainIsTheSteadyStateNoisePart) {
  for (int r = 1; r <= 4; ++r) {
    for (int j = 0; j < r; ++j) {
      const DifferentiatorSpec s = Spec(r, j, 1e-6);
      const KalmanSteady st = KalmanSteadyState(s);
      const auto h = KalmanDifferentiator(s).ImpulseResponse();
      ASSERT_TRUE(h.has_value());
      double sum = 0.0;
      for (double v : *h) sum += v * v;
      EXPECT_NEAR(sum * s.r_var / st.p_noise(j, j), 1.0, 1e-6) << "r=" << r << " j=" << j;
      EXPECT_NEAR(std::sqrt(sum * s.r_var) / st.noise_std[j], 1.0, 1e-6);
      EXPECT_DOUBLE_EQ((*h)[0], st.gain[j]);
      // The process part by its own series, in physical units.
      Eigen::MatrixXd ikh = Eigen::MatrixXd::Identity(r, r);
      ikh.col(0) -= st.gain;
      const Eigen::MatrixXd f = ikh * KalmanTransition(r, kTs);
      Eigen::MatrixXd term = ikh * KalmanProcessNoise(r, s.q, kTs) * ikh.transpose();
      Eigen::MatrixXd proc = Eigen::MatrixXd::Zero(r, r);
      for (std::size_t k = 0; k < 4 * h->size() + 1000; ++k) {
        proc += term;
        term = f * term * f.transpose();
      }
      EXPECT_NEAR((proc(j, j) + st.p_noise(j, j)) / st.p_filtered(j, j), 1.0, 1e-6)
          << "r=" << r << " j=" << j;
    }
  }
}

// When the signal IS the model's process (r-fold integrated white noise of intensity q), the
// error's std after convergence is the Riccati prediction sqrt(P⁺_jj).
TEST(Kalman, MonteCarloErrorMatchesRiccatiPrediction) {
  std::mt19937_64 rng(20261218);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (int r = 2; r <= 4; ++r) {
    const DifferentiatorSpec s = Spec(r, r - 1, 1e-4 * std::pow(1e-2, r - 2));
    const KalmanSteady st = KalmanSteadyState(s);
    // Simulate on the scaled states ζ_a = x^(a)·Ts^a (well conditioned), from zero.
    const Eigen::MatrixXd phi = KalmanTransition(r, 1.0);
    const Eigen::MatrixXd chol =
        KalmanProcessNoise(r, s.q * std::pow(kTs, 2 * r - 1), 1.0).llt().matrixL();
    std::vector<double> sum2(r, 0.0);
    long long count = 0;
    const int runs = 40, length = 10000, skip = 2000;
    for (int run = 0; run < runs; ++run) {
      KalmanDifferentiator kf(s);
      Eigen::VectorXd zeta = Eigen::VectorXd::Zero(r);
      for (int k = 0; k < length; ++k) {
        Eigen::VectorXd w(r);
        for (int a = 0; a < r; ++a) w[a] = normal(rng);
        zeta = phi * zeta + chol * w;
        ASSERT_EQ(kf.Push(k * kTs, zeta[0] + std::sqrt(s.r_var) * normal(rng)), Refusal::kNone);
        if (k < skip) continue;
        const Estimate& e = kf.Current();
        ASSERT_EQ(e.status, EstimateStatus::kReady) << "r=" << r << " k=" << k;
        for (int a = 0; a < r; ++a) {
          const double err = e.d[a] - zeta[a] / std::pow(kTs, a);
          sum2[a] += err * err;
        }
        ++count;
      }
    }
    for (int a = 0; a < r; ++a) {
      const double measured = std::sqrt(sum2[a] / count);
      EXPECT_NEAR(measured / st.std[a], 1.0, 0.05)
          << "r=" << r << " derivative " << a << ": measured " << measured << " predicted "
          << st.std[a];
      std::printf("r=%d a=%d measured %.6g predicted %.6g ratio %.4f\n", r, a, measured,
                  st.std[a], measured / st.std[a]);
    }
  }
}

// White noise around a line: the estimate's std is the noise gain σ·sqrt(Σh²).
TEST(Kalman, MonteCarloNoiseMatchesNoiseGain) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (int r = 2; r <= 4; ++r) {
    const DifferentiatorSpec s = Spec(r, 1, 1e-4 * std::pow(1e-2, r - 2));
    const KalmanSteady st = KalmanSteadyState(s);
    KalmanDifferentiator kf(s);
    std::vector<double> sum2(r, 0.0);
    long long count = 0;
    const double a0 = 2.0, a1 = -3.0;
    for (int k = 0; k < 300000; ++k) {
      const double t = k * kTs;
      kf.Push(t, a0 + a1 * t + std::sqrt(s.r_var) * normal(rng));
      if (k < 3000) continue;
      const Estimate& e = kf.Current();
      ASSERT_TRUE(e.ready());
      for (int a = 0; a < r; ++a) {
        const double truth = a == 0 ? a0 + a1 * t : (a == 1 ? a1 : 0.0);
        sum2[a] += (e.d[a] - truth) * (e.d[a] - truth);
      }
      ++count;
    }
    for (int a = 0; a < r; ++a) {
      const double measured = std::sqrt(sum2[a] / count);
      EXPECT_NEAR(measured / st.noise_std[a], 1.0, 0.05) << "r=" << r << " derivative " << a;
      std::printf("noise r=%d a=%d measured %.6g predicted %.6g ratio %.4f\n", r, a, measured,
                  st.noise_std[a], measured / st.noise_std[a]);
    }
  }
}

TEST(Kalman, TracksAPolynomialOfDegreeBelowTheChainOrderExactly) {
  for (int r = 1; r <= 4; ++r) {
    const DifferentiatorSpec s = Spec(r, r - 1, 1e-6);
    KalmanDifferentiator kf(s);
    // x(t) = Σ c_m t^m, m < r.
    const double c[4] = {1.5, -2.0, 4.0, 3.0};
    const double x_max = 600.0;  // above |x(t)| for t ≤ 5.25 s
    auto deriv = [&](int a, double t) {
      double v = 0.0;
      for (int m = a; m < r; ++m) {
        double f = 1.0;
        for (int i = 0; i < a; ++i) f *= m - i;
        v += c[m] * f * std::pow(t, m - a);
      }
      return v;
    };
    for (int k = 0; k < 5000; ++k) {
      const double t = 0.25 + k * kTs;
      kf.Push(t, deriv(0, t));
      const Estimate& e = kf.Current();
      if (k < r - 1) {
        EXPECT_FALSE(e.ready());
        continue;
      }
      if (!e.ready()) continue;
      for (int a = 0; a < r; ++a) {
        // Rounding: a few ulps of x on the scaled state x^(a)·Ts^a (seen: below 1e-15·x_max).
        EXPECT_NEAR(e.d[a], deriv(a, t), 1e-13 * x_max / std::pow(kTs, a)) << r << " " << a;
      }
    }
    EXPECT_TRUE(kf.Current().ready()) << r;
  }
}

// Jittered timestamps (±30 % of Ts, no gap): each step is discretised for its own dt, so a
// polynomial of degree r−1 is still tracked at rounding level.
TEST(Kalman, JitteredTimesKeepExactTracking) {
  const int r = 3;
  const DifferentiatorSpec s = Spec(r, 2, 1e-6);
  KalmanDifferentiator kf(s);
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> jitter(-0.3, 0.3);
  double t = 0.0, worst[3] = {0, 0, 0};
  for (int k = 0; k < 5000; ++k) {
    t += kTs * (1.0 + jitter(rng));
    kf.Push(t, 1.0 - 2.0 * t + 0.75 * t * t);
    const Estimate& e = kf.Current();
    if (!e.ready()) continue;
    worst[0] = std::max(worst[0], std::abs(e.d[0] - (1.0 - 2.0 * t + 0.75 * t * t)));
    worst[1] = std::max(worst[1], std::abs(e.d[1] - (-2.0 + 1.5 * t)));
    worst[2] = std::max(worst[2], std::abs(e.d[2] - 1.5));
  }
  EXPECT_TRUE(kf.Current().ready());
  EXPECT_EQ(kf.counters().gaps, 0u);
  for (int a = 0; a < r; ++a) EXPECT_LT(worst[a], 1e-13 * 20.0 / std::pow(kTs, a)) << a;
}

// The start from the first r samples is the filter's posterior under an infinitely wide prior:
// a plain physical-units filter from a very wide prior κ on every state reaches the same mean
// and covariance, process noise between the samples included. Non-uniform times.
TEST(Kalman, StartIsTheDiffusePosterior) {
  const int r = 3;
  DifferentiatorSpec s;
  s.family = Family::kKalman;
  s.deriv = 2;
  s.chain_order = r;
  s.ts_s = 0.1;
  s.r_var = 1.0;
  s.q = 0.5 / std::pow(s.ts_s, 2 * r - 1);  // λ = 0.5: the process noise counts
  const double t[3] = {0.0, 0.1, 0.25};
  const double y[3] = {1.0, 1.7, 1.2};
  KalmanDifferentiator kf(s);
  for (int k = 0; k < 3; ++k) kf.Push(t[k], y[k]);
  const Eigen::MatrixXd mine = kf.Covariance();
  ASSERT_EQ(mine.rows(), r);
  // The reference's distance from the diffuse limit falls as 1/κ (seen: 2e-3, 2e-5, 2e-7 for
  // κ = 1e7, 1e9, 1e11).
  const double kappa = 1e11;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(r);
  Eigen::MatrixXd p = kappa * Eigen::MatrixXd::Identity(r, r);
  for (int k = 0; k < 3; ++k) {
    if (k > 0) {
      const Eigen::MatrixXd phi = KalmanTransition(r, t[k] - t[k - 1]);
      x = phi * x;
      p = phi * p * phi.transpose() + KalmanProcessNoise(r, s.q, t[k] - t[k - 1]);
    }
    const Eigen::VectorXd gain = p.col(0) / (p(0, 0) + s.r_var);
    x += gain * (y[k] - x[0]);
    p = p - gain * p.row(0);
  }
  EXPECT_LT(RelDiff(mine, p), 2e-6);
  const Eigen::VectorXd state = kf.State();
  ASSERT_EQ(state.size(), r);
  for (int a = 0; a < r; ++a) EXPECT_NEAR(state[a], x[a], 1e-6 * (1.0 + std::abs(x[a]))) << a;
  // The test can tell: interpolation with the measurement noise alone, W r_var Wᵀ, is far off.
  Eigen::MatrixXd v(r, r);
  for (int k = 0; k < r; ++k) {
    for (int a = 0; a < r; ++a) v(k, a) = std::pow(t[k] - t[r - 1], a) / std::tgamma(a + 1.0);
  }
  const Eigen::MatrixXd w = v.inverse();
  EXPECT_GT(RelDiff(s.r_var * w * w.transpose(), p), 1e-2);
}

// One step of 2·Ts equals the reference filter that predicts twice by Ts and skips the middle
// measurement (a plain physical-units filter written here).
TEST(Kalman, AGapIsAnExactLongerPrediction) {
  const int r = 2;
  const DifferentiatorSpec s = Spec(r, 1, 1e-3);
  KalmanDifferentiator kf(s);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> normal(0.0, 0.01);
  std::vector<double> t, y;
  for (int k = 0; k < 400; ++k) {
    t.push_back(k * kTs);
    y.push_back(std::sin(3.0 * k * kTs) + normal(rng));
  }
  for (int k = 0; k < 300; ++k) kf.Push(t[k], y[k]);
  Eigen::VectorXd x(r);
  x << kf.Current().d[0], kf.Current().d[1];
  Eigen::MatrixXd p = kf.Covariance();
  // Skip sample 300; push 301.
  ASSERT_EQ(kf.Push(t[301], y[301]), Refusal::kNone);
  EXPECT_EQ(kf.counters().gaps, 1u);
  const Eigen::MatrixXd phi = KalmanTransition(r, kTs);
  const Eigen::MatrixXd q = KalmanProcessNoise(r, s.q, kTs);
  for (int step = 0; step < 2; ++step) {
    x = phi * x;
    p = phi * p * phi.transpose() + q;
  }
  const Eigen::VectorXd k = p.col(0) / (p(0, 0) + s.r_var);
  x += k * (y[301] - x[0]);
  p = p - k * p.row(0);
  const Estimate& e = kf.Current();
  EXPECT_NEAR(e.d[0], x[0], 1e-12);
  EXPECT_NEAR(e.d[1], x[1], 1e-9 * std::abs(x[1]) + 1e-9);
  EXPECT_LT(RelDiff(kf.Covariance(), p), 1e-9);
  // A long gap leaves the covariance far above its steady state: degraded, then ready again.
  kf.Push(t[301] + 100 * kTs, 0.0);
  EXPECT_EQ(kf.Current().status, EstimateStatus::kDegraded);
  EXPECT_EQ(kf.counters().gaps, 2u);
  for (int k = 1; k < 2000; ++k) kf.Push(t[301] + (100 + k) * kTs, 0.0);
  EXPECT_EQ(kf.Current().status, EstimateStatus::kReady);
  EXPECT_GE(kf.counters().degraded_estimates, 1u);
}

TEST(Kalman, RefusesAndCountsBadSamplesWithoutChangingTheState) {
  const DifferentiatorSpec s = Spec(3, 1, 1e-5);
  KalmanDifferentiator clean(s), dirty(s);
  const double nan = std::nan("");
  for (int k = 0; k < 500; ++k) {
    const double t = k * kTs, y = std::cos(5 * t);
    clean.Push(t, y);
    ASSERT_EQ(dirty.Push(t, y), Refusal::kNone);
    if (k % 50 == 10) {
      EXPECT_EQ(dirty.Push(t, 9.0), Refusal::kDuplicate);
      EXPECT_EQ(dirty.Push(t - 0.5 * kTs, 9.0), Refusal::kOutOfOrder);
      EXPECT_EQ(dirty.Push(t + 0.5 * kTs, nan), Refusal::kNonFinite);
      EXPECT_EQ(dirty.Push(nan, 1.0), Refusal::kNonFinite);
    }
  }
  EXPECT_EQ(dirty.counters().accepted, 500u);
  EXPECT_EQ(dirty.counters().rejected_duplicate, 10u);
  EXPECT_EQ(dirty.counters().rejected_out_of_order, 10u);
  EXPECT_EQ(dirty.counters().rejected_non_finite, 20u);
  for (int a = 0; a < 3; ++a) EXPECT_EQ(dirty.Current().d[a], clean.Current().d[a]);
}

TEST(Kalman, NotReadyUntilConvergedAndReconfigureKeepsTheState) {
  DifferentiatorSpec s = Spec(2, 1, 1e-4);
  KalmanDifferentiator kf(s);
  int first_ready = -1;
  for (int k = 0; k < 3000; ++k) {
    kf.Push(k * kTs, 0.5 * k * kTs);
    const Estimate& e = kf.Current();
    if (!e.ready()) {
      EXPECT_TRUE(std::isnan(e.d[1]));
      EXPECT_EQ(first_ready, -1) << "ready, then not ready without a gap at " << k;
    } else if (first_ready < 0) {
      first_ready = k;
      const Eigen::MatrixXd p = kf.Covariance();
      for (int a = 0; a < 2; ++a) EXPECT_LE(p(a, a), 2.0 * kf.steady().p_filtered(a, a));
    }
  }
  EXPECT_GT(first_ready, 1);
  EXPECT_EQ(kf.Current().order, 1);
  const double before = kf.Current().d[1];
  s.q *= 10.0;
  kf.Reconfigure(s);
  EXPECT_EQ(kf.Current().d[1], before);  // no jump: same state
  EXPECT_EQ(kf.counters().reconfigurations, 1u);
  DifferentiatorSpec bad = s;
  bad.r_var = -1.0;
  EXPECT_THROW(kf.Reconfigure(bad), std::invalid_argument);
  EXPECT_EQ(kf.spec().r_var, s.r_var);
}

TEST(Kalman, BadSpecsAreRefusedNamingTheField) {
  auto message = [](DifferentiatorSpec s) {
    try {
      MakeKalman(s);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  DifferentiatorSpec s = Spec(2, 1, 1e-4);
  DifferentiatorSpec b = s;
  b.q = -1.0;
  EXPECT_EQ(message(b), "kalman: q -1 is not positive");
  b = s;
  b.r_var = 0.0;
  EXPECT_NE(message(b).find("r_var 0"), std::string::npos);
  b = s;
  b.chain_order = 1;
  EXPECT_NE(message(b).find("chain_order 1 is below deriv+1 = 2"), std::string::npos);
  b = s;
  b.chain_order = 9;
  EXPECT_NE(message(b).find("chain_order 9"), std::string::npos);
  b = s;
  b.ts_s = 0.0;
  EXPECT_NE(message(b).find("ts_s 0"), std::string::npos);
  b = s;
  b.family = Family::kLevant;
  EXPECT_NE(message(b).find("family"), std::string::npos);
}

}  // namespace
}  // namespace derivlab::estimator
