// The `centridem` command: thin subcommands over library calls (one file each in app/).
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <vector>

#include "centridem/io/case.hpp"
#include "centridem/version.hpp"
#include "cmd_design.hpp"
#include "cmd_sweep.hpp"
#include "command.hpp"

using namespace centridem;

int main(int argc, char** argv) {
  CLI::App cli{"centridem: DEM granular chute flows in a centrifuge's rotating frame"};
  cli.set_version_flag("--version", fmt::format("centridem {} (commit {})", version, git_commit));
  cli.require_subcommand(1);
  const std::vector<app::Action> actions{
      app::add_run_command(cli),
      app::add_info_command(cli),
      app::add_validate_command(cli),
      app::add_keys_command(cli),
      app::add_design_command(cli),
      app::add_sweep_commands(cli),
  };
  try {
    cli.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // CLI11 prints the message; --help and --version end with 0. Any other parse error is bad
    // input, whose exit status is 2 whichever option it was (docs/outputs.md).
    return cli.exit(e) == 0 ? 0 : app::exit_bad_input;
  }
  try {
    for (const auto& action : actions)
      if (const int rc = action(); rc >= 0) return rc;
  } catch (const io::CaseError& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return app::exit_bad_input;
  } catch (const std::exception& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 1;
  }
  return 0;
}
