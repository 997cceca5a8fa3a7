// `<binary> --version` prints "<binary> <project version>" on stdout and exits 0, for the
// `derivlab` tool and every service, without a subcommand or the services' required --config.
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "derivlab/version.h"

namespace {

struct RunResult {
  int rc = -1;
  std::string out;
};

RunResult RunCommand(const std::string& cmd) {
  RunResult r;
  FILE* pipe = popen((cmd + " 2>/dev/null").c_str(), "r");
  if (pipe == nullptr) return r;
  std::array<char, 256> buf{};
  while (std::fgets(buf.data(), buf.size(), pipe) != nullptr) r.out += buf.data();
  const int status = pclose(pipe);
  r.rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

std::vector<std::string> Binaries() {
  std::vector<std::string> names;
  std::stringstream list(DERIVLAB_VERSIONED_BINARIES);
  for (std::string name; std::getline(list, name, ',');) names.push_back(name);
  return names;
}

TEST(Version, IsTheProjectVersionInMajorMinorPatchForm) {
  EXPECT_TRUE(std::regex_match(std::string(derivlab::kVersion), std::regex(R"(\d+\.\d+\.\d+)")))
      << derivlab::kVersion;
  EXPECT_EQ(std::string(derivlab::kVersion),
            std::to_string(derivlab::kVersionMajor) + "." + std::to_string(derivlab::kVersionMinor) +
                "." + std::to_string(derivlab::kVersionPatch));
}

TEST(Version, EveryBinaryPrintsItsNameAndTheVersion) {
  const std::vector<std::string> names = Binaries();
  ASSERT_FALSE(names.empty());
  EXPECT_EQ(names.front(), "derivlab");
  for (const std::string& name : names) {
    const RunResult r =
        RunCommand(std::string("'") + DERIVLAB_BIN_DIR + "/" + name + "' --version");
    EXPECT_EQ(r.rc, 0) << name;
    EXPECT_EQ(r.out, name + " " + derivlab::kVersion + "\n") << name;
  }
}

TEST(Version, ServicesStillRequireTheirConfigWithoutVersion) {
  for (const std::string& name : Binaries()) {
    if (name == "derivlab") continue;
    const RunResult r = RunCommand(std::string("'") + DERIVLAB_BIN_DIR + "/" + name + "'");
    EXPECT_NE(r.rc, 0) << name << " ran without --config";
  }
}

}  // namespace
