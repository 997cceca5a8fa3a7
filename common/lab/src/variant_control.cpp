#include "derivlab/lab/variant_control.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <stdexcept>

#include "derivlab/dds/qos.h"
#include "derivlab/dds/waitset.h"
#include "derivlab/estimator/design.h"
#include "derivlab/estimator/differentiator.h"
#include "derivlab/msg/family.h"
#include "derivlab/msg/topics.h"

#include "derivlab/text/number.h"

namespace derivlab::lab {

using text::Num;

namespace {
std::string Fmt(double v) { return Num(v, 6); }

[[noreturn]] void Refuse(const std::string& what) { throw std::invalid_argument("variant request: " + what); }

// The PARAM_* bits of the family parameters `r` sets.
std::uint32_t ParamsGiven(const VariantRequest& r) {
  std::uint32_t g = 0;
  if (r.alpha) g |= derivlab_msg_PARAM_ALPHA;
  if (r.beta) g |= derivlab_msg_PARAM_BETA;
  if (r.chain_order) g |= derivlab_msg_PARAM_CHAIN_ORDER;
  if (r.q) g |= derivlab_msg_PARAM_Q;
  if (r.r_var) g |= derivlab_msg_PARAM_R_VAR;
  if (r.levant_order) g |= derivlab_msg_PARAM_LEVANT_ORDER;
  if (r.lipschitz) g |= derivlab_msg_PARAM_LIPSCHITZ;
  if (r.filter_order) g |= derivlab_msg_PARAM_FILTER_ORDER;
  if (r.cutoff_hz) g |= derivlab_msg_PARAM_CUTOFF_HZ;
  return g;
}

// The family and the parameters `r` sets, checked by DifferentiatorSpec::Validate with every
// member the request leaves unset at a value that cannot be the one refused.
void ValidateFamily(const VariantRequest& r) {
  if (r.family.size() > 15) Refuse("family \"" + r.family + "\" is longer than 15 bytes");
  std::optional<estimator::Family> f;
  if (!r.family.empty()) {
    f = estimator::ParseFamily(r.family);
    if (!f) Refuse("family \"" + r.family + "\" is not ls, jacobi, kalman, levant or butterworth");
  } else if (r.action == VariantRequest::Action::kAdd) {
    f = estimator::Family::kLeastSquares;
  }
  const std::uint32_t given = ParamsGiven(r);
  if (!f) {
    if (given != 0)
      Refuse(std::string("family is required with ") + msg::FamilyParamName(given) +
             " (this client does not know which kind the running variant is)");
    return;
  }
  const std::uint32_t own = msg::FamilyParamBits(static_cast<derivlab_msg_DifferentiatorFamily>(*f));
  if ((given & ~own) != 0)
    Refuse(std::string(msg::FamilyParamName(given & ~own)) + " is not a parameter of family " +
           estimator::ToString(*f));
  estimator::DifferentiatorSpec d;
  d.family = *f;
  d.deriv = r.deriv.value_or(0);
  d.ts_s = 1e-9;  // the plant's Ts is not known here: only the estimator checks the Nyquist limit
  d.order = r.order.value_or(std::max(d.deriv, 0));
  d.n = estimator::kMaxOrder;
  d.chain_order = r.chain_order.value_or(std::max(d.deriv, 0) + 1);
  d.levant_order = r.levant_order.value_or(std::max(d.deriv, 0));
  if (r.alpha) d.alpha = *r.alpha;
  if (r.beta) d.beta = *r.beta;
  if (r.q) d.q = *r.q;
  if (r.r_var) d.r_var = *r.r_var;
  if (r.lipschitz) d.lipschitz = *r.lipschitz;
  if (r.filter_order) d.filter_order = *r.filter_order;
  if (r.cutoff_hz) d.cutoff_hz = *r.cutoff_hz;
  if (d.deriv < 0 || d.deriv > estimator::kMaxOrder) return;  // refused above in its own words
  try {
    d.Validate();
  } catch (const std::invalid_argument& e) {
    Refuse(e.what());
  }
}

}  // namespace

void ValidateVariantRequest(const VariantRequest& r) {
  if (r.id.empty()) Refuse("id is required");
  if (r.id.size() > msg::kMaxNameLength)
    Refuse("id \"" + r.id + "\" is longer than " + std::to_string(msg::kMaxNameLength) + " bytes");
  if (r.action == VariantRequest::Action::kAdd) {
    if (r.estimator.empty()) Refuse("estimator is required to add a variant (the service name of its host)");
    if (r.channel.empty()) Refuse("channel is required to add a variant");
    const bool windowed = r.family.empty() || r.family == "ls" || r.family == "jacobi";
    if (!r.window_s && windowed) Refuse("window_s is required to add a variant");
  }
  if (r.deriv || r.order) {
    // The estimator's own rules for j and M; a member the request leaves unset takes a value
    // that cannot be the one refused.
    if (!r.order && *r.deriv > estimator::kMaxOrder)
      Refuse("deriv " + std::to_string(*r.deriv) + " is above the supported maximum " +
             std::to_string(estimator::kMaxOrder));
    if (!r.deriv && *r.order < 0) Refuse("order " + std::to_string(*r.order) + " is negative");
    estimator::DesignSpec d;
    d.deriv = r.deriv.value_or(0);
    d.order = r.order.value_or(std::max(d.deriv, 0));
    d.n = estimator::kMaxOrder;  // a window long enough for any supported order
    d.ts_s = 1.0;
    try {
      d.Validate();
    } catch (const std::invalid_argument& e) {
      Refuse(e.what());
    }
  }
  if (r.window_s && !(*r.window_s > 0 && std::isfinite(*r.window_s)))
    Refuse("window_s " + Fmt(*r.window_s) + " is not a positive number of seconds");
  if (r.at.size() > 15) Refuse("at \"" + r.at + "\" is longer than 15 bytes");
  if (!r.at.empty()) {
    estimator::EvalPoint p;
    try {
      p = estimator::EvalPoint::Parse(r.at);
    } catch (const std::invalid_argument&) {
      Refuse("at \"" + r.at + "\" is not end, center or a number of seconds");
    }
    if (p.kind == estimator::EvalPoint::Kind::kTime && !(p.offset_s >= 0))
      Refuse("at \"" + r.at + "\" is a negative number of seconds");
  }
  ValidateFamily(r);
  if (r.action == VariantRequest::Action::kChange && !r.deriv && !r.order && !r.window_s &&
      r.at.empty() && r.channel.empty() && r.family.empty() && ParamsGiven(r) == 0)
    Refuse("a change needs one of order, window_s, at, deriv, channel, family or a family parameter");
}

namespace {
// True when estimate `e` shows the family and the family parameters `r` asks for.
bool ShowsFamily(const VariantRequest& r, const derivlab_msg_Estimate& e) {
  if (!r.family.empty()) {
    const auto f = estimator::ParseFamily(r.family);
    if (!f || static_cast<int>(e.family) != static_cast<int>(*f)) return false;
  }
  const auto& p = e.params;
  const auto same = [](const std::optional<double>& want, double have) {
    return !want || std::abs(*want - have) <= 1e-12 * std::max(1.0, std::abs(*want));
  };
  const auto same_int = [](const std::optional<int>& want, int have) { return !want || *want == have; };
  return same(r.alpha, p.alpha) && same(r.beta, p.beta) && same_int(r.chain_order, p.chain_order) &&
         same(r.q, p.q) && same(r.r_var, p.r_var) && same_int(r.levant_order, p.levant_order) &&
         same(r.lipschitz, p.lipschitz) && same_int(r.filter_order, p.filter_order) &&
         same(r.cutoff_hz, p.cutoff_hz);
}
}  // namespace

VariantReply SendVariantRequest(const VariantRequest& r, double timeout_s) {
  ValidateVariantRequest(r);
  dds::Participant p;
  dds::Writer<derivlab_msg_EstimatorControl> writer(p, dds::ControlQos());
  // Subscribe to estimates first, so the confirmation cannot be missed.
  dds::Reader<derivlab_msg_Estimate> estimates(p, dds::EstimateQos(0.0, dds::Delivery::kLossless));
  dds::Reader<derivlab_msg_EstimatorControlReply> answers(p, dds::ControlQos());

  VariantReply reply;
  if (!writer.WaitForReaders(1, timeout_s)) {
    reply.message = "no estimator is listening on the estimator-control topic of DDS domain " +
                    std::to_string(p.domain()) + " (waited " + Fmt(timeout_s) +
                    " s): is the lab running, with the same DERIVLAB_DOMAIN?";
    return reply;
  }
  // No wait for the other estimators of the lab to match: the request is transient-local, so
  // an estimator that matches the writer later still gets it while this waits for the effect.

  derivlab_msg_EstimatorControl c{};
  msg::SetName(c.variant_id, r.id);
  msg::SetName(c.estimator, r.estimator);
  msg::SetName(c.channel, r.channel);
  c.deriv = r.deriv ? *r.deriv : -1;
  c.order = r.order ? *r.order : -1;
  c.window_s = r.window_s ? *r.window_s : 0.0;
  msg::SetName(c.at, r.at);
  msg::SetName(c.family, r.family);
  c.params_given = ParamsGiven(r);
  c.params.alpha = r.alpha.value_or(0.0);
  c.params.beta = r.beta.value_or(0.0);
  c.params.chain_order = static_cast<std::uint8_t>(r.chain_order.value_or(0));
  c.params.q = r.q.value_or(0.0);
  c.params.r_var = r.r_var.value_or(0.0);
  c.params.levant_order = static_cast<std::uint8_t>(r.levant_order.value_or(0));
  c.params.lipschitz = r.lipschitz.value_or(0.0);
  c.params.filter_order = static_cast<std::uint8_t>(r.filter_order.value_or(0));
  c.params.cutoff_hz = r.cutoff_hz.value_or(0.0);
  c.request_id = std::random_device{}();
  c.pub_time_ns = dds::WallTimeNs();
  switch (r.action) {
    case VariantRequest::Action::kAdd: c.action = derivlab_msg_CONTROL_ADD; break;
    case VariantRequest::Action::kChange: c.action = derivlab_msg_CONTROL_CHANGE; break;
    case VariantRequest::Action::kRemove: c.action = derivlab_msg_CONTROL_REMOVE; break;
  }
  if (!writer.Write(c) || !writer.WaitForAcks(timeout_s)) {
    reply.message = "the request was not acknowledged by every estimator within " + Fmt(timeout_s) + " s";
    return reply;
  }
  reply.delivered = true;
  const std::uint32_t readers = writer.matched();

  // Confirmation: an estimate of the variant that shows the requested parameters (or, for a
  // removal, its instance disposed); refusal: the hosting estimator's reply. Woken by the
  // replies' and the estimates' read conditions (no polling) until either, or the timeout.
  const dds_time_t end = dds_time() + dds::ToDuration(timeout_s);
  dds::WaitSet ws(p);
  ws.Attach(answers.condition(), [&] {
    answers.Take([&](const derivlab_msg_EstimatorControlReply& a, const dds::SampleInfo& info) {
      if (!info.valid_data || a.request_id != c.request_id || a.accepted || reply.refused) return;
      reply.refused = true;
      reply.message = "estimator " + std::string(msg::GetName(a.estimator)) + " refused variant " + r.id +
                      ": " + std::string(msg::GetName(a.reason));
      for (int i = 0; i < a.channel_count && i < derivlab_msg_MAX_CHANNELS; ++i)
        reply.known_channels.emplace_back(msg::GetName(a.channels[i]));
    });
  });
  ws.Attach(estimates.condition(), [&] {
    estimates.Take([&](const derivlab_msg_Estimate& e, const dds::SampleInfo& info) {
      if (reply.confirmed || reply.refused || msg::GetName(e.variant_id) != r.id) return;
      if (r.action == VariantRequest::Action::kRemove) {
        if (info.instance_state == DDS_IST_NOT_ALIVE_DISPOSED) {
          reply.confirmed = true;
          reply.message = "variant " + r.id + " removed";
        }
        return;
      }
      if (!info.valid_data) return;
      const bool match = (!r.order || e.order == *r.order) && (!r.deriv || e.deriv == *r.deriv) &&
                         (!r.window_s || std::abs(e.window_s - *r.window_s) < 1e-9) &&
                         (r.channel.empty() || msg::GetName(e.channel) == r.channel) &&
                         ShowsFamily(r, e);
      if (match && e.pub_time_ns >= c.pub_time_ns) {
        reply.confirmed = true;
        const bool ls = e.family == derivlab_msg_FAMILY_LS;
        reply.message = "variant " + r.id + " on " + std::string(msg::GetName(e.estimator)) +
                        ": j=" + std::to_string(e.deriv) +
                        (ls ? " M=" + std::to_string(e.order) + " T=" + Fmt(e.window_s) + " s"
                            : " " + msg::FamilyText(e)) +
                        (std::isnan(e.predicted_delay_s)
                             ? std::string(", no predicted delay or std (nonlinear family)")
                             : ", predicted delay " + Fmt(e.predicted_delay_s) + " s, std " +
                                   Fmt(e.predicted_std)) +
                        " (from estimate " + std::to_string(e.seq) + ", source seq " +
                        std::to_string(e.source_seq) + ")";
      }
    });
  });
  for (dds_time_t now = dds_time(); !reply.confirmed && !reply.refused && now < end; now = dds_time()) {
    ws.WaitOnce(static_cast<double>(end - now) * 1e-9);
  }
  if (!reply.confirmed && !reply.refused) {
    reply.message = "request delivered to " + std::to_string(readers) +
                    " estimator(s), but no estimate of variant " + r.id + " showed it within " +
                    Fmt(timeout_s) +
                    " s (unknown variant id, rejected values, or no measurements flowing: see the "
                    "estimator's log)";
  }
  return reply;
}

}  // namespace derivlab::lab
