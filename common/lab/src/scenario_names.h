#pragma once
// Small translations the distributed scenario shares between its parts: DDS enums to the
// pendulum library's, and numbers in progress lines.

#include <cstdio>
#include <string>

#include "derivlab/msg/topics.h"
#include "derivlab/pendulum/controller.h"
#include "derivlab/pendulum/diagnosis.h"
#include "derivlab/text/number.h"

namespace derivlab::lab {

using text::Num;

constexpr double kTs = 1e-3;          // the lab's sampling period (s)
constexpr double kTimeOffset = -2.0;  // scenario time = plant time - 2 s (the side-step starts at -2)

/// The controller phase a ControlMode stands for.
inline pendulum::Phase PhaseOfMode(int mode) {
  switch (mode) {
    case derivlab_msg_MODE_SIDESTEP: return pendulum::Phase::kSideStep;
    case derivlab_msg_MODE_SWING_UP: return pendulum::Phase::kSwingUp;
    case derivlab_msg_MODE_STABILIZE:
    case derivlab_msg_MODE_STOP: return pendulum::Phase::kStabilise;
    default: return pendulum::Phase::kHold;
  }
}

/// A ControlMode in words (progress lines).
inline const char* ModeName(int mode) {
  switch (mode) {
    case derivlab_msg_MODE_IDLE: return "idle (hold / safe stop)";
    case derivlab_msg_MODE_SIDESTEP: return "side-step";
    case derivlab_msg_MODE_SWING_UP: return "swing-up";
    case derivlab_msg_MODE_STABILIZE: return "stabilise";
    case derivlab_msg_MODE_STOP: return "stop";
    default: return "waiting";
  }
}

/// The pendulum library's FaultKind of a DDS FaultKind.
inline pendulum::FaultKind KindOf(int k) {
  switch (k) {
    case derivlab_msg_FAULT_ACTUATOR: return pendulum::FaultKind::kActuator;
    case derivlab_msg_FAULT_X_OFFSET: return pendulum::FaultKind::kXOffset;
    case derivlab_msg_FAULT_PHI_OFFSET: return pendulum::FaultKind::kPhiOffset;
    default: return pendulum::FaultKind::kNone;
  }
}

}  // namespace derivlab::lab
