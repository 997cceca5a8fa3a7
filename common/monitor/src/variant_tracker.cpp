#include "derivlab/monitor/variant_tracker.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

namespace derivlab::monitor {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool Close(double a, double b) { return std::abs(a - b) <= 1e-9 * std::max(1.0, std::abs(a)); }
}  // namespace

const char* ToString(EstimateQuality q) {
  switch (q) {
    case EstimateQuality::kReady: return "ready";
    case EstimateQuality::kDegraded: return "degraded";
    case EstimateQuality::kNotReady: return "not_ready";
    case EstimateQuality::kRejected: return "input_rejected";
  }
  return "?";
}

const char* ToString(Liveliness l) {
  switch (l) {
    case Liveliness::kUnknown: return "-";
    case Liveliness::kAlive: return "alive";
    case Liveliness::kLost: return "LOST";
    case Liveliness::kBack: return "back";
    case Liveliness::kRemoved: return "removed";
  }
  return "?";
}

bool DesignKey::operator==(const DesignKey& o) const {
  const auto& a = params;
  const auto& b = o.params;
  return deriv == o.deriv && order == o.order && Close(window_s, o.window_s) &&
         Close(eval_offset_s, o.eval_offset_s) && family == o.family && a.alpha == b.alpha &&
         a.beta == b.beta && a.chain_order == b.chain_order && a.q == b.q && a.r_var == b.r_var &&
         a.levant_order == b.levant_order && a.lipschitz == b.lipschitz &&
         a.filter_order == b.filter_order && a.cutoff_hz == b.cutoff_hz;
}

estimator::DifferentiatorSpec DesignKey::Spec(double ts_s) const {
  estimator::DifferentiatorSpec d;
  d.family = family;
  d.deriv = deriv;
  d.ts_s = ts_s;
  d.order = order;
  d.n = ts_s > 0 ? static_cast<int>(std::lround(window_s / ts_s)) : 0;
  d.at = family == estimator::Family::kLeastSquares ? estimator::EvalPoint::At(eval_offset_s)
                                                     : estimator::EvalPoint::End();
  if (family == estimator::Family::kLeastSquares && Close(eval_offset_s, window_s))
    d.at = estimator::EvalPoint::End();
  params.ApplyTo(d);
  return d;
}

std::string DesignKey::ParamsText(double ts_s) const {
  estimator::DifferentiatorSpec d = Spec(ts_s);
  // The window as the estimate states it, not n times a measured Ts (0.0500000000001 s).
  if (d.n > 0) d.ts_s = window_s / d.n;
  return d.ParamsText();
}

void TrackerConfig::Validate() const {
  auto bad = [](const std::string& field, double v, const std::string& why) {
    throw std::invalid_argument(field + " " + std::to_string(v) + " " + why);
  };
  if (!(delay_window_s > 0.0) || !std::isfinite(delay_window_s))
    bad("delay_window_s", delay_window_s, "must be > 0");
  if (!std::isfinite(delay_search_min_s)) bad("delay_search_min_s", delay_search_min_s, "is not finite");
  if (!std::isfinite(delay_search_max_s) || delay_search_max_s <= delay_search_min_s)
    bad("delay_search_max_s", delay_search_max_s, "must be finite and above delay_search_min_s");
  if (!(record_s >= 0.0) || !std::isfinite(record_s)) bad("record_s", record_s, "must be >= 0");
  if (latency_max_exact == 0) bad("latency_max_exact", 0, "must be >= 1");
  if (max_pending == 0) bad("max_pending", 0, "must be >= 1");
  if (!(noise_highpass_s > 0.0) || !std::isfinite(noise_highpass_s))
    bad("noise_highpass_s", noise_highpass_s, "must be > 0");
}

VariantTracker::VariantTracker(std::string id, std::string channel, const TrackerConfig& config)
    : id_(std::move(id)), channel_(std::move(channel)), config_(config),
      latency_(config.latency_max_exact == 0 ? 1 : config.latency_max_exact),
      // The split is informative only: a smaller sample of it is enough.
      estimator_latency_(std::max<std::size_t>(1, std::min<std::size_t>(config.latency_max_exact, 8192))) {
  config_.Validate();
  counters_.id = id_;
  counters_.channel = channel_;
}

void VariantTracker::SetAlive(bool alive) noexcept {
  const Liveliness before = counters_.liveliness;
  const bool was_alive = before == Liveliness::kAlive || before == Liveliness::kBack;
  if (alive) {
    if (before == Liveliness::kLost) counters_.liveliness = Liveliness::kBack;
    else if (!was_alive) counters_.liveliness = Liveliness::kAlive;  // also after kRemoved
  } else if (was_alive) {
    counters_.liveliness = Liveliness::kLost;
    ++counters_.liveliness_lost;
  }
}

