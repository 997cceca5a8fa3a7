#pragma once
/// @file
/// Counters of DDS status events (deadline missed, liveliness changed, sample lost/rejected,
/// publication/subscription matched), filled by listeners on Cyclone's threads and read by
/// the node that owns the reader/writer.

#include <dds/dds.h>

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <string>

namespace derivlab::dds {

/// What a status event was; passed to the optional event callback.
enum class StatusEvent {
  kRequestedDeadlineMissed,  ///< a reader's instance got no sample within the deadline
  kOfferedDeadlineMissed,    ///< a writer's instance was not written within the deadline
  kLivelinessLost,           ///< a remote writer matched by this reader stopped being alive
  kLivelinessRegained,       ///< a remote writer became alive (again)
  kLivelinessLostOwn,        ///< this writer failed to assert its liveliness
  kSampleLost,               ///< samples never reached this reader
  kSampleRejected,           ///< samples this reader's resource limits refused
  kMatched,                  ///< the number of matched peers changed
};
const char* ToString(StatusEvent e);

/// Totals since creation; all fields are safe to read from any thread.
struct StatusCounters {
  std::atomic<std::uint64_t> deadline_missed{0};        ///< requested (reader) deadline misses
  std::atomic<std::uint64_t> offered_deadline_missed{0};///< offered (writer) deadline misses
  std::atomic<std::uint64_t> liveliness_lost{0};        ///< remote writers alive -> not alive
  std::atomic<std::uint64_t> liveliness_alive_events{0};///< remote writers not alive/new -> alive
  std::atomic<std::uint64_t> own_liveliness_lost{0};    ///< writer side liveliness lost
  std::atomic<std::uint64_t> samples_lost{0};
  std::atomic<std::uint64_t> samples_rejected{0};
  std::atomic<std::uint32_t> alive_writers{0};          ///< reader: remote writers alive now
  std::atomic<std::uint32_t> matched{0};                ///< peers matched now
  std::atomic<std::uint64_t> matched_total{0};          ///< peers ever matched
  /// Liveliness regained: remote writers that came back alive after having been lost.
  std::uint64_t liveliness_regained() const {
    const auto lost = liveliness_lost.load();
    const auto alive = liveliness_alive_events.load();
    const auto first = matched_total.load();
    return alive > first ? std::min(alive - first, lost) : 0;
  }
};

/// Called on a Cyclone thread for each event with the new total for that event kind (for
/// logging). Must be thread-safe and must not block.
using StatusCallback = std::function<void(StatusEvent, std::uint64_t total)>;

/// `next` (may be empty), and `on_matched()` as well for every kMatched event: e.g. to trigger
/// a GuardCondition that a start-up waitset waits on until enough peers matched (discovery
/// has no read condition). `on_matched` must be thread-safe and must not block.
StatusCallback AlsoOnMatched(StatusCallback next, std::function<void()> on_matched);

/// Listener state owned (heap, stable address) by a Reader/Writer.
struct StatusState {
  StatusCounters counters;
  /// Called by the publication/subscription-matched listener (a Cyclone thread): stores the
  /// peers matched now (`current`) and ever (`total`) and wakes every WaitMatched.
  void SetMatched(std::uint32_t current, std::uint64_t total);
  /// Blocks until at least `count` peers are matched or `timeout_s` seconds passed (<= 0: does
  /// not block); true when they matched. Woken by SetMatched, no polling. Any thread.
  bool WaitMatched(std::uint32_t count, double timeout_s) const;
  /// Blocks until `ok()` is true or `timeout_s` seconds passed; `ok` is evaluated now and after
  /// every new match (woken by SetMatched), outside the lock. True when `ok()` held.
  bool WaitMatchedUntil(const std::function<bool()>& ok, double timeout_s) const;
  StatusCallback callback;
  std::string topic;
  /// Reader only: called on Cyclone's receive thread when data arrived (see
  /// Reader::SetDataListener); empty = no data-available listener.
  std::function<void()> on_data;
  /// Reader only: the first exception a data listener threw (it must not unwind through
  /// Cyclone's C frames); see Reader::RethrowListenerError.
  std::exception_ptr listener_error;

 private:
  mutable std::mutex matched_mu_;               // orders SetMatched before a waiter's check
  mutable std::condition_variable matched_cv_;  // notified on every matched-status change
};

/// True when `writer` matched a reader whose USER_DATA is `tag` (Qos::UserData).
bool MatchesReaderTagged(dds_entity_t writer, const std::string& tag);

/// Creates a listener that updates `state` for every status above and, with `data_available`,
/// calls `state->on_data` when data arrived. Caller owns the listener (dds_delete_listener
/// after the entity is created or the listener set).
dds_listener_t* MakeStatusListener(StatusState* state, bool data_available = false);

}  // namespace derivlab::dds
