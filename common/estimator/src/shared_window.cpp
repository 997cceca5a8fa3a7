#include "derivlab/estimator/shared_window.h"

#include <algorithm>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace derivlab::estimator {
namespace {
constexpr int kM1 = kMaxOrder + 1;
// Members of up to this many derivatives 0..M get a block of four lanes of their own.
constexpr int kMemberBlockMax = 4;
// Four doubles, lane by lane (GCC's vector extension: AVX2 or two SSE2 registers).
typedef double V4 __attribute__((vector_size(32)));
typedef double V4u __attribute__((vector_size(32), aligned(8)));
[[gnu::always_inline]] inline V4 Load(const double* p) { return *reinterpret_cast<const V4u*>(p); }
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
  active_eval_s_.clear();
  for (int i = 0; i < static_cast<int>(members_.size()); ++i) {
    if (!members_[i].active) continue;
    active_members_.push_back(i);
    active_eval_s_.push_back(members_[i].eval_from_newest_s);
  }
  run_len_.clear();
  run_blocks_.clear();
  coef_.clear();
  row_dest_.clear();
  member_run_len_.clear();
  member_run_blocks_.clear();
  member_coef_.clear();
  member_dest_.clear();
  for (int len = kMemberBlockMax; len >= 1; --len) {
    std::size_t blocks = 0;
    for (const int i : active_members_) {
      if (members_[i].config.order + 1 != len) continue;
      const std::size_t at = member_coef_.size();
      member_coef_.resize(at + 4 * static_cast<std::size_t>(len), 0.0);
      for (int k = 0; k < len; ++k) {
        for (int l = 0; l < len; ++l) member_coef_[at + 4 * l + k] = members_[i].g[k * kM1 + l];
      }
      member_dest_.push_back(estimates_[i].d.data());
      ++blocks;
    }
    if (blocks == 0) continue;
    member_run_len_.push_back(len);
    member_run_blocks_.push_back(blocks);
  }
  for (int len = kM1; len > kMemberBlockMax; --len) {
    std::vector<std::pair<int, int>> rows;  // (member, k)
    for (const int i : active_members_) {
      if (members_[i].config.order + 1 != len) continue;
      for (int k = 0; k < len; ++k) rows.emplace_back(i, k);
    }
    if (rows.empty()) continue;
    run_len_.push_back(len);
    run_blocks_.push_back((rows.size() + 3) / 4);
    for (std::size_t r0 = 0; r0 < rows.size(); r0 += 4) {
      const std::size_t at = coef_.size();
      coef_.resize(coef_.size() + 4 * static_cast<std::size_t>(len), 0.0);
      for (std::size_t lane = 0; lane < 4; ++lane) {
        if (r0 + lane >= rows.size()) {
          row_dest_.push_back(&scratch_);
          continue;
        }
        const auto [i, k] = rows[r0 + lane];
        for (int l = 0; l < len; ++l) {
          coef_[at + 4 * l + lane] = members_[i].g[k * kM1 + l];
        }
        row_dest_.push_back(&estimates_[i].d[k]);
      }
    }
  }
}

