// derivlab/service/input_clock.h: a service's start-up and silence timeouts, on a given clock.
#include "derivlab/service/input_clock.h"

#include <gtest/gtest.h>

namespace derivlab::service {
namespace {

using std::chrono::milliseconds;
using Clock = InputClock::Clock;

TEST(InputClock, NeverHeardExpiresAsAStartTimeout) {
  const Clock::time_point t0 = Clock::now();
  InputClock c(2.0, 0.5);
  c.Start(t0);
  EXPECT_FALSE(c.Expired(t0 + milliseconds(1999)));
  const auto x = c.Expired(t0 + milliseconds(2100));
  ASSERT_TRUE(x);
  EXPECT_EQ(x->reason, EndReason::kStartTimeout);
  EXPECT_NEAR(x->quiet_s, 2.1, 1e-9);
}

TEST(InputClock, HeardThenQuietExpiresAsSilenceCountedFromTheLastProgress) {
  const Clock::time_point t0 = Clock::now();
  InputClock c(2.0, 0.5);
  c.Start(t0);
  c.Heard(t0 + milliseconds(1500));
  EXPECT_FALSE(c.Expired(t0 + milliseconds(1900))) << "silence counts from the first sample, not the start";
  c.Heard(t0 + milliseconds(1900));  // later samples are no progress by themselves
  const auto x = c.Expired(t0 + milliseconds(2100));
  ASSERT_TRUE(x);
  EXPECT_EQ(x->reason, EndReason::kPeerSilent);
  c.Progress(t0 + milliseconds(2100));
  EXPECT_FALSE(c.Expired(t0 + milliseconds(2500)));
  EXPECT_TRUE(c.Expired(t0 + milliseconds(2700)));
  EXPECT_TRUE(c.heard());
}

TEST(InputClock, StartRestartsTheWaitWithoutHearing) {
  const Clock::time_point t0 = Clock::now();
  InputClock c(1.0, 1.0);
  c.Start(t0);
  c.Start(t0 + milliseconds(900));
  EXPECT_FALSE(c.Expired(t0 + milliseconds(1500)));
  EXPECT_FALSE(c.heard());
}

}  // namespace
}  // namespace derivlab::service
