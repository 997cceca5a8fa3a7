#pragma once
/// @file
/// Several least-squares designs on one window of one signal, from one set of running moments.

#include <cstdint>
#include <optional>
#include <vector>

#include "derivlab/estimator/design.h"
#include "derivlab/estimator/refusal.h"
#include "derivlab/estimator/streaming.h"

namespace derivlab::estimator {

/// Designs of any order M and evaluation point on the same window (n, Ts) of one signal share
/// its running moments: only the projection d = G·ν on each design's combination matrix G
/// differs. SharedWindow keeps one StreamingEstimator of the members' highest order and, after
/// every push, computes every member's derivatives 0..M together, vectorised across members.
///
/// Each member's estimate is, bit for bit, what a StreamingEstimator of its own StreamConfig
/// (order, n, ts_s, at; the other fields default) returns from Current() after the same pushes:
/// the moments of orders 0..M and their shift ν are the same operations whatever the highest
/// order, and each member's sums run in the same order from 0.0. Members join only before the
/// first push (a stream started later would resynchronise its moments at other samples).
class SharedWindow {
 public:
  /// Throws std::invalid_argument for a bad window (DesignSpec::Validate of order 0).
  SharedWindow(int n, double ts_s);
  // It keeps pointers into its own buffers (the rows' destinations): neither copied nor moved.
  SharedWindow(const SharedWindow&) = delete;
  SharedWindow& operator=(const SharedWindow&) = delete;

  /// Adds a design of `order` evaluated at `at`; returns its member index. Throws
  /// std::invalid_argument for a bad design, std::logic_error after the first push.
  int Add(int order, EvalPoint at);
  /// Drops member `member`: it is no longer computed (its index is not reused).
  void Remove(int member);
  /// Members not removed.
  int members() const noexcept { return active_; }
  /// True once a sample has been pushed (no member can join any more).
  bool started() const noexcept { return stream_.has_value(); }
  int n() const noexcept { return n_; }

  /// StreamingEstimator::Push, then every member's estimate (when accepted).
  Refusal Push(double t_s, double y);
  /// The estimate of member `member` after the newest accepted sample (Current() of its own
  /// stream); kNotReady with reason kFilling before the first push.
  const Estimate& Current(int member) const { return estimates_[member]; }

 private:
  struct Member {
    StreamConfig config;
    std::array<double, (kMaxOrder + 1) * (kMaxOrder + 1)> g{};
    bool active = true;
    bool warm = false;
    std::uint64_t degraded = 0;
    double eval_from_newest_s = 0.0;  // as StreamingEstimator's
  };
  void Layout();
  void ProjectUniform();

  int n_;
  double ts_s_;
  std::optional<StreamingEstimator> stream_;
  std::vector<Member> members_;
  std::vector<Estimate> estimates_;  // by member
  std::vector<int> active_members_;
  std::vector<double> active_eval_s_;  // eval_from_newest_s of active_members_
  std::vector<double*> row_dest_;      // &estimates_[member].d[k] of each row
  int active_ = 0;
  // Every active member's estimate came from the moments at the last push, so only its values
  // and instants change at the next.
  bool steady_ = false;
  // The rows (member, derivative k) of the active members of order M > 3 in blocks of four rows
  // of one length M+1 (padded with rows into scratch_), in runs of one length, longest first:
  // run i has
  // run_blocks_[i] blocks of length run_len_[i]; block b (of all) has its coefficients one
  // after the other, l-major (4·l + lane), and writes lane i to *row_dest_[4·b + i].
  std::vector<int> run_len_;
  std::vector<std::size_t> run_blocks_;
  std::vector<double> coef_;
  double scratch_ = 0.0;
  // Members of order M ≤ 3 are not in those rows: each is one block of its own, lane k its
  // derivative k (lanes above M with coefficients 0), stored at once into d[0..3]. In runs of
  // one length M+1 (member_run_len_, member_run_blocks_), coefficients l-major as above.
  std::vector<int> member_run_len_;
  std::vector<std::size_t> member_run_blocks_;
  std::vector<double> member_coef_;
  std::vector<double*> member_dest_;  // &estimates_[member].d[0] of each block
};

}  // namespace derivlab::estimator
