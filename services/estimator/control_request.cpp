#include "control_request.h"

#include <cstdint>
#include <stdexcept>

#include "derivlab/msg/family.h"

namespace derivlab::estimator_service {
namespace {

// A request refused because of its channel (counted as an unknown id).
struct ChannelRefused : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

// The family of a request: "" keeps `current`; an unknown name is refused with the known ones.
estimator::Family FamilyOf(const derivlab_msg_EstimatorControl& c, estimator::Family current) {
  const std::string_view text = msg::GetName(c.family);
  if (text.empty()) return current;
  const auto f = estimator::ParseFamily(text);
  if (!f) {
    throw std::invalid_argument("family \"" + std::string(text) +
                                "\" is not ls, jacobi, kalman, levant or butterworth");
  }
  return *f;
}

// The family parameters a request sets (params_given) applied to `change`.
void ApplyParams(const derivlab_msg_EstimatorControl& c, estimator::VariantChange& ch) {
  constexpr std::uint32_t kAll = derivlab_msg_PARAM_ALPHA | derivlab_msg_PARAM_BETA |
                                 derivlab_msg_PARAM_CHAIN_ORDER | derivlab_msg_PARAM_Q |
                                 derivlab_msg_PARAM_R_VAR | derivlab_msg_PARAM_LEVANT_ORDER |
                                 derivlab_msg_PARAM_LIPSCHITZ | derivlab_msg_PARAM_FILTER_ORDER |
                                 derivlab_msg_PARAM_CUTOFF_HZ;
  const std::uint32_t g = c.params_given;
  if ((g & ~kAll) != 0) throw std::invalid_argument("params_given " + std::to_string(g) + " has unknown bits");
  const auto& p = c.params;
  if (g & derivlab_msg_PARAM_ALPHA) ch.alpha = p.alpha;
  if (g & derivlab_msg_PARAM_BETA) ch.beta = p.beta;
  if (g & derivlab_msg_PARAM_CHAIN_ORDER) ch.chain_order = p.chain_order;
  if (g & derivlab_msg_PARAM_Q) ch.q = p.q;
  if (g & derivlab_msg_PARAM_R_VAR) ch.r_var = p.r_var;
  if (g & derivlab_msg_PARAM_LEVANT_ORDER) ch.levant_order = p.levant_order;
  if (g & derivlab_msg_PARAM_LIPSCHITZ) ch.lipschitz = p.lipschitz;
  if (g & derivlab_msg_PARAM_FILTER_ORDER) ch.filter_order = p.filter_order;
  if (g & derivlab_msg_PARAM_CUTOFF_HZ) ch.cutoff_hz = p.cutoff_hz;
}

derivlab_msg_DifferentiatorFamily ToMsg(estimator::Family f) {
  return static_cast<derivlab_msg_DifferentiatorFamily>(static_cast<int>(f));
}

// A request setting a parameter of another family than the variant's is refused: it would
// be kept silently and never used.
void RequireOwnParams(const derivlab_msg_EstimatorControl& c, estimator::Family f) {
  const std::uint32_t foreign = c.params_given & ~msg::FamilyParamBits(ToMsg(f));
  if (foreign != 0 && (foreign & ~0x1FFu) == 0) {
    throw std::invalid_argument(std::string(msg::FamilyParamName(foreign)) +
                                " is not a parameter of family " + estimator::ToString(f));
  }
}

// Throws ChannelRefused unless `channel` is one the config lists or a measurement carried.
void RequireKnownChannel(const std::string& channel, const ControlContext& ctx) {
  if (ctx.known_channels.count(channel) != 0) return;
  if (ctx.known_channels.empty()) {
    throw ChannelRefused("channel \"" + channel + "\" cannot be checked: estimator " +
                         std::string(ctx.name) +
                         " has received no measurement yet and its config lists no channel; "
                         "retry once the plant runs, or list the plant's channels in its config");
  }
  std::string known;
  for (const auto& k : ctx.known_channels) known += (known.empty() ? "" : ", ") + k;
  throw ChannelRefused("channel \"" + channel + "\" is not measured by the plant" +
                       (ctx.source.empty() ? "" : " " + std::string(ctx.source)) +
                       " (known channels: " + known + ")");
}

}  // namespace

std::string DescribeVariant(const estimator::VariantSpec& s, double ts_s) {
  return s.id + " on " + s.channel + ": j=" + std::to_string(s.deriv) + " " + s.Describe(ts_s);
}

ControlOutcome ApplyControl(estimator::VariantBank& bank, const derivlab_msg_EstimatorControl& c,
                            const ControlContext& ctx) {
  ControlOutcome out;
  const std::string id(msg::GetName(c.variant_id));
  const std::string target(msg::GetName(c.estimator));
  out.for_me = target.empty() ? bank.Has(id) : target == ctx.name;
  if (!out.for_me) return out;
  try {
    switch (c.action) {
      case derivlab_msg_CONTROL_ADD: {
        estimator::VariantSpec spec;
        spec.id = id;
        spec.channel = std::string(msg::GetName(c.channel));
        spec.deriv = c.deriv >= 0 ? c.deriv : 1;
        spec.order = c.order >= 0 ? c.order : spec.deriv;
        spec.window_s = c.window_s;
        const std::string at(msg::GetName(c.at));
        spec.at = at.empty() ? estimator::EvalPoint::End() : estimator::EvalPoint::Parse(at);
        spec.family = FamilyOf(c, estimator::Family::kLeastSquares);
        RequireOwnParams(c, spec.family);
        estimator::VariantChange params;
        ApplyParams(c, params);
        spec = params.Applied(spec);
        if (bank.Has(id)) {
          // A repeated request (e.g. transient-local history): identical means nothing to do.
          const estimator::VariantSpec* cur = bank.Find(id);
          if (cur->channel == spec.channel && cur->SameDesign(spec)) return out;
        }
        RequireKnownChannel(spec.channel, ctx);
        bank.Add(spec);
        out.done = "added variant " + DescribeVariant(spec, ctx.ts_s);
        break;
      }
      case derivlab_msg_CONTROL_CHANGE: {
        estimator::VariantChange ch;
        if (c.channel[0] != '\0') {
          ch.channel = std::string(msg::GetName(c.channel));
          RequireKnownChannel(*ch.channel, ctx);
        }
        if (c.deriv >= 0) ch.deriv = c.deriv;
        if (c.order >= 0) ch.order = c.order;
        if (c.window_s > 0) ch.window_s = c.window_s;
        if (c.at[0] != '\0') ch.at = estimator::EvalPoint::Parse(std::string(msg::GetName(c.at)));
        // A change builds on the pending one, if any (Change applies it to that spec too).
        const estimator::VariantSpec* heading = bank.Target(id);
        const estimator::Family now = heading ? heading->family : estimator::Family::kLeastSquares;
        ch.family = FamilyOf(c, now);
        RequireOwnParams(c, *ch.family);
        ApplyParams(c, ch);
        bank.Change(id, ch);
        const std::string what = DescribeVariant(*bank.Find(id), ctx.ts_s);
        out.done = bank.ChangePending(id)
                       ? "variant " + what + " changes once its new differentiator is ready "
                                             "(the old one answers until then)"
                       : "changed variant " + what;
        break;
      }
      case derivlab_msg_CONTROL_REMOVE: {
        const estimator::VariantSpec* spec = bank.Find(id);
        if (spec == nullptr) {  // only when named: a request to whoever hosts it reaches only hosts
          std::string hosted;
          for (const auto& v : bank.Ids()) hosted += (hosted.empty() ? "" : ", ") + v;
          throw std::invalid_argument("estimator " + std::string(ctx.name) + " hosts no variant \"" +
                                      id + "\" (hosted: " + (hosted.empty() ? "none" : hosted) + ")");
        }
        out.removed.emplace(id, spec->channel);
        bank.Remove(id);
        out.done = "removed variant " + id;
        break;
      }
      default:
        throw std::invalid_argument("unknown action " + std::to_string(static_cast<int>(c.action)));
    }
  } catch (const ChannelRefused& e) {
    out.unknown_channel = true;
    out.refusal = e.what();
  } catch (const std::invalid_argument& e) {
    out.refusal = e.what();
  }
  return out;
}

}  // namespace derivlab::estimator_service
