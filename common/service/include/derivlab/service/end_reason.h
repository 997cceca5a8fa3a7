#pragma once
/// @file
/// Why a derivlab service ended: THE exit codes of every service, in one place. A service
/// returns ExitCode(reason) from main and publishes the same code, with a sentence saying why,
/// as its EVENT_ENDED LabEvent (EventWriter::Ended), so that the scenario, `lab up` and the tests
/// learn why from the topic or the exit status, never from the log.

#include <string>

namespace derivlab::service {

/// Why a service ended. The value is the process exit code and the LabEvent's `code`.
enum class EndReason : int {
  /// It ran its course: the controller's sequence ended (MODE_STOP sent), the plant's duration
  /// or a MODE_STOP, the diagnosis' report is out; or a stop (SIGINT/SIGTERM) was requested
  /// before its run began or after its result (a controller or a diagnosis stopped in the middle
  /// of its run ends with kFailed; the servers, estimator and monitor, end with 0 on a stop).
  kCompleted = 0,
  /// Its run ended in a failure of its own: the controller ended in hold or safe stop, the
  /// plant's cart hit the rail; also an unexpected exception (RunMain).
  kFailed = 1,
  /// The config file or the flags were rejected (RunMain; the message names file, field, value).
  kBadConfig = 2,
  /// The peers it needs did not match (or did not send a first sample) within its start timeout.
  kStartTimeout = 3,
  /// The peer it works with reported the end of the experiment: the plant's EVENT_RAIL_HIT,
  /// EVENT_FINISHED or EVENT_ENDED (for the controller and the diagnosis), the controller's
  /// EVENT_ENDED (for a lockstep plant).
  kPeerEnded = 4,
  /// The peer's writer it reads from was lost: it lost its liveliness (a killed or hung process,
  /// noticed within the writer's liveliness lease plus PeerWatch's grace) or is not matched any
  /// more after it was (deleted, or its participant's lease expired).
  kPeerLost = 5,
  /// No sample from the peer for longer than the configured timeout (the controller's
  /// plant_timeout_s, the diagnosis' input_timeout_s, the lockstep plant's command_timeout_s) while it waited for one.
  kPeerSilent = 6,
};

/// The process exit code of `reason` (its enum value).
constexpr int ExitCode(EndReason reason) noexcept { return static_cast<int>(reason); }

/// A short name: "completed", "failed", "bad config", "start timeout", "peer ended", "peer lost",
/// "peer silent"; "exit code N" for a code that is no EndReason.
std::string EndReasonName(int exit_code);

/// True when a service that exited with `exit_code` ended for a reason of the experiment (its
/// own outcome, or a peer's end, loss or silence, which another service's exit explains):
/// kCompleted, kFailed, kPeerEnded, kPeerLost, kPeerSilent. False for a rejected config, a
/// start-up timeout and any other code (a crash, exec failure).
bool IsExperimentEnd(int exit_code) noexcept;

}  // namespace derivlab::service
