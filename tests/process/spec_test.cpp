// process/spec.h: how a result reads, and what execve() gets.
#include <signal.h>

#include <cstring>
#include <string>

#include <gtest/gtest.h>

#include "derivlab/process/spec.h"

namespace derivlab::process {
namespace {

TEST(ProcessResult, DescribeSaysHowItEnded) {
  ProcessResult r;
  r.name = "plant";
  r.pid = 42;
  r.exit_code = 3;
  EXPECT_EQ(r.Describe(), "plant (pid 42): exited with code 3");
  r.exit_code = -1;
  r.term_signal = SIGKILL;
  EXPECT_EQ(r.Describe(), "plant (pid 42): killed by signal 9 (" + std::string(strsignal(SIGKILL)) + ")");
  r.killed_after_grace = true;
  EXPECT_EQ(r.Describe(), "plant (pid 42): did not stop within the grace period; killed");
  r.killed_after_grace = false;
  r.status_lost = true;
  EXPECT_NE(r.Describe().find("exit status is lost"), std::string::npos) << r.Describe();
}

TEST(ExecArgs, ArgvIsTheExecutableThenTheArgsAndBothListsEndInNull) {
  ProcessSpec s;
  s.executable = "/bin/sh";
  s.args = {"-c", "true"};
  ExecArgs e(s, {"A=1", "B=2"});
  EXPECT_STREQ(e.path(), "/bin/sh");
  EXPECT_STREQ(e.argv()[0], "/bin/sh");
  EXPECT_STREQ(e.argv()[1], "-c");
  EXPECT_STREQ(e.argv()[2], "true");
  EXPECT_EQ(e.argv()[3], nullptr);
  EXPECT_STREQ(e.envp()[0], "A=1");
  EXPECT_STREQ(e.envp()[1], "B=2");
  EXPECT_EQ(e.envp()[2], nullptr);
}

}  // namespace
}  // namespace derivlab::process
