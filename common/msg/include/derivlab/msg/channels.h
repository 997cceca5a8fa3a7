#pragma once
/// @file
/// The (name, value) pairs of a Measurement's channels, for code that joins by channel name
/// (e.g. lab::StepJoiner::AddMeasurement) without knowing the message layout.

#include <string_view>
#include <utility>
#include <vector>

#include "derivlab/msg/topics.h"

namespace derivlab::msg {

/// The first min(count, MAX_CHANNELS) channels of `m` as (name, value) pairs; the names view
/// into `m` (valid while `m` is).
inline std::vector<std::pair<std::string_view, double>> ChannelValues(const derivlab_msg_Measurement& m) {
  std::vector<std::pair<std::string_view, double>> out;
  for (int i = 0; i < m.count && i < derivlab_msg_MAX_CHANNELS; ++i) {
    out.emplace_back(GetName(m.channels[i].name), m.channels[i].value);
  }
  return out;
}

}  // namespace derivlab::msg
