#pragma once
// Sweep files (docs/sweep.md): a base case, overrides for every case, blocks of lists to
// cross and explicit cases, expanded into named, validated cases before anything runs.
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "centridem/io/case.hpp"

namespace centridem::sweep {

// A sweep that cannot run; a CaseError, so the CLI exits with status 2 before running anything.
class SweepError : public io::CaseError {
 public:
  using io::CaseError::CaseError;
};

struct SweepCase {
  std::string name;    // folder name, from the parameters (or the case's `name`)
  std::string origin;  // "cross block 2", "case 3": where it came from, for messages
  // The keys the block or case gives, in naming order, as TOML value text ("\"Ng\"", "50").
  std::vector<std::pair<std::string, std::string>> params;
  std::vector<std::string> overrides;  // "section.key=value" on the base: [sweep.set] first, then params
  io::Case c;                          // the validated case
  // The case whose final flowing state (state.bin) this one starts from; "" = from rest. The
  // state's velocities and spins are scaled by start_velocity_scale: sqrt(N / N_from), the
  // Bagnold scaling at a fixed inertial number, unless run.start_velocity_scale is given.
  std::string start_from;
  double start_velocity_scale = 1;
};

struct Sweep {
  std::filesystem::path file;  // the sweep file ("" when parsed from text)
  std::filesystem::path base;  // the base case file, absolute
  std::string text;            // the sweep file as read
  std::vector<std::pair<std::string, std::string>> set;  // [sweep.set]
  std::vector<SweepCase> cases;
};

// Reads, expands and validates a sweep; every case goes through io::load_case. Throws
// SweepError listing every problem (each naming the sweep file and the case).
Sweep load_sweep(const std::filesystem::path& file);
// `file` names the source in messages; its folder resolves the relative paths (base,
// run.packing, run.start_state).
Sweep parse_sweep(const std::string& text, const std::filesystem::path& file);

// The folder name of a case with these parameters: `ng_N50`, `centrifugal+coriolis_N10_L3`.
std::string case_name(const std::vector<std::pair<std::string, std::string>>& params);

// Only [A-Za-z0-9+._=,-]; anything else becomes '-'.
std::string filesystem_safe(const std::string&);

// A string as a TOML value (quoted and escaped), for `--set key=value`.
std::string toml_string(const std::string&);

}  // namespace centridem::sweep
