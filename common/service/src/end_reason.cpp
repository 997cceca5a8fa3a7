#include "derivlab/service/end_reason.h"

namespace derivlab::service {

std::string EndReasonName(int exit_code) {
  switch (exit_code) {
    case ExitCode(EndReason::kCompleted): return "completed";
    case ExitCode(EndReason::kFailed): return "failed";
    case ExitCode(EndReason::kBadConfig): return "bad config";
    case ExitCode(EndReason::kStartTimeout): return "start timeout";
    case ExitCode(EndReason::kPeerEnded): return "peer ended";
    case ExitCode(EndReason::kPeerLost): return "peer lost";
    case ExitCode(EndReason::kPeerSilent): return "peer silent";
    default: return "exit code " + std::to_string(exit_code);
  }
}

bool IsExperimentEnd(int exit_code) noexcept {
  switch (exit_code) {
    case ExitCode(EndReason::kCompleted):
    case ExitCode(EndReason::kFailed):
    case ExitCode(EndReason::kPeerEnded):
    case ExitCode(EndReason::kPeerLost):
    case ExitCode(EndReason::kPeerSilent): return true;
    default: return false;
  }
}

}  // namespace derivlab::service
