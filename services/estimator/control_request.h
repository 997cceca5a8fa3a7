#pragma once
/// @file
/// derivlab-estimator's handling of one estimator-control request (ADD, CHANGE or REMOVE of a
/// variant) against its variant bank, without DDS: the node takes the request off the topic,
/// calls ApplyControl, then logs, disposes a removed variant's estimates and replies.

#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <utility>

#include "derivlab/estimator/variant_bank.h"
#include "derivlab/msg/topics.h"

namespace derivlab::estimator_service {

/// What the estimator knows when it judges a request.
struct ControlContext {
  std::string_view name;    ///< this estimator's service name
  std::string_view source;  ///< the plant it follows ("" = any)
  double ts_s = 1e-3;       ///< the nominal sampling period
  /// The channels a request may name: the config's list plus every channel measured so far.
  const std::set<std::string, std::less<>>& known_channels;
};

/// What a request did.
struct ControlOutcome {
  /// The request is this estimator's: ADD naming it, or a request without an estimator name
  /// for a variant it hosts. Only such a request is answered; the others change nothing.
  bool for_me = false;
  std::string refusal;           ///< why it was refused (nothing changed); "" = accepted
  bool unknown_channel = false;  ///< refused for its channel (counted as an unknown id)
  std::string done;              ///< accepted: what changed, for the log ("" = nothing to do)
  /// REMOVE: the removed variant's id and channel (the key of its estimates' instance).
  std::optional<std::pair<std::string, std::string>> removed;
};

/// Applies request `c` (already checked by msg::Validate) to `bank`. Never throws for a bad
/// request: a refusal leaves `bank` as it was and says why, naming the field and the value.
ControlOutcome ApplyControl(estimator::VariantBank& bank, const derivlab_msg_EstimatorControl& c,
                            const ControlContext& context);

/// "m1 on x1: j=1 kalman r=2 q=10000 r_var=0.0001" for the log.
std::string DescribeVariant(const estimator::VariantSpec& s, double ts_s);

}  // namespace derivlab::estimator_service
