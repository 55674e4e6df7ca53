#pragma once
// Body accelerations of PHYSICS.md section 3: uniform N g, or the rotating frame's
// centrifugal term, with or without Coriolis, plus an optional constant extra gravity.
#include <optional>
#include <string>
#include <string_view>

#include "centridem/core/constants.hpp"
#include "centridem/core/vec3.hpp"

namespace centridem {

enum class Scenario { ng, centrifugal, centrifugal_coriolis };
std::string_view scenario_name(Scenario);
std::optional<Scenario> parse_scenario(std::string_view);

struct Field {
  Scenario scenario = Scenario::ng;
  Vec3 uniform{};        // m/s^2, the Ng field (zero when rotating)
  Vec3 g_extra{};        // m/s^2, constant extra gravity
  double omega = 0.0;    // rad/s, rotation rate (rotating scenarios)
  int sense = +1;        // W = sense * omega * e_z
  Vec3 axis{};           // a point A on the rotation axis, m

  bool rotating() const { return scenario != Scenario::ng; }
  bool coriolis() const { return scenario == Scenario::centrifugal_coriolis; }

  // a_cf = -W x (W x (x - A)): omega^2 times the distance vector from the axis (along e_z).
  Vec3 centrifugal(const Vec3& x) const {
    const double w2 = omega * omega;
    return {w2 * (x.x - axis.x), w2 * (x.y - axis.y), 0.0};
  }
  // The position-dependent acceleration (m/s^2): uniform or centrifugal, plus g_extra.
  Vec3 acceleration(const Vec3& x) const { return rotating() ? rotating_acceleration(x) : uniform + g_extra; }
  // The same in a rotating scenario, without the test (for the integrator's loops).
  Vec3 rotating_acceleration(const Vec3& x) const { return uniform + g_extra + centrifugal(x); }
  Vec3 coriolis_acceleration(const Vec3& v) const {
    return coriolis() ? Vec3{2.0 * sense * omega * v.y, -2.0 * sense * omega * v.x, 0.0} : Vec3{};
  }
  // Rate (rad/s) at which Coriolis turns a velocity about e_z: -2 s omega; spins turn at
  // half this rate (dw/dt = -W x w). Zero when Coriolis is off: the `centrifugal` scenario
  // drops every velocity-dependent frame term.
  double velocity_rotation_rate() const { return coriolis() ? -2.0 * sense * omega : 0.0; }
};

// Uniform field N g (sin zeta, -cos zeta, 0).
Field uniform_field(double N, double slope_rad, const Vec3& g_extra = {});
// Rotating frame with the axis placed above the base reference point C at distance R (m),
// omega = sqrt(N g / R), so |a_cf(C)| = N g along (sin zeta, -cos zeta, 0).
Field rotating_field(Scenario, double N, double radius, double slope_rad, int sense, const Vec3& base_point,
                     const Vec3& g_extra = {});

}  // namespace centridem
