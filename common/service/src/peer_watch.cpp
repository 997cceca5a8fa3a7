#include "derivlab/service/peer_watch.h"

#include <cmath>
#include <stdexcept>
#include <utility>

#include <spdlog/fmt/fmt.h>

namespace derivlab::service {

PeerWatch::PeerWatch(const dds::Participant& participant, std::string what, double grace_s)
    : changed_(participant), what_(std::move(what)), grace_s_(grace_s) {
  if (!(grace_s_ > 0.0) || !std::isfinite(grace_s_)) {
    throw std::invalid_argument("PeerWatch: grace_s " + std::to_string(grace_s_) + " is not a positive number");
  }
}

dds::StatusCallback PeerWatch::Wrap(dds::StatusCallback next) {
  return [this, next = std::move(next)](dds::StatusEvent e, std::uint64_t total) {
    if (e == dds::StatusEvent::kMatched || e == dds::StatusEvent::kLivelinessLost ||
        e == dds::StatusEvent::kLivelinessRegained) {
      changed_.Trigger();
    }
    if (next) next(e, total);
  };
}

std::string PeerWatch::Lost(const dds::StatusCounters& c, Clock::time_point now) {
  const std::uint32_t matched = c.matched.load();
  if (c.matched_total.load() > 0 && matched == 0) {
    not_alive_since_.reset();
    return what_ + " is not matched any more (deleted, its process ended, or its participant's lease expired)";
  }
  if (matched > 0 && c.alive_writers.load() == 0 && c.liveliness_lost.load() > 0) {
    if (!not_alive_since_) not_alive_since_ = now;
    const double for_s = std::chrono::duration<double>(now - *not_alive_since_).count();
    if (for_s < grace_s_) return "";
    return fmt::format("{} lost its liveliness (none of {} matched writer(s) alive for {:.2f} s)", what_, matched,
                       for_s);
  }
  not_alive_since_.reset();
  return "";
}

std::optional<double> PeerWatch::DueInS(Clock::time_point now) const {
  if (!not_alive_since_) return std::nullopt;
  const double left = grace_s_ - std::chrono::duration<double>(now - *not_alive_since_).count();
  return left > 0.0 ? left : 0.0;
}

}  // namespace derivlab::service
