// Curvature figures of the centrifugal field (PHYSICS.md section 8).
#include "centridem/theory/curvature.hpp"

#include <algorithm>
#include <cmath>

namespace centridem::theory {

namespace {

// (x - A)_perp for x = C + offset: the in-plane vector from the axis, proportional to a_cf.
Vec3 from_axis(const Vec3& offset, double R, double slope) {
  return {offset.x + R * std::sin(slope), offset.y - R * std::cos(slope), 0.0};
}

// (max - min) of |a_cf| / |a_cf(C)| along the segment C + p0 .. C + p1. The distance from
// the axis is a convex function of the segment parameter: largest at an end, smallest at
// the axis' projection onto the segment (clamped to it).
double change_along_segment(const Vec3& p0, const Vec3& p1, double R, double slope) {
  const Vec3 a = from_axis(p0, R, slope);
  const Vec3 b = from_axis(p1, R, slope);
  const Vec3 ab = b - a;
  const double len2 = norm2(ab);
  const double t = len2 > 0.0 ? std::clamp(-dot(a, ab) / len2, 0.0, 1.0) : 0.0;
  const double r_min = norm(a + t * ab);
  const double r_max = std::max(norm(a), norm(b));
  return (r_max - r_min) / R;
}

}  // namespace

double acf_relative_magnitude(const Vec3& offset, double R, double slope) {
  return norm(from_axis(offset, R, slope)) / R;
}

double acf_deviation_angle(const Vec3& offset, double R, double slope) {
  const Vec3 at_c = from_axis({}, R, slope);
  const Vec3 at_x = from_axis(offset, R, slope);
  // atan2 of |cross| and dot stays accurate for the tiny angles of interest, where acos
  // of a normalised dot product would lose half the digits.
  return std::atan2(norm(cross(at_c, at_x)), dot(at_c, at_x));
}

double acf_end_deviation_angle(double R, double L, double slope) {
  return std::atan(L * std::cos(slope) / (2.0 * R + L * std::sin(slope)));
}

double acf_change_over_depth(double R, double h, double slope) {
  return change_along_segment({0.0, 0.0, 0.0}, {0.0, h, 0.0}, R, slope);
}

double acf_change_along_flume(double R, double L, double slope) {
  return change_along_segment({-0.5 * L, 0.0, 0.0}, {0.5 * L, 0.0, 0.0}, R, slope);
}

CurvatureFigures curvature_figures(double R, double h, double L, double slope) {
  CurvatureFigures f;
  f.deviation_downslope_end = acf_deviation_angle({0.5 * L, 0.0, 0.0}, R, slope);
  f.deviation_upslope_end = acf_deviation_angle({-0.5 * L, 0.0, 0.0}, R, slope);
  f.deviation_surface = acf_deviation_angle({0.0, h, 0.0}, R, slope);
  f.change_over_depth = acf_change_over_depth(R, h, slope);
  f.change_along_flume = acf_change_along_flume(R, L, slope);
  return f;
}

}  // namespace centridem::theory
