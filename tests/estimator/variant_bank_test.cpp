// The estimator service's variant bank (no DDS): sequence checks, one output per variant and
// measurement, hot add/change/remove between samples without gaps.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <random>
#include <span>

#include "derivlab/estimator/variant_bank.h"

namespace derivlab::estimator {
namespace {

constexpr double kTs = 1e-3;

VariantSpec Spec(const std::string& id, int order, double window_s = 0.05, int deriv = 1) {
  VariantSpec s;
  s.id = id;
  s.channel = "x1";
  s.deriv = deriv;
  s.order = order;
  s.window_s = window_s;
  return s;
}

// Feeds x1 = t^2 (x1' = 2t exactly representable by M >= 2) at sample k.
void FeedQuadratic(VariantBank& bank, std::uint64_t k, std::vector<VariantOutput>& out) {
  const double t = static_cast<double>(k) * kTs;
  bank.Feed(t, [&](const std::string& ch) -> std::optional<double> {
    if (ch == "x1") return t * t;
    return std::nullopt;
  }, out);
}

TEST(VariantBank, SequenceChecksSeparateDuplicatesOutOfOrderAndGaps) {
  VariantBank bank(kTs, 0.01, 0.2);
  EXPECT_EQ(bank.CheckSequence("p", 5).refusal, Refusal::kNone);
  EXPECT_EQ(bank.CheckSequence("p", 6).refusal, Refusal::kNone);
  EXPECT_EQ(bank.CheckSequence("p", 6).refusal, Refusal::kDuplicate);
  EXPECT_EQ(bank.CheckSequence("p", 3).refusal, Refusal::kOutOfOrder);
  const auto gap = bank.CheckSequence("p", 10);
  EXPECT_EQ(gap.refusal, Refusal::kNone);
  EXPECT_EQ(gap.missing, 3u);
  EXPECT_EQ(bank.CheckSequence("other", 0).refusal, Refusal::kNone) << "sources are separate";
}

TEST(VariantBank, EveryVariantAnswersEveryMeasurementWithItsPredictions) {
  VariantBank bank(kTs, 0.01, 0.2);
  bank.Add(Spec("m1", 1));
  bank.Add(Spec("m2", 2));
  std::vector<VariantOutput> out;
  for (std::uint64_t k = 0; k <= 100; ++k) {
    out.clear();
    FeedQuadratic(bank, k, out);
    ASSERT_EQ(out.size(), 2u);
  }
  for (const auto& o : out) {
    EXPECT_EQ(o.seq, 101u);
    EXPECT_EQ(o.refusal, Refusal::kNone);
    ASSERT_EQ(o.estimate.status, EstimateStatus::kReady);
    const double t = 0.1;
    if (o.spec->id == "m1") {
      EXPECT_NEAR(o.predicted_delay_s, 0.025, 1e-12);
      // M = 1 on a parabola: the slope T/2 earlier (Theorem 1).
      EXPECT_NEAR(o.estimate.d[1], 2 * (t - 0.025), 1e-9);
    } else {
      EXPECT_NEAR(o.predicted_delay_s, 0.0, 1e-12);
      EXPECT_NEAR(o.estimate.d[1], 2 * t, 1e-9);
    }
    EXPECT_GT(o.predicted_std, 0.0);
  }
}

TEST(VariantBank, HotSwapKeepsTheOutputCounterAndUsesTheNewDesignAtOnce) {
  VariantBank bank(kTs, 0.01, 0.2);
  bank.Add(Spec("v", 1));
  std::vector<VariantOutput> out;
  std::uint64_t k = 0;
  for (; k <= 100; ++k) {
    out.clear();
    FeedQuadratic(bank, k, out);
  }
  VariantChange ch;
  ch.order = 2;
  ch.window_s = 0.08;  // longer than the old window: the kept history covers it
  bank.Change("v", ch);
  out.clear();
  FeedQuadratic(bank, k, out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].seq, 102u);
  EXPECT_EQ(out[0].revision, 1u);
  ASSERT_EQ(out[0].estimate.status, EstimateStatus::kReady) << "no gap after the swap";
  EXPECT_NEAR(out[0].window_s, 0.08, 1e-12);
  EXPECT_NEAR(out[0].estimate.d[1], 2 * static_cast<double>(k) * kTs, 1e-9);
  EXPECT_NEAR(out[0].predicted_delay_s, 0.0, 1e-12);
}

TEST(VariantBank, BadChangesAreRefusedAndTheOldDesignStays) {
  VariantBank bank(kTs, 0.01, 0.2);
  bank.Add(Spec("v", 2));
  VariantChange ch;
  ch.order = 0;  // below deriv 1
  EXPECT_THROW(bank.Change("v", ch), std::invalid_argument);
  VariantChange w;
  w.window_s = 0.0505;  // not a whole number of Ts
  EXPECT_THROW(bank.Change("v", w), std::invalid_argument);
  EXPECT_THROW(bank.Change("nope", VariantChange{}), std::invalid_argument);
  EXPECT_EQ(bank.Find("v")->order, 2);
  EXPECT_THROW(bank.Add(Spec("v", 1)), std::invalid_argument) << "duplicate id";
  try {
    bank.Add(Spec("w", 0));
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("variant \"w\": order 0 is below deriv 1"), std::string::npos) << e.what();
  }
}

