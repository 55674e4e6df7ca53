#pragma once
// Shared set-ups for the engine tests: the reference material (PHYSICS.md Table 2) and
// systems without periodic faces, so that nothing but the physics under test acts.
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "centridem/contact/contact_law.hpp"
#include "centridem/engine/system.hpp"

namespace centridem::testing {

inline constexpr double density = 2000.0;   // kg/m^3
inline constexpr double diameter = 1e-4;    // m
inline constexpr double stiffness = 100.0;  // N/m

inline contact::Material reference_material(double restitution = 0.88, double friction = 0.5) {
  return {stiffness, contact::damping_ratio_from_restitution(restitution), 0.5, friction};
}

// A bounded box much larger than anything in it, no walls, no field.
inline System open_system(double restitution = 0.88, double friction = 0.5) {
  System s;
  s.box.lo = {-1, -1, -1};
  s.box.hi = {1, 1, 1};
  s.material = reference_material(restitution, friction);
  s.wall_material = s.material;
  return s;
}

// A path under the system temp folder for a test's files, named by this process too, so that
// two test runs on one machine (a CI clone beside a working tree) do not share files.
inline std::filesystem::path test_path(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("centridem-test-" + name + "-" + std::to_string(::getpid()));
}

}  // namespace centridem::testing
