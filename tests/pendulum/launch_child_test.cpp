// launch::ChildProcess (common/launch): the one way derivlab scenario and the tests start,
// watch and stop service processes.
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "derivlab/launch/child.h"

namespace derivlab::launch {
namespace {

namespace fs = std::filesystem;

fs::path Log(const std::string& name) { return fs::temp_directory_path() / ("derivlab-child-" + name + ".log"); }

ProcessSpec Shell(const std::string& script) {
  ProcessSpec s;
  s.name = "sh";
  s.executable = "/bin/sh";
  s.args = {"-c", script};
  return s;
}

TEST(ChildProcess, ExitCodeAndOutputGoToTheResultAndTheLog) {
  ChildProcess c(Shell("echo first; echo second >&2; echo third; exit 3"), Log("exit"));
  const ProcessResult r = c.Wait(30.0);
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_TRUE(r.failed);
  EXPECT_EQ(r.term_signal, 0);
  const auto tail = c.TailLog(2);
  ASSERT_EQ(tail.size(), 2u);
  EXPECT_EQ(tail[0], "second");
  EXPECT_EQ(tail[1], "third");
  EXPECT_NE(r.Describe().find("exited with code 3"), std::string::npos) << r.Describe();
}

TEST(ChildProcess, AnExitStatusReapedElsewhereIsReportedAsLostNotWaitedForUntilTheTimeout) {
  // With SIGCHLD ignored the kernel reaps children itself: waitpid() then fails with ECHILD.
  struct sigaction ignore {}, old {};
  ignore.sa_handler = SIG_IGN;
  sigemptyset(&ignore.sa_mask);
  ASSERT_EQ(sigaction(SIGCHLD, &ignore, &old), 0);
  ChildProcess c(Shell("exit 0"), Log("lost"));
  const auto start = std::chrono::steady_clock::now();
  const ProcessResult r = c.Wait(60.0, 1.0);
  const double waited_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  sigaction(SIGCHLD, &old, nullptr);
  EXPECT_TRUE(r.status_lost);
  EXPECT_TRUE(r.failed);  // nothing says it succeeded
  EXPECT_FALSE(r.killed_after_grace);
  EXPECT_LT(waited_s, 30.0);  // not the 60 s timeout: the launcher would hang a whole lab on it
  EXPECT_NE(r.Describe().find("exit status is lost"), std::string::npos) << r.Describe();
}

TEST(ChildProcess, StopIsSigtermAndNotAFailureKillIsAFailure) {
  ChildProcess a(Shell("exec sleep 60"), Log("stop"));
  EXPECT_TRUE(a.Running());
  const ProcessResult ra = a.Stop(10.0);
  EXPECT_EQ(ra.term_signal, SIGTERM);
  EXPECT_FALSE(ra.failed);
  ChildProcess b(Shell("exec sleep 60"), Log("kill"));
  b.Signal(SIGKILL);
  const ProcessResult rb = b.Wait(30.0);
  EXPECT_EQ(rb.term_signal, SIGKILL);
  EXPECT_TRUE(rb.failed);
}

TEST(ChildProcess, AProcessIgnoringSigtermIsKilledAfterTheGrace) {
  // The shell ignores TERM, and so does the sleep it waits for.
  ChildProcess c(Shell("trap '' TERM; echo ready; sleep 60"), Log("grace"));
  for (int i = 0; i < 500 && c.TailLog(1).empty(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  const ProcessResult r = c.Stop(0.5);
  EXPECT_TRUE(r.killed_after_grace);
  EXPECT_TRUE(r.failed);
}

TEST(ChildProcess, MissingExecutableExits127WithTheReasonInTheLog) {
  ProcessSpec s;
  s.name = "ghost";
  s.executable = "/nonexistent/derivlab-ghost";
  ChildProcess c(s, Log("ghost"));
  EXPECT_EQ(c.Wait(30.0).exit_code, 127);
  const auto tail = c.TailLog(1);
  ASSERT_EQ(tail.size(), 1u);
  EXPECT_NE(tail[0].find("exec failed"), std::string::npos) << tail[0];
}

TEST(ChildProcess, EnvironmentGetsTheExtrasAndTheDefaultDdsUriOnlyWhenUnset) {
  ProcessSpec s = Shell("echo \"$DERIVLAB_DOMAIN|$CYCLONEDDS_URI\"");
  s.env = {"DERIVLAB_DOMAIN=77"};
  const char* had = std::getenv("CYCLONEDDS_URI");
  const std::string before = had ? had : "";
  unsetenv("CYCLONEDDS_URI");
  {
    ChildProcess c(s, Log("env1"), "file:///x/loopback.xml");
    c.Wait(30.0);
    EXPECT_EQ(c.TailLog(1).at(0), "77|file:///x/loopback.xml");
  }
  setenv("CYCLONEDDS_URI", "file:///mine.xml", 1);
  {
    ChildProcess c(s, Log("env2"), "file:///x/loopback.xml");
    c.Wait(30.0);
    EXPECT_EQ(c.TailLog(1).at(0), "77|file:///mine.xml");  // the caller's choice wins
  }
  if (before.empty()) unsetenv("CYCLONEDDS_URI");
  else setenv("CYCLONEDDS_URI", before.c_str(), 1);
}

TEST(ChildProcess, UnwritableLogIsAClearError) {
  try {
    ChildProcess c(Shell("true"), "/nonexistent-dir/x.log");
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-dir/x.log"), std::string::npos) << e.what();
  }
}

TEST(ChildProcess, FindsTheRepositoryLoopbackProfileAboveABuildFolder) {
  const std::string uri = FindLoopbackDdsUri(DERIVLAB_BIN_DIR);
  EXPECT_EQ(uri, "file://" + (fs::path(DERIVLAB_SOURCE_DIR) / "deploy/cyclonedds/loopback.xml").string());
  EXPECT_EQ(FindLoopbackDdsUri("/"), "");
}

}  // namespace
}  // namespace derivlab::launch
