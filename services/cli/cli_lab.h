#pragma once
/// @file
/// The `derivlab lab` subcommands that live in their own files.

#include <CLI/CLI.hpp>

namespace derivlab::cli {

/// Adds `derivlab lab events` (cli_lab_events.cpp) to the `lab` subcommand.
void AddLabEventsCommand(CLI::App* lab);
/// Adds `derivlab lab status` (cli_lab_status.cpp) to the `lab` subcommand.
void AddLabStatusCommand(CLI::App* lab);

/// Adds `--dashboard PORT` to `sub` (1..65535): the lab's monitor serves the live dashboard.
void AddDashboardFlag(CLI::App* sub, int& port);

/// Sets DERIVLAB_DASHBOARD_PORT for the processes this one starts (the monitor reads it).
void SetDashboardPort(int port);

}  // namespace derivlab::cli
