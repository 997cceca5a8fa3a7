#include <cmath>
#include <stdexcept>
#include <string>

#include "derivlab/estimator/differentiator.h"
#include "derivlab/text/number.h"

namespace derivlab::estimator {
namespace {

std::string Num(double v) { return text::Num(v, 12); }

/// "<family>: <field> <value> <problem>", the message of every refusal below.
[[noreturn]] void Refuse(Family f, const std::string& field, const std::string& value,
                         const std::string& problem) {
  throw std::invalid_argument(std::string(ToString(f)) + ": " + field + " " + value + " " +
                              problem);
}

void RequirePositive(Family f, const std::string& field, double v) {
  if (!std::isfinite(v)) Refuse(f, field, Num(v), "is not finite");
  if (v <= 0.0) Refuse(f, field, Num(v), "is not positive");
}

void RequireAboveMinusOne(Family f, const std::string& field, double v) {
  if (!std::isfinite(v)) Refuse(f, field, Num(v), "is not finite");
  if (v <= -1.0) Refuse(f, field, Num(v), "is not above -1 (the weight is not integrable)");
}

/// The window checks of the least-squares design (DesignSpec::Validate), with the family named.
void ValidateWindow(Family f, const DesignSpec& design) {
  try {
    design.Validate();
  } catch (const DesignError& e) {
    Refuse(f, e.field(), e.value(), e.Problem());
  }
}

}  // namespace

const char* ToString(Family f) {
  switch (f) {
    case Family::kLeastSquares: return "ls";
    case Family::kJacobi: return "jacobi";
    case Family::kKalman: return "kalman";
    case Family::kLevant: return "levant";
    case Family::kButterworth: return "butterworth";
  }
  return "?";
}

std::optional<Family> ParseFamily(std::string_view text) {
  for (Family f : {Family::kLeastSquares, Family::kJacobi, Family::kKalman, Family::kLevant,
                   Family::kButterworth}) {
    if (text == ToString(f)) return f;
  }
  return std::nullopt;
}

void DifferentiatorSpec::Validate() const {
  const Family f = family;
  // Common fields.
  if (deriv < 0) Refuse(f, "deriv", std::to_string(deriv), "is negative");
  if (deriv > kMaxOrder) {
    Refuse(f, "deriv", std::to_string(deriv),
           "is above the supported maximum " + std::to_string(kMaxOrder));
  }
  RequirePositive(f, "ts_s", ts_s);

  switch (f) {
    case Family::kLeastSquares:
      ValidateWindow(f, DesignSpec{deriv, order, n, ts_s, at});
      return;
    case Family::kJacobi:
      if (at.kind != EvalPoint::Kind::kEnd) {
        Refuse(f, "at", at.ToString(), "is not the end (the family evaluates at the newest sample)");
      }
      ValidateWindow(f, DesignSpec{deriv, order, n, ts_s, EvalPoint::End()});
      RequireAboveMinusOne(f, "alpha", alpha);
      RequireAboveMinusOne(f, "beta", beta);
      return;
    case Family::kKalman:
      // The state x, ẋ, ..., x^(r−1) fills d[0..r−1] of an Estimate.
      if (chain_order < deriv + 1) {
        Refuse(f, "chain_order", std::to_string(chain_order),
               "is below deriv+1 = " + std::to_string(deriv + 1) +
                   " (the state must hold derivative " + std::to_string(deriv) + ")");
      }
      if (chain_order > kMaxOrder + 1) {
        Refuse(f, "chain_order", std::to_string(chain_order),
               "is above the supported maximum " + std::to_string(kMaxOrder + 1));
      }
      RequirePositive(f, "q", q);
      RequirePositive(f, "r_var", r_var);
      return;
    case Family::kLevant:
      if (levant_order < deriv) {
        Refuse(f, "levant_order", std::to_string(levant_order),
               "is below deriv " + std::to_string(deriv));
      }
      if (levant_order > 5) {
        Refuse(f, "levant_order", std::to_string(levant_order), "is above the supported maximum 5");
      }
      RequirePositive(f, "lipschitz", lipschitz);
      if (!lambdas.empty()) {
        if (lambdas.size() != static_cast<std::size_t>(levant_order) + 1) {
          Refuse(f, "lambdas", std::to_string(lambdas.size()) + " values",
                 "are not levant_order+1 = " + std::to_string(levant_order + 1));
        }
        for (std::size_t i = 0; i < lambdas.size(); ++i) {
          RequirePositive(f, "lambdas[" + std::to_string(i) + "]", lambdas[i]);
        }
      }
      return;
    case Family::kButterworth: {
      if (filter_order < 1 || filter_order > 8) {
        Refuse(f, "filter_order", std::to_string(filter_order), "is outside 1..8");
      }
      RequirePositive(f, "cutoff_hz", cutoff_hz);
      const double nyquist = 0.5 / ts_s;
      if (cutoff_hz >= nyquist) {
        Refuse(f, "cutoff_hz", Num(cutoff_hz),
               "is not below the Nyquist frequency " + Num(nyquist) + " Hz of ts_s " + Num(ts_s));
      }
      return;
    }
  }
  throw std::invalid_argument("family " + std::to_string(static_cast<int>(f)) + " is unknown");
}

std::string DifferentiatorSpec::ParamsText() const {
  const std::string window = "T=" + Num(n * ts_s) + "s";
  switch (family) {
    case Family::kLeastSquares:
      return "M=" + std::to_string(order) + " " + window + " at=" + at.ToString();
    case Family::kJacobi:
      return "M=" + std::to_string(order) + " alpha=" + Num(alpha) + " beta=" + Num(beta) + " " +
             window;
    case Family::kKalman:
      return "r=" + std::to_string(chain_order) + " q=" + Num(q) + " r_var=" + Num(r_var);
    case Family::kLevant: {
      std::string s = "order=" + std::to_string(levant_order) + " L=" + Num(lipschitz);
      if (!lambdas.empty()) {
        s += " lambdas=";
        for (std::size_t i = 0; i < lambdas.size(); ++i) s += (i ? "," : "") + Num(lambdas[i]);
      }
      return s;
    }
    case Family::kButterworth:
      return "order=" + std::to_string(filter_order) + " fc=" + Num(cutoff_hz) + "Hz";
  }
  return "";
}

const DifferentiatorSpec& CheckedFor(Family f, const DifferentiatorSpec& spec) {
  if (spec.family != f) {
    throw std::invalid_argument(std::string(ToString(f)) + ": family " + ToString(spec.family) +
                                " is not " + ToString(f));
  }
  spec.Validate();
  return spec;
}

bool CountRefusal(Refusal r, StreamCounters& counters) {
  switch (r) {
    case Refusal::kNone: return false;
    case Refusal::kNonFinite: ++counters.rejected_non_finite; break;
    case Refusal::kDuplicate: ++counters.rejected_duplicate; break;
    case Refusal::kOutOfOrder: ++counters.rejected_out_of_order; break;
    case Refusal::kNoChannel: break;  // not a verdict on a (time, value) sample
  }
  return true;
}

}  // namespace derivlab::estimator
