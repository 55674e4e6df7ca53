#pragma once
// How far the centrifugal field a_cf departs from the uniform field it approximates, over
// a flume of given size (PHYSICS.md section 8): figures for designing an experiment, i.e.
// choosing R large enough that curvature does not matter, or knowing how much it does.
//
// Geometry of PHYSICS.md section 3: local frame x down the slope, y normal to the base;
// offsets are taken from the base reference point C; the rotation axis passes through
// A = C + R (-sin zeta, cos zeta, 0) along e_z, so a_cf(x) = omega^2 (x - A)_perp and
// |a_cf(C)| = omega^2 R. All figures here are ratios or angles, independent of omega.
#include "centridem/core/vec3.hpp"

namespace centridem::theory {

/// |a_cf(C + offset)| / |a_cf(C)| (dimensionless): the distance from the axis relative to R.
/// offset in m, R (axis to C) in m, slope zeta in rad; the z part of offset does not matter.
double acf_relative_magnitude(const Vec3& offset, double R, double slope);

/// Angle (rad, in [0, pi]) between a_cf at C + offset and a_cf at C. offset in m.
double acf_deviation_angle(const Vec3& offset, double R, double slope);

/// Closed-form deviation at the down-slope end of a flume of length L (offset (+L/2, 0, 0)):
/// atan(L cos zeta / (2R + L sin zeta)), rad. The up-slope end (-L/2) deviates slightly more,
/// atan(L cos zeta / (2R - L sin zeta)); use acf_deviation_angle for it.
double acf_end_deviation_angle(double R, double L, double slope);

/// Relative change of |a_cf| across the flow depth, along the normal through C from y = 0
/// to y = h: (max - min) / |a_cf(C)| over that segment (about h cos zeta / R). h, R in m.
double acf_change_over_depth(double R, double h, double slope);

/// Relative change of |a_cf| along the flume, over x in [C - L/2, C + L/2] on the base:
/// (max - min) / |a_cf(C)| (about L sin zeta / R). L, R in m.
double acf_change_along_flume(double R, double L, double slope);

/// The section-8 figures of one design, for reports.
struct CurvatureFigures {
  double deviation_downslope_end = 0.0;  ///< rad, at C + (L/2, 0, 0)
  double deviation_upslope_end = 0.0;    ///< rad, at C - (L/2, 0, 0)
  double deviation_surface = 0.0;        ///< rad, at C + (0, h, 0)
  double change_over_depth = 0.0;        ///< (max - min)/|a_cf(C)|, y in [0, h]
  double change_along_flume = 0.0;       ///< (max - min)/|a_cf(C)|, x in C +/- L/2
};

/// All figures for axis distance R, flow height h, flume length L (m) and slope (rad).
CurvatureFigures curvature_figures(double R, double h, double L, double slope);

}  // namespace centridem::theory
