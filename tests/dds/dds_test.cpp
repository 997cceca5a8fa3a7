// The RAII layer over Cyclone DDS: real participants on loopback (CYCLONEDDS_URI from ctest),
// each test on its own domain so tests can run in parallel.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "derivlab/dds/qos.h"
#include "derivlab/dds/waitset.h"
#include "derivlab/msg/topics.h"

namespace derivlab::dds {
namespace {

// Domains 10-39 belong to the lab backbone's tests; these in-process ones use 30-35.
void UseDomain(int d) {
  setenv("DERIVLAB_DOMAIN", std::to_string(d).c_str(), 1);
  // Hard rule: loopback only. ctest sets the profile; a hand-run test binary gets it here.
  const char* uri = std::getenv("CYCLONEDDS_URI");
  if (uri == nullptr || *uri == '\0')
    setenv("CYCLONEDDS_URI", "file://" DERIVLAB_SOURCE_DIR "/deploy/cyclonedds/loopback.xml", 1);
}

derivlab_msg_Measurement MakeMeasurement(std::uint64_t seq) {
  derivlab_msg_Measurement m{};
  msg::SetName(m.source, "test-plant");
  m.seq = seq;
  m.ts_s = 0.001;
  m.t_s = static_cast<double>(seq) * m.ts_s;
  m.pub_time_ns = WallTimeNs();
  m.count = 2;
  msg::SetName(m.channels[0].name, "x1");
  m.channels[0].value = std::sin(m.t_s);
  msg::SetName(m.channels[1].name, "x2");
  m.channels[1].value = std::cos(m.t_s);
  return m;
}

TEST(Participant, DefaultJoinsTheDomainOfDerivlabDomainAndRefusesABadOne) {
  UseDomain(30);
  {
    Participant p;
    EXPECT_EQ(p.domain(), 30u);
  }
  setenv("DERIVLAB_DOMAIN", "seven", 1);
  try {
    Participant p;
    FAIL() << "joined a domain for DERIVLAB_DOMAIN=seven";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("DERIVLAB_DOMAIN: value \"seven\""), std::string::npos) << e.what();
  }
  unsetenv("DERIVLAB_DOMAIN");
}

TEST(Names, BoundedStringsTruncateAndRoundTrip) {
  derivlab_msg_Measurement m{};
  msg::SetName(m.source, "plant");
  EXPECT_EQ(msg::GetName(m.source), "plant");
  const std::string longer(40, 'z');
  msg::SetName(m.source, longer);
  EXPECT_EQ(msg::GetName(m.source).size(), msg::kMaxNameLength);
}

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

TEST(Dds, TransientLocalLateJoinerGetsTheCurrentControl) {
  UseDomain(32);
  Participant p;
  Writer<derivlab_msg_EstimatorControl> writer(p, ControlQos());
  derivlab_msg_EstimatorControl c{};
  msg::SetName(c.variant_id, "m1");
  c.action = derivlab_msg_CONTROL_CHANGE;
  c.order = 1;
  ASSERT_TRUE(writer.Write(c));
  c.order = 2;  // the newest per key is what a late joiner must get
  ASSERT_TRUE(writer.Write(c));
  derivlab_msg_EstimatorControl other{};
  msg::SetName(other.variant_id, "m2");
  other.action = derivlab_msg_CONTROL_ADD;
  other.order = 3;
  ASSERT_TRUE(writer.Write(other));

  // A second participant joins after the writes.
  Participant late;
  Reader<derivlab_msg_EstimatorControl> reader(late, ControlQos());
  std::vector<std::pair<std::string, int>> got;
  const dds_time_t end = dds_time() + DDS_SECS(20);
  while (got.size() < 2 && dds_time() < end) {
    reader.Take([&](const derivlab_msg_EstimatorControl& s, const SampleInfo& info) {
      if (info.valid_data) got.emplace_back(std::string(msg::GetName(s.variant_id)), s.order);
    });
    dds_sleepfor(DDS_MSECS(20));
  }
  ASSERT_EQ(got.size(), 2u);
  std::sort(got.begin(), got.end());
  EXPECT_EQ(got[0], std::make_pair(std::string("m1"), 2));
  EXPECT_EQ(got[1], std::make_pair(std::string("m2"), 3));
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

TEST(Dds, CreatingAnEntityOnABadParentThrowsWithTheReturnCode) {
  try {
    Entity e(dds_create_waitset(123456), "dds_create_waitset");
    FAIL() << "no exception";
  } catch (const DdsError& e) {
    EXPECT_LT(e.code(), 0);
    EXPECT_NE(std::string(e.what()).find("dds_create_waitset: "), std::string::npos);
  }
}

}  // namespace
}  // namespace derivlab::dds