TEST(VariantBank, RefusedSamplesGetAnOutputWithTheReason) {
  VariantBank bank(kTs, 0.01, 0.2);
  bank.Add(Spec("v", 1));
  std::vector<VariantOutput> out;
  bank.Feed(0.0, [](const std::string&) -> std::optional<double> {
    return std::numeric_limits<double>::quiet_NaN();
  }, out);
  bank.Feed(0.001, [](const std::string&) -> std::optional<double> { return std::nullopt; }, out);
  bank.RefuseAll(Refusal::kDuplicate, out);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[0].refusal, Refusal::kNonFinite);
  EXPECT_EQ(out[1].refusal, Refusal::kNoChannel);
  EXPECT_EQ(out[2].refusal, Refusal::kDuplicate);
  EXPECT_EQ(out[2].seq, 3u);
}

TEST(VariantBank, RemoveDropsTheVariant) {
  VariantBank bank(kTs, 0.0, 0.0);
  bank.Add(Spec("a", 1));
  bank.Add(Spec("b", 1));
  EXPECT_TRUE(bank.Remove("a"));
  EXPECT_FALSE(bank.Remove("a"));
  EXPECT_EQ(bank.Ids(), std::vector<std::string>{"b"});
}


// Feeds x1 = sin(π t) at sample k (a slow signal every family follows closely).
void FeedSine(VariantBank& bank, std::uint64_t k, std::vector<VariantOutput>& out) {
  const double t = static_cast<double>(k) * kTs;
  bank.Feed(t, [&](const std::string&) -> std::optional<double> { return std::sin(M_PI * t); }, out);
}

TEST(VariantBank, EveryFamilyRunsAsAVariantWithItsOwnPredictions) {
  VariantBank bank(kTs, 0.01, 0.2);
  VariantSpec k = Spec("k", 1);
  k.family = Family::kKalman;
  VariantSpec l = Spec("l", 1);
  l.family = Family::kLevant;
  l.params.lipschitz = 100.0;  // above the third derivative's bound pi^3
  VariantSpec b = Spec("b", 1);
  b.family = Family::kButterworth;
  VariantSpec j = Spec("j", 1);
  j.family = Family::kJacobi;
  j.params.alpha = j.params.beta = 1.0;
  for (const auto& s : {Spec("ls", 1), j, k, l, b}) bank.Add(s);
  std::vector<VariantOutput> out;
  for (std::uint64_t i = 0; i <= 2250; ++i) {
    out.clear();
    FeedSine(bank, i, out);
  }
  ASSERT_EQ(out.size(), 5u);
  const double truth = M_PI * std::cos(M_PI * 2.25);
  for (const auto& o : out) {
    SCOPED_TRACE(o.spec->id);
    ASSERT_TRUE(o.estimate.ready());
    EXPECT_NEAR(o.estimate.d[1], truth, 0.1 * M_PI) << "follows the derivative";
    if (o.spec->family == Family::kLevant) {
      EXPECT_TRUE(std::isnan(o.predicted_std)) << "a nonlinear family has no prediction";
      EXPECT_TRUE(std::isnan(o.predicted_delay_s));
    } else {
      EXPECT_GT(o.predicted_std, 0.0);
      EXPECT_TRUE(std::isfinite(o.predicted_delay_s));
    }
    if (o.spec->family == Family::kLeastSquares || o.spec->family == Family::kJacobi) {
      EXPECT_NEAR(o.window_s, 0.05, 1e-12);
    } else {
      EXPECT_EQ(o.window_s, 0.0) << "a recursive family has no window";
    }
  }
}

