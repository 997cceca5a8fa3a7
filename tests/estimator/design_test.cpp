// The estimator design against exact arithmetic and the paper's numbers.
#include "derivlab/estimator/design.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <cmath>
#include <numeric>
#include <random>

namespace derivlab::estimator {
namespace {

// Exact rational arithmetic for small least-squares problems with integer sample times.
__extension__ typedef __int128 Int128;
struct Frac {
  Int128 num = 0;
  Int128 den = 1;
  Frac() = default;
  Frac(long long n) : num(n) {}  // NOLINT: implicit from integers is the point
  Frac(Int128 n, Int128 d) : num(n), den(d) { Normalize(); }
  static Int128 Gcd(Int128 a, Int128 b) {
    if (a < 0) a = -a;
    if (b < 0) b = -b;
    while (b != 0) {
      const Int128 t = a % b;
      a = b;
      b = t;
    }
    return a == 0 ? 1 : a;
  }
  void Normalize() {
    if (den < 0) {
      num = -num;
      den = -den;
    }
    const Int128 g = Gcd(num, den);
    num /= g;
    den /= g;
  }
  friend Frac operator+(Frac a, Frac b) { return {a.num * b.den + b.num * a.den, a.den * b.den}; }
  friend Frac operator-(Frac a, Frac b) { return {a.num * b.den - b.num * a.den, a.den * b.den}; }
  friend Frac operator*(Frac a, Frac b) { return {a.num * b.num, a.den * b.den}; }
  friend Frac operator/(Frac a, Frac b) { return {a.num * b.den, a.den * b.num}; }
  double ToDouble() const { return static_cast<double>(num) / static_cast<double>(den); }
};

// Exact weights h = V (VᵀV)⁻¹ c for times 0..n (Ts = 1), evaluated at integer time `at`.
std::vector<Frac> ExactWeights(int n, int order, int deriv, int at) {
  const int m = order + 1;
  std::vector<std::vector<Frac>> a(m, std::vector<Frac>(2 * m));
  for (int r = 0; r < m; ++r) {
    for (int c = 0; c < m; ++c) {
      long long s = 0;
      for (int i = 0; i <= n; ++i) {
        long long p = 1;
        for (int e = 0; e < r + c; ++e) p *= i;
        s += p;
      }
      a[r][c] = Frac(s);
    }
    a[r][m + r] = Frac(1);
  }
  for (int col = 0; col < m; ++col) {  // Gauss-Jordan, exact
    int piv = col;
    while (a[piv][col].num == 0) ++piv;
    std::swap(a[piv], a[col]);
    const Frac d = a[col][col];
    for (auto& x : a[col]) x = x / d;
    for (int r = 0; r < m; ++r) {
      if (r == col || a[r][col].num == 0) continue;
      const Frac f = a[r][col];
      for (int c = 0; c < 2 * m; ++c) a[r][c] = a[r][c] - f * a[col][c];
    }
  }
  std::vector<Frac> cvec(m, Frac(0));  // eq. (6) at t = at
  for (int k = deriv; k < m; ++k) {
    long long f = 1;
    for (int q = 0; q < deriv; ++q) f *= k - q;
    long long p = 1;
    for (int e = 0; e < k - deriv; ++e) p *= at;
    cvec[k] = Frac(f * p);
  }
  std::vector<Frac> g(m, Frac(0));
  for (int r = 0; r < m; ++r) {
    for (int c = 0; c < m; ++c) g[r] = g[r] + a[r][m + c] * cvec[c];
  }
  std::vector<Frac> h(n + 1, Frac(0));
  for (int i = 0; i <= n; ++i) {
    long long p = 1;
    for (int k = 0; k < m; ++k) {
      h[i] = h[i] + Frac(p) * g[k];
      p *= i;
    }
  }
  return h;
}

TEST(Design, WeightsMatchExactRationalValues) {
  for (int n = 1; n <= 9; ++n) {
    for (int order = 0; order <= std::min(n, 4); ++order) {
      for (int deriv = 0; deriv <= order; ++deriv) {
        for (int at : {n, 0, n / 2}) {
          const auto exact = ExactWeights(n, order, deriv, at);
          Design d({deriv, order, n, 1.0, EvalPoint::At(at)});
          ASSERT_EQ(d.weights().size(), exact.size());
          double scale = 0.0;
          for (const auto& f : exact) scale = std::max(scale, std::abs(f.ToDouble()));
          for (std::size_t i = 0; i < exact.size(); ++i) {
            EXPECT_NEAR(d.weights()[i], exact[i].ToDouble(), 1e-13 * scale)
                << "n=" << n << " M=" << order << " j=" << deriv << " at=" << at << " i=" << i;
          }
        }
      }
    }
  }
}

TEST(Design, KnownSmallWindowWeights) {
  // Linear fit over 3 samples, slope at the end: (y2 − y0)/(2Ts); value at the end: (−y0 + 2y1 + 5y2)/6.
  Design slope({1, 1, 2, 0.5, EvalPoint::End()});
  EXPECT_NEAR(slope.weights()[0], -1.0, 1e-15);
  EXPECT_NEAR(slope.weights()[1], 0.0, 1e-15);
  EXPECT_NEAR(slope.weights()[2], 1.0, 1e-15);
  Design value({0, 1, 2, 0.5, EvalPoint::End()});
  EXPECT_NEAR(value.weights()[0], -1.0 / 6, 1e-15);
  EXPECT_NEAR(value.weights()[1], 2.0 / 6, 1e-15);
  EXPECT_NEAR(value.weights()[2], 5.0 / 6, 1e-15);
}

TEST(Design, WeightsScaleWithSamplingTime) {
  Design unit({2, 3, 20, 1.0, EvalPoint::End()});
  Design fast({2, 3, 20, 1e-3, EvalPoint::End()});
  for (std::size_t i = 0; i < unit.weights().size(); ++i) {
    EXPECT_NEAR(fast.weights()[i], unit.weights()[i] * 1e6, 1e-9 * 1e6);
  }
}

// The paper, Section II-C and footnote 2: n = 250, Ts = 0.001, M = j.
TEST(Design, PaperGainTable) {
  struct Row {
    int j;
    double exact, approx, digits;
  };
  for (const Row& r : {Row{1, 0.76, 0.77, 0.01}, Row{2, 722.8, 737.3, 0.1},
                       Row{3, 1.61e6, 1.65e6, 0.01e6}}) {
    Design d({r.j, r.j, 250, 0.001, EvalPoint::End()});
    EXPECT_NEAR(d.NoiseGainExact(), r.exact, r.digits / 2) << "j=" << r.j;
    EXPECT_NEAR(d.NoiseGainApprox(), r.approx, r.digits / 2) << "j=" << r.j;
  }
  // Closed form for M = j = 1: Σh² = 12 / (Ts² n (n+1)(n+2)).
  Design d1({1, 1, 250, 0.001, EvalPoint::End()});
  EXPECT_NEAR(d1.NoiseGainExact(), 12.0 / (1e-6 * 250.0 * 251 * 252), 1e-13);
  EXPECT_NEAR(d1.NoiseGainApprox(), 12.0 / (1e-6 * 250.0 * 250 * 250), 1e-13);
}

TEST(Design, VarianceLiesOnTheCramerRaoBound) {
  for (int order = 0; order <= kMaxOrder; ++order) {
    for (int deriv = 0; deriv <= order; ++deriv) {
      for (int n : {order, order + 3, 50, 1000}) {
        for (EvalPoint at : {EvalPoint::End(), EvalPoint::Center()}) {
          Design d({deriv, order, n, 0.002, at});
          EXPECT_NEAR(d.NoiseGainExact() / d.CrbGain(), 1.0, 1e-9)
              << "n=" << n << " M=" << order << " j=" << deriv;
        }
      }
    }
  }
}

TEST(Design, ApproximationConvergesToExactForLargeWindows) {
  for (int order = 1; order <= 4; ++order) {
    for (int deriv = 0; deriv <= order; ++deriv) {
      Design d({deriv, order, 5000, 0.001, EvalPoint::End()});
      // eq. (21): the sums differ from the integrals by factors of at most (1 + 1/n)^(k+1).
      EXPECT_NEAR(d.NoiseGainApprox() / d.NoiseGainExact(), 1.0, 20.0 * order / 5000)
          << "M=" << order << " j=" << deriv;
    }
  }
}

TEST(Design, HilbertInverseIsTheInverse) {
  for (int m = 1; m <= kMaxOrder + 1; ++m) {
    for (int i = 1; i <= m; ++i) {
      for (int j = 1; j <= m; ++j) {
        long double s = 0.0L;
        for (int k = 1; k <= m; ++k) s += (1.0L / (i + k - 1)) * HilbertInverseEntry(m, k, j);
        EXPECT_NEAR(static_cast<double>(s), i == j ? 1.0 : 0.0, 1e-6) << m << " " << i << j;
      }
    }
  }
  EXPECT_EQ(HilbertInverseEntry(3, 3, 3), 180.0);
  EXPECT_EQ(HilbertInverseEntry(3, 1, 2), -36.0);
}

// Large windows and high orders: the weights still differentiate polynomials exactly.
TEST(Design, AccurateForTenThousandSamplesAndOrderSix) {
  const int n = 10000;
  const double ts = 1e-4;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> coef(-1.0, 1.0);
  for (int order : {3, 6}) {
    std::vector<double> c(order + 1);
    for (double& v : c) v = coef(rng);
    // x(t) = Σ c_k (t − T)^k / k!, so x^(j)(T) = c_j.
    std::vector<double> y(n + 1);
    const double window = n * ts;
    for (int i = 0; i <= n; ++i) {
      const double dt = i * ts - window;
      double p = 1.0, fact = 1.0, s = 0.0;
      for (int k = 0; k <= order; ++k) {
        if (k > 0) fact *= k;
        s += c[k] * p / fact;
        p *= dt;
      }
      y[i] = s;
    }
    for (int deriv = 0; deriv <= order; ++deriv) {
      Design d({deriv, order, n, ts, EvalPoint::End()});
      // Rounding in y is ~1e-16 relative; amplified by √gain·... keep a bound with margin.
      const double noise = 1e-15 * std::sqrt(d.NoiseGainExact() * (n + 1));
      EXPECT_NEAR(d.Apply(y), c[deriv], 1e-9 * std::abs(c[deriv]) + 100 * noise)
          << "M=" << order << " j=" << deriv;
    }
  }
}

TEST(Design, DelayIsHalfTheWindowForMinimalOrder) {
  for (int j = 0; j <= 4; ++j) {
    Design d({j, j, 100, 0.001, EvalPoint::End()});
    EXPECT_NEAR(d.DelayS(), 0.05, 1e-12) << j;
    Design c({j, j, 100, 0.001, EvalPoint::Center()});
    EXPECT_NEAR(c.DelayS(), 0.0, 1e-12) << j;
    Design q({j, j, 100, 0.001, EvalPoint::At(0.02)});
    EXPECT_NEAR(q.DelayS(), 0.02 - 0.05, 1e-12) << j;
    Design e({j, j + 1, 100, 0.001, EvalPoint::End()});
    EXPECT_EQ(e.DelayS(), 0.0);
  }
}

// Theorem 1 checked on data: the M = j estimate of a degree j+1 polynomial equals the true
// derivative T/2 earlier; with M = j+1 it equals the true derivative now.
TEST(Design, DelayOnADegreeJPlusOnePolynomial) {
  const double ts = 0.001;
  const int n = 50;
  for (int j = 1; j <= 3; ++j) {
    // x(t) = t^{j+1}/(j+1)! + 3 t^j; x^(j)(t) = t + 3·j!.
    auto x = [j](double t) {
      double f = 1.0;
      for (int k = 2; k <= j + 1; ++k) f *= k;
      return std::pow(t, j + 1) / f + 3.0 * std::pow(t, j);
    };
    double jf = 1.0;
    for (int k = 2; k <= j; ++k) jf *= k;
    auto dj = [jf](double t) { return t + 3.0 * jf; };
    const double t_now = 0.7;
    std::vector<double> y(n + 1);
    for (int i = 0; i <= n; ++i) y[i] = x(t_now - (n - i) * ts);
    Design lag({j, j, n, ts, EvalPoint::End()});
    Design nolag({j, j + 1, n, ts, EvalPoint::End()});
    EXPECT_NEAR(lag.Apply(y), dj(t_now - n * ts / 2), 1e-7) << j;
    EXPECT_NEAR(t_now - (lag.Apply(y) - 3.0 * jf), lag.DelayS(), 1e-7) << j;
    EXPECT_NEAR(nolag.Apply(y), dj(t_now), 1e-7) << j;
  }
}

TEST(Design, BiasPerUnitPredictsTheErrorOnTheNextDegree) {
  // x = t^{M+1}/(M+1)!: its (M+1)-th derivative is 1, so estimate − truth = BiasPerUnit().
  const double ts = 0.01;
  const int n = 30;
  for (int j = 1; j <= 2; ++j) {
    const int order = j + 1;
    Design d({j, order, n, ts, EvalPoint::End()});
    double f = 1.0;
    for (int k = 2; k <= order + 1; ++k) f *= k;
    const double t_now = 0.9;
    std::vector<double> y(n + 1);
    for (int i = 0; i <= n; ++i) y[i] = std::pow(t_now - (n - i) * ts, order + 1) / f;
    double truth = 1.0;  // d^j/dt^j t^{M+1}/(M+1)! = t^{M+1−j}/(M+1−j)!
    double g = 1.0;
    for (int k = 2; k <= order + 1 - j; ++k) g *= k;
    truth = std::pow(t_now, order + 1 - j) / g;
    EXPECT_NEAR(d.Apply(y) - truth, d.BiasPerUnit(), 1e-9 * std::max(1.0, std::abs(truth)));
    EXPECT_NE(d.BiasPerUnit(), 0.0);
  }
}

TEST(Design, MomentIsTheEstimateOfEachTaylorTerm) {
  // On x(t) = (t − t_e)^m/m!, whose m-th derivative at t_e is 1, the estimate is μ_m.
  const double ts = 0.01;
  const int n = 24;
  for (const EvalPoint at : {EvalPoint::End(), EvalPoint::Center(), EvalPoint::At(0.07)}) {
    for (int order = 1; order <= 3; ++order) {
      const Design d({1, order, n, ts, at});
      const double t_e = at.OffsetIn(n * ts);
      for (int m = 0; m <= order + 2; ++m) {
        double f = 1.0;
        for (int k = 2; k <= m; ++k) f *= k;
        std::vector<double> y(n + 1);
        for (int i = 0; i <= n; ++i) y[i] = std::pow(i * ts - t_e, m) / f;
        EXPECT_NEAR(d.Moment(m), d.Apply(y), 1e-10) << at.ToString() << " M " << order << " m " << m;
        // Exact on the polynomials it fits: 1 for the derivative itself, 0 for the rest.
        if (m <= order) {
          EXPECT_NEAR(d.Moment(m), m == 1 ? 1.0 : 0.0, 1e-9);
        }
      }
      EXPECT_EQ(d.Moment(order + 1), d.BiasPerUnit());
      if (order == 1) {
        EXPECT_EQ(d.DelayS(), -d.Moment(2));
      }
    }
  }
  EXPECT_THROW(Design({1, 1, n, ts, EvalPoint::End()}).Moment(-1), std::invalid_argument);
}

TEST(Design, FrequencyResponseTendsToTheIdealDifferentiator) {
  Design d({1, 1, 50, 0.001, EvalPoint::End()});
  const auto r = d.Response(0.5);
  EXPECT_NEAR(r.gain / r.ideal_gain, 1.0, 1e-3);
  EXPECT_NEAR(r.phase_delay_s, d.DelayS(), 1e-4);
  Design z({1, 2, 50, 0.001, EvalPoint::End()});
  // M = j+1 has no delay: its phase error grows only as ω² (the order-4 term of the fit).
  EXPECT_NEAR(z.Response(0.1).phase_delay_s, 0.0, 1e-5);
  EXPECT_GT(std::abs(z.Response(0.1).phase_delay_s), 0.0);
  Design smooth({0, 0, 10, 0.001, EvalPoint::End()});
  EXPECT_NEAR(smooth.Response(0.0).gain, 1.0, 1e-14);
  // A moving average of 11 samples has a zero at 1/(11 Ts).
  EXPECT_NEAR(smooth.Response(1.0 / 0.011).gain, 0.0, 1e-12);
  EXPECT_THROW(d.Response(-1.0), std::invalid_argument);
}

TEST(Design, RefusesBadDesignsWithAClearMessage) {
  auto message = [](const DesignSpec& s) {
    try {
      Design d(s);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(message({2, 1, 50, 0.001}), "order 1 is below deriv 2");
  EXPECT_NE(message({1, 3, 2, 0.001}).find("fewer than the 4"), std::string::npos);
  EXPECT_NE(message({1, 1, 50, 0.0}).find("ts_s 0"), std::string::npos);
  EXPECT_NE(message({1, 1, 50, -0.001}).find("not positive"), std::string::npos);
  EXPECT_NE(message({1, 1, 50, std::nan("")}).find("ts_s nan"), std::string::npos);
  EXPECT_NE(message({1, 7, 50, 0.001}).find("above the supported maximum 6"), std::string::npos);
  EXPECT_NE(message({-1, 1, 50, 0.001}).find("negative"), std::string::npos);
  EXPECT_NE(message({1, 1, 50, 0.001, EvalPoint::At(0.06)}).find("outside the window"),
            std::string::npos);
  EXPECT_NE(message({1, 1, 50, 0.001, EvalPoint::At(std::nan(""))}).find("outside the window"),
            std::string::npos);
  EXPECT_EQ(DesignSpec::SamplesForWindow(0.05, 0.001), 50);
  EXPECT_EQ(DesignSpec::SamplesForWindow(0.16, 0.001), 160);
  EXPECT_THROW(DesignSpec::SamplesForWindow(0.0505, 0.001), std::invalid_argument);
  EXPECT_THROW(DesignSpec::SamplesForWindow(std::nan(""), 0.001), std::invalid_argument);
  EXPECT_THROW(DesignSpec::SamplesForWindow(-0.05, 0.001), std::invalid_argument);
  EXPECT_THROW(DesignSpec::SamplesForWindow(0.05, 0.0), std::invalid_argument);
  try {
    DesignSpec::SamplesForWindow(0.0505, 0.001);
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("not a whole number"), std::string::npos);
  }
  const std::vector<double> times{0.0, 0.1, 0.1, 0.3};
  EXPECT_THROW(FitWeights(times, 1, 1, 0.3), std::invalid_argument);
  const std::vector<double> two{0.0, 0.1};
  EXPECT_THROW(FitWeights(two, 2, 1, 0.1), std::invalid_argument);
  EXPECT_THROW(EvalPoint::Parse("middle"), std::invalid_argument);
  EXPECT_EQ(EvalPoint::Parse("center").kind, EvalPoint::Kind::kCenter);
  EXPECT_DOUBLE_EQ(EvalPoint::Parse("0.02").offset_s, 0.02);
}

TEST(Design, NonUniformFitDifferentiatesPolynomialsExactly) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> jitter(0.2, 1.8);
  std::vector<double> t{0.0};
  for (int i = 0; i < 40; ++i) t.push_back(t.back() + 0.001 * jitter(rng));
  auto x = [](double s) { return 2.0 - 3.0 * s + 40.0 * s * s - 500.0 * s * s * s; };
  auto dx = [](double s) { return -3.0 + 80.0 * s - 1500.0 * s * s; };
  auto ddx = [](double s) { return 80.0 - 3000.0 * s; };
  std::vector<double> y;
  for (double s : t) y.push_back(x(s));
  const auto rows = FitWeights(t, 3, 2, t.back());
  auto apply = [&](const std::vector<double>& h) {
    return std::inner_product(h.begin(), h.end(), y.begin(), 0.0);
  };
  EXPECT_NEAR(apply(rows[0]), x(t.back()), 1e-10);
  EXPECT_NEAR(apply(rows[1]), dx(t.back()), 1e-7);
  EXPECT_NEAR(apply(rows[2]), ddx(t.back()), 1e-4);
  EXPECT_NEAR(CrbGainAt(t, 3, 1, t.back()),
              std::inner_product(rows[1].begin(), rows[1].end(), rows[1].begin(), 0.0),
              1e-9 * CrbGainAt(t, 3, 1, t.back()));
}

// The weighted fit (the Jacobi family's): the weights solve the weighted normal equations,
// h_k = W·V·(VᵀWV)⁻¹·e_k, and equal weights are the plain fit.
TEST(Design, WeightedFitSolvesTheWeightedNormalEquations) {
  const std::vector<double> t{-0.007, -0.006, -0.0045, -0.004, -0.003, -0.002, -0.001, 0.0};
  const std::vector<double> w{0.1, 0.5, 2.0, 1.0, 3.0, 0.7, 0.2, 1.5};
  const int order = 2;
  const auto rows = FitWeights(t, order, order, 0.0, w);
  Eigen::MatrixXd v(t.size(), order + 1);
  for (std::size_t i = 0; i < t.size(); ++i) {
    for (int l = 0; l <= order; ++l) v(i, l) = std::pow(t[i], l);
  }
  const Eigen::VectorXd wv = Eigen::Map<const Eigen::VectorXd>(w.data(), w.size());
  const Eigen::MatrixXd normal = v.transpose() * wv.asDiagonal() * v;
  for (int k = 0; k <= order; ++k) {
    Eigen::VectorXd e = Eigen::VectorXd::Zero(order + 1);
    e[k] = k == 2 ? 2.0 : 1.0;  // d^k/dt^k t^k at 0 is k!
    const Eigen::VectorXd h = wv.asDiagonal() * v * normal.ldlt().solve(e);
    for (std::size_t i = 0; i < t.size(); ++i) {
      EXPECT_NEAR(rows[k][i], h[i], 1e-9 * h.cwiseAbs().maxCoeff()) << "k=" << k << " i=" << i;
    }
  }
  const std::vector<double> ones(t.size(), 1.0);
  const auto plain = FitWeights(t, order, 1, 0.0);
  const auto unit = FitWeights(t, order, 1, 0.0, ones);
  for (std::size_t i = 0; i < t.size(); ++i) EXPECT_NEAR(unit[1][i], plain[1][i], 1e-9);
  const std::vector<double> short_w{1.0, 2.0};
  EXPECT_THROW(FitWeights(t, order, 1, 0.0, short_w), std::invalid_argument);
  std::vector<double> bad = w;
  bad[3] = 0.0;
  EXPECT_THROW(FitWeights(t, order, 1, 0.0, bad), std::invalid_argument);
  bad[3] = std::nan("");
  EXPECT_THROW(FitWeights(t, order, 1, 0.0, bad), std::invalid_argument);
}

// The one check of j and M every caller uses (the CLI, the services, the variant bank, the
// design itself): each bad value is refused on its field, with the value in the message.
TEST(Design, DerivOrderCheckRefusesEachBadValueNamingIt) {
  struct Case {
    int deriv, order;
    std::string field, message;
  };
  const Case cases[] = {
      {-1, 1, "deriv", "deriv -1 is negative"},
      {7, 7, "deriv", "deriv 7 is above the supported maximum 6"},
      {2, 1, "order", "order 1 is below deriv 2"},
      {1, -1, "order", "order -1 is below deriv 1"},
      {1, 7, "order", "order 7 is above the supported maximum 6"},
      {0, 9, "order", "order 9 is above the supported maximum 6"},
  };
  for (const Case& c : cases) {
    try {
      ValidateDerivOrder(c.deriv, c.order);
      ADD_FAILURE() << "accepted j=" << c.deriv << " M=" << c.order;
    } catch (const DesignError& e) {
      EXPECT_EQ(e.field(), c.field);
      EXPECT_EQ(e.what(), c.message);
    }
  }
  for (int order = 0; order <= kMaxOrder; ++order) {
    for (int deriv = 0; deriv <= order; ++deriv) EXPECT_NO_THROW(ValidateDerivOrder(deriv, order));
  }
  // DesignSpec::Validate refuses the same way, before any other field.
  try {
    DesignSpec{3, 2, 0, -1.0}.Validate();
    ADD_FAILURE();
  } catch (const DesignError& e) {
    EXPECT_EQ(e.Message([](const std::string& f) { return "--" + f; }), "--order 2 is below --deriv 3");
  }
}

// The evaluation point as `--at` and the config's `at` give it: end, center or seconds inside
// the window.
TEST(Design, EvaluationPointParserChecksTheTextAndTheWindow) {
  EXPECT_EQ(EvalPoint::Parse("end", 0.05).kind, EvalPoint::Kind::kEnd);
  EXPECT_EQ(EvalPoint::Parse("newest", 0.05).kind, EvalPoint::Kind::kEnd);
  EXPECT_EQ(EvalPoint::Parse("center", 0.05).kind, EvalPoint::Kind::kCenter);
  EXPECT_EQ(EvalPoint::Parse("centre", 0.05).kind, EvalPoint::Kind::kCenter);
  EXPECT_DOUBLE_EQ(EvalPoint::Parse("0.02", 0.05).offset_s, 0.02);
  EXPECT_DOUBLE_EQ(EvalPoint::Parse("0", 0.05).offset_s, 0.0);
  EXPECT_DOUBLE_EQ(EvalPoint::Parse("0.05", 0.05).offset_s, 0.05) << "the newest sample";
  EXPECT_DOUBLE_EQ(EvalPoint::Parse("0.3", 50 * 0.006).offset_s, 0.3) << "n*Ts rounding";
  struct Case {
    std::string text, message;
  };
  const Case cases[] = {
      {"middle", "at middle is not end, center or a number of seconds"},
      {"0.02s", "at 0.02s is not end, center or a number of seconds"},
      {"nan", "at nan is not end, center or a number of seconds"},
      {"inf", "at inf is not end, center or a number of seconds"},
      {"End", "at End is not end, center or a number of seconds"},
      {"0.3", "at 0.3 is outside the window [0, 0.05] s"},
      {"-0.01", "at -0.01 is outside the window [0, 0.05] s"},
      {"0.0501", "at 0.0501 is outside the window [0, 0.05] s"},
  };
  for (const Case& c : cases) {
    try {
      EvalPoint::Parse(c.text, 0.05);
      ADD_FAILURE() << "accepted \"" << c.text << "\"";
    } catch (const DesignError& e) {
      EXPECT_EQ(e.field(), "at") << c.text;
      EXPECT_EQ(e.what(), c.message);
    }
  }
  EXPECT_THROW(EvalPoint::Parse("", 0.05), DesignError);
  // Without a window only the text is checked; the design checks the window.
  EXPECT_DOUBLE_EQ(EvalPoint::Parse("0.3").offset_s, 0.3);
  EXPECT_THROW(DesignSpec({1, 1, 50, 0.001, EvalPoint::Parse("0.3")}).Validate(), DesignError);
}

// Every field of a design, refused with its value by the one validation.
TEST(Design, EveryBadFieldIsRefusedOnItsName) {
  const auto field = [](const DesignSpec& s) {
    try {
      s.Validate();
    } catch (const DesignError& e) {
      return e.field() + " " + e.value();
    }
    return std::string("accepted");
  };
  EXPECT_EQ(field({1, 1, 50, 0.0}), "ts_s 0");
  EXPECT_EQ(field({1, 1, 50, std::nan("")}), "ts_s nan");
  EXPECT_EQ(field({1, 3, 2, 0.001}), "n 2");
  EXPECT_EQ(field({1, 1, 50, 0.001, EvalPoint::At(0.06)}), "at 0.06");
  EXPECT_EQ(field({1, 1, 50, 0.001, EvalPoint::At(0.05)}), "accepted");
  const auto window = [](double window_s, double ts_s) {
    try {
      DesignSpec::SamplesForWindow(window_s, ts_s);
    } catch (const DesignError& e) {
      return e.field() + " " + e.value();
    }
    return std::string("accepted");
  };
  EXPECT_EQ(window(0.0505, 0.001), "window_s 0.0505");
  EXPECT_EQ(window(-2, 0.001), "window_s -2");
  EXPECT_EQ(window(0.05, 0.0), "ts_s 0");
  EXPECT_EQ(window(0.05, 0.001), "accepted");
}

}  // namespace
}  // namespace derivlab::estimator
