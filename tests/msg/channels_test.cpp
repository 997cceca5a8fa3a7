#include "derivlab/msg/channels.h"

#include <gtest/gtest.h>

namespace derivlab::msg {
namespace {

TEST(ChannelValuesTest, GivesTheCountedChannelsByName) {
  derivlab_msg_Measurement m{};
  SetName(m.channels[0].name, "x");
  m.channels[0].value = 0.5;
  SetName(m.channels[1].name, "phi");
  m.channels[1].value = 3.1;
  SetName(m.channels[2].name, "beyond-count");
  m.count = 2;
  const auto v = ChannelValues(m);
  ASSERT_EQ(v.size(), 2u);
  EXPECT_EQ(v[0].first, "x");
  EXPECT_DOUBLE_EQ(v[0].second, 0.5);
  EXPECT_EQ(v[1].first, "phi");
  EXPECT_DOUBLE_EQ(v[1].second, 3.1);
}

TEST(ChannelValuesTest, ACountAboveTheArrayIsClamped) {
  derivlab_msg_Measurement m{};
  m.count = 200;  // a bad sample must not read past channels[]
  EXPECT_EQ(ChannelValues(m).size(), static_cast<std::size_t>(derivlab_msg_MAX_CHANNELS));
}

}  // namespace
}  // namespace derivlab::msg
