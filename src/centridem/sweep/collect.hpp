#pragma once
#include "centridem/theory/power_law.hpp"
// A sweep folder's aggregate files (docs/sweep.md): sweep.json (the expanded sweep),
// failures.json, results.csv (one row per case) and exponents.json (power laws in N).
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "centridem/sweep/runner.hpp"
#include "centridem/sweep/sweep.hpp"

namespace centridem::sweep {

// DIR/sweep.json, and copies of the sweep file and its base case (sweep.toml, base.toml).
void write_manifest(const Sweep&, const Plan&, const std::filesystem::path& dir, const nlohmann::json& run_info);

struct Failure {
  std::string name;  // case folder or packing
  std::string kind;  // "case" or "packing"
  std::string error;
  std::string log;
};
// DIR/failures.json: the failures of the last sweep run ([] when none).
void write_failures(const std::filesystem::path& dir, const std::vector<Failure>&);

// The exponents' fit lives with the theory; named here for the sweep's callers.
using theory::PowerLaw;
using theory::fit_power_law;

struct CollectSummary {
  std::size_t cases = 0, ok = 0, failed = 0, missing = 0;
  // Distinct ways the finished cases were measured: once steady, or from each fixed time.
  std::size_t measurement_windows = 0;
  nlohmann::json exponents;
  std::string text;  // the exponents, as printed
};
// Writes DIR/results.csv and DIR/exponents.json from the case folders (those of sweep.json,
// or every sub-folder with a summary.json when there is none), with columns that pair cases
// and apply the theory (curvature of the field, the Coriolis slow-down and its models'
// predictions), and DIR/theory_profiles.csv (the study's Fig. 3 from the theory module).
// No plots: tools/plot_study.py.
CollectSummary collect(const std::filesystem::path& dir);

// Splits one CSV line (RFC 4180 quoting), for readers of results.csv.
std::vector<std::string> split_csv_line(const std::string& line);

}  // namespace centridem::sweep
