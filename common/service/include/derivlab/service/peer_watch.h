#pragma once
/// @file
/// Watches the remote writers a service waits on (the plant's measurement writer for the
/// controller and the diagnosis, the controller's command writer for a lockstep plant) through
/// the DDS status of the reader that matches them, so that the service ends when its peer is
/// gone instead of waiting for it for ever.
///
/// The peer counts as lost when, after a writer had matched,
/// - no writer is matched any more (the writer was deleted, its process ended, or its
///   participant's lease expired: Cyclone's default 10 s after a kill -9), or
/// - writers are matched but none is alive, for longer than `grace_s`: their liveliness lease
///   (QoS presets, qos.h: 1 s automatic for streams and commands) ran out. A live writer's
///   next sample makes it alive again, so the grace keeps a PMD message that came late on a
///   loaded machine from ending the run; a killed peer is noticed within lease + grace (2 s).
/// It watches every writer the reader matched: with several (another plant on the same topic)
/// only the loss of all of them shows; a timeout on the samples covers the rest.

#include <chrono>
#include <optional>
#include <string>

#include "derivlab/dds/entity.h"
#include "derivlab/dds/status.h"

namespace derivlab::service {

class PeerWatch {
 public:
  using Clock = std::chrono::steady_clock;
  /// The default grace (s) a writer may stay not alive before it counts as lost.
  static constexpr double kGraceS = 1.0;

  /// `what` names the writer in messages ("the plant's measurement writer"). `grace_s` > 0.
  /// Throws dds::DdsError (the guard condition) or std::invalid_argument (grace_s).
  PeerWatch(const dds::Participant& participant, std::string what, double grace_s = kGraceS);

  /// The reader's status callback: calls `next` (may be empty) and triggers condition() on a
  /// change of the matched writers or of their liveliness. Pass it to the reader's constructor;
  /// this PeerWatch must outlive the reader.
  dds::StatusCallback Wrap(dds::StatusCallback next);
  /// Triggered by Wrap()'s events: attach it to the loop's waitset; its handler calls Reset().
  dds_entity_t condition() const noexcept { return changed_.get(); }
  void Reset() noexcept { changed_.Reset(); }

  /// Why the peer counts as lost at `now`, judged from the reader's `counters`; "" while it
  /// does not. Call it on condition() and from the loop's timeout (DueInS).
  std::string Lost(const dds::StatusCounters& counters, Clock::time_point now = Clock::now());
  /// Seconds from `now` until Lost() may say lost without a new status event (the grace of a
  /// writer that is not alive running out): a bound for the loop's wait. Nothing when none runs.
  std::optional<double> DueInS(Clock::time_point now = Clock::now()) const;
  double grace_s() const noexcept { return grace_s_; }

 private:
  dds::GuardCondition changed_;
  std::string what_;
  double grace_s_;
  std::optional<Clock::time_point> not_alive_since_;
};

}  // namespace derivlab::service
