#include "derivlab/dds/status.h"

#include <algorithm>
#include <chrono>
#include <new>

namespace derivlab::dds {

const char* ToString(StatusEvent e) {
  switch (e) {
    case StatusEvent::kRequestedDeadlineMissed: return "requested deadline missed";
    case StatusEvent::kOfferedDeadlineMissed: return "offered deadline missed";
    case StatusEvent::kLivelinessLost: return "liveliness lost";
    case StatusEvent::kLivelinessRegained: return "liveliness regained";
    case StatusEvent::kLivelinessLostOwn: return "own liveliness lost";
    case StatusEvent::kSampleLost: return "sample lost";
    case StatusEvent::kSampleRejected: return "sample rejected";
    case StatusEvent::kMatched: return "matched";
  }
  return "?";
}

namespace {
StatusState* S(void* arg) { return static_cast<StatusState*>(arg); }
void Emit(StatusState* s, StatusEvent e, std::uint64_t total) {
  if (s->callback) s->callback(e, total);
}

void OnRequestedDeadline(dds_entity_t, const dds_requested_deadline_missed_status_t st,
                         void* arg) {
  auto* s = S(arg);
  if (st.total_count_change <= 0) return;
  const auto total = s->counters.deadline_missed += st.total_count_change;
  Emit(s, StatusEvent::kRequestedDeadlineMissed, total);
}
void OnOfferedDeadline(dds_entity_t, const dds_offered_deadline_missed_status_t st, void* arg) {
  auto* s = S(arg);
  if (st.total_count_change <= 0) return;
  const auto total = s->counters.offered_deadline_missed += st.total_count_change;
  Emit(s, StatusEvent::kOfferedDeadlineMissed, total);
}
void OnLivelinessChanged(dds_entity_t, const dds_liveliness_changed_status_t st, void* arg) {
  auto* s = S(arg);
  s->counters.alive_writers = st.alive_count;
  // A writer going alive -> not alive raises not_alive_count; one that is lost for good
  // (deleted, or its lease expired and it was removed) lowers alive_count without raising
  // not_alive_count. Either way a drop of alive_count is a loss.
  if (st.alive_count_change < 0) {
    const auto total = s->counters.liveliness_lost += static_cast<std::uint64_t>(-st.alive_count_change);
    Emit(s, StatusEvent::kLivelinessLost, total);
  }
  if (st.alive_count_change > 0) {
    s->counters.liveliness_alive_events += static_cast<std::uint64_t>(st.alive_count_change);
    if (s->counters.liveliness_regained() > 0)
      Emit(s, StatusEvent::kLivelinessRegained, s->counters.liveliness_regained());
  }
}
void OnLivelinessLost(dds_entity_t, const dds_liveliness_lost_status_t st, void* arg) {
  auto* s = S(arg);
  if (st.total_count_change <= 0) return;
  const auto total = s->counters.own_liveliness_lost += st.total_count_change;
  Emit(s, StatusEvent::kLivelinessLostOwn, total);
}
void OnSampleLost(dds_entity_t, const dds_sample_lost_status_t st, void* arg) {
  auto* s = S(arg);
  if (st.total_count_change <= 0) return;
  const auto total = s->counters.samples_lost += st.total_count_change;
  Emit(s, StatusEvent::kSampleLost, total);
}
void OnSampleRejected(dds_entity_t, const dds_sample_rejected_status_t st, void* arg) {
  auto* s = S(arg);
  if (st.total_count_change <= 0) return;
  const auto total = s->counters.samples_rejected += st.total_count_change;
  Emit(s, StatusEvent::kSampleRejected, total);
}
void OnPublicationMatched(dds_entity_t, const dds_publication_matched_status_t st, void* arg) {
  auto* s = S(arg);
  s->SetMatched(st.current_count, st.total_count);
  Emit(s, StatusEvent::kMatched, st.current_count);
}
void OnSubscriptionMatched(dds_entity_t, const dds_subscription_matched_status_t st, void* arg) {
  auto* s = S(arg);
  s->SetMatched(st.current_count, st.total_count);
  Emit(s, StatusEvent::kMatched, st.current_count);
}
void OnDataAvailable(dds_entity_t, void* arg) {
  auto* s = S(arg);
  if (s->on_data) s->on_data();
}
}  // namespace

void StatusState::SetMatched(std::uint32_t current, std::uint64_t total) {
  {
    // Under the lock, so a waiter that has just found too few peers is already waiting (or has
    // not yet checked) when the count changes: the wake-up cannot fall in between.
    const std::lock_guard lock(matched_mu_);
    counters.matched = current;
    counters.matched_total = total;
  }
  matched_cv_.notify_all();
}

bool StatusState::WaitMatched(std::uint32_t count, double timeout_s) const {
  // NaN and negatives do not block; a century stands for "forever" without overflowing the clock.
  constexpr double kForeverS = 100.0 * 365 * 24 * 3600;
  const auto timeout = std::chrono::duration<double>(timeout_s > 0 ? std::min(timeout_s, kForeverS) : 0.0);
  const auto until = std::chrono::steady_clock::now() +
                     std::chrono::duration_cast<std::chrono::steady_clock::duration>(timeout);
  std::unique_lock lock(matched_mu_);
  return matched_cv_.wait_until(lock, until, [&] { return counters.matched.load() >= count; });
}

bool StatusState::WaitMatchedUntil(const std::function<bool()>& ok, double timeout_s) const {
  constexpr double kForeverS = 100.0 * 365 * 24 * 3600;
  const auto timeout = std::chrono::duration<double>(timeout_s > 0 ? std::min(timeout_s, kForeverS) : 0.0);
  const auto until = std::chrono::steady_clock::now() +
                     std::chrono::duration_cast<std::chrono::steady_clock::duration>(timeout);
  for (;;) {
    const std::uint64_t total = counters.matched_total.load();
    if (ok()) return true;
    std::unique_lock lock(matched_mu_);
    if (!matched_cv_.wait_until(lock, until, [&] { return counters.matched_total.load() != total; }))
      break;
  }
  return ok();
}

bool MatchesReaderTagged(dds_entity_t writer, const std::string& tag) {
  dds_instance_handle_t handles[256];
  const dds_return_t n = dds_get_matched_subscriptions(writer, handles, 256);
  if (n < 0) return false;
  for (dds_return_t i = 0; i < std::min<dds_return_t>(n, 256); ++i) {
    dds_builtintopic_endpoint_t* ep = dds_get_matched_subscription_data(writer, handles[i]);
    if (ep == nullptr) continue;
    void* value = nullptr;
    size_t size = 0;
    const bool tagged = ep->qos != nullptr && dds_qget_userdata(ep->qos, &value, &size) &&
                        std::string(static_cast<const char*>(value), size) == tag;
    dds_free(value);
    dds_builtintopic_free_endpoint(ep);
    if (tagged) return true;
  }
  return false;
}

StatusCallback AlsoOnMatched(StatusCallback next, std::function<void()> on_matched) {
  return [next = std::move(next), on_matched = std::move(on_matched)](StatusEvent e, std::uint64_t total) {
    if (e == StatusEvent::kMatched && on_matched) on_matched();
    if (next) next(e, total);
  };
}

dds_listener_t* MakeStatusListener(StatusState* state, bool data_available) {
  dds_listener_t* l = dds_create_listener(state);
  if (l == nullptr) throw std::bad_alloc();
  dds_lset_requested_deadline_missed(l, OnRequestedDeadline);
  dds_lset_offered_deadline_missed(l, OnOfferedDeadline);
  dds_lset_liveliness_changed(l, OnLivelinessChanged);
  dds_lset_liveliness_lost(l, OnLivelinessLost);
  dds_lset_sample_lost(l, OnSampleLost);
  dds_lset_sample_rejected(l, OnSampleRejected);
  dds_lset_publication_matched(l, OnPublicationMatched);
  dds_lset_subscription_matched(l, OnSubscriptionMatched);
  if (data_available) dds_lset_data_available(l, OnDataAvailable);
  return l;
}

}  // namespace derivlab::dds
