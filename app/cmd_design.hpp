#pragma once
// `centridem design`: plan a centrifuge experiment (docs/design.md).
#include "command.hpp"

namespace centridem::app {

Action add_design_command(CLI::App& cli);

}  // namespace centridem::app