void VariantTracker::MarkRemoved() noexcept { counters_.liveliness = Liveliness::kRemoved; }

void VariantTracker::OnNewWriter() noexcept {
  ++counters_.writer_changes;
  have_seq_ = false;
}

void VariantTracker::Offer(const EstimateSample& e) {
  ++counters_.received;
  const std::uint64_t seq = e.seq != 0 ? e.seq : e.source_seq;
  if (have_seq_) {
    if (seq == last_seq_) {
      ++counters_.duplicates;
      return;
    }
    if (seq < last_seq_) {
      ++counters_.out_of_order;
      return;
    }
    if (seq > last_seq_ + 1) {
      counters_.sequence_gaps += seq - last_seq_ - 1;
      ++counters_.gap_events;
    }
  }
  have_seq_ = true;
  last_seq_ = seq;
  latency_.Add(e.latency_s);
  estimator_latency_.Add(e.estimator_latency_s);
  counters_.delay_predicted_s = e.predicted_delay_s;
  counters_.noise_std_predicted = e.predicted_std;
  switch (e.quality) {
    case EstimateQuality::kNotReady: ++counters_.not_ready; break;
    case EstimateQuality::kDegraded: ++counters_.degraded; break;
    case EstimateQuality::kRejected:
      ++counters_.rejected;
      // No value, input not used; but the estimate names the design it was asked for, which
      // the summary shows until a used estimate gives one.
      if (segments_.empty())
        last_design_ = DesignKey{e.deriv, e.order, e.window_s, e.eval_offset_s, e.family, e.params};
      return;
    case EstimateQuality::kReady: break;
  }
  if (have_source_) {
    if (e.source_seq <= last_source_) {
      ++counters_.source_out_of_order;
      return;
    }
    counters_.source_gaps += e.source_seq - last_source_ - 1;
  }
  have_source_ = true;
  last_source_ = e.source_seq;
  if (pending_head_ == pending_.size()) {
    pending_.clear();  // keeps the storage
    pending_head_ = 0;
  } else if (pending_head_ >= 64 && pending_head_ * 2 >= pending_.size()) {
    pending_.erase(pending_.begin(), pending_.begin() + static_cast<std::ptrdiff_t>(pending_head_));
    pending_head_ = 0;
  }
  pending_.push_back(e);
  while (pending_.size() - pending_head_ > config_.max_pending) {
    ++pending_head_;
    ++counters_.unmatched;
  }
}

void VariantTracker::Advance(const TruthStore& truth) {
  if (truth.empty() || truth.ts_s() <= 0.0) return;
  const std::uint64_t newest = truth.newest_seq();
  while (pending_head_ < pending_.size() && pending_[pending_head_].source_seq <= newest) {
    Process(pending_[pending_head_], truth);
    ++pending_head_;
  }
}

void VariantTracker::EnsureFir(Segment& seg, double ts_s) {
  if (seg.n >= 0) return;
  seg.n = 0;
  const estimator::Family family = seg.s.design.family;
  if (family == estimator::Family::kLeastSquares || family == estimator::Family::kJacobi) {
    // A window that is not a whole number of the truth's Ts (an estimator sampling at another
    // Ts) has no FIR on this grid: its noise stays NaN rather than that of a rounded window.
    const double n_real = seg.s.design.window_s / ts_s;
    if (std::abs(n_real - std::round(n_real)) > 1e-6 * std::max(1.0, n_real)) return;
  }
  try {
    const auto diff = estimator::MakeDifferentiator(seg.s.design.Spec(ts_s));
    const auto h = diff->ImpulseResponse(kMaxNoiseTaps);
    if (!h || h->empty()) return;  // nonlinear: the high-pass path measures it
    seg.fir.assign(h->rbegin(), h->rend());
    seg.n = static_cast<int>(seg.fir.size()) - 1;
  } catch (const std::invalid_argument&) {
    seg.fir.clear();  // the noise cannot be measured for this design; it stays NaN
  }
}

