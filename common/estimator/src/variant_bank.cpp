#include "derivlab/estimator/variant_bank.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "derivlab/estimator/theory.h"

namespace derivlab::estimator {

void FamilyParams::ApplyTo(DifferentiatorSpec& d) const {
  d.alpha = alpha;
  d.beta = beta;
  d.chain_order = chain_order;
  d.q = q;
  d.r_var = r_var;
  d.levant_order = levant_order;
  d.lipschitz = lipschitz;
  d.filter_order = filter_order;
  d.cutoff_hz = cutoff_hz;
}

FamilyParams FamilyParams::Of(const DifferentiatorSpec& d) {
  return {.alpha = d.alpha, .beta = d.beta, .chain_order = d.chain_order, .q = d.q,
          .r_var = d.r_var, .levant_order = d.levant_order, .lipschitz = d.lipschitz,
          .filter_order = d.filter_order, .cutoff_hz = d.cutoff_hz};
}

namespace {
std::string Prefix(const std::string& id) { return "variant \"" + id + "\": "; }
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
bool Windowed(Family f) { return f == Family::kLeastSquares || f == Family::kJacobi; }
}  // namespace

DifferentiatorSpec VariantSpec::ToDifferentiatorSpec(double ts_s) const {
  DifferentiatorSpec d;
  d.family = family;
  d.deriv = deriv;
  d.ts_s = ts_s;
  d.order = order;
  if (Windowed(family)) {
    // The least-squares words for j and M first, then the window (as before there were families).
    ValidateDerivOrder(deriv, order);
    d.n = DesignSpec::SamplesForWindow(window_s, ts_s);
  }
  d.at = family == Family::kLeastSquares ? at : EvalPoint::End();
  params.ApplyTo(d);
  d.Validate();
  return d;
}

std::string VariantSpec::Describe(double ts_s) const {
  try {
    return std::string(ToString(family)) + " " + ToDifferentiatorSpec(ts_s).ParamsText();
  } catch (const std::invalid_argument& e) {
    return std::string(ToString(family)) + " (invalid: " + e.what() + ")";
  }
}

bool VariantSpec::SameDesign(const VariantSpec& o) const {
  if (family != o.family || deriv != o.deriv) return false;
  const auto& a = params;
  const auto& b = o.params;
  switch (family) {
    case Family::kLeastSquares:
      return order == o.order && std::abs(window_s - o.window_s) < 1e-12 &&
             at.ToString() == o.at.ToString();
    case Family::kJacobi:
      return order == o.order && std::abs(window_s - o.window_s) < 1e-12 && a.alpha == b.alpha &&
             a.beta == b.beta;
    case Family::kKalman: return a.chain_order == b.chain_order && a.q == b.q && a.r_var == b.r_var;
    case Family::kLevant: return a.levant_order == b.levant_order && a.lipschitz == b.lipschitz;
    case Family::kButterworth: return a.filter_order == b.filter_order && a.cutoff_hz == b.cutoff_hz;
  }
  return false;
}

VariantSpec VariantChange::Applied(VariantSpec s) const {
  if (channel) s.channel = *channel;
  if (deriv) s.deriv = *deriv;
  if (order) s.order = *order;
  if (window_s) s.window_s = *window_s;
  if (at) s.at = *at;
  if (family) s.family = *family;
  if (alpha) s.params.alpha = *alpha;
  if (beta) s.params.beta = *beta;
  if (chain_order) s.params.chain_order = *chain_order;
  if (q) s.params.q = *q;
  if (r_var) s.params.r_var = *r_var;
  if (levant_order) s.params.levant_order = *levant_order;
  if (lipschitz) s.params.lipschitz = *lipschitz;
  if (filter_order) s.params.filter_order = *filter_order;
  if (cutoff_hz) s.params.cutoff_hz = *cutoff_hz;
  return s;
}

VariantBank::VariantBank(double ts_s, double sigma, double history_s)
    : ts_s_(ts_s), sigma_(sigma) {
  if (!(ts_s > 0) || !std::isfinite(ts_s))
    throw std::invalid_argument("ts_s " + std::to_string(ts_s) + " is not positive");
  if (!(sigma >= 0) || !std::isfinite(sigma))
    throw std::invalid_argument("sigma " + std::to_string(sigma) + " is not >= 0");
  if (!(history_s >= 0) || !std::isfinite(history_s))
    throw std::invalid_argument("history_s " + std::to_string(history_s) + " is not >= 0");
  history_samples_ = static_cast<int>(std::llround(history_s / ts_s));
}

VariantBank::Running VariantBank::Build(const VariantSpec& spec) const {
  if (spec.id.empty()) throw std::invalid_argument("variant id is empty");
  if (spec.channel.empty()) throw std::invalid_argument(Prefix(spec.id) + "channel is empty");
  Running d;
  d.spec = spec;
  try {
    const DifferentiatorSpec ds = spec.ToDifferentiatorSpec(ts_s_);
    d.diff = MakeDifferentiator(ds);
    if (spec.family == Family::kLeastSquares) {
      // The paper's figures of the design, relative to its evaluation point.
      const estimator::Design design(DesignSpec{ds.deriv, ds.order, ds.n, ds.ts_s, ds.at});
      d.predicted_delay_s = design.DelayS();
      d.predicted_std = design.PredictedStd(sigma_);
      d.window_s = ds.n * ts_s_;
      d.eval_offset_s = ds.at.OffsetIn(d.window_s);
    } else {
      // A linear family's figures from its impulse response (theory.h); none for a nonlinear one.
      const auto h = d.diff->ImpulseResponse();
      d.predicted_delay_s = h ? theory::Delay(*h, ts_s_, spec.deriv) : kNaN;
      d.predicted_std = h ? sigma_ * std::sqrt(theory::NoiseGain(*h)) : kNaN;
      d.window_s = Windowed(spec.family) ? ds.n * ts_s_ : 0.0;
      d.eval_offset_s = d.window_s;  // the newest sample
    }
    switch (spec.family) {
      case Family::kLeastSquares:
      case Family::kJacobi: d.order = ds.order; break;
      case Family::kKalman: d.order = ds.chain_order - 1; break;
      case Family::kLevant: d.order = ds.levant_order; break;
      case Family::kButterworth: d.order = ds.deriv; break;
    }
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(Prefix(spec.id) + e.what());
  }
  return d;
}

std::size_t VariantBank::HistoryCap(const Running& d) const {
  const DifferentiatorSpec& s = d.diff->spec();
  const std::size_t window = Windowed(s.family) ? static_cast<std::size_t>(s.n) + 1 : 0;
  return window + static_cast<std::size_t>(history_samples_);
}

void VariantBank::Add(const VariantSpec& spec) {
  if (Has(spec.id)) throw std::invalid_argument(Prefix(spec.id) + "already exists");
  Variant v;
  v.current = Build(spec);
  if (spec.family == Family::kLeastSquares) {
    // Joins the group of its channel and window that has not started yet, or starts one.
    const DifferentiatorSpec& ds = v.current.diff->spec();
    auto it = std::find_if(groups_.begin(), groups_.end(), [&](const auto& g) {
      return g->channel == spec.channel && g->window.n() == ds.n && !g->window.started();
    });
    if (it == groups_.end()) {
      // Built in place: a SharedWindow is neither copied nor moved.
      groups_.push_back(std::shared_ptr<Group>(
          new Group{spec.channel, SharedWindow(ds.n, ts_s_), HistoryCap(v.current), {}}));
      it = groups_.end() - 1;
    }
    v.current.shared = Member(*it, (*it)->window.Add(ds.order, ds.at));
  }
  v.history_cap = HistoryCap(v.current);
  variants_.emplace(spec.id, std::move(v));
  stale_ = true;
}

void VariantBank::Reorder() {
  slots_.clear();
  records_.clear();
  for (auto& [id, v] : variants_) {
    Slot s{&v, nullptr, nullptr, nullptr};
    if (const Member& m = v.current.shared; m.group && !v.incoming) {
      s.seq = &v.seq;
      s.shared = &m.group->window.Current(m.index);
      s.group_refusal = &m.group->refusal;
    }
    slots_.push_back(s);
    // The design's fields; Feed writes the counter, the refusal and the estimate.
    const Running& c = v.current;
    records_.push_back(VariantOutput{&c.spec, v.seq, v.revision, Refusal::kNone, Estimate{},
                                     c.order, c.window_s, c.eval_offset_s, c.predicted_delay_s,
                                     c.predicted_std});
  }
  stale_ = false;
}

void VariantBank::Change(const std::string& id, const VariantChange& change) {
  auto it = variants_.find(id);
  if (it == variants_.end()) throw std::invalid_argument(Prefix(id) + "does not exist");
  Variant& v = it->second;
  // A change while another waits applies to the waiting one's spec: the newest request wins.
  const VariantSpec& base = v.incoming ? v.incoming->spec : v.current.spec;
  auto next = std::make_unique<Running>(Build(change.Applied(base)));  // throws before anything changed
  if (const Group* g = v.current.shared.group.get(); g != nullptr && !v.incoming) {
    v.history.assign(g->history.begin(), g->history.end());  // the variant's own from here on
  }
  const bool new_channel = next->spec.channel != v.current.spec.channel;
  if (new_channel) {
    v.history.clear();  // another signal: the history is not its history
  } else {
    for (const auto& [t, y] : v.history) next->diff->Push(t, y);
  }
  v.history_cap = std::max(HistoryCap(*next), v.history_cap);
  v.incoming.reset();
  stale_ = true;
  // Another channel has nothing to wait for: the old design cannot answer for it either.
  if (new_channel || next->diff->Current().ready()) {
    v.current = std::move(*next);
    v.history_cap = HistoryCap(v.current);
    ++v.revision;
  } else {
    v.incoming = std::move(next);
  }
}

bool VariantBank::ChangePending(const std::string& id) const {
  auto it = variants_.find(id);
  return it != variants_.end() && it->second.incoming != nullptr;
}

bool VariantBank::Remove(const std::string& id) {
  const bool removed = variants_.erase(id) != 0;
  stale_ = stale_ || removed;
  return removed;
}

const VariantSpec* VariantBank::Find(const std::string& id) const {
  auto it = variants_.find(id);
  return it == variants_.end() ? nullptr : &it->second.current.spec;
}

const VariantSpec* VariantBank::Target(const std::string& id) const {
  auto it = variants_.find(id);
  if (it == variants_.end()) return nullptr;
  return it->second.incoming ? &it->second.incoming->spec : &it->second.current.spec;
}

std::vector<std::string> VariantBank::Ids() const {
  std::vector<std::string> ids;
  for (const auto& [id, v] : variants_) ids.push_back(id);
  return ids;
}

SequenceCheck VariantBank::CheckSequence(const std::string& source, std::uint64_t seq) {
  SequenceCheck r;
  auto it = newest_seq_.find(source);
  if (it == newest_seq_.end()) {
    newest_seq_.emplace(source, seq);
    return r;
  }
  r.refusal = CheckOrder(seq, it->second);
  if (r.refusal == Refusal::kNone) {
    r.missing = seq - it->second - 1;
    it->second = seq;
  }
  return r;
}

void VariantBank::RefuseAll(Refusal refusal, std::vector<VariantOutput>& out) {
  for (auto& [id, v] : variants_) out.push_back(Output(v, refusal, nullptr));
}

void VariantBank::FeedOne(Variant& v, double t_s, std::optional<double> y,
                          VariantOutput& rec) {
  if (!y) {
    rec = Output(v, Refusal::kNoChannel, nullptr);
    return;
  }
  const Group* group = v.current.shared.group.get();
  const Refusal r = group ? group->refusal : v.current.diff->Push(t_s, *y);
  if (r == Refusal::kNone) {
    // A group keeps its members' (identical) history; a variant with a change waiting keeps
    // its own (Change copies the group's to start it).
    if (!group || v.incoming) {
      v.history.emplace_back(t_s, *y);
      while (v.history.size() > v.history_cap) v.history.pop_front();
    }
    if (v.incoming) {
      v.incoming->diff->Push(t_s, *y);
      if (v.incoming->diff->Current().ready()) {  // the waiting design takes over from here
        v.current = std::move(*v.incoming);
        v.incoming.reset();
        v.history_cap = HistoryCap(v.current);
        ++v.revision;
        stale_ = true;
      }
    }
  }
  if (r != Refusal::kNone) {
    rec = Output(v, r, nullptr);
    return;
  }
  // (The current design may have just changed: read the group of the one answering now.)
  const Member& m = v.current.shared;
  rec = Output(v, r, m.group ? &m.group->window.Current(m.index) : &v.current.diff->Current());
}

}  // namespace derivlab::estimator
