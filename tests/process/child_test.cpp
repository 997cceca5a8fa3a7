// process::ChildProcess (common/process): the one way derivlab scenario, derivlab lab up and
// the tests start, watch and stop processes.
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "derivlab/process/child.h"

#include <poll.h>

namespace derivlab::process {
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

// Reads `fd` (non-blocking) until EOF, waiting with poll; at most 30 s.
std::string ReadToEof(int fd) {
  std::string text;
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  char buf[256];
  while (std::chrono::steady_clock::now() < end) {
    const ssize_t n = read(fd, buf, sizeof buf);
    if (n > 0) {
      text.append(buf, static_cast<std::size_t>(n));
    } else if (n == 0) {
      break;
    } else {
      pollfd p{fd, POLLIN, 0};
      poll(&p, 1, 1000);
    }
  }
  return text;
}

TEST(ChildProcess, WithoutALogStdoutAndStderrComeOnTwoPipes) {
  ChildOptions o;
  o.out_dir = "/tmp/derivlab-child-out";
  ChildProcess c(Shell("echo \"out=$DERIVLAB_OUT\"; echo oops >&2"), o);
  EXPECT_TRUE(c.log().empty());
  ASSERT_GE(c.stdout_fd(), 0);
  ASSERT_GE(c.stderr_fd(), 0);
  EXPECT_EQ(ReadToEof(c.stdout_fd()), "out=/tmp/derivlab-child-out\n");
  EXPECT_EQ(ReadToEof(c.stderr_fd()), "oops\n");
  EXPECT_EQ(c.Wait(30.0).exit_code, 0);
  EXPECT_TRUE(c.TailLog(5).empty());
}

TEST(ChildProcess, OwnProcessGroupOnlyWhenAsked) {
  ChildOptions own;
  own.own_process_group = true;
  ChildProcess a(Shell("cut -d' ' -f5 /proc/$$/stat"), own);
  ChildProcess b(Shell("cut -d' ' -f5 /proc/$$/stat"), ChildOptions{});
  const std::string pa = ReadToEof(a.stdout_fd()), pb = ReadToEof(b.stdout_fd());
  a.Wait(30.0);
  b.Wait(30.0);
  EXPECT_EQ(std::stoi(pa), a.pid()) << pa;
  EXPECT_EQ(std::stoi(pb), static_cast<int>(getpgrp())) << pb;
}

TEST(ChildProcess, WaitFdIsReadableOnceTheProcessEnded) {
  ChildProcess c(Shell("sleep 0.2"), Log("waitfd"));
  ASSERT_GE(c.wait_fd(), 0) << "no pidfd on this kernel";
  pollfd p{c.wait_fd(), POLLIN, 0};
  EXPECT_EQ(poll(&p, 1, 0), 0);  // still running
  EXPECT_EQ(poll(&p, 1, 30'000), 1);
  EXPECT_FALSE(c.Running());
  EXPECT_EQ(c.result()->exit_code, 0);
}

TEST(ChildProcess, WaitForReturnsWhenItEndsNotAfterTheTimeout) {
  ChildProcess c(Shell("sleep 0.2"), Log("waitfor"));
  EXPECT_FALSE(c.WaitFor(0.0));
  const auto start = std::chrono::steady_clock::now();
  EXPECT_TRUE(c.WaitFor(30.0));
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(10));
  EXPECT_FALSE(c.result()->failed);
}

TEST(ChildProcess, TerminateIsAStopKillAfterTheGraceIsAFailure) {
  ChildProcess a(Shell("exec sleep 60"), Log("terminate"));
  a.Terminate();
  ASSERT_TRUE(a.WaitFor(30.0));
  EXPECT_EQ(a.result()->term_signal, SIGTERM);
  EXPECT_FALSE(a.result()->failed);
  ChildProcess b(Shell("exec sleep 60"), Log("killgrace"));
  b.Kill();
  ASSERT_TRUE(b.WaitFor(30.0));
  EXPECT_EQ(b.result()->term_signal, SIGKILL);
  EXPECT_TRUE(b.result()->killed_after_grace);
  EXPECT_TRUE(b.result()->failed);
  ChildProcess c(Shell("exec sleep 60"), Log("signalterm"));
  c.Signal(SIGTERM);  // not ours to stop: dying of it is a failure
  ASSERT_TRUE(c.WaitFor(30.0));
  EXPECT_TRUE(c.result()->failed);
}

}  // namespace
}  // namespace derivlab::process
