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
  EXPECT_EQ(Refusal(Change()), "variant request: a change needs one of order, window_s, at, deriv, channel");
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

}  // namespace
}  // namespace derivlab::lab
