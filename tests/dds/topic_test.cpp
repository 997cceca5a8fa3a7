// derivlab/dds/topic.h: typed topics, writers and readers against real Cyclone DDS on loopback.
#include "derivlab/dds/topic.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "derivlab/dds/waitset.h"
#include "derivlab/msg/topics.h"
#include "test_env.h"

namespace derivlab::dds {
namespace {
using testing::MakeMeasurement;
using testing::UseDomain;

TEST(Dds, WriteReadRoundTripThroughAWaitSet) {
  UseDomain(30);
  Participant p;
  const double ts = 0.001;
  Writer<derivlab_msg_Measurement> writer(p, SensorStreamQos(ts, Delivery::kLossless));
  Reader<derivlab_msg_Measurement> reader(p, SensorStreamQos(ts, Delivery::kLossless));
  ASSERT_TRUE(writer.WaitForReaders(1, 10.0));
  constexpr int kCount = 200;
  for (int k = 0; k < kCount; ++k) ASSERT_TRUE(writer.Write(MakeMeasurement(k)));

  GuardCondition stop(p);
  WaitSet ws(p);
  std::vector<std::uint64_t> seqs;
  ws.Attach(reader.condition(), [&] {
    reader.Take([&](const derivlab_msg_Measurement& m, const SampleInfo& info) {
      if (!info.valid_data) return;
      seqs.push_back(m.seq);
      EXPECT_EQ(msg::GetName(m.source), "test-plant");
      ASSERT_EQ(m.count, 2);
      EXPECT_EQ(msg::GetName(m.channels[1].name), "x2");
      EXPECT_DOUBLE_EQ(m.channels[0].value, std::sin(m.t_s));
      if (seqs.size() == kCount) stop.Trigger();
    });
  });
  ws.AttachStop(stop);
  const bool timed_out = ws.Run(20.0);
  EXPECT_FALSE(timed_out) << "only " << seqs.size() << " of " << kCount << " samples arrived";
  ASSERT_EQ(seqs.size(), static_cast<std::size_t>(kCount));
  for (int k = 0; k < kCount; ++k) EXPECT_EQ(seqs[k], static_cast<std::uint64_t>(k));
  EXPECT_EQ(reader.counters().samples_lost.load(), 0u);
}

TEST(Dds, DataListenerTakesEverySampleAndStopsWhenItsScopeEnds) {
  UseDomain(34);
  Participant p;
  Writer<derivlab_msg_Measurement> writer(p, SensorStreamQos(0.001, Delivery::kLossless));
  Reader<derivlab_msg_Measurement> reader(p, SensorStreamQos(0.001, Delivery::kLossless));
  ASSERT_TRUE(writer.WaitForReaders(1, 10.0));
  ASSERT_TRUE(writer.Write(MakeMeasurement(0)));  // before the listener: handed over at once
  std::atomic<int> taken{0};
  {
    const Reader<derivlab_msg_Measurement>::ListenerScope scope(reader);
    reader.SetDataListener([&] {
      reader.Take([&](const derivlab_msg_Measurement&, const SampleInfo& info) {
        if (info.valid_data) ++taken;
      });
    });
    for (int k = 1; k < 50; ++k) ASSERT_TRUE(writer.Write(MakeMeasurement(k)));
    for (int i = 0; i < 1000 && taken.load() < 50; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    EXPECT_EQ(taken.load(), 50);
  }  // the scope removed the listener: later samples stay in the reader
  ASSERT_TRUE(writer.Write(MakeMeasurement(50)));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_EQ(taken.load(), 50);
  int left = 0;
  reader.Take([&](const derivlab_msg_Measurement& m, const SampleInfo& info) {
    if (info.valid_data && m.seq == 50) ++left;
  });
  EXPECT_EQ(left, 1);
}

TEST(Dds, AThrowingDataListenerIsReportedNotFatal) {
  // An exception must not unwind through Cyclone's C code (that would abort the process): the
  // first one is kept for the owner and its error hook runs.
  UseDomain(35);
  Participant p;
  Writer<derivlab_msg_Measurement> writer(p, SensorStreamQos(0.001, Delivery::kLossless));
  Reader<derivlab_msg_Measurement> reader(p, SensorStreamQos(0.001, Delivery::kLossless));
  ASSERT_TRUE(writer.WaitForReaders(1, 10.0));
  std::atomic<int> errors{0};
  reader.SetDataListener(
      [&] {
        reader.Take([](const derivlab_msg_Measurement& m, const SampleInfo&) {
          throw std::runtime_error("bad sample " + std::to_string(m.seq));
        });
      },
      [&] { ++errors; });
  ASSERT_TRUE(writer.Write(MakeMeasurement(7)));
  for (int i = 0; i < 500 && errors.load() == 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  reader.SetDataListener({});
  EXPECT_GE(errors.load(), 1);
  try {
    reader.RethrowListenerError();
    ADD_FAILURE() << "no error kept";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "bad sample 7");
  }
  EXPECT_NO_THROW(reader.RethrowListenerError());  // once
}

TEST(Topic, DefaultNameIsTheTraitsNameAndAnotherNameIsKept) {
  UseDomain(178);
  Participant p;
  Writer<derivlab_msg_Measurement> writer(p, SensorStreamQos(0.001));
  EXPECT_EQ(writer.topic_name(), "derivlab/measurement");
  const Topic<derivlab_msg_Measurement> again(p);  // the same name and type again: allowed
  EXPECT_EQ(again.name(), "derivlab/measurement");
  Reader<derivlab_msg_Measurement> reader(p, SensorStreamQos(0.001), "test/other_name");
  EXPECT_EQ(reader.topic_name(), "test/other_name");
  char name[64] = {};
  ASSERT_GE(dds_get_name(dds_get_topic(reader.get()), name, sizeof name), 0);
  EXPECT_STREQ(name, "test/other_name");
}

TEST(Topic, DisposeIsSeenByTheReaderAsInstanceGone) {
  UseDomain(178);
  Participant p;
  Writer<derivlab_msg_ServiceHealth> writer(p, HealthQos(0.0), "test/dispose");
  Reader<derivlab_msg_ServiceHealth> reader(p, HealthQos(0.0), "test/dispose");
  ASSERT_TRUE(writer.WaitForReaders(1, 10.0));
  derivlab_msg_ServiceHealth h{};
  msg::SetName(h.service, "svc");
  ASSERT_TRUE(writer.Write(h));
  writer.Dispose(h);
  ASSERT_TRUE(writer.WaitForAcks(5.0));
  bool alive_seen = false, gone_seen = false;
  const dds_time_t end = dds_time() + DDS_SECS(10);
  while (!gone_seen && dds_time() < end) {
    reader.Take([&](const derivlab_msg_ServiceHealth& s, const SampleInfo& info) {
      EXPECT_EQ(msg::GetName(s.service), "svc");
      if (info.valid_data) alive_seen = true;
      if (info.instance_gone()) gone_seen = true;
    });
    dds_sleepfor(DDS_MSECS(10));
  }
  EXPECT_TRUE(alive_seen);
  EXPECT_TRUE(gone_seen);
}

using Clock = std::chrono::steady_clock;
double SecondsSince(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// The wait blocks on the matched status: it returns once a peer that did not exist when it began
// matched, long before its timeout. Bounds are generous (a loaded machine); only "after the peer
// appeared" and "well before the timeout" are asserted.
TEST(Topic, WaitForReadersReturnsOnceAReaderAppearsFromAnotherThread) {
  UseDomain(178);
  Participant p;
  Writer<derivlab_msg_Measurement> writer(p, SensorStreamQos(0.001), "test/wait_readers");
  std::optional<Participant> peer;
  std::optional<Reader<derivlab_msg_Measurement>> reader;
  const auto start = Clock::now();
  std::thread late([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    peer.emplace();
    reader.emplace(*peer, SensorStreamQos(0.001, Delivery::kLossless), "test/wait_readers");
  });
  const bool matched = writer.WaitForReaders(1, 120.0);
  const double waited_s = SecondsSince(start);
  late.join();
  ASSERT_TRUE(matched);
  EXPECT_GE(writer.matched(), 1u);
  EXPECT_GE(waited_s, 0.5);   // it did wait for the reader
  EXPECT_LT(waited_s, 60.0);  // woken by the match, not by the 120 s timeout
}

TEST(Topic, WaitForTaggedReaderWaitsForTheReaderWithThatUserData) {
  UseDomain(178);
  Participant p;
  Writer<derivlab_msg_Measurement> writer(p, SensorStreamQos(0.001), "test/wait_tagged");
  Reader<derivlab_msg_Measurement> untagged(p, SensorStreamQos(0.001, Delivery::kLossless),
                                            "test/wait_tagged");
  ASSERT_TRUE(writer.WaitForReaders(1, 60.0));
  EXPECT_FALSE(writer.WaitForTaggedReader(kRecorderTag, 0.3)) << "an untagged reader does not count";
  std::optional<Participant> peer;
  std::optional<Reader<derivlab_msg_Measurement>> tagged;
  std::thread late([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    peer.emplace();
    Qos q = SensorStreamQos(0.001, Delivery::kLossless);
    q.UserData(kRecorderTag);
    tagged.emplace(*peer, q, "test/wait_tagged");
  });
  const auto start = Clock::now();
  const bool matched = writer.WaitForTaggedReader(kRecorderTag, 120.0);
  const double waited_s = SecondsSince(start);
  late.join();
  ASSERT_TRUE(matched);
  EXPECT_EQ(writer.matched(), 2u);
  EXPECT_LT(waited_s, 60.0);  // woken by the match, not by the 120 s timeout
  EXPECT_FALSE(writer.WaitForTaggedReader("another-tag", 0.0));
}

TEST(Topic, WaitForWritersReturnsOnceAWriterAppearsFromAnotherThread) {
  UseDomain(178);
  Participant p;
  Reader<derivlab_msg_Measurement> reader(p, SensorStreamQos(0.001, Delivery::kLossless), "test/wait_writers");
  std::optional<Participant> peer;
  std::optional<Writer<derivlab_msg_Measurement>> writer;
  const auto start = Clock::now();
  std::thread late([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    peer.emplace();
    writer.emplace(*peer, SensorStreamQos(0.001), "test/wait_writers");
  });
  const bool matched = reader.WaitForWriters(1, 120.0);
  const double waited_s = SecondsSince(start);
  late.join();
  ASSERT_TRUE(matched);
  EXPECT_GE(reader.matched(), 1u);
  EXPECT_GE(waited_s, 0.5);
  EXPECT_LT(waited_s, 60.0);  // woken by the match, not by the 120 s timeout
}

TEST(Topic, WaitForReadersIsFalseAtItsTimeoutAndTrueAtOnceWhenAlreadyMatched) {
  UseDomain(178);
  Participant p;
  Writer<derivlab_msg_Measurement> writer(p, SensorStreamQos(0.001), "test/wait_timeout");
  auto start = Clock::now();
  EXPECT_FALSE(writer.WaitForReaders(1, 0.3));  // nobody reads this topic
  double waited_s = SecondsSince(start);
  EXPECT_GE(waited_s, 0.3);
  EXPECT_LT(waited_s, 30.0);
  EXPECT_FALSE(writer.WaitForReaders(1, 0.0));  // no timeout: does not block
  EXPECT_FALSE(writer.WaitForReaders(1, -1.0));

  Reader<derivlab_msg_Measurement> reader(p, SensorStreamQos(0.001, Delivery::kLossless), "test/wait_timeout");
  ASSERT_TRUE(writer.WaitForReaders(1, 60.0));
  EXPECT_TRUE(writer.WaitForReaders(1, 0.0));  // already matched: true without waiting
  start = Clock::now();
  EXPECT_FALSE(writer.WaitForReaders(2, 0.3));  // one reader is not two
  waited_s = SecondsSince(start);
  EXPECT_GE(waited_s, 0.3);
  EXPECT_LT(waited_s, 30.0);
}

}  // namespace
}  // namespace derivlab::dds
