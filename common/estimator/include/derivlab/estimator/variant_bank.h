#pragma once
/// @file
/// The estimator variants one derivlab-estimator process hosts, with no DDS: each variant is a
/// Differentiator of any family (MakeDifferentiator) on one measurement channel plus its
/// predictions (delay, noise standard deviation). Measurements are checked once for their
/// sequence number (duplicate / out of order / gap) and then fed to every variant; add, change
/// and remove happen between two measurements.
///
/// A change builds a new Differentiator and primes it with the variant's recent input history
/// (its window plus `history_s`, kept by the bank), so the next estimate already comes from the
/// new design. When the primed one is not ready yet (a family that needs more start-up than the
/// history holds, e.g. Levant), the old one keeps answering — its output, spec and revision —
/// while both take every sample, until the new one is ready and takes over: the variant's
/// output never has a not-ready gap from a change. A change of channel is another signal: the
/// new one starts empty.
///
/// Least-squares variants added on the same channel with the same window before that channel's
/// first measurement share one SharedWindow: their running moments are computed once per
/// measurement and only the projections differ, with each variant's output bit for bit what it
/// computes alone. A change gives the variant a differentiator of its own (primed as above).

#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "derivlab/estimator/design.h"
#include "derivlab/estimator/differentiator.h"
#include "derivlab/estimator/refusal.h"
#include "derivlab/estimator/shared_window.h"
#include "derivlab/estimator/streaming.h"

namespace derivlab::estimator {

/// The parameters of one family beyond deriv, order, window and evaluation point (the members
/// of DifferentiatorSpec of the same names and defaults; only the family's own ones count).
struct FamilyParams {
  double alpha = 0.0;      ///< jacobi
  double beta = 0.0;       ///< jacobi
  int chain_order = 2;     ///< kalman: r
  double q = 1e4;          ///< kalman
  double r_var = 1e-4;     ///< kalman
  int levant_order = 2;    ///< levant: n_L
  double lipschitz = 1.0;  ///< levant: L
  int filter_order = 2;    ///< butterworth: N
  double cutoff_hz = 20.0; ///< butterworth

  /// Sets `d`'s members of these names to these values.
  void ApplyTo(DifferentiatorSpec& d) const;
  /// `d`'s members of these names.
  static FamilyParams Of(const DifferentiatorSpec& d);
};

/// The parameters of one variant.
struct VariantSpec {
  std::string id;
  std::string channel;
  int deriv = 1;           ///< j
  int order = 1;           ///< M (ls, jacobi)
  double window_s = 0.05;  ///< T (a whole number of Ts; ls, jacobi)
  EvalPoint at = EvalPoint::End();  ///< ls
  Family family = Family::kLeastSquares;
  FamilyParams params;

  /// The differentiator this variant runs at sampling time `ts_s`. Throws
  /// std::invalid_argument naming the field and value (DifferentiatorSpec::Validate's words,
  /// or the window's: "window_s 0.0505 is not a whole number of Ts").
  DifferentiatorSpec ToDifferentiatorSpec(double ts_s) const;
  /// "ls M=1 T=0.05s at=end", "kalman r=2 q=10000 r_var=0.0001", ...: family and ParamsText.
  std::string Describe(double ts_s) const;
  /// The same design (channel excluded): a repeated ADD of it is nothing to do.
  bool SameDesign(const VariantSpec& o) const;
};

/// A requested change; unset members keep their value.
struct VariantChange {
  std::optional<std::string> channel;
  std::optional<int> deriv;
  std::optional<int> order;
  std::optional<double> window_s;
  std::optional<EvalPoint> at;
  std::optional<Family> family;
  std::optional<double> alpha, beta;
  std::optional<int> chain_order;
  std::optional<double> q, r_var;
  std::optional<int> levant_order;
  std::optional<double> lipschitz;
  std::optional<int> filter_order;
  std::optional<double> cutoff_hz;
  /// `spec` with the set members of this change applied.
  VariantSpec Applied(VariantSpec spec) const;
};

/// One variant's output for one measurement.
struct VariantOutput {
  const VariantSpec* spec = nullptr;
  std::uint64_t seq = 0;              ///< the variant's output counter, 1, 2, ...
  std::uint32_t revision = 0;         ///< accepted changes so far
  Refusal refusal = Refusal::kNone;
  Estimate estimate;                  ///< valid when refusal == kNone
  int order = 0;                      ///< the estimates' order: d[0..order] valid (M for ls, jacobi)
  double window_s = 0;                ///< T (ls, jacobi); 0 for a family without a window
  double eval_offset_s = 0;           ///< evaluation point after the window's oldest sample
  double predicted_delay_s = 0;       ///< NaN: the family has no prediction (levant)
  double predicted_std = 0;           ///< NaN: the family has no prediction (levant)
};

namespace detail {
// Copies `src` to `dst` in 16-byte moves. GCC copies records of this size with `rep movs`, whose
// start-up costs more than the copy; the bank writes one or two per variant and measurement.
template <class T>
[[gnu::always_inline]] inline void CopyRecord(T& dst, const T& src) {
  static_assert(std::is_trivially_copyable_v<T> && sizeof(T) % 8 == 0);
  typedef double V2 __attribute__((vector_size(16), aligned(8), may_alias));
  typedef double V1 __attribute__((aligned(8), may_alias));
  auto* d = reinterpret_cast<unsigned char*>(&dst);
  const auto* s = reinterpret_cast<const unsigned char*>(&src);
  [&]<std::size_t... I>(std::index_sequence<I...>) {
    ((*reinterpret_cast<V2*>(d + 16 * I) = *reinterpret_cast<const V2*>(s + 16 * I)), ...);
  }(std::make_index_sequence<sizeof(T) / 16>{});
  if constexpr (sizeof(T) % 16 != 0) {
    constexpr std::size_t kLast = sizeof(T) - 8;
    *reinterpret_cast<V1*>(d + kLast) = *reinterpret_cast<const V1*>(s + kLast);
  }
}
}  // namespace detail

/// Sequence-number bookkeeping of one source.
struct SequenceCheck {
  Refusal refusal = Refusal::kNone;  ///< kNone, kDuplicate or kOutOfOrder
  std::uint64_t missing = 0;  ///< sequence numbers skipped before this one (a gap)
};

/// The variants of one estimator process. Not thread-safe: one loop thread drives it.
class VariantBank {
 public:
  /// `ts_s` the nominal sampling period, `sigma` the sensor noise standard deviation for the
  /// predicted std, `history_s` extra history kept for hot swaps. Throws std::invalid_argument.
  VariantBank(double ts_s, double sigma, double history_s);

