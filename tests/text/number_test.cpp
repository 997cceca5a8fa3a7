// derivlab/text/number.h: a value in an error message reads as the user wrote it.
#include "derivlab/text/number.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

namespace derivlab::text {
namespace {

TEST(Num, WritesWhatAUserTypedWithoutTrailingZeros) {
  EXPECT_EQ(Num(0.001), "0.001");
  EXPECT_EQ(Num(250), "250");
  EXPECT_EQ(Num(0.0505), "0.0505");
  EXPECT_EQ(Num(-2), "-2");
  EXPECT_EQ(Num(1e-12), "1e-12");
}

TEST(Num, NamesNonFiniteValues) {
  EXPECT_EQ(Num(std::numeric_limits<double>::quiet_NaN()), "nan");
  EXPECT_EQ(Num(std::numeric_limits<double>::infinity()), "inf");
  EXPECT_EQ(Num(-std::numeric_limits<double>::infinity()), "-inf");
}

TEST(Num, KeepsTheDigitsAsked) {
  EXPECT_EQ(Num(1.0 / 3.0), "0.3333333333");
  EXPECT_EQ(Num(1.0 / 3.0, 12), "0.333333333333");
  EXPECT_EQ(Num(1.0 / 3.0, 6), "0.333333");
  EXPECT_EQ(Num(0.1 + 0.2, 17), "0.30000000000000004");
}

}  // namespace
}  // namespace derivlab::text