namespace {

// Each block's four sums Σ_l g_l·ν_l from 0.0 in the order of l, in one vector (the same
// operations lane by lane as StreamingEstimator's scalar sums), for blocks of length L.
template <int L>
[[gnu::always_inline]] inline void ProjectRun(const double* coef, std::size_t blocks,
                                              const double* nu, double* const* dest) {
  V4 n[L];
  for (int l = 0; l < L; ++l) n[l] = V4{nu[l], nu[l], nu[l], nu[l]};
  for (std::size_t b = 0; b < blocks; ++b, coef += 4 * L, dest += 4) {
    V4 acc = V4{0.0, 0.0, 0.0, 0.0};
    #pragma GCC unroll 8
    for (int l = 0; l < L; ++l) acc += Load(coef + 4 * l) * n[l];
    *dest[0] = acc[0];
    *dest[1] = acc[1];
    *dest[2] = acc[2];
    *dest[3] = acc[3];
  }
}

// Blocks come in runs of one length, longest first: run_len[i], run_blocks[i].
[[gnu::always_inline]] inline void ProjectBlocks(const int* run_len, const std::size_t* run_blocks,
                                                 std::size_t runs, const double* coef,
                                                 const double* nu, double* const* dest) {
  for (std::size_t i = 0; i < runs; ++i) {
    const std::size_t b = run_blocks[i];
    switch (run_len[i]) {
      case 1: ProjectRun<1>(coef, b, nu, dest); break;
      case 2: ProjectRun<2>(coef, b, nu, dest); break;
      case 3: ProjectRun<3>(coef, b, nu, dest); break;
      case 4: ProjectRun<4>(coef, b, nu, dest); break;
      case 5: ProjectRun<5>(coef, b, nu, dest); break;
      case 6: ProjectRun<6>(coef, b, nu, dest); break;
      default: ProjectRun<7>(coef, b, nu, dest); break;
    }
    coef += 4 * static_cast<std::size_t>(run_len[i]) * b;
    dest += 4 * b;
  }
}
static_assert(kMaxOrder == 6, "ProjectBlocks dispatches lengths 1..7");

// A member's four sums (derivatives 0..3) as in ProjectRun, stored together at dest[b].
template <int L>
[[gnu::always_inline]] inline void ProjectMemberRun(const double* coef, std::size_t blocks,
                                                    const double* nu, double* const* dest) {
  V4 n[L];
  for (int l = 0; l < L; ++l) n[l] = V4{nu[l], nu[l], nu[l], nu[l]};
  for (std::size_t b = 0; b < blocks; ++b, coef += 4 * L) {
    V4 acc = V4{0.0, 0.0, 0.0, 0.0};
    #pragma GCC unroll 8
    for (int l = 0; l < L; ++l) acc += Load(coef + 4 * l) * n[l];
    *reinterpret_cast<V4u*>(dest[b]) = acc;
  }
}

[[gnu::always_inline]] inline void ProjectMembers(const int* run_len, const std::size_t* run_blocks,
                                                  std::size_t runs, const double* coef,
                                                  const double* nu, double* const* dest) {
  for (std::size_t i = 0; i < runs; ++i) {
    const std::size_t b = run_blocks[i];
    switch (run_len[i]) {
      case 1: ProjectMemberRun<1>(coef, b, nu, dest); break;
      case 2: ProjectMemberRun<2>(coef, b, nu, dest); break;
      case 3: ProjectMemberRun<3>(coef, b, nu, dest); break;
      default: ProjectMemberRun<4>(coef, b, nu, dest); break;
    }
    coef += 4 * static_cast<std::size_t>(run_len[i]) * b;
    dest += b;
  }
}
static_assert(kMemberBlockMax == 4, "ProjectMembers dispatches lengths 1..4");

struct Projection {
  const int* run_len;
  const std::size_t* run_blocks;
  std::size_t runs;
  const double* coef;
  double* const* dest;
  const int* member_run_len;
  const std::size_t* member_run_blocks;
  std::size_t member_runs;
  const double* member_coef;
  double* const* member_dest;
};

[[gnu::always_inline]] inline void ProjectAll(const Projection& p, const double* nu) {
  ProjectMembers(p.member_run_len, p.member_run_blocks, p.member_runs, p.member_coef, nu,
                 p.member_dest);
  ProjectBlocks(p.run_len, p.run_blocks, p.runs, p.coef, nu, p.dest);
}
[[gnu::target("avx2")]] void ProjectAvx2(const Projection& p, const double* nu) {
  ProjectAll(p, nu);
}
void ProjectBase(const Projection& p, const double* nu) { ProjectAll(p, nu); }

}  // namespace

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
  static const bool avx2 = __builtin_cpu_supports("avx2");
  const Projection p{run_len_.data(),        run_blocks_.data(),        run_len_.size(),
                     coef_.data(),           row_dest_.data(),          member_run_len_.data(),
                     member_run_blocks_.data(), member_run_len_.size(), member_coef_.data(),
                     member_dest_.data()};
  (avx2 ? ProjectAvx2 : ProjectBase)(p, nu);
  const double y_ref = s.y_ref_;
  const double newest = s.last_t_;
  const std::size_t active = active_members_.size();
  for (std::size_t a = 0; a < active; ++a) {
    Estimate& e = estimates_[active_members_[a]];
    e.d[0] += y_ref;  // as StreamingEstimator::ComputeUniform adds it
    e.newest_t_s = newest;
    e.t_s = newest + active_eval_s_[a];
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
