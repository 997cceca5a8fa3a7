// A service's log level from --log-level or $DERIVLAB_LOG_LEVEL (the flag wins), and a misspelt
// level refused with exit code 2 before the service's body runs (no DDS entity is made).
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>
#include <vector>

#include "derivlab/service/end_reason.h"
#include "derivlab/service/service.h"

namespace derivlab::service {
namespace {

class LogLevel : public ::testing::Test {
 protected:
  void SetUp() override { ::unsetenv("DERIVLAB_LOG_LEVEL"); }
  void TearDown() override {
    ::unsetenv("DERIVLAB_LOG_LEVEL");
    spdlog::set_level(spdlog::level::info);
  }
  // Runs RunMain on `args` (after the program name), the body only recording that it ran and
  // the level it saw; stderr is kept in err_.
  int Run(std::vector<std::string> args) {
    args.insert(args.begin(), "derivlab-test");
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    ran_ = false;
    ::testing::internal::CaptureStderr();
    const int rc = RunMain("test", "log level test", static_cast<int>(argv.size()), argv.data(),
                           [this](const CommonFlags&) {
                             ran_ = true;
                             level_ = spdlog::get_level();
                             return 0;
                           });
    err_ = ::testing::internal::GetCapturedStderr();
    return rc;
  }
  bool ran_ = false;
  spdlog::level::level_enum level_ = spdlog::level::off;
  std::string err_;
};

TEST_F(LogLevel, TheFlagSetsTheLevel) {
  EXPECT_EQ(Run({"--config", "x.textproto", "--log-level", "debug"}), 0);
  EXPECT_TRUE(ran_);
  EXPECT_EQ(level_, spdlog::level::debug);
}

TEST_F(LogLevel, TheVariableSetsTheLevelWithoutTheFlag) {
  ::setenv("DERIVLAB_LOG_LEVEL", "warn", 1);
  EXPECT_EQ(Run({"--config", "x.textproto"}), 0);
  EXPECT_EQ(level_, spdlog::level::warn);
}

TEST_F(LogLevel, TheFlagWinsOverTheVariable) {
  ::setenv("DERIVLAB_LOG_LEVEL", "error", 1);
  EXPECT_EQ(Run({"--config", "x.textproto", "--log-level", "trace"}), 0);
  EXPECT_EQ(level_, spdlog::level::trace);
}

TEST_F(LogLevel, NeitherGivenIsInfo) {
  spdlog::set_level(spdlog::level::off);
  EXPECT_EQ(Run({"--config", "x.textproto"}), 0);
  EXPECT_EQ(level_, spdlog::level::info);
}

TEST_F(LogLevel, AMisspeltFlagIsABadConfigNamingTheFlagTheValueAndTheLevels) {
  EXPECT_EQ(Run({"--config", "x.textproto", "--log-level", "verbose"}),
            ExitCode(EndReason::kBadConfig));
  EXPECT_FALSE(ran_);
  EXPECT_NE(err_.find("--log-level \"verbose\""), std::string::npos) << err_;
  EXPECT_NE(err_.find(kLogLevels), std::string::npos) << err_;
}

TEST_F(LogLevel, AMisspeltVariableIsABadConfigNamingTheVariableAndTheValue) {
  ::setenv("DERIVLAB_LOG_LEVEL", "WARN", 1);  // spdlog's names are lower case
  EXPECT_EQ(Run({"--config", "x.textproto"}), ExitCode(EndReason::kBadConfig));
  EXPECT_FALSE(ran_);
  EXPECT_NE(err_.find("DERIVLAB_LOG_LEVEL \"WARN\""), std::string::npos) << err_;
  EXPECT_NE(err_.find(kLogLevels), std::string::npos) << err_;
}

TEST_F(LogLevel, ParseLogLevelRefusesWhatSpdlogWouldTurnIntoOff) {
  EXPECT_EQ(ParseLogLevel("error"), spdlog::level::err);
  EXPECT_FALSE(ParseLogLevel("off"));
  EXPECT_FALSE(ParseLogLevel("warning"));
  EXPECT_FALSE(ParseLogLevel(""));
}

}  // namespace
}  // namespace derivlab::service
