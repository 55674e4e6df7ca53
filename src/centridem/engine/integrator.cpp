#include "centridem/engine/integrator.hpp"

#include <algorithm>
#include <cmath>

#include "centridem/core/vector_clones.hpp"

namespace centridem::integrator {

namespace {

// Every array the stages touch, as unaliased pointers: with std::vector members the
// compiler must assume that a store to one array may move another's data pointer.
struct Arrays {
  double* __restrict x; double* __restrict y; double* __restrict z;
  double* __restrict vx; double* __restrict vy; double* __restrict vz;
  double* __restrict wx; double* __restrict wy; double* __restrict wz;
  const double* __restrict fx; const double* __restrict fy; const double* __restrict fz;
  const double* __restrict tx; const double* __restrict ty; const double* __restrict tz;
  const double* __restrict inv_mass; const double* __restrict inv_inertia;
  const std::uint8_t* __restrict fixed;
  explicit Arrays(Particles& p)
      : x(p.x.data()), y(p.y.data()), z(p.z.data()), vx(p.vx.data()), vy(p.vy.data()), vz(p.vz.data()),
        wx(p.wx.data()), wy(p.wy.data()), wz(p.wz.data()), fx(p.fx.data()), fy(p.fy.data()), fz(p.fz.data()),
        tx(p.tx.data()), ty(p.ty.data()), tz(p.tz.data()), inv_mass(p.inv_mass.data()),
        inv_inertia(p.inv_inertia.data()), fixed(p.fixed.data()) {}
};

// A kick of one particle's velocity v and spin w by hi (0 for a fixed particle): the one
// definition of the kick, used by the lone kick and by the opening's pass alike.
[[gnu::always_inline]] inline void kick_one(const Arrays& a, std::size_t i, double hi, const Vec3& acc, Vec3& v,
                                            Vec3& w) {
  v.x += hi * (a.fx[i] * a.inv_mass[i] + acc.x);
  v.y += hi * (a.fy[i] * a.inv_mass[i] + acc.y);
  v.z += hi * (a.fz[i] * a.inv_mass[i] + acc.z);
  w.x += hi * a.tx[i] * a.inv_inertia[i];
  w.y += hi * a.ty[i] * a.inv_inertia[i];
  w.z += hi * a.tz[i] * a.inv_inertia[i];
}

// The field is copied: a local the loop's stores cannot reach, so the compiler may keep it in
// registers and vectorise.
template <bool rotating>
[[gnu::always_inline]] inline void kick_loop(const Arrays a, const Field& field, double h, std::size_t begin, std::size_t end) {
  const Field f = field;
  for (std::size_t i = begin; i < end; ++i) {
    const double hi = a.fixed[i] ? 0.0 : h;
    const Vec3 acc = rotating ? f.rotating_acceleration(Vec3{a.x[i], a.y[i], a.z[i]}) : f.uniform + f.g_extra;
    Vec3 v{a.vx[i], a.vy[i], a.vz[i]}, w{a.wx[i], a.wy[i], a.wz[i]};
    kick_one(a, i, hi, acc, v, w);
    a.vx[i] = v.x; a.vy[i] = v.y; a.vz[i] = v.z;
    a.wx[i] = w.x; a.wy[i] = w.y; a.wz[i] = w.z;
  }
}

// (Function templates cannot be multiversioned, so the clones are these two.)
CENTRIDEM_VECTOR_CLONES void kick_uniform(const Arrays a, const Field& f, double h, std::size_t begin,
                                          std::size_t end) {
  kick_loop<false>(a, f, h, begin, end);
}
CENTRIDEM_VECTOR_CLONES void kick_rotating(const Arrays a, const Field& f, double h, std::size_t begin,
                                           std::size_t end) {
  kick_loop<true>(a, f, h, begin, end);
}

// The Coriolis turn of half a step, done exactly: cosine and sine of the velocities' angle
// -s omega dt / 2, and of the spins' half of it (dw/dt = -W x w).
struct Turn {
  double cv, sv, cw, sw;
};
Turn half_step_turn(const Field& f, double dt) {
  const double rate = f.velocity_rotation_rate();
  const double angle_v = 0.5 * rate * dt, angle_w = 0.25 * rate * dt;
  return {std::cos(angle_v), std::sin(angle_v), std::cos(angle_w), std::sin(angle_w)};
}

// (x, y) turned about e_z by the angle of cosine c and sine s.
[[gnu::always_inline]] inline void turn_about_z(double& x, double& y, double c, double s) {
  const double x0 = x, y0 = y;
  x = c * x0 - s * y0;
  y = s * x0 + c * y0;
}

// The stages kick, turn, drift, turn of one particle in turn: each particle's arithmetic is
// exactly that of the separate stages, in one pass over the arrays. With `closing`, the
// previous step's closing kick comes first, from the same forces at the same place, so that
// the two kicks between one step's forces and the next step's drift cost one pass, not two.
// (The periodic wrap is a loop of its own: its rare branch would stop the vectorisation.)
template <bool rotating, bool coriolis, bool closing>
[[gnu::always_inline]] inline void opening_loop(const Arrays a, const Field& field, double h, double dt, const Turn turn,
                                                std::size_t begin, std::size_t end) {
  const Field f = field;
  for (std::size_t i = begin; i < end; ++i) {
    const bool still = a.fixed[i];
    const double hi = still ? 0.0 : h, dti = still ? 0.0 : dt;
    const double x = a.x[i], y = a.y[i], z = a.z[i];
    const Vec3 acc = rotating ? f.rotating_acceleration(Vec3{x, y, z}) : f.uniform + f.g_extra;
    Vec3 v{a.vx[i], a.vy[i], a.vz[i]}, w{a.wx[i], a.wy[i], a.wz[i]};
    for (int kick = closing ? 0 : 1; kick < 2; ++kick) kick_one(a, i, hi, acc, v, w);
    const double c1 = still ? 1.0 : turn.cv, s1 = still ? 0.0 : turn.sv;
    const double c2 = still ? 1.0 : turn.cw, s2 = still ? 0.0 : turn.sw;
    if (coriolis) {
      turn_about_z(v.x, v.y, c1, s1);
      turn_about_z(w.x, w.y, c2, s2);
    }
    a.x[i] = x + dti * v.x;
    a.y[i] = y + dti * v.y;
    a.z[i] = z + dti * v.z;
    if (coriolis) {
      turn_about_z(v.x, v.y, c1, s1);
      turn_about_z(w.x, w.y, c2, s2);
    }
    a.vx[i] = v.x; a.vy[i] = v.y; a.vz[i] = v.z;
    a.wx[i] = w.x; a.wy[i] = w.y; a.wz[i] = w.z;
  }
}

#define CENTRIDEM_OPENING(name, rotating, coriolis, closing)                                                 \
  CENTRIDEM_VECTOR_CLONES void name(const Arrays a, const Field& f, double h, double dt, const Turn turn,    \
                                    std::size_t begin, std::size_t end) {                                   \
    opening_loop<rotating, coriolis, closing>(a, f, h, dt, turn, begin, end);                              \
  }
CENTRIDEM_OPENING(opening_uniform, false, false, false)
CENTRIDEM_OPENING(opening_centrifugal, true, false, false)
CENTRIDEM_OPENING(opening_coriolis, true, true, false)
CENTRIDEM_OPENING(closing_opening_uniform, false, false, true)
CENTRIDEM_OPENING(closing_opening_centrifugal, true, false, true)
CENTRIDEM_OPENING(closing_opening_coriolis, true, true, true)
#undef CENTRIDEM_OPENING

// Whether every c[i] of [begin, end) lies in [lo, hi), which is where Box::wrap_coordinate
// leaves a coordinate as it is. One vector loop of reductions.
CENTRIDEM_VECTOR_CLONES bool all_within(const double* __restrict c, std::size_t begin, std::size_t end, double lo,
                                        double hi) {
  int outside = 0;
#pragma omp simd reduction(| : outside)
  for (std::size_t i = begin; i < end; ++i) outside |= static_cast<int>(!(c[i] >= lo) | !(c[i] < hi));
  return !outside;
}

}  // namespace

void opening(Particles& p, const Field& f, const Box& box, double dt, std::size_t begin, std::size_t end,
             bool close_previous) {
  const Turn turn = half_step_turn(f, dt);
  const Arrays a(p);
  if (f.velocity_rotation_rate() != 0.0)
    (close_previous ? closing_opening_coriolis : opening_coriolis)(a, f, 0.5 * dt, dt, turn, begin, end);
  else if (f.rotating())
    (close_previous ? closing_opening_centrifugal : opening_centrifugal)(a, f, 0.5 * dt, dt, turn, begin, end);
  else
    (close_previous ? closing_opening_uniform : opening_uniform)(a, f, 0.5 * dt, dt, turn, begin, end);
  // Few particles cross a face in a step, and most steps none: a vector pass finds the
  // chunks that hold one, and only theirs are wrapped.
  constexpr std::size_t chunk = 256;
  const Vec3 L = box.length();
  double* coordinate[3] = {p.x.data(), p.y.data(), p.z.data()};
  const double lo[3] = {box.lo.x, box.lo.y, box.lo.z}, length[3] = {L.x, L.y, L.z};
  for (int d = 0; d < 3; ++d) {
    if (!box.periodic[d]) continue;
    double* __restrict c = coordinate[d];
    for (std::size_t first = begin; first < end; first += chunk) {
      const std::size_t last = std::min(end, first + chunk);
      if (all_within(c, first, last, lo[d], lo[d] + length[d])) continue;
      for (std::size_t i = first; i < last; ++i) c[i] = Box::wrap_coordinate(c[i], lo[d], length[d]);
    }
  }
}

void kick(Particles& p, const Field& f, double h, std::size_t begin, std::size_t end) {
  if (f.rotating())
    kick_rotating(Arrays(p), f, h, begin, end);
  else
    kick_uniform(Arrays(p), f, h, begin, end);
}

}  // namespace centridem::integrator
