// MakeDifferentiator: every family through the one interface (the contract of differentiator.h).
#include "derivlab/estimator/differentiator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace derivlab::estimator {
namespace {

constexpr double kTs = 0.001;
constexpr Family kFamilies[] = {Family::kLeastSquares, Family::kJacobi, Family::kKalman, Family::kLevant,
                                Family::kButterworth};

DifferentiatorSpec SpecOf(Family f) {
  DifferentiatorSpec s;
  s.family = f;
  s.deriv = 1;
  s.ts_s = kTs;
  s.order = 2;  // LS and Jacobi: no delay on a ramp
  s.n = 40;
  s.q = 1e6;
  s.r_var = 1e-6;
  s.lipschitz = 10.0;
  s.cutoff_hz = 50.0;
  return s;
}

TEST(Differentiator, EveryFamilyIsMadeWithItsSpecAndTracksARamp) {
  for (const Family f : kFamilies) {
    SCOPED_TRACE(ToString(f));
    const auto d = MakeDifferentiator(SpecOf(f));
    ASSERT_NE(d, nullptr);
    EXPECT_EQ(d->spec().family, f);
    // x = 2t + 1 without noise: every family's first derivative settles on the slope 2.
    for (int k = 0; k < 3000; ++k) EXPECT_EQ(d->Push(k * kTs, 2.0 * k * kTs + 1.0), Refusal::kNone);
    const Estimate& e = d->Current();
    ASSERT_TRUE(e.ready()) << ToString(e.status);
    EXPECT_GE(e.order, 1);
    EXPECT_NEAR(e.d[1], 2.0, 1e-3);
    EXPECT_EQ(d->counters().accepted, 3000u);
    // Linear families have an impulse response; Levant's differentiator has none.
    EXPECT_EQ(d->ImpulseResponse().has_value(), f != Family::kLevant);
  }
}

TEST(Differentiator, EveryFamilyRefusesAndCountsBadSamplesLeavingItsEstimate) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  for (const Family f : kFamilies) {
    SCOPED_TRACE(ToString(f));
    const auto d = MakeDifferentiator(SpecOf(f));
    for (int k = 0; k < 1000; ++k) d->Push(k * kTs, std::sin(k * kTs));
    const Estimate before = d->Current();
    const double newest = 999 * kTs;
    EXPECT_EQ(d->Push(newest + kTs, kNaN), Refusal::kNonFinite);
    EXPECT_EQ(d->Push(kNaN, 1.0), Refusal::kNonFinite);
    EXPECT_EQ(d->Push(newest, 0.5), Refusal::kDuplicate);
    EXPECT_EQ(d->Push(newest - kTs, 0.5), Refusal::kOutOfOrder);
    const auto& c = d->counters();
    EXPECT_EQ(c.rejected_non_finite, 2u);
    EXPECT_EQ(c.rejected_duplicate, 1u);
    EXPECT_EQ(c.rejected_out_of_order, 1u);
    EXPECT_EQ(c.accepted, 1000u);
    const Estimate& after = d->Current();
    EXPECT_EQ(after.status, before.status);
    for (int k = 0; k <= before.order; ++k) EXPECT_EQ(after.d[k], before.d[k]) << k;
  }
}

TEST(Differentiator, ABadSpecIsRefusedNamingFamilyFieldAndValue) {
  auto s = SpecOf(Family::kKalman);
  s.q = -1;
  try {
    MakeDifferentiator(s);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("kalman: q -1"), std::string::npos) << e.what();
  }
  s = SpecOf(Family::kButterworth);
  s.cutoff_hz = 600;  // above Nyquist at 1 kHz
  EXPECT_THROW(MakeDifferentiator(s), std::invalid_argument);
}

TEST(Differentiator, AReconfigureToAnotherFamilyIsRefusedAndTheOldSpecStays) {
  for (const Family f : kFamilies) {
    SCOPED_TRACE(ToString(f));
    const auto d = MakeDifferentiator(SpecOf(f));
    const Family other = f == Family::kKalman ? Family::kLeastSquares : Family::kKalman;
    EXPECT_THROW(d->Reconfigure(SpecOf(other)), std::invalid_argument);
    EXPECT_EQ(d->spec().family, f);
  }
}

TEST(Differentiator, FamilyNamesReadBack) {
  for (const Family f : kFamilies) EXPECT_EQ(ParseFamily(ToString(f)), f);
  EXPECT_FALSE(ParseFamily("savgol").has_value());
}

}  // namespace
}  // namespace derivlab::estimator
