// derivlab/msg/estimate_batch.h: an Estimate goes into a batch entry and comes back whole.
#include "derivlab/msg/estimate_batch.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace derivlab::msg {
namespace {

derivlab_msg_Estimate Sample(int i) {
  derivlab_msg_Estimate e{};
  SetName(e.variant_id, "v" + std::to_string(i));
  SetName(e.channel, "x1");
  SetName(e.estimator, "est");
  SetName(e.source, "chen");
  e.seq = 100 + i;
  e.source_seq = 42;
  e.sample_t_s = 0.042;
  e.eval_t_s = 0.042 - 0.001 * i;
  e.source_pub_time_ns = 1234567;
  e.pub_time_ns = 1234999 + i;
  e.deriv = 1;
  e.order = static_cast<std::uint8_t>(1 + i % 3);
  e.window_s = 0.01 * (i + 1);
  e.eval_offset_s = 0.005 * i;
  for (int k = 0; k <= derivlab_msg_MAX_ORDER; ++k) e.d[k] = k <= e.order ? 0.5 * k + i : std::nan("");
  e.value = e.d[1];
  e.predicted_delay_s = 0.002 * i;
  e.predicted_std = 0.3 + i;
  e.status = derivlab_msg_ESTIMATE_DEGRADED;
  e.reject_reason = derivlab_msg_REJECT_NONE;
  e.config_revision = 3u + i;
  e.family = derivlab_msg_FAMILY_KALMAN;
  e.params.chain_order = 3;
  e.params.q = 1e4 + i;
  e.params.r_var = 1e-4;
  return e;
}

// Byte for byte, NaN included (the C struct has no padding in what is compared: every field).
void ExpectSame(const derivlab_msg_Estimate& a, const derivlab_msg_Estimate& b) {
  EXPECT_EQ(GetName(a.variant_id), GetName(b.variant_id));
  EXPECT_EQ(GetName(a.channel), GetName(b.channel));
  EXPECT_EQ(GetName(a.estimator), GetName(b.estimator));
  EXPECT_EQ(GetName(a.source), GetName(b.source));
  EXPECT_EQ(a.seq, b.seq);
  EXPECT_EQ(a.source_seq, b.source_seq);
  EXPECT_EQ(a.sample_t_s, b.sample_t_s);
  EXPECT_EQ(a.eval_t_s, b.eval_t_s);
  EXPECT_EQ(a.source_pub_time_ns, b.source_pub_time_ns);
  EXPECT_EQ(a.pub_time_ns, b.pub_time_ns);
  EXPECT_EQ(a.deriv, b.deriv);
  EXPECT_EQ(a.order, b.order);
  EXPECT_EQ(a.window_s, b.window_s);
  EXPECT_EQ(a.eval_offset_s, b.eval_offset_s);
  EXPECT_EQ(0, std::memcmp(a.d, b.d, sizeof a.d));
  EXPECT_EQ(a.value, b.value);
  EXPECT_EQ(a.predicted_delay_s, b.predicted_delay_s);
  EXPECT_EQ(a.predicted_std, b.predicted_std);
  EXPECT_EQ(a.status, b.status);
  EXPECT_EQ(a.reject_reason, b.reject_reason);
  EXPECT_EQ(a.config_revision, b.config_revision);
  EXPECT_EQ(a.family, b.family);
  EXPECT_EQ(0, std::memcmp(&a.params, &b.params, sizeof a.params));
}

TEST(EstimateBatch, EveryEntryComesBackAsTheEstimateItWasMadeFrom) {
  std::vector<derivlab_msg_Estimate> in;
  std::vector<derivlab_msg_EstimateEntry> entries;
  for (int i = 0; i < 5; ++i) {
    in.push_back(Sample(i));
    entries.push_back(EntryOf(in.back()));
  }
  derivlab_msg_EstimateBatch b{};
  SetName(b.estimator, "est");
  SetName(b.channel, "x1");
  SetName(b.source, "chen");
  b.source_seq = 42;
  b.sample_t_s = 0.042;
  b.source_pub_time_ns = 1234567;
  b.entries._buffer = entries.data();
  b.entries._length = static_cast<std::uint32_t>(entries.size());
  b.entries._maximum = b.entries._length;
  std::vector<derivlab_msg_Estimate> out;
  ForEachEstimate(b, [&](const derivlab_msg_Estimate& e) { out.push_back(e); });
  ASSERT_EQ(out.size(), in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {
    SCOPED_TRACE(i);
    ExpectSame(out[i], in[i]);
  }
}

TEST(EstimateBatch, AnEmptyBatchStandsForNoEstimate) {
  derivlab_msg_EstimateBatch b{};
  int n = 0;
  ForEachEstimate(b, [&](const derivlab_msg_Estimate&) { ++n; });
  EXPECT_EQ(n, 0);
}

TEST(EstimateBatch, HasItsTopicName) {
  EXPECT_STREQ(dds::TopicTraits<derivlab_msg_EstimateBatch>::kName, "derivlab/estimate_batch");
}

}  // namespace
}  // namespace derivlab::msg
