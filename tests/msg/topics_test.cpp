// derivlab/msg/topics.h: bounded names, the service-state words, and each type's topic name.
#include "derivlab/msg/topics.h"

#include <gtest/gtest.h>

#include <string>

namespace derivlab::msg {
namespace {

TEST(Names, BoundedStringsTruncateAndRoundTrip) {
  derivlab_msg_Measurement m{};
  SetName(m.source, "plant");
  EXPECT_EQ(GetName(m.source), "plant");
  const std::string longer(40, 'z');
  SetName(m.source, longer);
  EXPECT_EQ(GetName(m.source).size(), kMaxNameLength);
}

TEST(Names, TruncationKeepsTheFirst31BytesAndAShorterNameReplacesALongerOne) {
  derivlab_msg_Measurement m{};
  static_assert(sizeof(m.source) == kMaxNameLength + 1);
  const std::string exact(31, 'a');
  SetName(m.source, exact);
  EXPECT_EQ(GetName(m.source), exact);
  SetName(m.source, "0123456789012345678901234567890123456789");
  EXPECT_EQ(GetName(m.source), "0123456789012345678901234567890");
  EXPECT_EQ(m.source[kMaxNameLength], '\0');
  SetName(m.source, "x1");
  EXPECT_EQ(GetName(m.source), "x1");
  SetName(m.source, "");
  EXPECT_EQ(GetName(m.source), "");
}

TEST(Names, GetNameStopsAtTheFieldEndWithoutATerminator) {
  derivlab_msg_Measurement m{};
  for (char& c : m.source) c = 'q';  // what a malformed sample could carry
  EXPECT_EQ(GetName(m.source), std::string(sizeof(m.source), 'q'));
}

TEST(ServiceStateName, NamesEveryStateAndUnknownValues) {
  EXPECT_STREQ(ServiceStateName(derivlab_msg_SERVICE_STARTING), "starting");
  EXPECT_STREQ(ServiceStateName(derivlab_msg_SERVICE_RUNNING), "running");
  EXPECT_STREQ(ServiceStateName(derivlab_msg_SERVICE_DEGRADED), "degraded");
  EXPECT_STREQ(ServiceStateName(derivlab_msg_SERVICE_STOPPING), "stopping");
  EXPECT_STREQ(ServiceStateName(99), "unknown");
  EXPECT_STREQ(ServiceStateName(-1), "unknown");
}

// Every process finds the others by these names: a change breaks a mixed deployment.
TEST(TopicTraits, EachTypeHasItsTopicNameAndDescriptor) {
  using dds::TopicTraits;
  EXPECT_STREQ(TopicTraits<derivlab_msg_Measurement>::kName, "derivlab/measurement");
  EXPECT_STREQ(TopicTraits<derivlab_msg_GroundTruth>::kName, "derivlab/ground_truth");
  EXPECT_STREQ(TopicTraits<derivlab_msg_Estimate>::kName, "derivlab/estimate");
  EXPECT_STREQ(TopicTraits<derivlab_msg_EstimatorControl>::kName, "derivlab/estimator_control");
  EXPECT_STREQ(TopicTraits<derivlab_msg_ControlCommand>::kName, "derivlab/control_command");
  EXPECT_STREQ(TopicTraits<derivlab_msg_FaultReport>::kName, "derivlab/fault_report");
  EXPECT_STREQ(TopicTraits<derivlab_msg_ServiceHealth>::kName, "derivlab/health");
  EXPECT_STREQ(TopicTraits<derivlab_msg_LabEvent>::kName, "derivlab/lab_event");
  EXPECT_STREQ(TopicTraits<derivlab_msg_VariantSummary>::kName, "derivlab/variant_summary");
  EXPECT_STREQ(TopicTraits<derivlab_msg_TimingStats>::kName, "derivlab/timing");
  EXPECT_EQ(TopicTraits<derivlab_msg_Measurement>::descriptor(), &derivlab_msg_Measurement_desc);
  EXPECT_STREQ(TopicTraits<derivlab_msg_Measurement>::descriptor()->m_typename, "derivlab::msg::Measurement");
  EXPECT_STREQ(TopicTraits<derivlab_msg_LabEvent>::descriptor()->m_typename, "derivlab::msg::LabEvent");
  EXPECT_STREQ(TopicTraits<derivlab_msg_VariantSummary>::descriptor()->m_typename,
               "derivlab::msg::VariantSummary");
  EXPECT_EQ(TopicTraits<derivlab_msg_Measurement>::descriptor()->m_size, sizeof(derivlab_msg_Measurement));
}

}  // namespace
}  // namespace derivlab::msg
