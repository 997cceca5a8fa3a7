// lab/variant_control.h: a request is checked with the estimator's own rules before it is sent,
// and a refusal names the request's member and value.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "derivlab/estimator/design.h"
#include "derivlab/lab/variant_control.h"

namespace derivlab::lab {
namespace {

std::string Refusal(const VariantRequest& r) {
  try {
    ValidateVariantRequest(r);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

VariantRequest Change() {
  VariantRequest r;
  r.action = VariantRequest::Action::kChange;
  r.id = "m1";
  return r;
}

TEST(VariantRequest, AcceptsWhatTheEstimatorAccepts) {
  VariantRequest r = Change();
  r.order = estimator::kMaxOrder;
  r.deriv = 1;
  r.at = "center";
  EXPECT_EQ(Refusal(r), "");
  r = Change();
  r.window_s = 0.05;
  EXPECT_EQ(Refusal(r), "");
  VariantRequest remove;
  remove.action = VariantRequest::Action::kRemove;
  remove.id = "m1";
  EXPECT_EQ(Refusal(remove), "");
}

TEST(VariantRequest, RefusalsNameTheMemberAndTheValue) {
  VariantRequest r = Change();
  r.order = 9;
  EXPECT_EQ(Refusal(r), "variant request: order 9 is above the supported maximum " + std::to_string(estimator::kMaxOrder));
  r = Change();
  r.order = 1;
  r.deriv = 2;
  EXPECT_EQ(Refusal(r), "variant request: order 1 is below deriv 2");
  r = Change();
  r.deriv = 9;
  EXPECT_EQ(Refusal(r), "variant request: deriv 9 is above the supported maximum " + std::to_string(estimator::kMaxOrder));
  r = Change();
  r.deriv = -1;
  EXPECT_EQ(Refusal(r), "variant request: deriv -1 is negative");
  r = Change();
  r.order = -1;
  EXPECT_EQ(Refusal(r), "variant request: order -1 is negative");
  r = Change();
  r.window_s = -0.5;
  EXPECT_EQ(Refusal(r), "variant request: window_s -0.5 is not a positive number of seconds");
  r = Change();
  r.at = "soon";
  EXPECT_EQ(Refusal(r), "variant request: at \"soon\" is not end, center or a number of seconds");
  r = Change();
  r.at = "-1";
  EXPECT_EQ(Refusal(r), "variant request: at \"-1\" is a negative number of seconds");
  EXPECT_EQ(Refusal(Change()),
            "variant request: a change needs one of order, window_s, at, deriv, channel, family or a "
            "family parameter");
  r = Change();
  r.id = "";
  r.order = 2;
  EXPECT_EQ(Refusal(r), "variant request: id is required");
  VariantRequest add;
  add.action = VariantRequest::Action::kAdd;
  add.id = "m9";
  add.estimator = "est";
  add.channel = "x1";
  EXPECT_EQ(Refusal(add), "variant request: window_s is required to add a variant");
}


TEST(VariantRequest, EveryFamilyIsAcceptedWithItsOwnParameters) {
  VariantRequest r = Change();
  r.family = "kalman";
  r.q = 1e4;
  EXPECT_EQ(Refusal(r), "");
  r = Change();
  r.family = "jacobi";
  r.alpha = 1.0;
  r.beta = 1.0;
  EXPECT_EQ(Refusal(r), "");
  r = Change();
  r.family = "levant";
  r.levant_order = 2;
  r.lipschitz = 3e5;
  EXPECT_EQ(Refusal(r), "");
  r = Change();
  r.family = "butterworth";
  r.filter_order = 2;
  r.cutoff_hz = 40;
  EXPECT_EQ(Refusal(r), "");
  r = Change();
  r.family = "ls";
  EXPECT_EQ(Refusal(r), "") << "a family alone is a change";
  VariantRequest add;
  add.action = VariantRequest::Action::kAdd;
  add.id = "k";
  add.estimator = "est";
  add.channel = "x1";
  add.family = "kalman";
  EXPECT_EQ(Refusal(add), "") << "a recursive family needs no window";
}

TEST(VariantRequest, BadFamilyParametersAreRefusedNamingTheMemberAndTheValue) {
  VariantRequest r = Change();
  r.family = "kalman";
  r.q = -1.0;
  EXPECT_EQ(Refusal(r), "variant request: kalman: q -1 is not positive");
  r = Change();
  r.family = "kalman";
  r.deriv = 2;
  r.chain_order = 2;
  EXPECT_EQ(Refusal(r).rfind("variant request: kalman: chain_order 2 is below deriv+1 = 3", 0), 0u) << Refusal(r);
  r = Change();
  r.family = "jacobi";
  r.alpha = -1.0;
  EXPECT_EQ(Refusal(r).rfind("variant request: jacobi: alpha -1 is not above -1", 0), 0u) << Refusal(r);
  r = Change();
  r.family = "levant";
  r.levant_order = 6;
  EXPECT_EQ(Refusal(r), "variant request: levant: levant_order 6 is above the supported maximum 5");
  r = Change();
  r.family = "butterworth";
  r.filter_order = 9;
  EXPECT_EQ(Refusal(r), "variant request: butterworth: filter_order 9 is outside 1..8");
  r = Change();
  r.family = "spline";
  EXPECT_EQ(Refusal(r), "variant request: family \"spline\" is not ls, jacobi, kalman, levant or butterworth");
  r = Change();
  r.family = "kalman";
  r.alpha = 1.0;
  EXPECT_EQ(Refusal(r), "variant request: alpha is not a parameter of family kalman");
  r = Change();
  r.q = 1e4;  // the variant's family is not known here
  EXPECT_EQ(Refusal(r).rfind("variant request: family is required with q", 0), 0u) << Refusal(r);
}

}  // namespace
}  // namespace derivlab::lab
