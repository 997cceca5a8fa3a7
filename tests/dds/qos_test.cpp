// derivlab/dds/qos.h: the presets match their own reader/writer pairs and keep what they
// promise for late joiners.
#include "derivlab/dds/qos.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <utility>
#include <vector>

#include "derivlab/dds/topic.h"
#include "derivlab/dds/waitset.h"
#include "derivlab/msg/topics.h"
#include "test_env.h"

namespace derivlab::dds {
namespace {
using testing::UseDomain;

TEST(StreamDeadlineS, IsTenSamplingPeriodsButAtLeastFiftyMilliseconds) {
  EXPECT_DOUBLE_EQ(StreamDeadlineS(0.001), 0.05);
  EXPECT_DOUBLE_EQ(StreamDeadlineS(0.01), 0.1);
  EXPECT_DOUBLE_EQ(StreamDeadlineS(0.1), 1.0);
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

TEST(EventQos, ALateJoinerGetsEveryEventInOrder) {
  UseDomain(175);
  Participant p;
  Writer<derivlab_msg_LabEvent> writer(p, EventQos());
  constexpr int kEvents = 50;
  for (int k = 1; k <= kEvents; ++k) {
    derivlab_msg_LabEvent e{};
    msg::SetName(e.source, "controller");  // one key: keep-last would leave only the newest
    e.seq = static_cast<unsigned long long>(k);
    e.kind = derivlab_msg_EVENT_PHASE;
    e.step = static_cast<unsigned long long>(10 * k);
    ASSERT_TRUE(writer.Write(e));
  }

  Participant late;  // joins after all 50 were written
  Reader<derivlab_msg_LabEvent> reader(late, EventQos());
  std::vector<unsigned long long> seqs;
  const dds_time_t end = dds_time() + DDS_SECS(20);
  while (seqs.size() < kEvents && dds_time() < end) {
    reader.Take([&](const derivlab_msg_LabEvent& e, const SampleInfo& info) {
      if (!info.valid_data) return;
      EXPECT_EQ(msg::GetName(e.source), "controller");
      EXPECT_EQ(e.step, 10 * e.seq);
      seqs.push_back(e.seq);
    });
    dds_sleepfor(DDS_MSECS(20));
  }
  ASSERT_EQ(seqs.size(), static_cast<std::size_t>(kEvents));
  for (int k = 0; k < kEvents; ++k) EXPECT_EQ(seqs[k], static_cast<unsigned long long>(k + 1)) << k;
}

TEST(SummaryQos, ALateJoinerGetsOnlyTheNewestSummaryOfEveryVariant) {
  UseDomain(175);
  const Qos q = SummaryQos();
  dds_reliability_kind_t rel{};
  dds_duration_t blocking = 0;
  ASSERT_TRUE(dds_qget_reliability(q.get(), &rel, &blocking));
  EXPECT_EQ(rel, DDS_RELIABILITY_RELIABLE);
  dds_durability_kind_t dur{};
  ASSERT_TRUE(dds_qget_durability(q.get(), &dur));
  EXPECT_EQ(dur, DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_history_kind_t hist{};
  int32_t depth = 0;
  ASSERT_TRUE(dds_qget_history(q.get(), &hist, &depth));
  EXPECT_EQ(hist, DDS_HISTORY_KEEP_LAST);
  EXPECT_EQ(depth, 1);

  Participant p;
  Writer<derivlab_msg_VariantSummary> writer(p, SummaryQos());
  EXPECT_EQ(writer.topic_name(), "derivlab/variant_summary");
  auto summary = [](const char* id, unsigned long long seq) {
    derivlab_msg_VariantSummary v{};
    msg::SetName(v.variant_id, id);
    v.seq = seq;
    v.received = 100 * seq;
    return v;
  };
  for (unsigned long long seq = 1; seq <= 3; ++seq) ASSERT_TRUE(writer.Write(summary("vel-x", seq)));
  ASSERT_TRUE(writer.Write(summary("vel-phi", 1)));

  Participant late;  // joins after every write
  Reader<derivlab_msg_VariantSummary> reader(late, SummaryQos());
  WaitSet ws(late);
  std::vector<std::pair<std::string, unsigned long long>> got;
  ws.Attach(reader.condition(), [&] {
    reader.Take([&](const derivlab_msg_VariantSummary& v, const SampleInfo& info) {
      if (!info.valid_data) return;
      EXPECT_EQ(v.received, 100 * v.seq);
      got.emplace_back(std::string(msg::GetName(v.variant_id)), v.seq);
    });
  });
  const dds_time_t end = dds_time() + DDS_SECS(20);
  while (got.size() < 2 && dds_time() < end) ws.WaitOnce(1.0);
  ws.WaitOnce(0.2);  // nothing older may follow
  std::sort(got.begin(), got.end());
  ASSERT_EQ(got.size(), 2u) << ::testing::PrintToString(got);
  EXPECT_EQ(got[0], std::make_pair(std::string("vel-phi"), 1ull));
  EXPECT_EQ(got[1], std::make_pair(std::string("vel-x"), 3ull));
}

// Waits until `writer` saw a reader whose requested QoS it cannot offer.
template <class T>
bool WaitIncompatible(const Writer<T>& writer, double timeout_s) {
  const dds_time_t end = dds_time() + ToDuration(timeout_s);
  for (;;) {
    dds_offered_incompatible_qos_status_t st{};
    if (dds_get_offered_incompatible_qos_status(writer.get(), &st) == DDS_RETCODE_OK &&
        st.total_count > 0)
      return true;
    if (dds_time() >= end) return false;
    dds_sleepfor(DDS_MSECS(10));
  }
}

TEST(Presets, EachReaderMatchesItsWriter) {
  UseDomain(176);
  Participant p;
  using M = derivlab_msg_Measurement;
  using E = derivlab_msg_Estimate;
  using C = derivlab_msg_ControlCommand;
  using H = derivlab_msg_ServiceHealth;
  using Ctl = derivlab_msg_EstimatorControl;
  using Ev = derivlab_msg_LabEvent;
  using Sum = derivlab_msg_VariantSummary;
  // Stream writers of either delivery match the lossless reader of the same rate, and a reader
  // that does not know the rate (ts <= 0).
  Writer<M> latest(p, SensorStreamQos(0.001), "test/sensor_latest");
  Reader<M> latest_r(p, SensorStreamQos(0.001, Delivery::kLossless), "test/sensor_latest");
  Reader<M> latest_any(p, SensorStreamQos(0.0, Delivery::kLossless), "test/sensor_latest");
  Writer<M> lossless(p, SensorStreamQos(0.001, Delivery::kLossless), "test/sensor_lossless");
  Reader<M> lossless_r(p, SensorStreamQos(0.001, Delivery::kLossless), "test/sensor_lossless");
  Writer<E> est(p, EstimateQos(0.001), "test/estimate");
  Reader<E> est_r(p, EstimateQos(0.001, Delivery::kLossless), "test/estimate");
  Reader<E> est_any(p, EstimateQos(0.0, Delivery::kLossless), "test/estimate");
  Writer<C> cmd(p, CommandQos(0.5), "test/command");
  Reader<C> cmd_r(p, CommandQos(0.5), "test/command");
  Writer<Ctl> ctl(p, ControlQos(), "test/control");
  Reader<Ctl> ctl_r(p, ControlQos(), "test/control");
  // A health reader requesting period P matches a service publishing every P or faster, and
  // one requesting no deadline matches every service.
  Writer<H> health(p, HealthQos(0.5), "test/health");
  Reader<H> health_r(p, HealthQos(1.0), "test/health");
  Reader<H> health_any(p, HealthQos(0.0), "test/health");
  Writer<Ev> ev(p, EventQos(), "test/event");
  Reader<Ev> ev_r(p, EventQos(), "test/event");
  Writer<Sum> sum(p, SummaryQos(), "test/summary");
  Reader<Sum> sum_r(p, SummaryQos(), "test/summary");
  EXPECT_TRUE(latest.WaitForReaders(2, 10.0));
  EXPECT_TRUE(lossless.WaitForReaders(1, 10.0));
  EXPECT_TRUE(est.WaitForReaders(2, 10.0));
  EXPECT_TRUE(cmd.WaitForReaders(1, 10.0));
  EXPECT_TRUE(ctl.WaitForReaders(1, 10.0));
  EXPECT_TRUE(health.WaitForReaders(2, 10.0));
  EXPECT_TRUE(ev.WaitForReaders(1, 10.0));
  EXPECT_TRUE(sum.WaitForReaders(1, 10.0));
  EXPECT_TRUE(latest_r.WaitForWriters(1, 10.0));
  EXPECT_TRUE(health_r.WaitForWriters(1, 10.0));
}

TEST(Presets, ADeadlineTheWriterCannotKeepDoesNotMatch) {
  UseDomain(176);
  Participant p;
  // A reader of a 1 kHz stream (deadline 50 ms) and a writer of a 10 Hz stream (1 s).
  Writer<derivlab_msg_Measurement> slow(p, SensorStreamQos(0.1), "test/mismatch_stream");
  Reader<derivlab_msg_Measurement> fast(p, SensorStreamQos(0.001, Delivery::kLossless),
                                        "test/mismatch_stream");
  EXPECT_TRUE(WaitIncompatible(slow, 10.0));
  EXPECT_EQ(slow.matched(), 0u);
  // A health reader wanting every 0.1 s, a service publishing every 1 s.
  Writer<derivlab_msg_ServiceHealth> rare(p, HealthQos(1.0), "test/mismatch_health");
  Reader<derivlab_msg_ServiceHealth> eager(p, HealthQos(0.1), "test/mismatch_health");
  EXPECT_TRUE(WaitIncompatible(rare, 10.0));
  EXPECT_EQ(rare.matched(), 0u);
  // Transient-local events are not offered by a volatile command writer.
  Writer<derivlab_msg_LabEvent> volatile_w(p, CommandQos(1.0), "test/mismatch_event");
  Reader<derivlab_msg_LabEvent> durable_r(p, EventQos(), "test/mismatch_event");
  EXPECT_TRUE(WaitIncompatible(volatile_w, 10.0));
  EXPECT_EQ(volatile_w.matched(), 0u);
}

TEST(EstimateQos, ARealTimeWriterKeepsWhatARepairNeedsAndNeverBlocks) {
  dds_history_kind_t kind{};
  int32_t depth = 0;
  // 1 kHz: a keep-last history spanning kEstimateRepairS, so that a retransmission asked for
  // after several lost heartbeat/NACK rounds still finds the sample; keep-last never blocks.
  const Qos fast = EstimateQos(0.001);
  ASSERT_TRUE(dds_qget_history(fast.get(), &kind, &depth));
  EXPECT_EQ(kind, DDS_HISTORY_KEEP_LAST);
  EXPECT_EQ(depth, EstimateHistoryDepth(0.001));
  EXPECT_GE(depth * 0.001, kEstimateRepairS - 1e-12);
  // A slow stream keeps at least kMinEstimateDepth samples, as does a writer of unknown rate.
  EXPECT_EQ(EstimateHistoryDepth(0.5), kMinEstimateDepth);
  EXPECT_EQ(EstimateHistoryDepth(0.0), kMinEstimateDepth);
  EXPECT_GE(EstimateHistoryDepth(0.03) * 0.03, kEstimateRepairS - 1e-12);
  // Lossless: keep-all with flow control, whatever the rate.
  const Qos lossless = EstimateQos(0.001, Delivery::kLossless);
  ASSERT_TRUE(dds_qget_history(lossless.get(), &kind, &depth));
  EXPECT_EQ(kind, DDS_HISTORY_KEEP_ALL);
}

TEST(Qos, CopiesAreIndependent) {
  Qos a;
  a.Reliable().KeepLast(5);
  Qos b = a;
  b.KeepLast(7);
  dds_history_kind_t kind{};
  int32_t depth = 0;
  ASSERT_TRUE(dds_qget_history(a.get(), &kind, &depth));
  EXPECT_EQ(kind, DDS_HISTORY_KEEP_LAST);
  EXPECT_EQ(depth, 5);
  ASSERT_TRUE(dds_qget_history(b.get(), &kind, &depth));
  EXPECT_EQ(depth, 7);
  const Qos c = std::move(b);
  ASSERT_TRUE(dds_qget_history(c.get(), &kind, &depth));
  EXPECT_EQ(depth, 7);
}

}  // namespace
}  // namespace derivlab::dds
