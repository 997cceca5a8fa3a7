#pragma once
/// @file
/// What a service that consumes a plant's measurements (the controller, the diagnosis) watches
/// to learn that the experiment is over: the plant's end events on derivlab/lab_event
/// (EVENT_RAIL_HIT, EVENT_FINISHED, EVENT_ENDED of source `plant`) and its measurement writer
/// (PeerWatch: unmatched, or not alive past the grace).

#include <functional>
#include <optional>
#include <string>

#include "derivlab/dds/topic.h"
#include "derivlab/dds/waitset.h"
#include "derivlab/msg/topics.h"
#include "derivlab/service/end_reason.h"
#include "derivlab/service/peer_watch.h"
#include "derivlab/service/service.h"

namespace derivlab::service {

/// Why the plant's consumer ends, and the sentence for its EVENT_ENDED.
struct PlantEnd {
  EndReason reason = EndReason::kPeerEnded;  ///< kPeerEnded or kPeerLost
  std::string why;
};

class PlantWatch {
 public:
  /// Creates the LabEvent reader on the service's participant. Throws dds::DdsError.
  PlantWatch(Service& svc, std::string plant);

  /// The measurement reader's status callback (PeerWatch::Wrap); this object must outlive it.
  dds::StatusCallback Wrap(dds::StatusCallback next) { return writer_.Wrap(std::move(next)); }
  /// Attaches the events' read condition and the writer's changes to `ws`: `check()` runs on
  /// each (it calls Ended()).
  void Attach(dds::WaitSet& ws, std::function<void()> check);

  /// The plant's end: its end event (kPeerEnded, its text) taken from the topic first (a plant
  /// that ends says so before its writer goes), else its lost measurement writer (kPeerLost),
  /// judged from the measurement reader's `counters`. Nothing while the plant runs.
  std::optional<PlantEnd> Ended(const dds::StatusCounters& counters);

 private:
  std::string plant_;
  PeerWatch writer_;
  dds::Reader<derivlab_msg_LabEvent> events_;
  std::optional<PlantEnd> ended_;
};

}  // namespace derivlab::service
