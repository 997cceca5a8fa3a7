// Why a sample is refused: the one list, its names, and the checks that decide it.
#include "derivlab/estimator/refusal.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <set>
#include <string>

namespace derivlab::estimator {
namespace {

TEST(Refusal, EveryReasonHasItsOwnName) {
  EXPECT_STREQ(ToString(Refusal::kNone), "none");
  EXPECT_STREQ(ToString(Refusal::kNonFinite), "non-finite");
  EXPECT_STREQ(ToString(Refusal::kDuplicate), "duplicate");
  EXPECT_STREQ(ToString(Refusal::kOutOfOrder), "out of order");
  EXPECT_STREQ(ToString(Refusal::kNoChannel), "no such channel");
  std::set<std::string> names;
  for (auto r : {Refusal::kNone, Refusal::kNonFinite, Refusal::kDuplicate, Refusal::kOutOfOrder,
                 Refusal::kNoChannel}) {
    names.insert(ToString(r));
  }
  EXPECT_EQ(names.size(), 5u);
}

TEST(Refusal, OrderCheckOnSequenceNumbersAndTimes) {
  EXPECT_EQ(CheckOrder<std::uint64_t>(7, 6), Refusal::kNone);
  EXPECT_EQ(CheckOrder<std::uint64_t>(6, 6), Refusal::kDuplicate);
  EXPECT_EQ(CheckOrder<std::uint64_t>(5, 6), Refusal::kOutOfOrder);
  EXPECT_EQ(CheckOrder<std::uint64_t>(0, 1), Refusal::kOutOfOrder) << "no wrap-around";
  EXPECT_EQ(CheckOrder(0.002, 0.001), Refusal::kNone);
  EXPECT_EQ(CheckOrder(0.001, 0.001), Refusal::kDuplicate);
  EXPECT_EQ(CheckOrder(0.0009999, 0.001), Refusal::kOutOfOrder);
}

TEST(Refusal, SampleCheckRefusesNonFiniteFirstThenOrder) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(CheckSample(0.0, 1.0, std::nullopt), Refusal::kNone) << "the first sample";
  EXPECT_EQ(CheckSample(-5.0, 1.0, std::nullopt), Refusal::kNone) << "any finite time first";
  EXPECT_EQ(CheckSample(0.002, 1.0, 0.001), Refusal::kNone);
  EXPECT_EQ(CheckSample(0.001, 1.0, 0.001), Refusal::kDuplicate);
  EXPECT_EQ(CheckSample(0.0, 1.0, 0.001), Refusal::kOutOfOrder);
  for (double bad : {nan, inf, -inf}) {
    EXPECT_EQ(CheckSample(0.002, bad, 0.001), Refusal::kNonFinite) << bad;
    EXPECT_EQ(CheckSample(bad, 1.0, 0.001), Refusal::kNonFinite) << bad;
    EXPECT_EQ(CheckSample(bad, 1.0, std::nullopt), Refusal::kNonFinite) << bad;
    // A non-finite value at a duplicate time is counted as non-finite, not as a duplicate.
    EXPECT_EQ(CheckSample(0.001, bad, 0.001), Refusal::kNonFinite) << bad;
  }
}

}  // namespace
}  // namespace derivlab::estimator
