// EndReason: the exit codes every service returns and publishes in its EVENT_ENDED.
#include "derivlab/service/end_reason.h"

#include <gtest/gtest.h>

namespace derivlab::service {
namespace {

TEST(EndReason, CodesAreTheDocumentedExitCodes) {
  // Scripts, compose health checks and the scenario read these numbers: they must not move.
  EXPECT_EQ(ExitCode(EndReason::kCompleted), 0);
  EXPECT_EQ(ExitCode(EndReason::kFailed), 1);
  EXPECT_EQ(ExitCode(EndReason::kBadConfig), 2);
  EXPECT_EQ(ExitCode(EndReason::kStartTimeout), 3);
  EXPECT_EQ(ExitCode(EndReason::kPeerEnded), 4);
  EXPECT_EQ(ExitCode(EndReason::kPeerLost), 5);
  EXPECT_EQ(ExitCode(EndReason::kPeerSilent), 6);
}

TEST(EndReason, NamesSayWhyAndUnknownCodesAreNamedByNumber) {
  EXPECT_EQ(EndReasonName(4), "peer ended");
  EXPECT_EQ(EndReasonName(5), "peer lost");
  EXPECT_EQ(EndReasonName(6), "peer silent");
  EXPECT_EQ(EndReasonName(127), "exit code 127");
}

TEST(EndReason, AnExperimentEndIsAnOutcomeAndAStartOrConfigFailureIsNot) {
  for (int c : {0, 1, 4, 5, 6}) EXPECT_TRUE(IsExperimentEnd(c)) << c;
  for (int c : {2, 3, -1, 7, 127}) EXPECT_FALSE(IsExperimentEnd(c)) << c;
}

}  // namespace
}  // namespace derivlab::service
