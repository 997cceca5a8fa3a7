#include "derivlab/dashboard/live_series.h"

#include <cmath>
#include <stdexcept>

namespace derivlab::dashboard {

LiveSeries::LiveSeries(double window_s, int points)
    : window_s_(window_s), points_(points > 0 ? static_cast<std::size_t>(points) : 0),
      bucket_s_(window_s / points) {
  if (!(window_s > 0) || !std::isfinite(window_s))
    throw std::invalid_argument("live series: window_s " + std::to_string(window_s) + " is not positive");
  if (points <= 0) throw std::invalid_argument("live series: points " + std::to_string(points) + " is not positive");
}

void LiveSeries::AddTruth(const std::string& channel, std::uint64_t seq, double t_s, const double* d,
                          int count) {
  if (!std::isfinite(t_s)) return;
  Channel& c = channels_[channel];
  if (c.ring_seq.empty()) {
    c.ring_seq.assign(kRing, UINT64_MAX);
    c.ring_d.assign(kRing * (kMaxDeriv + 1), std::nan(""));
  }
  const std::size_t slot = seq % kRing;
  c.ring_seq[slot] = seq;
  for (int i = 0; i <= kMaxDeriv; ++i) c.ring_d[slot * (kMaxDeriv + 1) + i] = i < count ? d[i] : std::nan("");
  const auto k = static_cast<std::int64_t>(std::floor(t_s / bucket_s_));
  if (k <= c.last_k) return;  // one point per bucket: its first sample
  c.last_k = k;
  c.points.push_back({k, std::vector<double>(d, d + std::min(count, kMaxDeriv + 1))});
  ++c.fresh;
  Trim(k);
}

void LiveSeries::AddEstimate(const std::string& id, const std::string& channel, int deriv,
                             std::uint64_t source_seq, double t_s, double value) {
  if (!std::isfinite(t_s)) return;
  const auto k = static_cast<std::int64_t>(std::floor(t_s / bucket_s_));
  auto it = variants_.find(id);
  if (it == variants_.end()) it = variants_.emplace(id, Variant{}).first;
  Variant& v = it->second;
  if (k <= v.last_k && v.channel == channel && v.deriv == deriv) return;
  if (v.channel != channel || v.deriv != deriv) {  // a new variant, or a swap to another signal
    v.points.clear();
    v.fresh = 0;
    v.channel = channel;
    v.deriv = deriv;
  }
  v.last_k = k;
  double e = std::nan("");
  if (auto c = channels_.find(channel);
      c != channels_.end() && deriv >= 0 && deriv <= kMaxDeriv && !c->second.ring_seq.empty()) {
    const std::size_t slot = source_seq % kRing;
    if (c->second.ring_seq[slot] == source_seq) e = value - c->second.ring_d[slot * (kMaxDeriv + 1) + deriv];
  }
  v.points.push_back({k, value, e});
  ++v.fresh;
  Trim(k);
}

void LiveSeries::Forget(const std::string& id) { variants_.erase(id); }

void LiveSeries::Trim(std::int64_t newest_k) {
  if (newest_k <= newest_k_) return;
  newest_k_ = newest_k;
  const std::int64_t oldest = newest_k - static_cast<std::int64_t>(points_);
  for (auto& [name, c] : channels_) {
    while (!c.points.empty() && c.points.front().k <= oldest) c.points.pop_front();
    c.fresh = std::min(c.fresh, c.points.size());
  }
  for (auto& [name, v] : variants_) {
    while (!v.points.empty() && v.points.front().k <= oldest) v.points.pop_front();
    v.fresh = std::min(v.fresh, v.points.size());
  }
}

namespace {
nlohmann::json Finite(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }
}  // namespace

nlohmann::json LiveSeries::Json(bool only_fresh) const {
  nlohmann::json truth = nlohmann::json::object();
  for (const auto& [name, c] : channels_) {
    nlohmann::json k = nlohmann::json::array(), d = nlohmann::json::array();
    const std::size_t from = only_fresh ? c.points.size() - c.fresh : 0;
    for (std::size_t i = from; i < c.points.size(); ++i) {
      k.push_back(c.points[i].k);
      nlohmann::json row = nlohmann::json::array();
      for (double x : c.points[i].d) row.push_back(Finite(x));
      d.push_back(std::move(row));
    }
    truth[name] = {{"k", std::move(k)}, {"d", std::move(d)}};
  }
  nlohmann::json variants = nlohmann::json::object();
  for (const auto& [id, v] : variants_) {
    nlohmann::json k = nlohmann::json::array(), val = nlohmann::json::array(), e = nlohmann::json::array();
    const std::size_t from = only_fresh ? v.points.size() - v.fresh : 0;
    for (std::size_t i = from; i < v.points.size(); ++i) {
      k.push_back(v.points[i].k);
      val.push_back(Finite(v.points[i].v));
      e.push_back(Finite(v.points[i].e));
    }
    variants[id] = {{"channel", v.channel}, {"deriv", v.deriv}, {"k", std::move(k)},
                    {"v", std::move(val)},  {"e", std::move(e)}};
  }
  return {{"bucket_s", bucket_s_}, {"window_s", window_s_}, {"truth", std::move(truth)},
          {"variants", std::move(variants)}};
}

nlohmann::json LiveSeries::History() const { return Json(false); }

nlohmann::json LiveSeries::TakeNew() {
  nlohmann::json out = Json(true);
  for (auto& [name, c] : channels_) c.fresh = 0;
  for (auto& [id, v] : variants_) v.fresh = 0;
  return out;
}

}  // namespace derivlab::dashboard
