// The Butterworth family: scipy's sections, unit DC gain, the differences, readiness and gaps.
#include "derivlab/estimator/butterworth.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

namespace derivlab::estimator {
namespace {

DifferentiatorSpec Butter(int deriv, int order, double cutoff_hz, double ts_s) {
  DifferentiatorSpec s;
  s.family = Family::kButterworth;
  s.deriv = deriv;
  s.filter_order = order;
  s.cutoff_hz = cutoff_hz;
  s.ts_s = ts_s;
  return s;
}

struct Reference {
  int order;
  double cutoff_hz;
  double ts_s;
  std::vector<std::array<double, 5>> sos;  // b0, b1, b2, a1, a2 (a0 = 1)
};

// Produced with scipy 1.10.1 (Debian's python3-scipy) by
//   /usr/bin/python3 -c "from scipy import signal; print(signal.butter(N, fc, fs=fs,
//   output='sos'))"  (printed with '%.17g') for the (N, fc, fs) in each comment.
const std::vector<Reference>& References() {
  static const std::vector<Reference> refs = {
      // signal.butter(1, 20, fs=1000, output="sos")
      {1, 20.0, 1e-3, {{0.059190703818405445, 0.059190703818405445, 0, -0.88161859236318896, 0}}},
      // signal.butter(3, 50, fs=1000, output="sos")
      {3, 50.0, 1e-3,
       {{0.0028981946337214297, 0.0057963892674428594, 0.0028981946337214297,
         -0.72654252800536101, 0},
        {1, 1, 0, -1.647552215703991, 0.73233891727280376}}},
      // signal.butter(4, 5, fs=100, output="sos")
      {4, 5.0, 1e-2,
       {{0.00041659920440659937, 0.00083319840881319873, 0.00041659920440659937,
         -1.4796742169311934, 0.55582154328248889},
        {1, 2, 1, -1.7009643319435257, 0.78849973981529786}}},
      // signal.butter(8, 20, fs=1000, output="sos")
      {8, 20.0, 1e-3,
       {{1.7783793880734747e-10, 3.5567587761469495e-10, 1.7783793880734747e-10,
         -1.7670186514632635, 0.78106286412457737},
        {1, 2, 1, -1.7969661656423479, 0.81124840027216816},
        {1, 2, 1, -1.8550590203998147, 0.86980297534347606},
        {1, 2, 1, -1.9368704016430212, 0.95226459105667183}}},
  };
  return refs;
}

TEST(Butterworth, SectionsEqualScipy) {
  for (const Reference& ref : References()) {
    const auto sos = ButterworthSections(ref.order, ref.cutoff_hz, ref.ts_s);
    ASSERT_EQ(sos.size(), ref.sos.size()) << "N=" << ref.order;
    for (std::size_t i = 0; i < sos.size(); ++i) {
      const double got[5] = {sos[i].b0, sos[i].b1, sos[i].b2, sos[i].a1, sos[i].a2};
      for (int c = 0; c < 5; ++c) {
        const double want = ref.sos[i][c];
        EXPECT_NEAR(got[c], want, 1e-12 * std::abs(want) + 1e-15)
            << "N=" << ref.order << " section " << i << " coefficient " << c;
      }
    }
  }
}

TEST(Butterworth, DcGainIsOne) {
  for (int order = 1; order <= 8; ++order) {
    for (double fc : {0.5, 20.0, 300.0}) {
      double gain = 1.0;
      for (const auto& s : ButterworthSections(order, fc, 1e-3)) gain *= s.DcGain();
      EXPECT_NEAR(gain, 1.0, 1e-10) << "N=" << order << " fc=" << fc;
    }
  }
  // And the running filter settles on a constant input (it starts at its steady state).
  ButterworthDifferentiator d(Butter(1, 4, 20.0, 1e-3));
  for (int i = 0; i < 10; ++i) d.Push(i * 1e-3, 2.5);
  EXPECT_NEAR(d.Current().d[0], 2.5, 1e-12);
  EXPECT_NEAR(d.Current().d[1], 0.0, 1e-9);
}

TEST(Butterworth, RampDerivativeConvergesToTheSlope) {
  for (int order : {1, 2, 5}) {
    ButterworthDifferentiator d(Butter(1, order, 20.0, 1e-3));
    for (int i = 0; i < 2000; ++i) d.Push(i * 1e-3, 1.0 + 4.0 * i * 1e-3);
    ASSERT_EQ(d.Current().status, EstimateStatus::kReady);
    EXPECT_NEAR(d.Current().d[1], 4.0, 1e-8) << "N=" << order;
  }
  // The second derivative of a parabola: its curvature.
  ButterworthDifferentiator d2(Butter(2, 3, 10.0, 1e-3));
  for (int i = 0; i < 4000; ++i) {
    const double t = i * 1e-3;
    d2.Push(t, 3.0 * t * t);
  }
  EXPECT_NEAR(d2.Current().d[2], 6.0, 1e-5);
  EXPECT_EQ(d2.Current().order, 2);
}

TEST(Butterworth, ReadyAfterOrderPlusDerivSamples) {
  ButterworthDifferentiator d(Butter(2, 3, 20.0, 1e-3));  // N + j = 5
  for (int i = 0; i < 4; ++i) {
    d.Push(i * 1e-3, 1.0);
    EXPECT_EQ(d.Current().status, EstimateStatus::kNotReady) << i;
    EXPECT_TRUE(std::isnan(d.Current().d[0]));
  }
  d.Push(4e-3, 1.0);
  EXPECT_EQ(d.Current().status, EstimateStatus::kReady);
}

TEST(Butterworth, GapDegradesAndIrregularTimesUseDividedDifferences) {
  ButterworthDifferentiator d(Butter(1, 2, 20.0, 1e-3));
  for (int i = 0; i < 100; ++i) d.Push(i * 1e-3, 7.0);
  d.Push(0.2, 7.0);  // a 100-sample gap
  EXPECT_EQ(d.counters().gaps, 1u);
  EXPECT_EQ(d.Current().status, EstimateStatus::kDegraded);
  // On a constant the filtered value stays the constant, so the divided difference over the
  // gap is zero.
  EXPECT_NEAR(d.Current().d[1], 0.0, 1e-9);
  d.Push(0.201, 7.0);
  EXPECT_EQ(d.Current().status, EstimateStatus::kDegraded);
  d.Push(0.202, 7.0);
  EXPECT_EQ(d.Current().status, EstimateStatus::kReady);
  EXPECT_EQ(d.counters().degraded_estimates, 2u);
}

TEST(Butterworth, RefusalsReconfigureAndReset) {
  ButterworthDifferentiator d(Butter(1, 2, 20.0, 1e-3));
  for (int i = 0; i < 500; ++i) d.Push(i * 1e-3, 2.0 * i * 1e-3);
  const double before = d.Current().d[1];
  EXPECT_EQ(d.Push(0.499, 1.0), Refusal::kDuplicate);
  EXPECT_EQ(d.Push(0.3, 1.0), Refusal::kOutOfOrder);
  EXPECT_EQ(d.Push(0.6, std::numeric_limits<double>::quiet_NaN()), Refusal::kNonFinite);
  EXPECT_EQ(d.Current().d[1], before);
  EXPECT_EQ(d.counters().rejected(), 3u);
  d.Reconfigure(Butter(1, 4, 50.0, 1e-3));
  d.Push(0.5, 1.0);
  EXPECT_TRUE(d.Current().ready());  // no gap across the swap
  EXPECT_EQ(d.sections().size(), 2u);
  EXPECT_THROW(d.Reconfigure(Butter(1, 9, 50.0, 1e-3)), std::invalid_argument);
  EXPECT_THROW(d.Reconfigure(Butter(1, 2, 600.0, 1e-3)), std::invalid_argument);
  EXPECT_EQ(d.spec().filter_order, 4);
  d.Reset();
  d.Push(1.0, 1.0);
  EXPECT_FALSE(d.Current().ready());
  EXPECT_THROW(ButterworthSections(0, 20.0, 1e-3), std::invalid_argument);
  EXPECT_THROW(MakeButterworth(Butter(1, 2, 0.0, 1e-3)), std::invalid_argument);
}

TEST(Butterworth, ImpulseResponseMatchesTheRunningFilterAndDecays) {
  const DifferentiatorSpec spec = Butter(1, 3, 30.0, 1e-3);
  const auto h = *ButterworthDifferentiator(spec).ImpulseResponse();
  EXPECT_GT(h.size(), 50u);
  EXPECT_LT(h.size(), 100000u);
  // Any input: the estimate is the convolution with h once the start-up has decayed; a signal
  // that is zero before t = 0 starts the filter at zero, as the impulse response assumes.
  ButterworthDifferentiator d(spec);
  std::vector<double> y;
  for (int i = 0; i < 3000; ++i) {
    y.push_back(i == 0 ? 0.0 : std::sin(0.01 * i) + 0.3 * std::cos(0.07 * i));
    d.Push(i * 1e-3, y.back());
  }
  double conv = 0.0;
  for (std::size_t k = 0; k < h.size() && k < y.size(); ++k) conv += h[k] * y[y.size() - 1 - k];
  EXPECT_NEAR(d.Current().d[1], conv, 1e-8 * std::abs(conv) + 1e-8);
  EXPECT_EQ(ButterworthDifferentiator(spec).ImpulseResponse(10)->size(), 10u);
}

}  // namespace
}  // namespace derivlab::estimator
