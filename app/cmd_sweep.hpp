#pragma once
// `centridem sweep`, `collect` and `report` (docs/sweep.md), and the internal
// `sweep-packing` that builds a sweep's shared packing in a child process.
#include "command.hpp"

namespace centridem::app {

// Registers the four subcommands; the action runs whichever was given.
Action add_sweep_commands(CLI::App& cli);

}  // namespace centridem::app
