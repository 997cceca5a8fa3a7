#pragma once
/// @file
/// The live dashboard's plotted signals: the ground truth of every channel and each variant's
/// estimate and error over the last window, decimated to at most one point per bucket of
/// window_s / points seconds, so that the page draws the same number of points whatever the
/// sampling rate and the number of variants. Plain C++, not thread-safe (the monitor node calls
/// it under its own lock).
///
/// A point is (k, value) with k the bucket index floor(t_s / bucket_s): every series of a
/// channel shares the same grid, so the page lines them up without interpolating.

#include <cstdint>
#include <deque>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace derivlab::dashboard {

class LiveSeries {
 public:
  /// Keeps `window_s` seconds of `points` buckets. Throws std::invalid_argument unless both
  /// are positive.
  LiveSeries(double window_s, int points);

  /// A ground-truth sample of `channel`: derivatives d[0..count) at time t_s (plant sequence
  /// number seq, which estimates name as their source_seq).
  void AddTruth(const std::string& channel, std::uint64_t seq, double t_s, const double* d, int count);
  /// An estimate of variant `id` (derivative `deriv` of `channel`) of the measurement
  /// `source_seq` taken at t_s. Its error is value minus the truth of that measurement, when
  /// that truth is still held (the last few seconds at full rate), else not plotted.
  void AddEstimate(const std::string& id, const std::string& channel, int deriv,
                   std::uint64_t source_seq, double t_s, double value);
  /// Drops a variant's series (it was removed).
  void Forget(const std::string& id);

  /// Every point kept: {"bucket_s", "window_s", "truth": {channel: {"k": [...], "d": [[d0,
  /// d1, ...], ...]}}, "variants": {id: {"channel", "deriv", "k": [...], "v": [...],
  /// "e": [...]}}} (null where an error is unknown).
  nlohmann::json History() const;
  /// The points added since the previous TakeNew (or since the start), in the same shape.
  nlohmann::json TakeNew();

  double bucket_s() const noexcept { return bucket_s_; }

 private:
  struct TruthPoint {
    std::int64_t k;
    std::vector<double> d;
  };
  struct Channel {
    std::int64_t last_k = INT64_MIN;
    std::deque<TruthPoint> points;
    std::size_t fresh = 0;
    // Full-rate truth of the last kRing samples, for the errors: slot seq % kRing.
    std::vector<std::uint64_t> ring_seq;
    std::vector<double> ring_d;  // kRing x kMaxDeriv + 1
  };
  struct VariantPoint {
    std::int64_t k;
    double v, e;
  };
  struct Variant {
    std::string channel;
    int deriv = 0;
    std::int64_t last_k = INT64_MIN;
    std::deque<VariantPoint> points;
    std::size_t fresh = 0;
  };
  static constexpr std::size_t kRing = 8192;
  static constexpr int kMaxDeriv = 3;
  nlohmann::json Json(bool only_fresh) const;
  void Trim(std::int64_t newest_k);

  double window_s_;
  std::size_t points_;
  double bucket_s_;
  std::int64_t newest_k_ = INT64_MIN;
  std::map<std::string, Channel> channels_;
  std::map<std::string, Variant> variants_;
};

}  // namespace derivlab::dashboard
