// The launcher behind `derivlab lab up`, with plain shell processes (no DDS needed) and the
// real CLI.
#include <gtest/gtest.h>

#include <chrono>
#include <sstream>

#include "derivlab/config/textproto.h"
#include "derivlab/lab/launcher.h"
#include "derivlab/process/environment.h"
#include "lab_harness.h"

namespace derivlab::lab {
namespace {

namespace fs = std::filesystem;
using labtest::ScratchDir;
using labtest::WriteFile;

std::string Sh(const std::string& name, const std::string& script, const std::string& extra = "") {
  return "process { name: \"" + name + "\" executable: \"/bin/sh\" args: \"-c\" args: \"" +
         script + "\" " + extra + "}\n";
}

TEST(Launcher, PrefixesEveryLineAndPassesTheEnvironment) {
  const auto dir = ScratchDir("launch-env");
  const auto file = WriteFile(dir, "d.textproto",
                              Sh("alpha", "echo one; echo two; echo oops >&2") +
                                  Sh("beta-long", "echo uri=$CYCLONEDDS_URI; echo out=$DERIVLAB_OUT; echo x=$X",
                                     "env: \"X=42\" "));
  unsetenv("CYCLONEDDS_URI");
  const LabPlan plan = LoadDeployment(file, process::SelfDir());
  ASSERT_EQ(plan.processes.size(), 2u);
  std::ostringstream out, err;
  LaunchOptions o;
  o.out_dir = (dir / "out").string();
  o.default_dds_uri = "file:///somewhere/loopback.xml";
  o.out = &out;
  o.err = &err;
  const LabResult r = RunLab(plan, o);
  EXPECT_TRUE(r.ok());
  const std::string s = out.str();
  // Lines of different processes interleave; each process's own lines keep their order.
  const auto one = s.find("alpha     | one\n"), two = s.find("alpha     | two\n");
  EXPECT_NE(one, std::string::npos) << s;
  EXPECT_NE(two, std::string::npos) << s;
  EXPECT_LT(one, two) << s;
  EXPECT_NE(err.str().find("alpha     | oops"), std::string::npos) << err.str();
  EXPECT_NE(s.find("beta-long | uri=file:///somewhere/loopback.xml"), std::string::npos) << s;
  EXPECT_NE(s.find("beta-long | out=" + fs::absolute(dir / "out").string()), std::string::npos) << s;
  EXPECT_NE(s.find("beta-long | x=42"), std::string::npos) << s;
  EXPECT_TRUE(fs::is_directory(dir / "out"));
}

TEST(Launcher, KeepsTheUsersDdsProfile) {
  const auto dir = ScratchDir("launch-uri");
  const auto file = WriteFile(dir, "d.textproto", Sh("a", "echo uri=$CYCLONEDDS_URI"));
  setenv("CYCLONEDDS_URI", "file:///mine.xml", 1);
  std::ostringstream out;
  LaunchOptions o;
  o.default_dds_uri = "file:///default.xml";
  o.out = &out;
  EXPECT_TRUE(RunLab(LoadDeployment(file, process::SelfDir()), o).ok());
  EXPECT_NE(out.str().find("a   | uri=file:///mine.xml"), std::string::npos) << out.str();
}

TEST(Launcher, AFailedProcessStopsTheOthersAndFailsTheRun) {
  const auto dir = ScratchDir("launch-fail");
  const auto file = WriteFile(dir, "d.textproto",
                              Sh("long", "exec sleep 60") + Sh("bad", "sleep 0.3; exit 3"));
  std::ostringstream out;
  LaunchOptions o;
  o.out = &out;
  const auto t0 = std::chrono::steady_clock::now();
  const LabResult r = RunLab(LoadDeployment(file, process::SelfDir()), o);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(30));
  EXPECT_FALSE(r.ok());
  ASSERT_EQ(r.processes.size(), 2u);
  EXPECT_EQ(r.processes[1].exit_code, 3);
  EXPECT_TRUE(r.processes[1].failed);
  EXPECT_FALSE(r.processes[0].failed) << "stopped by our SIGTERM is not a failure";
  EXPECT_NE(out.str().find("bad failed: stopping the lab"), std::string::npos) << out.str();
}

TEST(Launcher, DurationEndsTheRunAndAStubbornProcessIsKilledAfterTheGrace) {
  const auto dir = ScratchDir("launch-grace");
  const auto file = WriteFile(dir, "d.textproto",
                              "grace_s: 1\n" + Sh("polite", "exec sleep 60") +
                                  Sh("stubborn", "trap '' TERM; while true; do sleep 0.1; done"));
  std::ostringstream out;
  LaunchOptions o;
  o.duration_s = 0.5;
  o.out = &out;
  const LabResult r = RunLab(LoadDeployment(file, process::SelfDir()), o);
  ASSERT_EQ(r.processes.size(), 2u);
  EXPECT_FALSE(r.processes[0].failed);
  EXPECT_TRUE(r.processes[1].killed_after_grace);
  EXPECT_TRUE(r.processes[1].failed);
  EXPECT_FALSE(r.ok());
  EXPECT_NE(out.str().find("duration of 0.5 s over: stopping"), std::string::npos) << out.str();
}

process::ProcessSpec ShSpec(const std::string& name, const std::string& script) {
  process::ProcessSpec s;
  s.name = name;
  s.executable = "/bin/sh";
  s.args = {"-c", script};
  return s;
}

TEST(Launcher, TheCompanionStartsFirstAndStopsAfterThePlan) {
  const auto dir = ScratchDir("launch-companion");
  // The plan's process ends on its own; the companion runs until it is told to stop.
  const auto file = WriteFile(dir, "d.textproto", Sh("a", "sleep 0.5; echo a-done"));
  std::ostringstream out;
  LaunchOptions o;
  o.out = &out;
  o.companion = ShSpec("rec", "trap 'echo rec-stopped; exit 0' TERM; while true; do sleep 0.1; done");
  const LabResult r = RunLab(LoadDeployment(file, process::SelfDir()), o);
  EXPECT_TRUE(r.ok()) << out.str();
  ASSERT_EQ(r.processes.size(), 2u);
  EXPECT_FALSE(r.processes[0].failed);
  const std::string s = out.str();
  const auto rec_started = s.find("started rec"), a_started = s.find("started a");
  const auto a_done = s.find("a   | a-done"), rec_stopped = s.find("rec | rec-stopped");
  ASSERT_NE(rec_started, std::string::npos) << s;
  ASSERT_NE(a_done, std::string::npos) << s;
  ASSERT_NE(rec_stopped, std::string::npos) << s;
  EXPECT_LT(rec_started, a_started) << s;
  EXPECT_LT(a_done, rec_stopped) << s;
}

TEST(Launcher, AFailedCompanionDoesNotStopTheLab) {
  const auto dir = ScratchDir("launch-companion-fail");
  const auto file = WriteFile(dir, "d.textproto", Sh("a", "sleep 1; echo a-done"));
  std::ostringstream out;
  LaunchOptions o;
  o.out = &out;
  o.companion = ShSpec("rec", "exit 4");
  const LabResult r = RunLab(LoadDeployment(file, process::SelfDir()), o);
  EXPECT_FALSE(r.ok()) << "the companion's failure is reported";
  const std::string s = out.str();
  EXPECT_NE(s.find("rec failed: the lab goes on without it"), std::string::npos) << s;
  EXPECT_NE(s.find("a   | a-done"), std::string::npos) << s;
}

TEST(Launcher, BadDeploymentsNameTheFieldAndValue) {
  const auto dir = ScratchDir("launch-bad");
  auto expect_error = [&](const std::string& text, const std::string& what) {
    const auto file = WriteFile(dir, "d.textproto", text);
    try {
      LoadDeployment(file, process::SelfDir());
      ADD_FAILURE() << "accepted: " << text;
    } catch (const config::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(file.string() + what), std::string::npos) << e.what();
    }
  };
  expect_error("process { name: \"a\" executable: \"no-such-program-here\" }\n",
               ": field \"process[0].executable\": value \"no-such-program-here\" is not an executable");
  expect_error("process { name: \"a\" executable: \"/bin/sh\" config: \"nope.textproto\" }\n",
               ": field \"process[0].config\": value \"nope.textproto\" is not a file");
  expect_error("process { executable: \"/bin/sh\" }\n", ": field \"process[0].name\": is required");
  expect_error("", ": field \"process\": is required");
  expect_error("process { name: \"a\" executable: \"/bin/sh\" }\nprocess { name: \"a\" executable: \"/bin/sh\" }\n",
               ": field \"process[1].name\": value \"a\" is used by an earlier process");
  expect_error("proces { }\n", ":1:8: Message type \"derivlab.config.Deployment\" has no field named \"proces\"");
}