TEST(VariantBank, ASwapAcrossFamiliesAnswersEverySampleWithAReadyEstimate) {
  VariantBank bank(kTs, 0.01, 0.2);
  bank.Add(Spec("v", 1));
  std::vector<VariantOutput> out;
  std::uint64_t k = 0;
  for (; k <= 100; ++k) {
    out.clear();
    FeedSine(bank, k, out);
  }
  // To Kalman: primed from the history, ready at once.
  VariantChange to_kalman;
  to_kalman.family = Family::kKalman;
  to_kalman.q = 1e5;
  bank.Change("v", to_kalman);
  EXPECT_FALSE(bank.ChangePending("v"));
  out.clear();
  FeedSine(bank, k++, out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].spec->family, Family::kKalman);
  EXPECT_EQ(out[0].spec->params.q, 1e5);
  EXPECT_EQ(out[0].revision, 1u);
  EXPECT_EQ(out[0].seq, 102u) << "one output counter across the swap";
  EXPECT_TRUE(out[0].estimate.ready());
  // To Levant, which needs more start-up than the history holds: Kalman answers until then.
  VariantChange to_levant;
  to_levant.family = Family::kLevant;
  to_levant.lipschitz = 100.0;
  bank.Change("v", to_levant);
  EXPECT_TRUE(bank.ChangePending("v"));
  // Kalman answers; Levant is where the variant is heading (what a further change builds on).
  EXPECT_EQ(bank.Find("v")->family, Family::kKalman);
  EXPECT_EQ(bank.Target("v")->family, Family::kLevant);
  EXPECT_EQ(bank.Target("nope"), nullptr);
  std::uint64_t kalman_after = 0;
  for (int i = 0; i < 2000 && bank.ChangePending("v"); ++i, ++k) {
    out.clear();
    FeedSine(bank, k, out);
    ASSERT_EQ(out.size(), 1u);
    ASSERT_TRUE(out[0].estimate.ready()) << "no gap while the new one starts, sample " << k;
    if (out[0].spec->family == Family::kKalman) ++kalman_after;
  }
  EXPECT_FALSE(bank.ChangePending("v"));
  EXPECT_GT(kalman_after, 0u);
  out.clear();
  FeedSine(bank, k++, out);
  EXPECT_EQ(out[0].spec->family, Family::kLevant);
  EXPECT_EQ(out[0].revision, 2u);
  EXPECT_TRUE(out[0].estimate.ready());
  // And back to least squares, ready at once again.
  VariantChange to_ls;
  to_ls.family = Family::kLeastSquares;
  bank.Change("v", to_ls);
  out.clear();
  FeedSine(bank, k++, out);
  EXPECT_EQ(out[0].spec->family, Family::kLeastSquares);
  EXPECT_TRUE(out[0].estimate.ready());
  EXPECT_EQ(out[0].revision, 3u);
}

