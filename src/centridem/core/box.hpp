#pragma once
// The simulation box: [lo, hi] in each direction, periodic or bounded per direction.
#include <array>
#include <cmath>

#include "centridem/core/vec3.hpp"

namespace centridem {

struct Box {
  Vec3 lo, hi;                                  // m
  std::array<bool, 3> periodic{false, false, false};

  Vec3 length() const { return hi - lo; }

  // The shortest image of a separation vector across the periodic directions.
  Vec3 minimum_image(Vec3 d) const {
    const Vec3 L = length();
    if (periodic[0]) d.x -= L.x * std::nearbyint(d.x / L.x);
    if (periodic[1]) d.y -= L.y * std::nearbyint(d.y / L.y);
    if (periodic[2]) d.z -= L.z * std::nearbyint(d.z / L.z);
    return d;
  }

  // Maps a position back into [lo, hi) along the periodic directions.
  static double wrap_coordinate(double v, double lo, double length) {
    double w = v - length * std::floor((v - lo) / length);
    return w >= lo + length ? w - length : w;
  }
  Vec3 wrap(Vec3 p) const {
    const Vec3 L = length();
    if (periodic[0]) p.x = wrap_coordinate(p.x, lo.x, L.x);
    if (periodic[1]) p.y = wrap_coordinate(p.y, lo.y, L.y);
    if (periodic[2]) p.z = wrap_coordinate(p.z, lo.z, L.z);
    return p;
  }
};

}  // namespace centridem
