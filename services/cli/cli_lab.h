#pragma once
/// @file
/// The `derivlab lab` subcommands that live in their own files.

#include <CLI/CLI.hpp>

namespace derivlab::cli {

/// Adds `derivlab lab events` (cli_lab_events.cpp) to the `lab` subcommand.
void AddLabEventsCommand(CLI::App* lab);
/// Adds `derivlab lab status` (cli_lab_status.cpp) to the `lab` subcommand.
void AddLabStatusCommand(CLI::App* lab);

}  // namespace derivlab::cli