void VariantTracker::AddHighPass(Segment& seg, std::uint64_t seq, double err, double ts_s) const {
  const int width = std::max(3, 2 * static_cast<int>(std::lround(config_.noise_highpass_s / ts_s / 2)) + 1);
  if (seq != seg.hp_next) seg.hp.clear();  // a missing estimate: the centred mean restarts
  seg.hp_next = seq + 1;
  seg.hp.push_back(err);
  if (seg.hp.size() > static_cast<std::size_t>(width)) seg.hp.pop_front();
  if (seg.hp.size() < static_cast<std::size_t>(width)) return;
  double sum = 0.0;
  for (double v : seg.hp) sum += v;
  const double mean = sum / width;
  // e − mean has variance σ²(1 − 1/W) for white e: scaled back to σ.
  seg.noise.Add((seg.hp[static_cast<std::size_t>(width / 2)] - mean) * std::sqrt(width / (width - 1.0)));
}

void VariantTracker::Process(const EstimateSample& e, const TruthStore& truth) {
  const DesignKey key{e.deriv, e.order, e.window_s, e.eval_offset_s, e.family, e.params};
  if (segments_.empty() || !(segments_.back().s.design == key)) {
    if (!segments_.empty()) {
      Segment& old = segments_.back();
      MeasureDelay(old, truth, old.s);
      old.frozen = true;
      old.window.clear();
      old.window.shrink_to_fit();
    }
    Segment seg;
    seg.s.design = key;
    seg.s.first_seq = e.source_seq;
    segments_.push_back(std::move(seg));
  }
  last_design_ = key;
  Segment& seg = segments_.back();
  seg.s.last_seq = e.source_seq;
  ++seg.s.estimates;
  seg.s.predicted_delay_s = e.predicted_delay_s;
  seg.s.predicted_std = e.predicted_std;
  const double ts = truth.ts_s();
  const bool has_value = (e.quality == EstimateQuality::kReady ||
                          e.quality == EstimateQuality::kDegraded) && std::isfinite(e.value);
  if (!has_value) return;
  // The estimate refers to its evaluation point, `lead` seconds before the newest sample.
  const double lead_samples = (e.window_s - e.eval_offset_s) / ts;
  const double ref_pos = static_cast<double>(e.source_seq) - lead_samples;
  const double truth_ref = truth.Interpolate(ref_pos, e.deriv);
  if (!std::isfinite(truth_ref)) {
    ++counters_.unmatched;
    return;
  }
  ++counters_.matched;
  ++seg.s.matched;
  const double err = e.value - truth_ref;
  err_all_.Add(err);
  seg.err.Add(err);

  if (config_.record_s > 0.0) {
    const TruthSample* newest = truth.Get(e.source_seq);
    const double t_ref = (newest ? newest->t_s : e.sample_time_s) - lead_samples * ts;
    record_.push_back(AlignedRow{e.source_seq, t_ref, e.value, truth_ref});
    while (!record_.empty() && record_.front().t_s < t_ref - config_.record_s) record_.pop_front();
  }
  if (e.quality != EstimateQuality::kReady) return;  // noise and delay: uniform windows only

  // Noise: x̂ minus the same FIR applied to the noiseless truth of the same samples; for a
  // nonlinear family the error's high-pass part.
  EnsureFir(seg, ts);
  if (seg.fir.empty() && e.family == estimator::Family::kLevant) AddHighPass(seg, e.source_seq, err, ts);
  // A recursive family (Kalman, Butterworth) starts from a state its impulse response does not
  // describe: its first estimates of a segment hold that start-up, which is not noise. They
  // count once the segment is as long as the response (which has decayed by then); a window's
  // FIR is exact from its first ready estimate.
  const bool windowed = e.family == estimator::Family::kLeastSquares ||
                        e.family == estimator::Family::kJacobi;
  const bool settled = windowed || seg.s.estimates > static_cast<std::uint64_t>(seg.n);
  if (!seg.fir.empty() && settled && e.source_seq >= static_cast<std::uint64_t>(seg.n)) {
    double clean = 0.0;
    bool complete = true;
    const std::uint64_t oldest = e.source_seq - static_cast<std::uint64_t>(seg.n);
    for (int i = 0; i <= seg.n; ++i) {
      const TruthSample* s = truth.Get(oldest + static_cast<std::uint64_t>(i));
      if (!s) {
        complete = false;
        break;
      }
      clean += seg.fir[static_cast<std::size_t>(i)] * s->d[0];
    }
    if (complete) seg.noise.Add(e.value - clean);
  }

  // Delay window: consecutive sequence numbers, NaN where an estimate is missing.
  const auto cap = static_cast<std::size_t>(std::ceil(config_.delay_window_s / ts));
  if (seg.window.empty()) {
    seg.window_first = e.source_seq;
  } else {
    const std::uint64_t next = seg.window_first + seg.window.size();
    if (e.source_seq >= next + cap) {
      seg.window.clear();
      seg.window_first = e.source_seq;
    } else {
      for (std::uint64_t k = next; k < e.source_seq; ++k) seg.window.push_back(kNaN);
    }
  }
  seg.window.push_back(e.value);
  while (seg.window.size() > cap) {
    seg.window.pop_front();
    ++seg.window_first;
  }
}

