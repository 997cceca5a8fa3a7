#pragma once
/// @file
/// The differentiator family of an Estimate or an EstimatorControl request, between the DDS
/// types (DifferentiatorFamily, FamilyParams, the PARAM_* bits) and
/// derivlab::estimator::DifferentiatorSpec. Header only; a user links derivlab::estimator.

#include <cstdint>
#include <string>

#include "derivlab/estimator/differentiator.h"
#include "derivlab/msg/topics.h"

namespace derivlab::msg {

/// The PARAM_* bits of the parameters family `f` takes (0 for least squares).
inline std::uint32_t FamilyParamBits(derivlab_msg_DifferentiatorFamily f) noexcept {
  switch (f) {
    case derivlab_msg_FAMILY_LS: return 0;
    case derivlab_msg_FAMILY_JACOBI: return derivlab_msg_PARAM_ALPHA | derivlab_msg_PARAM_BETA;
    case derivlab_msg_FAMILY_KALMAN:
      return derivlab_msg_PARAM_CHAIN_ORDER | derivlab_msg_PARAM_Q | derivlab_msg_PARAM_R_VAR;
    case derivlab_msg_FAMILY_LEVANT: return derivlab_msg_PARAM_LEVANT_ORDER | derivlab_msg_PARAM_LIPSCHITZ;
    case derivlab_msg_FAMILY_BUTTERWORTH: return derivlab_msg_PARAM_FILTER_ORDER | derivlab_msg_PARAM_CUTOFF_HZ;
  }
  return 0;
}

/// The member name of the lowest PARAM_* bit set in `bits` ("alpha", "q", ...); "?" for none.
inline const char* FamilyParamName(std::uint32_t bits) noexcept {
  if (bits & derivlab_msg_PARAM_ALPHA) return "alpha";
  if (bits & derivlab_msg_PARAM_BETA) return "beta";
  if (bits & derivlab_msg_PARAM_CHAIN_ORDER) return "chain_order";
  if (bits & derivlab_msg_PARAM_Q) return "q";
  if (bits & derivlab_msg_PARAM_R_VAR) return "r_var";
  if (bits & derivlab_msg_PARAM_LEVANT_ORDER) return "levant_order";
  if (bits & derivlab_msg_PARAM_LIPSCHITZ) return "lipschitz";
  if (bits & derivlab_msg_PARAM_FILTER_ORDER) return "filter_order";
  if (bits & derivlab_msg_PARAM_CUTOFF_HZ) return "cutoff_hz";
  return "?";
}

/// The differentiator an estimate was made with, at sampling time `ts_s` (not validated: a
/// sample may be bad; DifferentiatorSpec::Validate tells).
inline estimator::DifferentiatorSpec SpecOf(const derivlab_msg_Estimate& e, double ts_s) {
  estimator::DifferentiatorSpec d;
  d.family = static_cast<estimator::Family>(static_cast<int>(e.family));
  d.deriv = e.deriv;
  d.ts_s = ts_s;
  d.order = e.order;
  d.n = ts_s > 0 ? static_cast<int>(e.window_s / ts_s + 0.5) : 0;
  d.at = estimator::EvalPoint::At(e.eval_offset_s);
  if (d.family != estimator::Family::kLeastSquares) d.at = estimator::EvalPoint::End();
  d.alpha = e.params.alpha;
  d.beta = e.params.beta;
  d.chain_order = e.params.chain_order;
  d.q = e.params.q;
  d.r_var = e.params.r_var;
  d.levant_order = e.params.levant_order;
  d.lipschitz = e.params.lipschitz;
  d.filter_order = e.params.filter_order;
  d.cutoff_hz = e.params.cutoff_hz;
  return d;
}

/// "kalman r=2 q=10000 r_var=0.0001": the family and its parameters, for messages.
inline std::string FamilyText(const derivlab_msg_Estimate& e) {
  // ParamsText shows the window as n·Ts: any Ts dividing window_s shows it as it is.
  auto d = SpecOf(e, e.window_s > 0 ? e.window_s / 1000.0 : 1e-3);
  d.n = 1000;
  return std::string(estimator::ToString(d.family)) + " " + d.ParamsText();
}

}  // namespace derivlab::msg