TEST(VariantBank, BadFamilyParametersAreRefusedAndNothingChanges) {
  VariantBank bank(kTs, 0.01, 0.2);
  bank.Add(Spec("v", 1));
  VariantChange bad;
  bad.family = Family::kKalman;
  bad.q = -1.0;
  try {
    bank.Change("v", bad);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("variant \"v\": kalman: q -1 is not positive"), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(bank.Find("v")->family, Family::kLeastSquares);
  EXPECT_FALSE(bank.ChangePending("v"));
  VariantSpec b = Spec("b", 1);
  b.family = Family::kButterworth;
  b.params.cutoff_hz = 600.0;  // above Nyquist at 1 kHz
  EXPECT_THROW(bank.Add(b), std::invalid_argument);
  EXPECT_FALSE(bank.Has("b"));
}

// Variants of one channel and window share their moments; each output must be what the
// variant's own differentiator computes alone, bit for bit (status, instants and d[0..M]).
void ExpectSameEstimate(const Estimate& a, const Estimate& b, const std::string& id, int i) {
  ASSERT_EQ(a.status, b.status) << id << " at " << i;
  ASSERT_EQ(a.why, b.why) << id << " at " << i;
  ASSERT_EQ(a.samples, b.samples) << id << " at " << i;
  ASSERT_EQ(std::memcmp(&a.t_s, &b.t_s, sizeof a.t_s), 0) << id << " at " << i;
  for (int k = 0; k <= a.order; ++k) {
    ASSERT_EQ(std::memcmp(&a.d[k], &b.d[k], sizeof(double)), 0)
        << id << " at " << i << " d" << k << ": " << a.d[k] << " vs " << b.d[k];
  }
}

TEST(VariantBank, SharedMomentsGiveEachVariantItsOwnOutputBitForBit) {
  VariantBank bank(kTs, 0.01, 0.2);
  std::map<std::string, std::unique_ptr<Differentiator>> alone;
  auto add = [&](VariantSpec s) {
    bank.Add(s);
    alone[s.id] = MakeDifferentiator(s.ToDifferentiatorSpec(kTs));
  };
  for (int v = 0; v < 24; ++v) {
    VariantSpec s = Spec("ls" + std::to_string(v), 1 + v % 3, v < 16 ? 0.05 : 0.1, 1);
    if (v % 4 == 3) s.at = EvalPoint::Center();
    if (v % 5 == 4) s.deriv = 0;
    add(s);
  }
  VariantSpec kalman = Spec("kalman", 1);
  kalman.family = Family::kKalman;
  add(kalman);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 0.01);
  std::vector<VariantOutput> out;
  std::vector<std::pair<double, double>> fed;
  double t = 0.0;
  for (int i = 0; i < 1500; ++i) {
    t += kTs + (i > 800 && i < 850 ? 2e-5 : 0.0) + (i == 600 ? 5 * kTs : 0.0);
    if (i == 300) add(Spec("late", 2));  // starts after the others: a group of its own
    if (i == 1000) bank.Remove("ls5");
    if (i == 1000) alone.erase("ls5");
    if (i == 1100) {
      // A change leaves the group: the new design, primed with the variant's history (its
      // window plus history_s, kept by the group), answers from now on.
      VariantChange ch;
      ch.order = 3;
      bank.Change("ls7", ch);
      VariantSpec s = *bank.Find("ls7");
      ASSERT_EQ(s.order, 3);
      alone["ls7"] = MakeDifferentiator(s.ToDifferentiatorSpec(kTs));
      const std::size_t keep = 51 + 200;
      for (std::size_t k = fed.size() - keep; k < fed.size(); ++k) {
        alone["ls7"]->Push(fed[k].first, fed[k].second);
      }
    }
    const double y = 3.0 + std::sin(5.0 * t) + noise(rng);
    fed.emplace_back(t, y);
    out.clear();
    bank.Feed(t, [&](const std::string& ch) -> std::optional<double> {
      if (ch == "x1") return y;
      return std::nullopt;
    }, out);
    ASSERT_EQ(out.size(), alone.size());
    for (const VariantOutput& o : out) {
      Differentiator& d = *alone.at(o.spec->id);
      ASSERT_EQ(o.refusal, d.Push(t, y));
      ExpectSameEstimate(o.estimate, d.Current(), o.spec->id, i);
    }
  }
  EXPECT_EQ(out.front().estimate.status, EstimateStatus::kReady);
}

