// derivlab/dds/status.h: the status counters and the event callback, filled by Cyclone's
// listeners on a real reader/writer pair.
#include "derivlab/dds/status.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <set>
#include <string>

#include "derivlab/dds/topic.h"
#include "derivlab/dds/waitset.h"
#include "derivlab/msg/topics.h"
#include "test_env.h"

namespace derivlab::dds {
namespace {
using testing::MakeMeasurement;
using testing::UseDomain;

TEST(Dds, DeadlineMissIsCountedOnBothSides) {
  UseDomain(31);
  Participant p;
  const double ts = 0.001;  // deadline StreamDeadlineS(ts) = 50 ms
  Writer<derivlab_msg_Measurement> writer(p, SensorStreamQos(ts));
  Reader<derivlab_msg_Measurement> reader(p, SensorStreamQos(ts, Delivery::kLossless));
  ASSERT_TRUE(writer.WaitForReaders(1, 10.0));
  ASSERT_TRUE(reader.WaitForWriters(1, 10.0));
  // Cyclone raises deadline events only on instances that got data: write one, then go silent.
  ASSERT_TRUE(writer.Write(MakeMeasurement(0)));
  const dds_time_t end = dds_time() + DDS_SECS(20);
  while (reader.counters().deadline_missed.load() < 2 && dds_time() < end)
    dds_sleepfor(DDS_MSECS(20));
  EXPECT_GE(reader.counters().deadline_missed.load(), 2u);
  EXPECT_GE(writer.counters().offered_deadline_missed.load(), 1u);
  // Writing again stops the misses: after a few samples in time the count no longer grows
  // by more than what the silence before it explains.
  const auto before = reader.counters().deadline_missed.load();
  for (int k = 1; k <= 20; ++k) {
    ASSERT_TRUE(writer.Write(MakeMeasurement(k)));
    dds_sleepfor(DDS_MSECS(5));
  }
  EXPECT_LE(reader.counters().deadline_missed.load(), before + 1);
}

TEST(Dds, WriterGoneIsSeenAsLivelinessLossAndInstanceGone) {
  UseDomain(33);
  Participant p;
  Reader<derivlab_msg_ServiceHealth> reader(p, HealthQos(0.5));
  bool gone = false;
  {
    Participant remote;
    Writer<derivlab_msg_ServiceHealth> writer(remote, HealthQos(0.5));
    ASSERT_TRUE(writer.WaitForReaders(1, 10.0));
    derivlab_msg_ServiceHealth h{};
    msg::SetName(h.service, "svc");
    ASSERT_TRUE(writer.Write(h));
    ASSERT_TRUE(writer.WaitForAcks(5.0));
    ASSERT_TRUE(reader.WaitForWriters(1, 10.0));
  }  // writer deleted
  const dds_time_t end = dds_time() + DDS_SECS(20);
  while ((!gone || reader.counters().liveliness_lost.load() < 1) && dds_time() < end) {
    reader.Take([&](const derivlab_msg_ServiceHealth& s, const SampleInfo& info) {
      if (info.instance_gone() && msg::GetName(s.service) == "svc") gone = true;
    });
    dds_sleepfor(DDS_MSECS(20));
  }
  EXPECT_TRUE(gone);
  EXPECT_GE(reader.counters().liveliness_lost.load(), 1u);
  EXPECT_EQ(reader.counters().alive_writers.load(), 0u);
}

TEST(StatusCounters, MatchedCountsPeersNowAndEverAndTheCallbackHearsIt) {
  UseDomain(177);
  Participant p;
  std::mutex mu;
  std::multiset<StatusEvent> events;
  Reader<derivlab_msg_Measurement> reader(
      p, SensorStreamQos(0.001, Delivery::kLossless), "test/status", [&](StatusEvent e, std::uint64_t) {
        const std::lock_guard<std::mutex> lock(mu);
        events.insert(e);
      });
  {
    Writer<derivlab_msg_Measurement> first(p, SensorStreamQos(0.001), "test/status");
    Writer<derivlab_msg_Measurement> second(p, SensorStreamQos(0.001), "test/status");
    ASSERT_TRUE(reader.WaitForWriters(2, 10.0));
    const dds_time_t end = dds_time() + DDS_SECS(10);
    while (reader.counters().matched.load() < 2 && dds_time() < end) dds_sleepfor(DDS_MSECS(10));
    EXPECT_EQ(reader.counters().matched.load(), 2u);
    EXPECT_EQ(first.counters().matched.load(), 1u);
    EXPECT_EQ(reader.counters().alive_writers.load(), 2u);
  }  // both writers deleted
  const dds_time_t end = dds_time() + DDS_SECS(10);
  while (reader.counters().matched.load() > 0 && dds_time() < end) dds_sleepfor(DDS_MSECS(10));
  EXPECT_EQ(reader.counters().matched.load(), 0u);
  EXPECT_EQ(reader.counters().matched_total.load(), 2u);
  // Writers deleted are lost for good, not "regained".
  EXPECT_EQ(reader.counters().liveliness_regained(), 0u);
  const std::lock_guard<std::mutex> lock(mu);
  EXPECT_GE(events.count(StatusEvent::kMatched), 2u);
}

TEST(StatusCounters, LivelinessRegainedCountsOnlyWritersThatCameBack) {
  StatusCounters c;
  c.matched_total = 2;            // two writers matched ...
  c.liveliness_alive_events = 2;  // ... and became alive once each
  EXPECT_EQ(c.liveliness_regained(), 0u);
  c.liveliness_lost = 1;          // one was lost
  EXPECT_EQ(c.liveliness_regained(), 0u);
  c.liveliness_alive_events = 3;  // and came back
  EXPECT_EQ(c.liveliness_regained(), 1u);
}

TEST(StatusCounters, AMatchTriggersAGuardConditionAWaitSetWaitsOn) {
  UseDomain(36);
  Participant p;
  GuardCondition matched(p);
  std::atomic<int> logged{0};
  Reader<derivlab_msg_Measurement> reader(
      p, SensorStreamQos(0.01, Delivery::kLossless), TopicTraits<derivlab_msg_Measurement>::kName,
      AlsoOnMatched([&](StatusEvent e, std::uint64_t) { if (e == StatusEvent::kMatched) logged++; },
                    [&] { matched.Trigger(); }));
  EXPECT_FALSE(matched.triggered());
  WaitSet ws(p);
  bool woke = false;
  ws.Attach(matched.get(), [&] {
    woke = true;
    matched.Reset();
  });
  Participant other;  // a peer that matches through discovery, later than this line
  Writer<derivlab_msg_Measurement> writer(other, SensorStreamQos(0.01, Delivery::kLossless));
  const auto t0 = std::chrono::steady_clock::now();
  while (!woke && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(10)) ws.WaitOnce(10.0);
  ASSERT_TRUE(woke);
  EXPECT_EQ(reader.matched(), 1u);
  EXPECT_GE(logged.load(), 1);  // the event still reaches the callback it wraps
}

TEST(StatusEvent, EveryKindHasItsWords) {
  EXPECT_STREQ(ToString(StatusEvent::kRequestedDeadlineMissed), "requested deadline missed");
  EXPECT_STREQ(ToString(StatusEvent::kOfferedDeadlineMissed), "offered deadline missed");
  EXPECT_STREQ(ToString(StatusEvent::kLivelinessLost), "liveliness lost");
  EXPECT_STREQ(ToString(StatusEvent::kLivelinessRegained), "liveliness regained");
  EXPECT_STREQ(ToString(StatusEvent::kLivelinessLostOwn), "own liveliness lost");
  EXPECT_STREQ(ToString(StatusEvent::kSampleLost), "sample lost");
  EXPECT_STREQ(ToString(StatusEvent::kSampleRejected), "sample rejected");
  EXPECT_STREQ(ToString(StatusEvent::kMatched), "matched");
}

}  // namespace
}  // namespace derivlab::dds
