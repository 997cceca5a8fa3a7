// A refused design field: the library's message, and the same refusal named by a caller.
#include "derivlab/estimator/design_error.h"

#include <gtest/gtest.h>

#include <string>

namespace derivlab::estimator {
namespace {

TEST(DesignError, MessageNamesTheFieldTheValueAndTheProblem) {
  const DesignError e("order", "1", "is below", "deriv", "2");
  EXPECT_STREQ(e.what(), "order 1 is below deriv 2");
  EXPECT_EQ(e.Message(), e.what());
  EXPECT_EQ(e.field(), "order");
  EXPECT_EQ(e.value(), "1");
  EXPECT_EQ(e.Problem(), "is below deriv 2");
  const DesignError single("at", "middle", "is not end, center or a number of seconds");
  EXPECT_STREQ(single.what(), "at middle is not end, center or a number of seconds");
  EXPECT_EQ(single.Problem(), "is not end, center or a number of seconds");
}

TEST(DesignError, ACallerNamesEveryFieldItsOwnWay) {
  const DesignError e("order", "1", "is below", "deriv", "2");
  const auto flag = [](const std::string& field) { return "--" + field; };
  EXPECT_EQ(e.Message(flag), "--order 1 is below --deriv 2");
  EXPECT_EQ(e.Problem(flag), "is below --deriv 2");
  EXPECT_STREQ(e.what(), "order 1 is below deriv 2") << "what() keeps the library's names";
  const std::invalid_argument& base = e;  // callers that only know std::invalid_argument
  EXPECT_STREQ(base.what(), "order 1 is below deriv 2");
}

}  // namespace
}  // namespace derivlab::estimator