  /// Adds a variant; throws std::invalid_argument naming the variant, the field and the value
  /// (duplicate id, order below deriv, window not a whole number of Ts, ...).
  void Add(const VariantSpec& spec);
  /// Changes a variant between two samples, keeping its output counter: a new Differentiator
  /// primed from the variant's input history (see the file comment). Throws
  /// std::invalid_argument (unknown id or bad values); the old configuration then stays.
  void Change(const std::string& id, const VariantChange& change);
  /// True while variant `id` has a change waiting for its new differentiator to be ready.
  bool ChangePending(const std::string& id) const;
  /// Removes a variant; false when there is none of that id.
  bool Remove(const std::string& id);
  bool Has(const std::string& id) const { return variants_.count(id) != 0; }
  std::size_t size() const { return variants_.size(); }
  /// The spec of variant `id` (the one answering now), or nullptr.
  const VariantSpec* Find(const std::string& id) const;
  /// The spec variant `id` is heading for: the waiting change's while one is pending (the one a
  /// further Change builds on), else Find's; nullptr for an unknown id.
  const VariantSpec* Target(const std::string& id) const;
  std::vector<std::string> Ids() const;

  /// Checks the sequence number `seq` of `source` against the newest accepted one; accepted
  /// numbers become the newest.
  SequenceCheck CheckSequence(const std::string& source, std::uint64_t seq);

  /// Feeds one measurement (already sequence-checked) to every variant; `value_of(channel)`
  /// returns the channel's value or std::nullopt when absent (Refusal::kNoChannel); it is asked
  /// once per group of shared variants and per other variant, so it must give one answer per
  /// channel within a call. Returns one output per variant, in id order, held by the bank: valid
  /// until the next call of a non-const member (the records are rewritten in place, so a
  /// measurement costs no allocation and a shared variant's record only its changing fields).
  template <class ValueOf>
  std::span<const VariantOutput> Feed(double t_s, ValueOf&& value_of);
  /// The same, appending a copy of the outputs to `out`.
  template <class ValueOf>
  void Feed(double t_s, ValueOf&& value_of, std::vector<VariantOutput>& out) {
    const std::span<const VariantOutput> r = Feed(t_s, value_of);
    out.insert(out.end(), r.data(), r.data() + r.size());
  }
  /// Appends an output with `refusal` for every variant (a measurement refused as a whole).
  void RefuseAll(Refusal refusal, std::vector<VariantOutput>& out);

