// derivlab-estimator's judgement of estimator-control requests (services/estimator/
// control_request.h) on a variant bank, without DDS: what is accepted, what is refused and
// why, and that a refusal changes nothing.
#include "control_request.h"

#include <gtest/gtest.h>

#include <set>
#include <string>

namespace derivlab::estimator_service {
namespace {

constexpr double kTs = 0.01;

derivlab_msg_EstimatorControl Request(derivlab_msg_ControlAction action, const char* id) {
  derivlab_msg_EstimatorControl c{};
  c.action = action;
  msg::SetName(c.variant_id, id);
  msg::SetName(c.estimator, "est");
  msg::SetName(c.channel, "x1");
  c.deriv = 1;
  c.order = 2;
  c.window_s = 0.05;
  return c;
}

struct Fixture : ::testing::Test {
  estimator::VariantBank bank{kTs, 0.01, 0.2};
  std::set<std::string, std::less<>> known{"x1", "x2"};
  ControlContext context{"est", "chen", kTs, known};
};

TEST_F(Fixture, AnAddOnAKnownChannelHostsTheVariant) {
  const ControlOutcome o = ApplyControl(bank, Request(derivlab_msg_CONTROL_ADD, "m1"), context);
  EXPECT_TRUE(o.for_me);
  EXPECT_EQ(o.refusal, "");
  ASSERT_TRUE(bank.Has("m1"));
  EXPECT_EQ(bank.Find("m1")->order, 2);
  EXPECT_NE(o.done.find("added variant m1 on x1"), std::string::npos) << o.done;
}

TEST_F(Fixture, AnAddOnAnUnknownChannelIsRefusedNamingTheKnownOnes) {
  auto c = Request(derivlab_msg_CONTROL_ADD, "m1");
  msg::SetName(c.channel, "x9");
  const ControlOutcome o = ApplyControl(bank, c, context);
  EXPECT_TRUE(o.unknown_channel);
  EXPECT_NE(o.refusal.find("\"x9\""), std::string::npos) << o.refusal;
  EXPECT_NE(o.refusal.find("x1, x2"), std::string::npos) << o.refusal;
  EXPECT_FALSE(bank.Has("m1"));
}

TEST_F(Fixture, AParameterOfAnotherFamilyIsRefusedAndTheVariantKept) {
  ApplyControl(bank, Request(derivlab_msg_CONTROL_ADD, "m1"), context);
  auto c = Request(derivlab_msg_CONTROL_CHANGE, "m1");
  c.params_given = derivlab_msg_PARAM_Q;
  c.params.q = 1e4;
  const ControlOutcome o = ApplyControl(bank, c, context);
  EXPECT_FALSE(o.unknown_channel);
  EXPECT_NE(o.refusal.find("is not a parameter of family ls"), std::string::npos) << o.refusal;
  EXPECT_EQ(bank.Find("m1")->family, estimator::Family::kLeastSquares);
}

TEST_F(Fixture, ARemoveOfAVariantNotHostedListsTheHostedOnes) {
  ApplyControl(bank, Request(derivlab_msg_CONTROL_ADD, "m1"), context);
  const ControlOutcome o = ApplyControl(bank, Request(derivlab_msg_CONTROL_REMOVE, "m7"), context);
  EXPECT_NE(o.refusal.find("hosts no variant \"m7\" (hosted: m1)"), std::string::npos) << o.refusal;
  const ControlOutcome removed = ApplyControl(bank, Request(derivlab_msg_CONTROL_REMOVE, "m1"), context);
  EXPECT_EQ(removed.refusal, "");
  ASSERT_TRUE(removed.removed);
  EXPECT_EQ(removed.removed->first, "m1");
  EXPECT_EQ(removed.removed->second, "x1");
  EXPECT_FALSE(bank.Has("m1"));
}

TEST_F(Fixture, ARequestForAnotherEstimatorIsNotAnswered) {
  auto c = Request(derivlab_msg_CONTROL_ADD, "m1");
  msg::SetName(c.estimator, "other");
  const ControlOutcome o = ApplyControl(bank, c, context);
  EXPECT_FALSE(o.for_me);
  EXPECT_FALSE(bank.Has("m1"));
}

TEST_F(Fixture, ARepeatedIdenticalAddIsNothingToDo) {
  ApplyControl(bank, Request(derivlab_msg_CONTROL_ADD, "m1"), context);
  const ControlOutcome o = ApplyControl(bank, Request(derivlab_msg_CONTROL_ADD, "m1"), context);
  EXPECT_TRUE(o.for_me);
  EXPECT_EQ(o.refusal, "");
  EXPECT_EQ(o.done, "");
  EXPECT_EQ(bank.size(), 1u);
}

}  // namespace
}  // namespace derivlab::estimator_service
