// derivlab/text/number.h: a value in an error message reads as the user wrote it.
#include "derivlab/text/number.h"

#include <cmath>
#include <cstdlib>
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

TEST(RoundTrip, ReadsBackAsExactlyTheSameDouble) {
  // An epoch timestamp in microseconds needs 16 digits: %.12g would write 1735689600.12.
  EXPECT_EQ(RoundTrip(1735689600.123456), "1735689600.123456");
  EXPECT_EQ(RoundTrip(0.1), "0.1");
  EXPECT_EQ(RoundTrip(0.1 + 0.2), "0.30000000000000004");
  EXPECT_EQ(RoundTrip(-2.0), "-2");
  for (const double v : {1.0 / 3.0, 1735689600.123456 + 1e-6, -4.9e-324, 1.7976931348623157e308,
                         2.2250738585072014e-308, 123456.789e-20}) {
    EXPECT_EQ(std::strtod(RoundTrip(v).c_str(), nullptr), v) << RoundTrip(v);
  }
  EXPECT_EQ(RoundTrip(std::numeric_limits<double>::quiet_NaN()), "nan");
  EXPECT_EQ(RoundTrip(-std::numeric_limits<double>::infinity()), "-inf");
}

}  // namespace
}  // namespace derivlab::text
