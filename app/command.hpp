#pragma once
// Each subcommand registers itself on the CLI11 app and returns the action to run once the
// command line has been parsed: a subcommand is one file in app/, a line in main.cpp.
#include <CLI/CLI.hpp>

#include <functional>

namespace centridem::app {

// Exit codes: 0 success, 1 run-time failure, 2 bad input (nothing was written).
inline constexpr int exit_bad_input = 2;
// A run stopped by SIGINT/SIGTERM after writing a checkpoint.
inline constexpr int exit_interrupted = 3;

using Action = std::function<int()>;

// Adds the subcommand to `cli`; the returned action runs it when that subcommand was given.
Action add_run_command(CLI::App& cli);
Action add_info_command(CLI::App& cli);
Action add_validate_command(CLI::App& cli);
Action add_keys_command(CLI::App& cli);

// Runs a plotting script of tools/ with Debian's python3 on an output folder; a failure
// is reported but does not fail the command (the data files are complete).
int run_plot_script(const char* script, const std::string& folder);

}  // namespace centridem::app