 private:
  // Least-squares variants of one channel and window that started together.
  struct Group {
    std::string channel;
    SharedWindow window;
    std::size_t history_cap = 0;  // each member's (the same window, so the same)
    std::deque<std::pair<double, double>> history;  // accepted (t, y), newest last
    Refusal refusal = Refusal::kNone;  // of the measurement being fed
  };
  // Membership of a Group; leaves it when destroyed.
  struct Member {
    std::shared_ptr<Group> group;
    int index = -1;
    Member() = default;
    Member(std::shared_ptr<Group> g, int i) : group(std::move(g)), index(i) {}
    Member(Member&& o) noexcept : group(std::move(o.group)), index(o.index) {}
    Member& operator=(Member&& o) noexcept {
      if (this != &o) {
        Leave();
        group = std::move(o.group);
        index = o.index;
      }
      return *this;
    }
    ~Member() { Leave(); }
    void Leave() {
      if (group) group->window.Remove(index);
      group.reset();
    }
  };
  // One running design: the spec, its differentiator (or its group's member) and predictions.
  struct Running {
    VariantSpec spec;
    std::unique_ptr<Differentiator> diff;  // not fed while `shared` is set
    Member shared;
    double predicted_delay_s = 0;
    double predicted_std = 0;
    double eval_offset_s = 0;
    double window_s = 0;
    int order = 0;
  };
  struct Variant {
    Running current;
    std::unique_ptr<Running> incoming;  // a change not ready yet (the file comment)
    // Accepted (t, y), newest last; empty while the group keeps it (current in a group, no
    // change waiting).
    std::deque<std::pair<double, double>> history;
    std::size_t history_cap = 0;
    std::uint64_t seq = 0;
    std::uint32_t revision = 0;
  };
  // What Feed walks, per variant in id order: the variant, and for a member of a group with no
  // change waiting, its output counter, the member's estimate and the group's refusal of the
  // measurement being fed (else all three null: FeedOne).
  struct Slot {
    Variant* v = nullptr;
    std::uint64_t* seq = nullptr;
    const Estimate* shared = nullptr;
    const Refusal* group_refusal = nullptr;
  };
  Running Build(const VariantSpec& spec) const;
  std::size_t HistoryCap(const Running& d) const;
  // v's output for `r` with estimate `e` (nullptr: none), the next of its counter. Braces, not
  // parentheses: clang 14 (the sanitized build) has no parenthesised aggregate initialisation.
  static VariantOutput Output(Variant& v, Refusal r, const Estimate* e) {
    const Running& c = v.current;
    const std::uint64_t seq = ++v.seq;
    return VariantOutput{&c.spec, seq, v.revision, r, e != nullptr ? *e : Estimate{}, c.order,
                         c.window_s, c.eval_offset_s, c.predicted_delay_s, c.predicted_std};
  }
  // Rebuilds slots_ and records_ after a variant, a group membership or a current design changed.
  void Reorder();
  // v's output for one measurement, written whole into `rec`; sets stale_ when the waiting
  // design took over.
  void FeedOne(Variant& v, double t_s, std::optional<double> y, VariantOutput& rec);

  double ts_s_;
  double sigma_;
  int history_samples_;
  std::map<std::string, Variant> variants_;
  std::vector<std::shared_ptr<Group>> groups_;
  std::vector<Slot> slots_;  // variants_ in id order (what Feed walks)
  std::vector<VariantOutput> records_;  // by slots_: Feed's outputs, rewritten in place
  bool stale_ = true;  // slots_ no longer describe the variants: Reorder before the next Feed
  std::map<std::string, std::uint64_t> newest_seq_;
};

template <class ValueOf>
std::span<const VariantOutput> VariantBank::Feed(double t_s, ValueOf&& value_of) {
  // Each group takes the measurement once (its members, below, only read the result).
  if (std::erase_if(groups_, [](const auto& g) { return g->window.members() == 0; }) != 0) {
    stale_ = true;
  }
  bool all_accepted = true;
  for (auto& g : groups_) {
    const std::optional<double> y = value_of(g->channel);
    g->refusal = y ? g->window.Push(t_s, *y) : Refusal::kNoChannel;
    if (g->refusal != Refusal::kNone) {
      all_accepted = false;
      continue;
    }
    g->history.emplace_back(t_s, *y);
    while (g->history.size() > g->history_cap) g->history.pop_front();
  }
  if (stale_) Reorder();
  const std::size_t count = slots_.size();
  const Slot* slot = slots_.data();
  VariantOutput* rec = records_.data();
  // A member of a group with no change waiting, its measurement accepted: FeedOne's result (the
  // group read the same channel's value), without its history or takeover to do. Its record's
  // other fields are those of its design, unchanged since the last write.
  auto walk = [&]<bool kAllAccepted>() {
    for (std::size_t i = 0; i < count; ++i) {
      const Slot& s = slot[i];
      VariantOutput& r = rec[i];
      if (s.shared != nullptr && (kAllAccepted || *s.group_refusal == Refusal::kNone)) {
        r.seq = ++*s.seq;
        r.refusal = Refusal::kNone;
        detail::CopyRecord(r.estimate, *s.shared);
      } else {
        FeedOne(*s.v, t_s, value_of(s.v->current.spec.channel), r);
      }
    }
  };
  if (all_accepted) {
    walk.template operator()<true>();
  } else {
    walk.template operator()<false>();
  }
  return {records_.data(), count};
}

}  // namespace derivlab::estimator
