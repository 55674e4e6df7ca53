// `centridem info CASE.toml` and `centridem keys`: what a case means before it runs.
#include <fmt/format.h>

#include <filesystem>

#include "centridem/io/case.hpp"
#include "centridem/study/case_info.hpp"
#include "command.hpp"

namespace fs = std::filesystem;

namespace centridem::app {

Action add_info_command(CLI::App& cli) {
  struct Options {
    fs::path case_file;
    std::vector<std::string> sets;
    bool no_calibration = false;
    int processes = 1;
  };
  auto o = std::make_shared<Options>();
  auto* info = cli.add_subcommand("info", "derived quantities of a case, and an estimated wall time");
  info->add_option("case", o->case_file, "case file (TOML)")->required()->check(CLI::ExistingFile);
  info->add_option("--set", o->sets, "override a key (repeatable)");
  info->add_flag("--no-calibration", o->no_calibration, "skip the short timing run");
  info->add_option("--processes,-n", o->processes, "also say how a run over this many MPI processes would split")
      ->check(CLI::Range(1, 1 << 20));
  return [o, info]() -> int {
    if (!*info) return -1;
    const io::Case c = io::load_case(o->case_file, o->sets);
    fmt::print("{}", study::case_info_text(c, !o->no_calibration));
    if (o->processes > 1) fmt::print("{}", study::split_text(study::preview_split(c, o->processes), c.material.diameter));
    return 0;
  };
}

Action add_keys_command(CLI::App& cli) {
  auto markdown = std::make_shared<bool>(false);
  auto* keys = cli.add_subcommand("keys", "list every case-file key (unit, default, allowed range)");
  keys->add_flag("--markdown", *markdown, "as the Markdown tables of docs/case-file.md");
  return [markdown, keys]() -> int {
    if (!*keys) return -1;
    if (*markdown) {
      fmt::print("{}", io::case_keys_markdown());
      return 0;
    }
    for (const auto& k : io::case_keys())
      fmt::print("{:<28} {:<8} {:<7} default {:<24} allowed {}\n", k.key, k.type, k.unit, k.default_value, k.range);
    return 0;
  };
}

}  // namespace centridem::app
