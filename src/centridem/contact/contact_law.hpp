#pragma once
// The contact law of PHYSICS.md section 2, as pure functions shared by the engine, the
// measurements, the info command and the tests: a linear spring-dashpot in the normal
// direction, a viscous tangential force capped by Coulomb friction, no contact history.
#include <algorithm>
#include <cmath>
#include <numbers>

#include "centridem/core/vec3.hpp"

namespace centridem::contact {

struct Material {
  double stiffness;            // k, N/m
  double damping_ratio;        // alpha_n, from the restitution coefficient
  double tangential_damping;   // alpha_t
  double friction;             // mu (particle-particle) or mu_w (wall)
};

// Damping ratio of the normal oscillator that rebounds with restitution c, 0 < c <= 1.
inline double damping_ratio_from_restitution(double c) {
  const double l = std::log(c);
  return -l / std::sqrt(std::numbers::pi * std::numbers::pi + l * l);
}

// Duration (s) of a binary collision of reduced mass m_eff (kg): half a damped period.
inline double collision_time(double stiffness, double m_eff, double damping_ratio) {
  return std::numbers::pi / (std::sqrt(stiffness / m_eff) * std::sqrt(1.0 - damping_ratio * damping_ratio));
}

// m_eff from inverse masses; a fixed body or a wall has inverse mass zero, so the moving
// particle's own mass results, as PHYSICS.md requires.
inline double reduced_mass(double inv_mass_i, double inv_mass_j) { return 1.0 / (inv_mass_i + inv_mass_j); }

struct Force {
  Vec3 on_i;        // N, total contact force on i (on j: the opposite)
  Vec3 torque_i;    // N m
  Vec3 torque_j;    // N m
  double normal;    // F_n, N (positive when repulsive)
};

// The damping coefficients (N s/m) of a pair of reduced mass m_eff (kg): 2 alpha_n sqrt(k m_eff)
// in the normal direction and 2 alpha_t sqrt(2/7) sqrt(k m_eff) in the tangential one.
struct Damping {
  double normal, tangential;
};
// The pair's part of both, sqrt(k m_eff) (kg/s). It depends only on the pair, so the engine
// works it out once per neighbour-list entry and keeps this one number, not the two.
inline double damping_scale(double m_eff, const Material& mat) { return std::sqrt(mat.stiffness * m_eff); }
inline Damping damping_from_scale(double sqrt_km, const Material& mat) {
  // sqrt(2/7) = 0.534522483824848...
  return {2.0 * mat.damping_ratio * sqrt_km, 2.0 * mat.tangential_damping * 0.53452248382484879 * sqrt_km};
}
inline Damping damping(double m_eff, const Material& mat) { return damping_from_scale(damping_scale(m_eff, mat), mat); }

// The unit normal from i to j, and the distance (m), from the separation d = x_j - x_i of
// squared length dist2 > 0: one division, three products.
struct Normal {
  Vec3 n;
  double dist;
};
inline Normal unit_normal(const Vec3& d, double dist2) {
  const double dist = std::sqrt(dist2);
  return {(1.0 / dist) * d, dist};
}

// Force between i and j in contact with overlap xi > 0 (m); n is the unit normal from i to j
// and c the pair's damping coefficients.
// The contact point is the middle of the overlap, shared by both bodies, so the lever arms
// l_i = (r_i - xi/2) n and l_j = -(r_j - xi/2) n conserve angular momentum exactly.
// A plane wall is body j with r_j = xi/2 (its lever arm vanishes), zero velocity and spin.
inline Force pair_force(const Vec3& n, double xi, double r_i, double r_j, const Vec3& v_i, const Vec3& v_j,
                        const Vec3& w_i, const Vec3& w_j, Damping c, const Material& mat) {
  const double overlap_rate = dot(v_i - v_j, n);
  const double f_n = mat.stiffness * xi + c.normal * overlap_rate;
  const Vec3 l_i = (r_i - 0.5 * xi) * n;
  const Vec3 l_j = -(r_j - 0.5 * xi) * n;
  const Vec3 v_c = (v_i + cross(w_i, l_i)) - (v_j + cross(w_j, l_j));
  const Vec3 u_t = v_c - dot(v_c, n) * n;
  const double u_t_norm = norm(u_t);
  const double viscous = c.tangential * u_t_norm;
  const double magnitude = std::min(mat.friction * std::abs(f_n), viscous);
  // Without sliding (u_t = 0) the magnitude is zero; the guard on the division is a select,
  // not a branch, so that loops over many contacts vectorise.
  const Vec3 f_t = (-magnitude / (u_t_norm > 0.0 ? u_t_norm : 1.0)) * u_t;
  return {-f_n * n + f_t, cross(l_i, f_t), cross(l_j, -f_t), f_n};
}

// The same for a pair of reduced mass m_eff (kg).
inline Force pair_force(const Vec3& n, double xi, double r_i, double r_j, const Vec3& v_i, const Vec3& v_j,
                        const Vec3& w_i, const Vec3& w_j, double m_eff, const Material& mat) {
  return pair_force(n, xi, r_i, r_j, v_i, v_j, w_i, w_j, damping(m_eff, mat), mat);
}

// Force of a plane wall on particle i; n_wall is the wall's unit normal pointing into the
// domain and gap = (x_i - p_wall) . n_wall the distance of the centre from the plane (m).
inline Force wall_force(const Vec3& n_wall, double gap, double r_i, const Vec3& v_i, const Vec3& w_i, double m_i,
                        const Material& wall_mat) {
  const double xi = r_i - gap;
  return pair_force(-n_wall, xi, r_i, 0.5 * xi, v_i, Vec3{}, w_i, Vec3{}, m_i, wall_mat);
}

}  // namespace centridem::contact
