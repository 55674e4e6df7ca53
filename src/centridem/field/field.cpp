#include "centridem/field/field.hpp"

#include <cmath>

namespace centridem {

std::string_view scenario_name(Scenario s) {
  switch (s) {
    case Scenario::ng: return "Ng";
    case Scenario::centrifugal: return "centrifugal";
    case Scenario::centrifugal_coriolis: return "centrifugal+coriolis";
  }
  return "?";
}

std::optional<Scenario> parse_scenario(std::string_view s) {
  for (Scenario c : {Scenario::ng, Scenario::centrifugal, Scenario::centrifugal_coriolis})
    if (s == scenario_name(c)) return c;
  return std::nullopt;
}

Field uniform_field(double N, double slope, const Vec3& g_extra) {
  Field f;
  f.scenario = Scenario::ng;
  f.uniform = N * standard_gravity * Vec3{std::sin(slope), -std::cos(slope), 0.0};
  f.g_extra = g_extra;
  return f;
}

Field rotating_field(Scenario s, double N, double R, double slope, int sense, const Vec3& C, const Vec3& g_extra) {
  Field f;
  f.scenario = s;
  f.g_extra = g_extra;
  f.omega = std::sqrt(N * standard_gravity / R);
  f.sense = sense;
  f.axis = C + R * Vec3{-std::sin(slope), std::cos(slope), 0.0};
  return f;
}

}  // namespace centridem