// The records Feed returns are held by the bank and rewritten in place, a shared variant's only
// in its counter, refusal and estimate: every field must still be what the variant alone gives
// through refusals of one group, a refusal of the whole measurement, a change that waits, a
// change that leaves its group, a removal and a late addition; and the appending call must give
// the same records.
TEST(VariantBank, HeldOutputRecordsAreEachVariantsOwnThroughRefusalsAndChanges) {
  VariantBank bank(kTs, 0.01, 0.2);
  VariantBank twin(kTs, 0.01, 0.2);  // fed through Feed(t, value_of, out)
  std::map<std::string, std::unique_ptr<Differentiator>> alone;
  std::map<std::string, std::unique_ptr<Differentiator>> waiting;  // a change not ready yet
  std::map<std::string, std::uint64_t> seq;
  std::map<std::string, std::uint32_t> revision;
  auto add = [&](VariantSpec s) {
    bank.Add(s);
    twin.Add(s);
    alone[s.id] = MakeDifferentiator(s.ToDifferentiatorSpec(kTs));
  };
  for (int v = 0; v < 16; ++v) {
    VariantSpec s = Spec("ls" + std::to_string(10 + v), 1 + v % 3, v < 12 ? 0.05 : 0.1, v % 5 == 4 ? 0 : 1);
    if (v % 2 == 1) s.at = EvalPoint::Center();
    add(s);
  }
  for (int v = 0; v < 3; ++v) {
    VariantSpec s = Spec("x2_" + std::to_string(v), 1 + v);
    s.channel = "x2";
    add(s);
  }
  VariantSpec kalman = Spec("kalman", 1);
  kalman.family = Family::kKalman;
  add(kalman);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, 0.01);
  std::vector<std::pair<double, double>> fed;  // x1's accepted samples
  std::vector<VariantOutput> appended;
  auto expect_design = [&](const VariantOutput& o) {
    const std::string& id = o.spec->id;
    ASSERT_EQ(o.seq, seq[id]) << id;
    ASSERT_EQ(o.revision, revision[id]) << id;
    const VariantSpec* now = bank.Find(id);
    ASSERT_EQ(o.spec, now) << id << ": the spec answering now";
    if (now->family != Family::kLeastSquares) return;
    const DifferentiatorSpec ds = now->ToDifferentiatorSpec(kTs);
    const Design design(DesignSpec{ds.deriv, ds.order, ds.n, kTs, ds.at});
    ASSERT_EQ(o.order, now->order) << id;
    ASSERT_EQ(o.window_s, ds.n * kTs) << id;
    ASSERT_EQ(o.eval_offset_s, ds.at.OffsetIn(ds.n * kTs)) << id;
    ASSERT_EQ(o.predicted_delay_s, design.DelayS()) << id;
    ASSERT_EQ(o.predicted_std, design.PredictedStd(0.01)) << id;
  };
  double t = 0.0;
  for (int i = 0; i < 1400; ++i) {
    t += kTs;
    if (i == 600) {
      // A measurement refused as a whole: an output with the reason, nothing fed.
      appended.clear();
      twin.RefuseAll(Refusal::kDuplicate, appended);
      appended.clear();
      bank.RefuseAll(Refusal::kDuplicate, appended);
      for (const VariantOutput& o : appended) {
        ++seq[o.spec->id];
        ASSERT_EQ(o.refusal, Refusal::kDuplicate);
        expect_design(o);
      }
    }
    if (i == 700) {
      // Beyond the kept history (window 0.05 + 0.2 s): the old design answers until it is ready.
      VariantChange ch;
      ch.window_s = 0.5;
      bank.Change("ls13", ch);
      twin.Change("ls13", ch);
      ASSERT_TRUE(bank.ChangePending("ls13"));
      waiting["ls13"] = MakeDifferentiator(bank.Target("ls13")->ToDifferentiatorSpec(kTs));
      for (std::size_t k = fed.size() - (51 + 200); k < fed.size(); ++k)
        waiting["ls13"]->Push(fed[k].first, fed[k].second);
    }
    if (i == 900) {
      // Ready at once from the history: it leaves its group.
      VariantChange ch;
      ch.order = 3;
      ch.at = EvalPoint::Center();
      bank.Change("ls15", ch);
      twin.Change("ls15", ch);
      ASSERT_FALSE(bank.ChangePending("ls15"));
      ++revision["ls15"];
      alone["ls15"] = MakeDifferentiator(bank.Find("ls15")->ToDifferentiatorSpec(kTs));
      for (std::size_t k = fed.size() - (51 + 200); k < fed.size(); ++k)
        alone["ls15"]->Push(fed[k].first, fed[k].second);
    }
    if (i == 1000) {
      ASSERT_TRUE(bank.Remove("ls10"));
      ASSERT_TRUE(twin.Remove("ls10"));
      alone.erase("ls10");
      add(Spec("late", 2));  // after the others started: a group of its own
    }
    const double x1 = i == 400 ? std::numeric_limits<double>::quiet_NaN()
                               : 3.0 + std::sin(5.0 * t) + noise(rng);
    const bool has_x2 = i < 500 || i > 520;  // x2's group is refused alone meanwhile
    const double x2 = std::cos(3.0 * t);
    auto value_of = [&](const std::string& ch) -> std::optional<double> {
      if (ch == "x1") return x1;
      if (ch == "x2" && has_x2) return x2;
      return std::nullopt;
    };
    appended.clear();
    twin.Feed(t, value_of, appended);
    const std::span<const VariantOutput> held = bank.Feed(t, value_of);
    ASSERT_EQ(held.size(), alone.size());
    ASSERT_EQ(appended.size(), held.size());
    if (std::isfinite(x1)) fed.emplace_back(t, x1);
    for (std::size_t r = 0; r < held.size(); ++r) {
      const VariantOutput& o = held[r];
      const std::string& id = o.spec->id;
      SCOPED_TRACE(id + " at " + std::to_string(i));
      ++seq[id];
      const bool x2_channel = o.spec->channel == "x2";
      Refusal expected = Refusal::kNone;
      Differentiator& d = *alone.at(id);
      if (x2_channel && !has_x2) {
        expected = Refusal::kNoChannel;
      } else {
        expected = d.Push(t, x2_channel ? x2 : x1);
        if (auto w = waiting.find(id); w != waiting.end() && expected == Refusal::kNone) {
          w->second->Push(t, x1);
          if (!bank.ChangePending(id)) {  // the waiting design took over at this sample
            alone[id] = std::move(w->second);
            waiting.erase(w);
            ++revision[id];
          }
        }
      }
      ASSERT_EQ(o.refusal, expected);
      expect_design(o);
      if (expected == Refusal::kNone) {
        ExpectSameEstimate(o.estimate, alone.at(id)->Current(), id, i);
      } else {
        ASSERT_FALSE(o.estimate.ready()) << "a refused sample carries no estimate";
      }
      // The appending call's record is the same, field by field.
      const VariantOutput& a = appended[r];
      ASSERT_EQ(a.spec->id, id);
      ASSERT_EQ(a.seq, o.seq);
      ASSERT_EQ(a.revision, o.revision);
      ASSERT_EQ(a.refusal, o.refusal);
      ASSERT_EQ(a.order, o.order);
      ASSERT_EQ(std::memcmp(&a.window_s, &o.window_s, sizeof o.window_s), 0);
      ASSERT_EQ(std::memcmp(&a.eval_offset_s, &o.eval_offset_s, sizeof o.eval_offset_s), 0);
      ASSERT_EQ(std::memcmp(&a.predicted_delay_s, &o.predicted_delay_s, sizeof o.predicted_delay_s), 0);
      ASSERT_EQ(std::memcmp(&a.predicted_std, &o.predicted_std, sizeof o.predicted_std), 0);
      if (o.refusal == Refusal::kNone) ExpectSameEstimate(a.estimate, o.estimate, id, i);
    }
  }
  EXPECT_TRUE(waiting.empty()) << "the waiting change took over";
  EXPECT_EQ(revision["ls13"], 1u);
}

}  // namespace
}  // namespace derivlab::estimator
