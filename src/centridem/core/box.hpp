#pragma once
// The simulation box: [lo, hi] in each direction, periodic or bounded per direction.
#include <array>
#include <cmath>
#include <limits>

#include "centridem/core/vec3.hpp"

namespace centridem {

struct Box {
  Vec3 lo, hi;                                  // m
  std::array<bool, 3> periodic{false, false, false};

  Vec3 length() const { return hi - lo; }

  // The shortest image of a separation vector across the periodic directions. Separations
  // of wrapped positions are shorter than L, so the common case is a compare, not a division.
  static double nearest_image(double d, double length) {
    if (std::abs(d) <= 0.5 * length) return d;
    return d - length * std::nearbyint(d / length);
  }
  // The same for a separation of two wrapped positions (|d| < length, so one shift at most),
  // by selects, which vectorise; half = length / 2, or infinity for a bounded direction.
  static double nearest_wrapped_image(double d, double half, double length) {
    d = d > half ? d - length : d;
    return d < -half ? d + length : d;
  }
  // half for nearest_wrapped_image along each direction.
  Vec3 image_half_lengths() const {
    constexpr double open = std::numeric_limits<double>::infinity();
    const Vec3 L = length();
    return {periodic[0] ? 0.5 * L.x : open, periodic[1] ? 0.5 * L.y : open, periodic[2] ? 0.5 * L.z : open};
  }
  Vec3 minimum_image(Vec3 d) const {
    const Vec3 L = length();
    if (periodic[0]) d.x = nearest_image(d.x, L.x);
    if (periodic[1]) d.y = nearest_image(d.y, L.y);
    if (periodic[2]) d.z = nearest_image(d.z, L.z);
    return d;
  }

  // Maps a position back into [lo, lo + length) along a periodic direction; a particle
  // crosses at most one face per step, so this is a compare in the common case.
  static double wrap_coordinate(double v, double lo, double length) {
    if (v >= lo && v < lo + length) return v;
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
