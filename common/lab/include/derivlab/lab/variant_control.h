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
  std::string family;               ///< "ls", "jacobi", "kalman", "levant", "butterworth"; "" = keep / ls
  // The family's own parameters (estimator::DifferentiatorSpec's members); unset = keep / default.
  std::optional<double> alpha, beta;     ///< jacobi
  std::optional<int> chain_order;        ///< kalman: r
  std::optional<double> q, r_var;        ///< kalman
  std::optional<int> levant_order;       ///< levant: n_L
  std::optional<double> lipschitz;       ///< levant: L
  std::optional<int> filter_order;       ///< butterworth: N
  std::optional<double> cutoff_hz;       ///< butterworth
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
/// deriv and order, estimator::EvalPoint::Parse for at, estimator::DifferentiatorSpec::Validate
/// for the family's parameters as far as the request sets them; a parameter of another family
/// than `family` is refused). Throws std::invalid_argument naming the request's member and
/// value: `variant request: order 9 is above the supported maximum 6`,
/// `variant request: kalman: q -1 is not positive`.
void ValidateVariantRequest(const VariantRequest& request);

/// ValidateVariantRequest(request) (throws std::invalid_argument), then publishes it
/// on the current DDS domain (DERIVLAB_DOMAIN), waits up to `timeout_s` for a matched
/// estimator-control reader and its acknowledgement, then up to `timeout_s` for an estimate
/// that shows the effect or for the hosting estimator's refusal (on the
/// estimator-control-reply topic), whichever comes first.
VariantReply SendVariantRequest(const VariantRequest& request, double timeout_s);

}  // namespace derivlab::lab
