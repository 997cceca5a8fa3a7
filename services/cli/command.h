#pragma once
/// @file
/// The `derivlab` command-line tool: each subcommand lives in its own cli_*.cpp file and
/// registers itself here, so subcommands can be added without touching main.cpp.

#include <functional>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>

namespace derivlab::cli {

/// A bad flag value found after parsing; main prints "error: <what>" and exits with 2.
/// The message names the flag and the value: "--order 0 is below --deriv 1".
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Adds one subcommand to `app`. The callback it installs runs the command and returns the
/// process exit code through SetExitCode.
using CommandFactory = std::function<void(CLI::App& app)>;

/// Registers a subcommand factory; called from a static initialiser in each cli_*.cpp.
bool RegisterCommand(const std::string& name, CommandFactory factory);

/// Sets the exit code the tool returns after the subcommand ran (default 0).
void SetExitCode(int code);

}  // namespace derivlab::cli
