#pragma once

namespace centridem {

inline constexpr double standard_gravity = 9.81;  // g, m/s^2 (PHYSICS.md section 3)

}  // namespace centridem
