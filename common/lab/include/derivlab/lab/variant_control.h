#pragma once
/// @file
/// The client of `derivlab lab set-variant|add-variant|remove-variant`: publishes one request on the
/// estimator-control topic of a running lab and waits for its effect on the estimate topic.

#include <optional>
#include <string>
#include <vector>

namespace derivlab::lab {

/// One request; unset members keep their value (set-variant) or take their default (add).
struct VariantRequest {
  enum class Action { kAdd, kChange, kRemove };
  Action action = Action::kChange;
  std::string id;                   ///< variant id (required)
  std::string estimator;            ///< add: the hosting estimator's service name (required)
  std::string channel;              ///< add: required; change: "" = keep
  std::optional<int> deriv;
  std::optional<int> order;
  std::optional<double> window_s;
  std::string at;                   ///< "" = keep / "end"
};

/// What happened.
struct VariantReply {
  bool delivered = false;   ///< a control reader matched and acknowledged the request
  bool confirmed = false;   ///< an estimate showed the change (or the removal) in time
  bool refused = false;     ///< the hosting estimator refused it (nothing changed): see message
  std::string message;      ///< one line for the user (refused: the estimator's reason)
  /// refused: the measurement channels the refusing estimator knows.
  std::vector<std::string> known_channels;
};

/// Checks `request` against the estimator's own rules (estimator::DesignSpec::Validate for
/// deriv and order, estimator::EvalPoint::Parse for at). Throws std::invalid_argument naming
/// the request's member and value: `variant request: order 9 is above the supported maximum 6`.
void ValidateVariantRequest(const VariantRequest& request);

/// ValidateVariantRequest(request) (throws std::invalid_argument), then publishes it
/// on the current DDS domain (DERIVLAB_DOMAIN), waits up to `timeout_s` for a matched
/// estimator-control reader and its acknowledgement, then up to `timeout_s` for an estimate
/// that shows the effect or for the hosting estimator's refusal (on the
/// estimator-control-reply topic), whichever comes first.
VariantReply SendVariantRequest(const VariantRequest& request, double timeout_s);

}  // namespace derivlab::lab
