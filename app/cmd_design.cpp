// `centridem design [--file DESIGN.toml] [flags]`: what a planned centrifuge experiment will
// see (flow scales, Coriolis, curvature, prototype equivalents, warnings), as a table or JSON.
#include "cmd_design.hpp"

#include <fmt/format.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <vector>

#include "centridem/io/case.hpp"
#include "centridem/study/design.hpp"

namespace fs = std::filesystem;

namespace centridem::app {

namespace {

using RealSlot = std::optional<study::DesignValue<double>> study::DesignSpec::*;

struct RealFlag {
  const char* name;
  RealSlot slot;
  const char* help;
};

// Values are parsed here rather than by CLI11 so that a bad one exits with status 2 and a
// message naming the flag, like every other bad input.
double parse_number(const std::string& text, const char* flag) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(v))
    throw io::CaseError(fmt::format("{}: value '{}' is not a number", flag, text));
  return v;
}

}  // namespace

Action add_design_command(CLI::App& cli) {
  static const RealFlag reals[] = {
      {"--radius", &study::DesignSpec::radius, "R, m: from the rotation axis to the flume's reference point"},
      {"--N", &study::DesignSpec::N, "acceleration factor N at R (give --N or --omega)"},
      {"--omega", &study::DesignSpec::omega, "angular velocity, rad/s (omega = sqrt(N g / R))"},
      {"--slope", &study::DesignSpec::slope_deg, "slope angle, deg (default 24)"},
      {"--diameter", &study::DesignSpec::diameter, "mean particle diameter d, m"},
      {"--depth", &study::DesignSpec::depth, "flow depth h, m"},
      {"--length", &study::DesignSpec::length, "flume length L, m"},
      {"--phi", &study::DesignSpec::phi, "solid fraction (default 0.6)"},
      {"--inertial-number", &study::DesignSpec::inertial_number, "inertial number I (default 0.1), or give --results"},
      {"--density", &study::DesignSpec::density, "particle density, kg/m^3 (default 2000)"},
  };
  struct Options {
    std::vector<std::string> real_values = std::vector<std::string>(std::size(reals));
    std::string file, sense, results, scenario;
    bool json = false;
  };
  auto o = std::make_shared<Options>();
  auto* cmd = cli.add_subcommand("design", "plan a centrifuge experiment: flow scales, Coriolis, curvature, "
                                           "prototype equivalents, warnings (docs/design.md)");
  std::vector<CLI::Option*> real_opts;
  for (std::size_t i = 0; i < std::size(reals); ++i)
    real_opts.push_back(cmd->add_option(reals[i].name, o->real_values[i], reals[i].help)->type_name("NUMBER"));
  auto* file = cmd->add_option("--file", o->file, "design file (TOML, keys as the flags; flags override it)")
                    ->type_name("FILE");
  auto* sense = cmd->add_option("--sense", o->sense, "+1 or compressive (default), -1 or dilating")
                     ->type_name("SENSE");
  auto* results = cmd->add_option("--results", o->results,
                                  "a sweep's results.csv: I from its per-radius fits I(N) = a N^b, and the Coriolis "
                                  "model that fits its profiles best")
                       ->type_name("FILE");
  auto* scenario = cmd->add_option("--scenario", o->scenario, "with --results: only the rows of this scenario")
                        ->type_name("NAME");
  cmd->add_flag("--json", o->json, "a flat JSON object instead of the table");

  return [o, cmd, real_opts, file, sense, results, scenario]() -> int {
    if (!*cmd) return -1;
    study::DesignSpec flags;
    for (std::size_t i = 0; i < real_opts.size(); ++i)
      if (real_opts[i]->count() > 0)
        flags.*(reals[i].slot) = study::DesignValue<double>{parse_number(o->real_values[i], reals[i].name), reals[i].name};
    if (sense->count() > 0) {
      const auto s = study::parse_sense(o->sense);
      if (!s)
        throw io::CaseError(
            fmt::format("--sense: value '{}' is not allowed; allowed +1 (compressive) or -1 (dilating)", o->sense));
      flags.sense = study::DesignValue<int>{*s, "--sense"};
    }
    if (results->count() > 0) flags.results = study::DesignValue<fs::path>{o->results, "--results"};
    if (scenario->count() > 0) flags.scenario = study::DesignValue<std::string>{o->scenario, "--scenario"};
    const study::DesignSpec from_file = file->count() > 0 ? study::load_design_file(o->file) : study::DesignSpec{};
    const study::DesignReport report = study::compute_design(study::resolve_design(flags, from_file));
    if (o->json) fmt::print("{}\n", study::design_json(report).dump(2));
    else fmt::print("{}", study::design_table(report));
    return 0;
  };
}

}  // namespace centridem::app
