#pragma once
/// @file
/// The built `derivlab` tool run as a user runs it, for the tests of its subcommands: exit
/// code, stdout and stderr of one run, and a scratch folder per test program (removed when the
/// program ends). The including target defines DERIVLAB_BIN_DIR.
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

namespace derivlab::cli_test {

namespace fs = std::filesystem;

struct RunResult {
  int rc = -1;
  std::string out, err;
};

/// The test program's scratch folder: derivlab_<program>_<pid> in the temporary directory.
inline const fs::path& TempDir() {
  static const fs::path dir = [] {
    fs::path d = fs::temp_directory_path() /
                 ("derivlab_" + std::string(program_invocation_short_name) + "_" +
                  std::to_string(getpid()));
    fs::create_directories(d);
    return d;
  }();
  return dir;
}

/// Removes the scratch folder when the test program ends.
class ScratchCleanup : public ::testing::Environment {
 public:
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(TempDir(), ec);
  }
};
inline ::testing::Environment* const kScratchCleanup =
    ::testing::AddGlobalTestEnvironment(new ScratchCleanup);

/// The whole content of file `p` ("" when it cannot be read).
inline std::string Slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

/// Runs `derivlab ARGS` with stdin from `stdin_file` (none: /dev/null), capturing exit code,
/// stdout and stderr.
inline RunResult Derivlab(const std::string& args, const std::string& stdin_file = "") {
  static int counter = 0;
  const fs::path out = TempDir() / ("out" + std::to_string(counter) + ".txt");
  const fs::path err = TempDir() / ("err" + std::to_string(counter++) + ".txt");
  std::string cmd = std::string("'") + DERIVLAB_BIN_DIR + "/derivlab' " + args + " >'" +
                    out.string() + "' 2>'" + err.string() + "'";
  cmd += stdin_file.empty() ? " </dev/null" : " <'" + stdin_file + "'";
  const int status = std::system(cmd.c_str());
  RunResult r;
  r.rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = Slurp(out);
  r.err = Slurp(err);
  return r;
}

}  // namespace derivlab::cli_test
