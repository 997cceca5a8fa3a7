#pragma once
/// @file
/// A waitset loop: handlers for attached conditions, a guard condition that ends the loop,
/// and an optional periodic tick (for health publishing), as in Cyclone's roundtrip example.

#include <dds/dds.h>

#include <functional>
#include <vector>

#include "derivlab/dds/entity.h"

namespace derivlab::dds {

/// Owns a DDS waitset and the handlers of the conditions attached to it. Not thread-safe:
/// one thread runs it; other threads stop it through the guard condition.
class WaitSet {
 public:
  /// Throws DdsError.
  explicit WaitSet(const Participant& participant);
  WaitSet(WaitSet&&) noexcept = default;
  WaitSet& operator=(WaitSet&&) noexcept = default;
  /// Detaches everything; never throws.
  ~WaitSet();

  /// Calls `handler` whenever `condition` (e.g. Reader::condition()) triggers. Throws DdsError.
  void Attach(dds_entity_t condition, std::function<void()> handler);
  /// Makes `stop` end Run()/RunUntil() when it is triggered. Throws DdsError.
  void AttachStop(const GuardCondition& stop);

  /// Waits up to `timeout_s` and dispatches the handlers of every triggered condition.
  /// Returns false when the stop guard condition is triggered (handlers are still run).
  bool WaitOnce(double timeout_s);

  /// Dispatches until the stop guard triggers, or until `duration_s` (> 0) of wall time
  /// passed, calling `tick()` every `tick_period_s` (> 0; 0 = no tick). Returns true when the
  /// duration ended the loop, false when the guard did.
  bool Run(double duration_s = 0.0, double tick_period_s = 0.0,
           const std::function<void()>& tick = {});

 private:
  Entity ws_;
  std::vector<std::function<void()>> handlers_;
  std::vector<dds_entity_t> attached_;
  dds_entity_t stop_ = 0;
};

}  // namespace derivlab::dds
