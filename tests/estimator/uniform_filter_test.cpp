// The uniform-signal FIR kernels against the design's weights (Design::Apply on every window).
#include "derivlab/estimator/uniform_filter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <stdexcept>
#include <vector>

namespace derivlab::estimator {
namespace {

constexpr double kTs = 0.001;

// A sensor's signal: an offset, two tones and noise.
std::vector<double> Signal(std::size_t count, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.01);
  std::vector<double> y(count);
  for (std::size_t k = 0; k < count; ++k) {
    const double t = k * kTs;
    y[k] = 100.0 + std::sin(7.0 * t) + 0.4 * std::cos(23.0 * t) + noise(rng);
  }
  return y;
}

// Design::Apply on the window ending at k, and its rounding scale Σ|h_i·y_i|.
double Reference(const Design& d, const std::vector<double>& y, std::size_t k, double* scale) {
  const std::size_t taps = d.weights().size();
  const std::span<const double> w(y.data() + k + 1 - taps, taps);
  *scale = 0.0;
  for (std::size_t i = 0; i < taps; ++i) *scale += std::abs(d.weights()[i] * w[i]);
  return d.Apply(w);
}

TEST(UniformFilter, DirectEqualsTheDesignsWeightsBitForBit) {
  const auto y = Signal(3001, 1);  // not a multiple of the outputs done at once: a tail too
  for (int order = 0; order <= kMaxOrder; ++order) {
    for (int n : {order, order + 1, 10, 50, 250}) {
      if (n < 1 && order > 0) continue;
      for (int deriv = 0; deriv <= order; deriv += std::max(1, order)) {
        for (EvalPoint at : {EvalPoint::End(), EvalPoint::Center()}) {
          const Design d({deriv, order, std::max(n, order), kTs, at});
          const UniformFilter f(d, FirMethod::kDirect);
          const auto out = f.Apply(y);
          for (std::size_t k = 0; k < y.size(); ++k) {
            if (k < d.weights().size() - 1) {
              ASSERT_TRUE(std::isnan(out[k])) << k;
              continue;
            }
            double scale = 0.0;
            const double ref = Reference(d, y, k, &scale);
            ASSERT_EQ(std::memcmp(&out[k], &ref, sizeof ref), 0)
                << "M=" << order << " n=" << n << " j=" << deriv << " k=" << k << ": " << out[k]
                << " vs " << ref;
          }
        }
      }
    }
  }
}

TEST(UniformFilter, MomentsAgreeWithTheDesignsWeightsToRounding) {
  const auto y = Signal(6000, 2);
  for (int order = 0; order <= kMaxOrder; ++order) {
    for (int n : {std::max(order, 1), order + 3, 50, 250, 1000}) {
      for (int deriv : {0, 1, order}) {
        if (deriv > order) continue;
        for (EvalPoint at : {EvalPoint::End(), EvalPoint::Center(), EvalPoint::At(0.0)}) {
          const Design d({deriv, order, n, kTs, at});
          const UniformFilter f(d, FirMethod::kMoments);
          ASSERT_EQ(f.method(), FirMethod::kMoments);
          const auto out = f.Apply(y);
          double worst = 0.0;
          for (std::size_t k = n; k < y.size(); ++k) {
            double scale = 0.0;
            const double ref = Reference(d, y, k, &scale);
            worst = std::max(worst, std::abs(out[k] - ref) / scale);
          }
          for (int k = 0; k < n; ++k) ASSERT_TRUE(std::isnan(out[k]));
          EXPECT_LT(worst, 1e-10) << "M=" << order << " n=" << n << " j=" << deriv << " at="
                                  << at.ToString();
        }
      }
    }
  }
}

TEST(UniformFilter, ChoosesTheDirectFirForShortWindowsOnly) {
  EXPECT_EQ(ChooseFirMethod(5, 1), FirMethod::kDirect);
  EXPECT_EQ(ChooseFirMethod(251, 1), FirMethod::kMoments);
  EXPECT_EQ(ChooseFirMethod(1001, 3), FirMethod::kMoments);
  for (int taps : {2, 11, 51, 251, 1001}) {
    const Design d({1, 1, taps - 1, kTs});
    EXPECT_EQ(UniformFilter(d).method(), ChooseFirMethod(taps, 1)) << taps;
  }
  // The choice is a matter of speed: both give the weights' values.
  const auto y = Signal(2000, 3);
  const Design d({1, 2, 40, kTs});
  const auto a = UniformFilter(d, FirMethod::kDirect).Apply(y);
  const auto b = UniformFilter(d, FirMethod::kMoments).Apply(y);
  for (std::size_t k = 40; k < y.size(); ++k) EXPECT_NEAR(a[k], b[k], 1e-9 * std::abs(a[k]) + 1e-9);
}

TEST(UniformFilter, ShortSignalsAreAllNaNAndSizesMustMatch) {
  const Design d({1, 2, 20, kTs});
  for (FirMethod m : {FirMethod::kDirect, FirMethod::kMoments}) {
    const UniformFilter f(d, m);
    const auto out = f.Apply(Signal(15, 4));
    ASSERT_EQ(out.size(), 15u);
    for (double v : out) EXPECT_TRUE(std::isnan(v));
    EXPECT_TRUE(f.Apply(std::vector<double>{}).empty());
    std::vector<double> small(3);
    EXPECT_THROW(f.Apply(Signal(5, 4), small), std::invalid_argument);
  }
}

}  // namespace
}  // namespace derivlab::estimator
