#pragma once
// Each subcommand registers itself on the CLI11 app and returns the action to run once the
// command line has been parsed: a subcommand is one file in app/, a line in main.cpp.
#include <CLI/CLI.hpp>

#include <functional>
#include <string>

namespace centridem::app {

// Exit codes: 0 success, 1 run-time failure, 2 bad input (nothing was written).
inline constexpr int exit_bad_input = 2;
// A run stopped by SIGINT/SIGTERM after writing a checkpoint.
inline constexpr int exit_interrupted = 3;

using Action = std::function<int()>;

// A number of seconds, > 0 (or >= 0 with `zero_allowed`). CLI11's PositiveNumber and
// NonNegativeNumber name the largest double as the top of their range in their message.
inline CLI::Validator seconds_check(bool zero_allowed) {
  return CLI::Validator(
      [zero_allowed](std::string& text) -> std::string {
        double v = 0;
        if (!CLI::detail::lexical_cast(text, v) || !(zero_allowed ? v >= 0 : v > 0))
          return "value " + text + " is not " + (zero_allowed ? "a number >= 0" : "a number > 0") + " of seconds";
        return "";
      },
      zero_allowed ? "SECONDS >= 0" : "SECONDS > 0");
}

// A count (cases, threads) of at least `least`.
inline CLI::Validator count_check(int least) {
  return CLI::Validator(
      [least](std::string& text) -> std::string {
        int v = 0;
        if (!CLI::detail::lexical_cast(text, v) || v < least)
          return "value " + text + " is not a whole number >= " + std::to_string(least);
        return "";
      },
      "INT >= " + std::to_string(least));
}

// Adds the subcommand to `cli`; the returned action runs it when that subcommand was given.
Action add_run_command(CLI::App& cli);
Action add_info_command(CLI::App& cli);
Action add_validate_command(CLI::App& cli);
Action add_keys_command(CLI::App& cli);

// Runs a plotting script of tools/ with Debian's python3 on an output folder; a failure
// is reported but does not fail the command (the data files are complete).
int run_plot_script(const char* script, const std::string& folder);

}  // namespace centridem::app
