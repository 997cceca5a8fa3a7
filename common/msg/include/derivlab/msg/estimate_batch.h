#pragma once
/// @file
/// EstimateBatch (topic "derivlab/estimate_batch"): the estimates of all variants one
/// estimator hosts on one channel for one input sample, in one DDS sample. An entry and its
/// batch hold exactly the fields of one Estimate; these two functions move between the forms,
/// so that a writer builds its entries from the Estimates it would publish and a reader hands
/// each entry on as the Estimate it stands for (EstimateOf(b, EntryOf(e)) == e for every
/// field of e whose batch fields b carries).

#include <cstdint>
#include <cstring>

#include "derivlab/msg/topics.h"

namespace derivlab::msg {

/// The per-variant part of `e` (variant_id, seq, eval_t_s, pub_time_ns, design, values,
/// status, revision, family); channel, estimator, source, source_seq, sample_t_s and
/// source_pub_time_ns belong to the batch.
inline derivlab_msg_EstimateEntry EntryOf(const derivlab_msg_Estimate& e) noexcept {
  derivlab_msg_EstimateEntry x{};
  std::memcpy(x.variant_id, e.variant_id, sizeof x.variant_id);
  x.seq = e.seq;
  x.eval_t_s = e.eval_t_s;
  x.pub_time_ns = e.pub_time_ns;
  x.deriv = e.deriv;
  x.order = e.order;
  x.window_s = e.window_s;
  x.eval_offset_s = e.eval_offset_s;
  std::memcpy(x.d, e.d, sizeof x.d);
  x.value = e.value;
  x.predicted_delay_s = e.predicted_delay_s;
  x.predicted_std = e.predicted_std;
  x.status = e.status;
  x.reject_reason = e.reject_reason;
  x.config_revision = e.config_revision;
  x.family = e.family;
  x.params = e.params;
  return x;
}

/// The Estimate entry `x` of batch `b` stands for (the sample "derivlab/estimate" would carry).
inline derivlab_msg_Estimate EstimateOf(const derivlab_msg_EstimateBatch& b,
                                        const derivlab_msg_EstimateEntry& x) noexcept {
  derivlab_msg_Estimate e{};
  std::memcpy(e.variant_id, x.variant_id, sizeof e.variant_id);
  std::memcpy(e.channel, b.channel, sizeof e.channel);
  std::memcpy(e.estimator, b.estimator, sizeof e.estimator);
  std::memcpy(e.source, b.source, sizeof e.source);
  e.seq = x.seq;
  e.source_seq = b.source_seq;
  e.sample_t_s = b.sample_t_s;
  e.eval_t_s = x.eval_t_s;
  e.source_pub_time_ns = b.source_pub_time_ns;
  e.pub_time_ns = x.pub_time_ns;
  e.deriv = x.deriv;
  e.order = x.order;
  e.window_s = x.window_s;
  e.eval_offset_s = x.eval_offset_s;
  std::memcpy(e.d, x.d, sizeof e.d);
  e.value = x.value;
  e.predicted_delay_s = x.predicted_delay_s;
  e.predicted_std = x.predicted_std;
  e.status = x.status;
  e.reject_reason = x.reject_reason;
  e.config_revision = x.config_revision;
  e.family = x.family;
  e.params = x.params;
  return e;
}

/// Calls `fn(const derivlab_msg_Estimate&)` for every entry of `b`, in order.
template <class F>
void ForEachEstimate(const derivlab_msg_EstimateBatch& b, F&& fn) {
  for (std::uint32_t i = 0; i < b.entries._length; ++i) fn(EstimateOf(b, b.entries._buffer[i]));
}

}  // namespace derivlab::msg