TEST(Launcher, CliUpRunsTheDeploymentAndExitsWithItsVerdict) {
  const auto dir = ScratchDir("launch-cli");
  const auto ok = WriteFile(dir, "ok.textproto", Sh("a", "echo hello"));
  auto [code, out] = labtest::RunToEnd({labtest::Bin("derivlab"), "lab", "up", ok.string()}, 30, dir / "ok.log");
  EXPECT_EQ(code, 0) << out;
  EXPECT_NE(out.find("a   | hello"), std::string::npos) << out;
  const auto bad = WriteFile(dir, "bad.textproto", Sh("a", "exit 1"));
  std::tie(code, out) = labtest::RunToEnd({labtest::Bin("derivlab"), "lab", "up", bad.string()}, 30, dir / "bad.log");
  EXPECT_EQ(code, 1) << out;
  const auto broken = WriteFile(dir, "broken.textproto", "process { name: 1 }\n");
  std::tie(code, out) = labtest::RunToEnd({labtest::Bin("derivlab"), "lab", "up", broken.string()}, 30, dir / "broken.log");
  EXPECT_EQ(code, 2) << out;
  EXPECT_NE(out.find("error: " + broken.string() + ":1:"), std::string::npos) << out;
}

TEST(Launcher, SetVariantWithoutALabSaysSoAndFails) {
  const auto dir = ScratchDir("launch-nolab");
  labtest::UseDomain(20);  // nothing runs on this domain
  auto [code, out] = labtest::RunToEnd({labtest::Bin("derivlab"), "lab", "set-variant", "--id", "m1",
                                        "--order", "2", "--timeout", "1"},
                                       30, dir / "nolab.log");
  EXPECT_EQ(code, 1) << out;
  EXPECT_NE(out.find("no estimator is listening"), std::string::npos) << out;
  std::tie(code, out) = labtest::RunToEnd({labtest::Bin("derivlab"), "lab", "set-variant", "--id", "m1",
                                           "--order", "1", "--deriv", "2"},
                                          30, dir / "badflag.log");
  EXPECT_EQ(code, 2) << out;
  EXPECT_NE(out.find("--order 1 is below --deriv 2"), std::string::npos) << out;
}

}  // namespace
}  // namespace derivlab::lab
