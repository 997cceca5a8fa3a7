#pragma once
/// @file
/// The paper's least-squares estimator (Mai & Hillermeier) as a Differentiator: a
/// StreamingEstimator with order M, window n·Ts and evaluation point, unchanged, so its
/// estimates are those of StreamingEstimator bit for bit.

#include <memory>

#include "derivlab/estimator/differentiator.h"

namespace derivlab::estimator {

/// The least-squares family (Family::kLeastSquares).
///
/// Current() is StreamingEstimator::Current(): d[0..M] at the evaluation point, kNotReady until
/// a full window, kDegraded on a window with a gap. ImpulseResponse() is the design's FIR for
/// derivative j, newest sample first (n+1 taps; `max_taps` truncates it); for an evaluation point
/// other than the end its delay (theory.h) is measured from the newest sample, not from the
/// evaluation point the estimate is stamped with.
class LeastSquaresDifferentiator final : public Differentiator {
 public:
  /// Throws std::invalid_argument for a bad spec or one of another family.
  explicit LeastSquaresDifferentiator(const DifferentiatorSpec& spec);

  Refusal Push(double t_s, double y) override { return stream_.Push(t_s, y); }
  const Estimate& Current() override { return stream_.Current(); }
  /// StreamingEstimator::Reconfigure: the history is kept, a shorter window is ready at once.
  void Reconfigure(const DifferentiatorSpec& spec) override;
  void Reset() override { stream_.Reset(); }
  const DifferentiatorSpec& spec() const noexcept override { return spec_; }
  const StreamCounters& counters() const noexcept override { return stream_.counters(); }
  std::optional<std::vector<double>> ImpulseResponse(int max_taps = 100000) const override;

  /// The streaming configuration `spec` maps to (order, n, ts_s, at; other fields default).
  static StreamConfig ToStreamConfig(const DifferentiatorSpec& spec);

 private:
  DifferentiatorSpec spec_;
  StreamingEstimator stream_;
};

/// A least-squares differentiator for `spec` (throws std::invalid_argument for a bad spec or a
/// spec of another family).
std::unique_ptr<Differentiator> MakeLeastSquares(const DifferentiatorSpec& spec);

}  // namespace derivlab::estimator
