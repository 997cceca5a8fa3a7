#pragma once
// Runs the real `derivlab scenario` binary (every part of the lab a process of its own) and
// returns its exit code, its stdout (the report or the JSON) and its progress/stderr lines.
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace derivlab::pendulum {

struct ScenarioRun {
  int code = -1;
  std::string out;   ///< stdout
  std::string err;   ///< stderr (progress lines, failures)
  std::filesystem::path dir;
  /// The log of one process of the run, e.g. "controller".
  std::string Log(const std::string& name) const {
    std::ifstream in(dir / (name + ".log"));
    return {std::istreambuf_iterator<char>(in), {}};
  }
};

/// What a shell command printed on stdout, and its exit code (-1: it did not exit normally).
struct CommandRun {
  int code = -1;
  std::string out;
};

/// Runs `cmd` through /bin/sh (redirect stderr in `cmd` to capture it, e.g. " 2>&1").
inline CommandRun RunCommand(const std::string& cmd) {
  CommandRun r;
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return r;
  std::array<char, 4096> buf{};
  while (fgets(buf.data(), buf.size(), p)) r.out += buf.data();
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

/// `derivlab scenario ARGS --out <tmp>/derivlab-<name>`; stdout and stderr kept apart.
inline ScenarioRun RunScenarioBinary(const std::string& name, const std::string& args) {
  ScenarioRun r;
  r.dir = std::filesystem::temp_directory_path() / ("derivlab-" + name);
  std::filesystem::remove_all(r.dir);
  std::filesystem::create_directories(r.dir);
  const auto err_file = r.dir / "stderr.txt";
  const CommandRun c = RunCommand(std::string(DERIVLAB_BIN_DIR) + "/derivlab scenario " + args + " --out " +
                                  r.dir.string() + " 2>" + err_file.string());
  r.code = c.code;
  r.out = c.out;
  std::ifstream in(err_file);
  r.err.assign(std::istreambuf_iterator<char>(in), {});
  return r;
}

}  // namespace derivlab::pendulum
