#pragma once
/// @file
/// The `derivlab lab` subcommands that live in their own files.

#include <CLI/CLI.hpp>

namespace derivlab::cli {

/// Adds `derivlab lab events` (cli_lab_events.cpp) to the `lab` subcommand.
void AddLabEventsCommand(CLI::App* lab);

}  // namespace derivlab::cli
