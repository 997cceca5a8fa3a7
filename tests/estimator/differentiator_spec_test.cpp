// DifferentiatorSpec: family names, the refusal of every bad field of every family, ParamsText.
#include <gtest/gtest.h>

#include <limits>
#include <stdexcept>
#include <string>

#include "derivlab/estimator/differentiator.h"

namespace derivlab::estimator {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

DifferentiatorSpec Spec(Family f) {
  DifferentiatorSpec s;
  s.family = f;
  return s;
}

// The spec is refused with a message containing `expected` (family, field, value, problem).
void ExpectRefused(const DifferentiatorSpec& s, const std::string& expected) {
  try {
    s.Validate();
    ADD_FAILURE() << "accepted; expected \"" << expected << "\"";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(expected), std::string::npos)
        << "message \"" << e.what() << "\" lacks \"" << expected << "\"";
  }
}

TEST(Family, NamesRoundTrip) {
  for (Family f : {Family::kLeastSquares, Family::kJacobi, Family::kKalman, Family::kLevant,
                   Family::kButterworth}) {
    EXPECT_EQ(ParseFamily(ToString(f)), f) << ToString(f);
  }
  EXPECT_STREQ(ToString(Family::kLeastSquares), "ls");
  EXPECT_STREQ(ToString(Family::kButterworth), "butterworth");
  EXPECT_FALSE(ParseFamily("LS"));
  EXPECT_FALSE(ParseFamily(""));
  EXPECT_FALSE(ParseFamily("kalman "));
}

TEST(DifferentiatorSpec, DefaultsOfEveryFamilyAreValid) {
  for (Family f : {Family::kLeastSquares, Family::kJacobi, Family::kKalman, Family::kLevant,
                   Family::kButterworth}) {
    EXPECT_NO_THROW(Spec(f).Validate()) << ToString(f);
  }
}

TEST(DifferentiatorSpec, CommonFieldsAreRefusedForEveryFamily) {
  for (Family f : {Family::kLeastSquares, Family::kJacobi, Family::kKalman, Family::kLevant,
                   Family::kButterworth}) {
    const std::string name = ToString(f);
    DifferentiatorSpec s = Spec(f);
    s.deriv = -1;
    ExpectRefused(s, name + ": deriv -1 is negative");
    s.deriv = kMaxOrder + 1;
    ExpectRefused(s, name + ": deriv 7 is above the supported maximum 6");
    s = Spec(f);
    s.ts_s = 0.0;
    ExpectRefused(s, name + ": ts_s 0 is not positive");
    s.ts_s = -1e-3;
    ExpectRefused(s, name + ": ts_s -0.001 is not positive");
    s.ts_s = kNan;
    ExpectRefused(s, name + ": ts_s nan is not finite");
    s.ts_s = kInf;
    ExpectRefused(s, name + ": ts_s inf is not finite");
  }
}

TEST(DifferentiatorSpec, LeastSquaresWindowAndOrder) {
  DifferentiatorSpec s = Spec(Family::kLeastSquares);
  s.deriv = 2;
  s.order = 1;
  ExpectRefused(s, "ls: order 1 is below deriv 2");
  s = Spec(Family::kLeastSquares);
  s.order = 7;
  ExpectRefused(s, "ls: order 7 is above the supported maximum 6");
  s = Spec(Family::kLeastSquares);
  s.order = 3;
  s.n = 2;
  ExpectRefused(s, "ls: n 2 gives 3 samples");
  s = Spec(Family::kLeastSquares);
  s.at = EvalPoint::At(0.2);  // the window is 0.05 s
  ExpectRefused(s, "ls: at 0.2 is outside the window");
  s.at = EvalPoint::At(0.02);
  EXPECT_NO_THROW(s.Validate());
}

TEST(DifferentiatorSpec, JacobiWeightAndWindow) {
  DifferentiatorSpec s = Spec(Family::kJacobi);
  s.alpha = -1.0;
  ExpectRefused(s, "jacobi: alpha -1 is not above -1");
  s.alpha = kNan;
  ExpectRefused(s, "jacobi: alpha nan is not finite");
  s = Spec(Family::kJacobi);
  s.beta = -2.5;
  ExpectRefused(s, "jacobi: beta -2.5 is not above -1");
  s.beta = kInf;
  ExpectRefused(s, "jacobi: beta inf is not finite");
  s = Spec(Family::kJacobi);
  s.alpha = -0.9;
  s.beta = 3.0;
  EXPECT_NO_THROW(s.Validate());
  s = Spec(Family::kJacobi);
  s.deriv = 2;
  s.order = 1;
  ExpectRefused(s, "jacobi: order 1 is below deriv 2");
  s = Spec(Family::kJacobi);
  s.order = 2;
  s.n = 1;
  ExpectRefused(s, "jacobi: n 1 gives 2 samples");
  s = Spec(Family::kJacobi);
  s.at = EvalPoint::Center();
  ExpectRefused(s, "jacobi: at center is not the end");
}

