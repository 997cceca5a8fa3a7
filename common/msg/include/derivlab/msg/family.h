#pragma once
/// @file
/// The differentiator family of an Estimate or an EstimatorControl request, between the DDS
/// types (DifferentiatorFamily, FamilyParams, the PARAM_* bits) and
/// derivlab::estimator::DifferentiatorSpec. Header only; a user links derivlab::estimator.

#include <cstdint>
#include <string>

#include "derivlab/estimator/differentiator.h"
#include "derivlab/estimator/variant_bank.h"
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

/// The DDS FamilyParams as the estimator's, and back (the integer members as octets).
inline estimator::FamilyParams FromMsg(const derivlab_msg_FamilyParams& p) {
  return {.alpha = p.alpha, .beta = p.beta, .chain_order = p.chain_order, .q = p.q,
          .r_var = p.r_var, .levant_order = p.levant_order, .lipschitz = p.lipschitz,
          .filter_order = p.filter_order, .cutoff_hz = p.cutoff_hz};
}
inline derivlab_msg_FamilyParams ToMsg(const estimator::FamilyParams& p) {
  derivlab_msg_FamilyParams m{};
  m.alpha = p.alpha;
  m.beta = p.beta;
  m.chain_order = static_cast<std::uint8_t>(p.chain_order);
  m.q = p.q;
  m.r_var = p.r_var;
  m.levant_order = static_cast<std::uint8_t>(p.levant_order);
  m.lipschitz = p.lipschitz;
  m.filter_order = static_cast<std::uint8_t>(p.filter_order);
  m.cutoff_hz = p.cutoff_hz;
  return m;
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
  FromMsg(e.params).ApplyTo(d);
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