void VariantTracker::MeasureDelay(const Segment& seg, const TruthStore& truth,
                                  SegmentSummary& out) const {
  out.rmse = seg.err.rms();
  out.noise_std_measured = seg.noise.stddev();
  out.noise_mean = seg.noise.mean();
  out.noise_samples = seg.noise.count();
  if (seg.frozen) return;  // measured when the segment ended; its window is gone
  out.delay_measured_s = kNaN;
  out.error_std_aligned = kNaN;
  const double ts = truth.ts_s();
  if (seg.window.empty() || ts <= 0.0) return;
  const DesignKey& d = seg.s.design;
  const double lead_s = d.window_s - d.eval_offset_s;
  const int min_shift = static_cast<int>(std::floor((lead_s + config_.delay_search_min_s) / ts));
  const int max_shift = static_cast<int>(std::ceil((lead_s + config_.delay_search_max_s) / ts));
  // Truth x^(j) for every sequence number any shift can pair with.
  const std::int64_t first = static_cast<std::int64_t>(seg.window_first) - max_shift;
  const std::int64_t last =
      static_cast<std::int64_t>(seg.window_first + seg.window.size() - 1) - min_shift;
  std::vector<double> tv;
  tv.reserve(static_cast<std::size_t>(std::max<std::int64_t>(0, last - first + 1)));
  for (std::int64_t q = first; q <= last; ++q) {
    const TruthSample* s = q >= 0 ? truth.Get(static_cast<std::uint64_t>(q)) : nullptr;
    tv.push_back(s ? s->d[d.deriv] : kNaN);
  }
  const std::vector<double> ev(seg.window.begin(), seg.window.end());
  const int min_pairs = std::max(20, static_cast<int>(ev.size() / 4));
  // Coarse-to-fine: ~150 coarse shifts over the range, then every shift near the best.
  const int coarse = std::max(1, (max_shift - min_shift + 1) / 150);
  const ShiftFit fit = MeasureShift(ev, static_cast<std::int64_t>(seg.window_first), tv, first,
                                    min_shift, max_shift, min_pairs, coarse);
  out.delay_pairs = fit.pairs;
  if (!fit.ok) return;
  out.delay_measured_s = fit.shift_samples * ts - lead_s;
  // Error once the measured delay is taken out (noise plus the fit's model bias).
  RunningStats aligned;
  for (std::size_t i = 0; i < ev.size(); ++i) {
    if (std::isnan(ev[i])) continue;
    const double pos = static_cast<double>(seg.window_first + i) - fit.shift_samples;
    const double tr = truth.Interpolate(pos, d.deriv);
    if (std::isfinite(tr)) aligned.Add(ev[i] - tr);
  }
  out.error_std_aligned = aligned.stddev();
}

VariantSummary VariantTracker::Summary(const TruthStore& truth) const {
  VariantSummary v = counters_;
  v.design = last_design_;
  if (truth.ts_s() > 0) v.params = v.design.ParamsText(truth.ts_s());
  v.rmse = err_all_.rms();
  v.deadline_misses = deadline_misses_;
  v.latency_count = latency_.count();
  v.latency_p50_s = latency_.Percentile(50);
  v.latency_p99_s = latency_.Percentile(99);
  v.latency_max_s = latency_.max_s();
  v.latency_exact = latency_.exact();
  v.estimator_latency_p50_s = estimator_latency_.Percentile(50);
  v.estimator_latency_p99_s = estimator_latency_.Percentile(99);
  v.segments.reserve(segments_.size());
  for (const Segment& seg : segments_) {
    SegmentSummary s = seg.s;
    MeasureDelay(seg, truth, s);
    if (truth.ts_s() > 0) s.params = s.design.ParamsText(truth.ts_s());
    v.segments.push_back(s);
  }
  if (!v.segments.empty()) {
    const SegmentSummary& cur = v.segments.back();
    v.delay_measured_s = cur.delay_measured_s;
    v.noise_std_measured = cur.noise_std_measured;
    v.error_std_aligned = cur.error_std_aligned;
  }
  return v;
}

}  // namespace derivlab::monitor
