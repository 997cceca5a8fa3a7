// PeerWatch: a reader's peer writer counts as lost once it unmatched, or stayed not alive past
// the grace; in one process on its own loopback DDS domain (91).
#include "derivlab/service/peer_watch.h"

#include <gtest/gtest.h>

#include <chrono>
#include <optional>

#include "derivlab/dds/qos.h"
#include "derivlab/dds/topic.h"
#include "derivlab/dds/waitset.h"
#include "derivlab/msg/topics.h"

namespace derivlab::service {
namespace {

using Clock = PeerWatch::Clock;

// Waits up to `timeout_s` on the watch's condition until Lost() says something; returns it.
std::string WaitLost(dds::Participant& p, PeerWatch& watch, const dds::StatusCounters& c, double timeout_s) {
  dds::WaitSet ws(p);
  ws.Attach(watch.condition(), [&] { watch.Reset(); });
  const auto end = Clock::now() + std::chrono::duration<double>(timeout_s);
  for (;;) {
    const std::string why = watch.Lost(c);
    if (!why.empty() || Clock::now() >= end) return why;
    ws.WaitOnce(std::min(watch.DueInS().value_or(0.1), 0.1));
  }
}

TEST(PeerWatch, NothingIsLostBeforeAWriterEverMatched) {
  dds::Participant p(91);
  PeerWatch watch(p, "the command writer");
  dds::Reader<derivlab_msg_ControlCommand> reader(p, dds::CommandQos(10.0), "test/peer_watch_none", watch.Wrap({}));
  EXPECT_EQ(watch.Lost(reader.counters()), "");
  EXPECT_FALSE(watch.DueInS().has_value());
}

TEST(PeerWatch, AWriterThatIsDeletedIsLostAsNotMatchedAnyMore) {
  dds::Participant p(91);
  PeerWatch watch(p, "the command writer");
  dds::Reader<derivlab_msg_ControlCommand> reader(p, dds::CommandQos(10.0), "test/peer_watch_deleted", watch.Wrap({}));
  {
    dds::Writer<derivlab_msg_ControlCommand> writer(p, dds::CommandQos(10.0), "test/peer_watch_deleted");
    ASSERT_TRUE(reader.WaitForWriters(1, 10.0));
    EXPECT_EQ(watch.Lost(reader.counters()), "");
  }
  const std::string why = WaitLost(p, watch, reader.counters(), 10.0);
  EXPECT_NE(why.find("the command writer is not matched any more"), std::string::npos) << why;
}

TEST(PeerWatch, AWriterNotAliveCountsAsLostOnlyAfterTheGrace) {
  // The counters as the reader's listener leaves them when its only writer's lease ran out.
  dds::Participant p(91);
  PeerWatch watch(p, "the measurement writer", 0.5);
  dds::StatusCounters c;
  c.matched = 1;
  c.matched_total = 1;
  c.liveliness_lost = 1;
  c.alive_writers = 0;
  const auto t0 = Clock::now();
  EXPECT_EQ(watch.Lost(c, t0), "");
  ASSERT_TRUE(watch.DueInS(t0).has_value());
  EXPECT_DOUBLE_EQ(*watch.DueInS(t0), 0.5);
  EXPECT_EQ(watch.Lost(c, t0 + std::chrono::milliseconds(400)), "");
  const std::string why = watch.Lost(c, t0 + std::chrono::milliseconds(600));
  EXPECT_NE(why.find("the measurement writer lost its liveliness"), std::string::npos) << why;
  // Alive again (its next sample) before the grace ran out: not lost, the grace starts anew.
  c.alive_writers = 1;
  EXPECT_EQ(watch.Lost(c, t0 + std::chrono::milliseconds(700)), "");
  EXPECT_FALSE(watch.DueInS().has_value());
}

}  // namespace
}  // namespace derivlab::service
