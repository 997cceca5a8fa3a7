#pragma once
/// @file
/// The two timeouts of a service that waits for its input (the controller and the diagnosis
/// waiting for the plant): nothing heard within `start_timeout_s` of the start, or no progress
/// for `silence_s` once it was heard. The service decides what counts as progress.

#include <chrono>
#include <optional>

#include "derivlab/service/end_reason.h"

namespace derivlab::service {

class InputClock {
 public:
  using Clock = std::chrono::steady_clock;

  /// Both in seconds, > 0.
  InputClock(double start_timeout_s, double silence_s) : start_timeout_s_(start_timeout_s), silence_s_(silence_s) {}

  /// (Re)starts the wait at `now` without hearing anything (start-up, or a request sent that the
  /// input answers).
  void Start(Clock::time_point now = Clock::now()) { at_ = now; }
  /// A first sample arrived: the input is heard; the silence counts from the first one only.
  void Heard(Clock::time_point now = Clock::now()) {
    if (!heard_) at_ = now;
    heard_ = true;
  }
  /// The input made progress at `now` (and is heard).
  void Progress(Clock::time_point now = Clock::now()) {
    heard_ = true;
    at_ = now;
  }

  /// Why the wait is over at `now`, and how long it was quiet.
  struct Expiry {
    EndReason reason;  ///< kStartTimeout (never heard) or kPeerSilent (heard, then quiet)
    double quiet_s;    ///< seconds since the start or the last progress
  };
  /// The expiry, or nothing while the input is within its timeouts.
  std::optional<Expiry> Expired(Clock::time_point now = Clock::now()) const {
    const double quiet_s = std::chrono::duration<double>(now - at_).count();
    if (!heard_ && quiet_s > start_timeout_s_) return Expiry{EndReason::kStartTimeout, quiet_s};
    if (heard_ && quiet_s > silence_s_) return Expiry{EndReason::kPeerSilent, quiet_s};
    return std::nullopt;
  }
  bool heard() const noexcept { return heard_; }

 private:
  double start_timeout_s_, silence_s_;
  Clock::time_point at_ = Clock::now();
  bool heard_ = false;
};

}  // namespace derivlab::service
