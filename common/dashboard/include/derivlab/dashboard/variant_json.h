#pragma once
/// @file
/// The body of the dashboard's POST /api/variants as a lab::VariantRequest: the members of
/// `derivlab lab set-variant|add-variant|remove-variant` by their request names (id,
/// estimator, channel, deriv, order, window_s, at, family, alpha, beta, chain_order, q, r_var,
/// levant_order, lipschitz, filter_order, cutoff_hz), with "add": true or "remove": true for
/// the other two actions (default: change).

#include <string>

#include "derivlab/lab/variant_control.h"

namespace derivlab::dashboard {

/// Parses `body` (JSON text) into a request and checks it with lab::ValidateVariantRequest,
/// the CLI's own validation. Throws std::invalid_argument naming the field and the value:
/// `field "order": "two" is not an integer`, `unknown field "ordr"`,
/// `variant request: order 9 is above the supported maximum 6`.
lab::VariantRequest ParseVariantRequest(const std::string& body);

}  // namespace derivlab::dashboard