TEST(DifferentiatorSpec, KalmanChainAndNoise) {
  DifferentiatorSpec s = Spec(Family::kKalman);
  s.deriv = 2;
  s.chain_order = 2;
  ExpectRefused(s, "kalman: chain_order 2 is below deriv+1 = 3");
  s.chain_order = 3;
  EXPECT_NO_THROW(s.Validate());
  s.chain_order = kMaxOrder + 2;
  ExpectRefused(s, "kalman: chain_order 8 is above the supported maximum 7");
  s = Spec(Family::kKalman);
  s.q = -1.0;
  ExpectRefused(s, "kalman: q -1 is not positive");
  s.q = 0.0;
  ExpectRefused(s, "kalman: q 0 is not positive");
  s.q = kInf;
  ExpectRefused(s, "kalman: q inf is not finite");
  s = Spec(Family::kKalman);
  s.r_var = 0.0;
  ExpectRefused(s, "kalman: r_var 0 is not positive");
  s.r_var = kNan;
  ExpectRefused(s, "kalman: r_var nan is not finite");
}

TEST(DifferentiatorSpec, LevantOrderGainAndLambdas) {
  DifferentiatorSpec s = Spec(Family::kLevant);
  s.deriv = 3;
  s.levant_order = 2;
  ExpectRefused(s, "levant: levant_order 2 is below deriv 3");
  s = Spec(Family::kLevant);
  s.levant_order = 6;
  ExpectRefused(s, "levant: levant_order 6 is above the supported maximum 5");
  s.levant_order = 5;
  EXPECT_NO_THROW(s.Validate());
  s = Spec(Family::kLevant);
  s.lipschitz = 0.0;
  ExpectRefused(s, "levant: lipschitz 0 is not positive");
  s.lipschitz = kNan;
  ExpectRefused(s, "levant: lipschitz nan is not finite");
  s = Spec(Family::kLevant);  // levant_order 2: three λ's
  s.lambdas = {1.1, 1.5};
  ExpectRefused(s, "levant: lambdas 2 values are not levant_order+1 = 3");
  s.lambdas = {1.1, 1.5, 2.0, 3.0};
  ExpectRefused(s, "levant: lambdas 4 values are not levant_order+1 = 3");
  s.lambdas = {1.1, -1.5, 2.0};
  ExpectRefused(s, "levant: lambdas[1] -1.5 is not positive");
  s.lambdas = {1.1, 1.5, kInf};
  ExpectRefused(s, "levant: lambdas[2] inf is not finite");
  s.lambdas = {1.1, 1.5, 2.0};
  EXPECT_NO_THROW(s.Validate());
}

TEST(DifferentiatorSpec, ButterworthOrderAndCutoff) {
  DifferentiatorSpec s = Spec(Family::kButterworth);
  s.filter_order = 0;
  ExpectRefused(s, "butterworth: filter_order 0 is outside 1..8");
  s.filter_order = 9;
  ExpectRefused(s, "butterworth: filter_order 9 is outside 1..8");
  s = Spec(Family::kButterworth);
  s.cutoff_hz = 0.0;
  ExpectRefused(s, "butterworth: cutoff_hz 0 is not positive");
  s.cutoff_hz = kNan;
  ExpectRefused(s, "butterworth: cutoff_hz nan is not finite");
  s.cutoff_hz = 500.0;  // Nyquist of 1 ms
  ExpectRefused(s, "butterworth: cutoff_hz 500 is not below the Nyquist frequency 500 Hz");
  s.cutoff_hz = 499.0;
  EXPECT_NO_THROW(s.Validate());
}

TEST(DifferentiatorSpec, OnlyTheFamilysOwnFieldsAreRead) {
  DifferentiatorSpec s = Spec(Family::kButterworth);
  s.order = -5;  // an LS field
  s.q = -1.0;    // a Kalman field
  EXPECT_NO_THROW(s.Validate());
}

TEST(DifferentiatorSpec, ParamsText) {
  DifferentiatorSpec s = Spec(Family::kLeastSquares);
  EXPECT_EQ(s.ParamsText(), "M=1 T=0.05s at=end");
  s.at = EvalPoint::Center();
  EXPECT_EQ(s.ParamsText(), "M=1 T=0.05s at=center");
  s = Spec(Family::kJacobi);
  s.alpha = 1.0;
  EXPECT_EQ(s.ParamsText(), "M=1 alpha=1 beta=0 T=0.05s");
  EXPECT_EQ(Spec(Family::kKalman).ParamsText(), "r=2 q=10000 r_var=0.0001");
  s = Spec(Family::kLevant);
  EXPECT_EQ(s.ParamsText(), "order=2 L=1");
  s.lambdas = {1.1, 1.5, 2.0};
  EXPECT_EQ(s.ParamsText(), "order=2 L=1 lambdas=1.1,1.5,2");
  EXPECT_EQ(Spec(Family::kButterworth).ParamsText(), "order=2 fc=20Hz");
}

}  // namespace
}  // namespace derivlab::estimator
