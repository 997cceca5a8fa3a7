#include "derivlab/estimator/shared_window.h"

#include <Eigen/Core>
#include <algorithm>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace derivlab::estimator {
namespace {
constexpr int kM1 = kMaxOrder + 1;
}  // namespace

SharedWindow::SharedWindow(int n, double ts_s) : n_(n), ts_s_(ts_s) {
  DesignSpec{0, 0, n, ts_s}.Validate();
}

int SharedWindow::Add(int order, EvalPoint at) {
  if (started()) throw std::logic_error("SharedWindow: a member cannot join after the first push");
  Member m;
  m.config.order = order;
  m.config.n = n_;
  m.config.ts_s = ts_s_;
  m.config.at = at;
  m.config.Validate();
  StreamingEstimator::Combination(m.config, m.g.data());
  m.eval_from_newest_s = at.OffsetIn(n_ * ts_s_) - n_ * ts_s_;
  members_.push_back(m);
  estimates_.emplace_back().order = order;
  ++active_;
  Layout();
  return static_cast<int>(members_.size()) - 1;
}

void SharedWindow::Remove(int member) {
  if (member < 0 || member >= static_cast<int>(members_.size()) || !members_[member].active) return;
  members_[member].active = false;
  --active_;
  Layout();
}

void SharedWindow::Layout() {
  steady_ = false;
  active_members_.clear();
  for (int i = 0; i < static_cast<int>(members_.size()); ++i) {
    if (members_[i].active) active_members_.push_back(i);
  }
  row_member_.clear();
  row_k_.clear();
  for (int i = 0; i < static_cast<int>(members_.size()); ++i) {
    if (!members_[i].active) continue;
    for (int k = 0; k <= members_[i].config.order; ++k) {
      row_member_.push_back(i);
      row_k_.push_back(k);
    }
  }
  const std::size_t rows = row_member_.size();
  std::vector<std::size_t> by_length(rows);
  std::iota(by_length.begin(), by_length.end(), 0);
  std::stable_sort(by_length.begin(), by_length.end(), [&](std::size_t a, std::size_t b) {
    return members_[row_member_[a]].config.order > members_[row_member_[b]].config.order;
  });
  std::vector<int> member(rows), k(rows);
  for (std::size_t r = 0; r < rows; ++r) {
    member[r] = row_member_[by_length[r]];
    k[r] = row_k_[by_length[r]];
  }
  row_member_ = std::move(member);
  row_k_ = std::move(k);
  coef_.assign(rows * kM1, 0.0);
  rows_with_.fill(0);
  for (std::size_t r = 0; r < rows; ++r) {
    const Member& m = members_[row_member_[r]];
    for (int l = 0; l <= m.config.order; ++l) {
      coef_[l * rows + r] = m.g[row_k_[r] * kM1 + l];
      ++rows_with_[l];
    }
  }
  acc_.assign(rows, 0.0);
}

// StreamingEstimator::ComputeUniform for every member: ν once (the stream's order), then each
// row's Σ_l g_l·ν_l from 0.0 in the order of l, across rows at once.
void SharedWindow::ProjectUniform() {
  const StreamingEstimator& s = *stream_;
  const int order = s.config_.order;
  const double delta =
      (static_cast<double>(s.abs_index_) - 0.5 * s.config_.n - s.origin_) / s.scale_;
  double neg_pow[kM1];
  neg_pow[0] = 1.0;
  for (int l = 1; l <= order; ++l) neg_pow[l] = neg_pow[l - 1] * -delta;
  // CombineMoments' ν: the binomial coefficients as there (exact small integers).
  double nu[kM1];
  for (int l = 0; l <= order; ++l) {
    double sum = 0.0;
    double c = 1.0;  // C(l, q), built up exactly
    for (int q = 0; q <= l; ++q) {
      sum += c * neg_pow[l - q] * s.mu_[q];
      c = c * (l - q) / (q + 1);
    }
    nu[l] = sum;
  }
  const Eigen::Index rows = static_cast<Eigen::Index>(acc_.size());
  Eigen::Map<Eigen::ArrayXd> acc(acc_.data(), rows);
  acc.setZero();
  for (int l = 0; l <= order; ++l) {
    const Eigen::Index count = rows_with_[l];
    acc.head(count) += Eigen::Map<const Eigen::ArrayXd>(coef_.data() + l * rows, count) * nu[l];
  }
  const double y_ref = s.y_ref_;
  for (Eigen::Index r = 0; r < rows; ++r) {
    // d[0] += y_ref as StreamingEstimator::ComputeUniform adds it.
    estimates_[row_member_[r]].d[row_k_[r]] = row_k_[r] == 0 ? acc[r] + y_ref : acc[r];
  }
  const double newest = s.last_t_;
  for (const int i : active_members_) {
    Estimate& e = estimates_[i];
    e.newest_t_s = newest;
    e.t_s = newest + members_[i].eval_from_newest_s;
  }
  if (steady_) return;
  for (const int i : active_members_) {
    Estimate& e = estimates_[i];
    e.order = members_[i].config.order;
    e.status = EstimateStatus::kReady;
    e.why = NotReady::kNone;
    e.samples = s.window_;
    members_[i].warm = true;
  }
  steady_ = true;
}

Refusal SharedWindow::Push(double t_s, double y) {
  if (!stream_) {
    StreamConfig c;
    c.n = n_;
    c.ts_s = ts_s_;
    c.order = 0;
    for (const Member& m : members_) c.order = std::max(c.order, m.config.order);
    stream_.emplace(c);
  }
  const Refusal r = stream_->Push(t_s, y);
  if (r != Refusal::kNone) return r;
  const StreamingEstimator& s = *stream_;
  if (s.moments_valid_) {
    ProjectUniform();
    return r;
  }
  // StreamingEstimator::Current's other branches, member by member.
  steady_ = false;
  for (const int i : active_members_) {
    Member& m = members_[i];
    Estimate& e = estimates_[i];
    e.order = m.config.order;
    e.newest_t_s = s.last_t_;
    e.t_s = s.last_t_ + m.eval_from_newest_s;
    s.ComputeNonUniformFor(m.config.order, m.config.at, m.warm, e, m.degraded);
    if (e.status == EstimateStatus::kNotReady) {
      e.d.fill(std::numeric_limits<double>::quiet_NaN());
    } else {
      m.warm = true;
    }
  }
  return r;
}

}  // namespace derivlab::estimator
