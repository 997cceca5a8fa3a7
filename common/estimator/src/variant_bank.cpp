#include "derivlab/estimator/variant_bank.h"

#include <cmath>
#include <stdexcept>

namespace derivlab::estimator {

namespace {
std::string Prefix(const std::string& id) { return "variant \"" + id + "\": "; }
}  // namespace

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

StreamConfig VariantBank::ConfigFor(const VariantSpec& spec) const {
  if (spec.id.empty()) throw std::invalid_argument("variant id is empty");
  if (spec.channel.empty()) throw std::invalid_argument(Prefix(spec.id) + "channel is empty");
  StreamConfig c;
  c.order = spec.order;
  c.ts_s = ts_s_;
  c.at = spec.at;
  try {
    ValidateDerivOrder(spec.deriv, spec.order);
    c.n = DesignSpec::SamplesForWindow(spec.window_s, ts_s_);
    c.history_samples = history_samples_;
    c.Validate();
    c.AsDesign(spec.deriv).Validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(Prefix(spec.id) + e.what());
  }
  return c;
}

void VariantBank::Predict(Variant& v) const {
  const Design design(v.stream.config().AsDesign(v.spec.deriv));
  v.predicted_delay_s = design.DelayS();
  v.predicted_std = design.PredictedStd(sigma_);
  v.eval_offset_s = v.spec.at.OffsetIn(design.spec().window_s());
}

void VariantBank::Add(const VariantSpec& spec) {
  if (Has(spec.id)) throw std::invalid_argument(Prefix(spec.id) + "already exists");
  const StreamConfig c = ConfigFor(spec);
  Variant v{spec, StreamingEstimator(c)};
  Predict(v);
  variants_.emplace(spec.id, std::move(v));
}

void VariantBank::Change(const std::string& id, const VariantChange& change) {
  auto it = variants_.find(id);
  if (it == variants_.end()) throw std::invalid_argument(Prefix(id) + "does not exist");
  Variant& v = it->second;
  VariantSpec spec = v.spec;
  if (change.channel) spec.channel = *change.channel;
  if (change.deriv) spec.deriv = *change.deriv;
  if (change.order) spec.order = *change.order;
  if (change.window_s) spec.window_s = *change.window_s;
  if (change.at) spec.at = *change.at;
  const StreamConfig c = ConfigFor(spec);  // throws before anything changed
  const bool new_channel = spec.channel != v.spec.channel;
  v.stream.Reconfigure(c);
  if (new_channel) v.stream.Reset();  // another signal: the history is not its history
  v.spec = spec;
  ++v.revision;
  Predict(v);
}

bool VariantBank::Remove(const std::string& id) { return variants_.erase(id) != 0; }

const VariantSpec* VariantBank::Find(const std::string& id) const {
  auto it = variants_.find(id);
  return it == variants_.end() ? nullptr : &it->second.spec;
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

VariantOutput VariantBank::Output(Variant& v, Refusal r) {
  VariantOutput o;
  o.spec = &v.spec;
  o.seq = ++v.seq;
  o.revision = v.revision;
  o.refusal = r;
  o.window_s = v.stream.config().n * ts_s_;
  o.eval_offset_s = v.eval_offset_s;
  o.predicted_delay_s = v.predicted_delay_s;
  o.predicted_std = v.predicted_std;
  return o;
}

void VariantBank::RefuseAll(Refusal refusal, std::vector<VariantOutput>& out) {
  for (auto& [id, v] : variants_) out.push_back(Output(v, refusal));
}

void VariantBank::FeedOne(Variant& v, double t_s, std::optional<double> y,
                          std::vector<VariantOutput>& out) {
  if (!y) {
    out.push_back(Output(v, Refusal::kNoChannel));
    return;
  }
  Refusal r = Refusal::kNone;
  const Estimate& e = v.stream.Update(t_s, *y, &r);
  VariantOutput o = Output(v, r);
  if (r == Refusal::kNone) o.estimate = e;
  out.push_back(o);
}

}  // namespace derivlab::estimator
