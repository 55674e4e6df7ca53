#pragma once
// Depth profiles of a chute flow (PHYSICS.md section 5): solid fraction, velocity,
// granular temperature and stress in horizontal slabs above the rough base, averaged
// over snapshots; plus the flow height h and the velocity averages built on it.
//
// Conventions (also the documentation of the choices the spec leaves open):
// - Heights are y - y_base; slab k covers [k w, (k+1) w], k = 0..slab_count-1. Parts of
//   spheres or branch vectors below 0 (inside the base) or above the top are dropped.
// - A particle's weight in slab k is m_i V_ik / V_i (V_ik its exact volume in the slab).
//   The same weights are used for u, T and the kinetic stress; in T and the kinetic
//   stress v' = v - u_k with u_k the mean of slab k in the same snapshot (volume weights,
//   not the centre slab), so that trace(sigma_kin) = 3 rho phi T in every slab.
// - Across snapshots phi and sigma are plain means over snapshots; u and T are
//   mass-weighted (sums of weights and weighted sums accumulated over all snapshots),
//   so a snapshot with more mass in a slab counts more there.
// - Stress, compression positive: s_ab = (1/V)[sum m f v'_a v'_b - sum_c f_a b_b frac_c],
//   f the force on i from j, b = x_j - x_i. sxy is -f_x b_y: the x force carried across
//   planes normal to y (the component that balances the down-slope weight); not
//   symmetrised. Likewise sxz = -f_x b_z, syz = -f_y b_z.
// - Slabs with no flowing mass in any snapshot have ux, uy, uz, temperature = NaN.
#include <cstdint>
#include <span>
#include <vector>

#include "centridem/core/vec3.hpp"

namespace centridem::measure {

// Volume (m^3) of the sphere (centre height centre_y, radius, m) inside y0 <= y <= y1.
// Exact: integral of the circular cross-section, equal to the spherical-cap formulas.
double sphere_slab_volume(double centre_y, double radius, double y0, double y1);

// Fraction of a segment from height ya to yb (m) lying in y0 <= y <= y1.
// A horizontal segment (ya == yb) counts 1 in the half-open slab y0 <= ya < y1, else 0,
// so over contiguous slabs it is counted exactly once even on a shared boundary.
double segment_slab_length_fraction(double ya, double yb, double y0, double y1);

// A read-only snapshot the engine fills. All spans have the same length; `fixed` may be
// empty (all particles flowing) or flag base particles (non-zero = fixed).
struct ParticleView {
  std::span<const double> x, y, z;     // m
  std::span<const double> vx, vy, vz;  // m/s
  std::span<const double> radius;      // m
  std::span<const double> mass;        // kg
  std::span<const std::uint8_t> fixed;
};

// One contact pair, listed once.
struct ContactRecord {
  Vec3 position_i;  // centre of i, m
  Vec3 branch;      // x_j - x_i, minimum image, m
  Vec3 force_on_i;  // force on i from j, N
};

struct ProfileGrid {
  double y_base;      // top of the rough base, m
  double slab_width;  // m
  int slab_count;
  double area;        // Lx * Lz, m^2
  double rho;         // particle density, kg/m^3
  double diameter;    // mean diameter d, m
};

struct Profiles {
  std::vector<double> y;  // slab centre height above the base, m
  std::vector<double> phi;
  std::vector<double> ux, uy, uz;   // m/s
  std::vector<double> temperature;  // m^2/s^2
  std::vector<double> sxx, syy, szz, sxy, sxz, syz;  // Pa, compression positive
  std::vector<double> pressure;         // = syy, Pa
  std::vector<double> mu;               // |sxy| / syy, NaN where syy <= 0
  std::vector<double> inertial_number;  // |du_x/dy| d / sqrt(p/rho), NaN where p <= 0
  double slab_width = 0.0;              // m
};

class ProfileAccumulator {
 public:
  // Throws std::invalid_argument unless slab_width, slab_count, area, rho, diameter > 0.
  explicit ProfileAccumulator(ProfileGrid grid);

  // Adds one snapshot. Fixed particles are excluded from phi, u, T and the kinetic
  // stress; contacts with them count in the contact stress. Throws std::invalid_argument
  // on spans of different lengths or a radius <= 0.
  void add_snapshot(const ParticleView& particles, std::span<const ContactRecord> contacts);

  // Averages over the snapshots so far (all zeros / NaN before the first one).
  // du_x/dy by central differences, one-sided at the ends or next to a NaN slab.
  Profiles result() const;
  int snapshots() const { return snapshots_; }
  const ProfileGrid& grid() const { return grid_; }

  // The running sums, in a fixed order, and their restoration (for checkpoints): an
  // accumulator restored from another's sums continues exactly as that one would.
  std::vector<std::vector<double>> sums() const;
  // Throws std::invalid_argument when the sums do not fit this accumulator's grid.
  void restore(int snapshots, std::vector<std::vector<double>> sums);

 private:
  ProfileGrid grid_;
  int snapshots_ = 0;
  std::vector<double> phi_sum_;    // sum over snapshots of phi
  std::vector<double> w_sum_;      // sum of mass weights, kg
  std::vector<double> wvx_, wvy_, wvz_;  // weighted velocity sums, kg m/s
  std::vector<double> wdv2_;       // weighted |v'|^2 sums, kg m^2/s^2
  std::vector<double> s_sum_[6];   // sum over snapshots of sigma (xx,yy,zz,xy,xz,yz), Pa
};

struct FlowHeight {
  double h;         // m above the base
  double phi_star;  // mean phi over [0.25 h, 0.75 h] of the returned h
  int iterations;   // number of scans for h
};

// PHYSICS.md 5: phi* starts as the median phi of the occupied slabs (phi > 0); h is the
// first height, scanning down from the top, where phi rises above phi*/2, interpolated
// linearly between slab centres (the top of the grid if the top slab is already above);
// phi* = mean phi over slabs with centres in [0.25 h, 0.75 h]; repeated until h changes
// by less than one slab width (at most 50 scans). An empty profile gives {0, 0, 0}.
FlowHeight flow_height(const Profiles& p);

// Mean u_x (m/s) over [h - d, h] (clipped at 0), slabs weighted by phi times their
// overlap with the band. NaN if the band holds no flowing mass.
double surface_velocity(const Profiles& p, double h, double d);

// Mean u_x (m/s) over [0, h] weighted by phi times overlap: the mass flux divided by the
// mass (uniform density), i.e. the depth-averaged velocity of the Froude number.
double depth_averaged_velocity(const Profiles& p, double h);

// The centre of mass of the flowing particles as the profiles see it, over every slab (also
// above h): the phi-weighted mean height (m above the base) and velocity (m/s). The parts of
// particles below the base's top, between its bumps, are left out as in every profile. With
// the field linear in position and velocity, this is what the mean body force needs.
struct MassCentre {
  double height = 0.0;
  Vec3 velocity{};
};
// NaN height if the profiles hold no flowing mass.
MassCentre mass_centre(const Profiles& p);

}  // namespace centridem::measure
