#include "centridem/engine/integrator.hpp"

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

template <bool rotating>
inline void kick_loop(const Arrays a, const Field& f, double h, std::size_t begin, std::size_t end) {
  for (std::size_t i = begin; i < end; ++i) {
    const double hi = a.fixed[i] ? 0.0 : h;
    const Vec3 acc = rotating ? f.acceleration(Vec3{a.x[i], a.y[i], a.z[i]}) : f.uniform + f.g_extra;
    a.vx[i] += hi * (a.fx[i] * a.inv_mass[i] + acc.x);
    a.vy[i] += hi * (a.fy[i] * a.inv_mass[i] + acc.y);
    a.vz[i] += hi * (a.fz[i] * a.inv_mass[i] + acc.z);
    a.wx[i] += hi * a.tx[i] * a.inv_inertia[i];
    a.wy[i] += hi * a.ty[i] * a.inv_inertia[i];
    a.wz[i] += hi * a.tz[i] * a.inv_inertia[i];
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

}  // namespace

void kick(Particles& p, const Field& f, double h, std::size_t begin, std::size_t end) {
  if (f.rotating())
    kick_rotating(Arrays(p), f, h, begin, end);
  else
    kick_uniform(Arrays(p), f, h, begin, end);
}

CENTRIDEM_VECTOR_CLONES void rotate(Particles& p, double cv, double sv, double cw, double sw, std::size_t begin, std::size_t end) {
  const Arrays a(p);
  for (std::size_t i = begin; i < end; ++i) {
    const bool still = a.fixed[i];
    const double c1 = still ? 1.0 : cv, s1 = still ? 0.0 : sv;
    const double c2 = still ? 1.0 : cw, s2 = still ? 0.0 : sw;
    const double vx = a.vx[i], vy = a.vy[i];
    a.vx[i] = c1 * vx - s1 * vy;
    a.vy[i] = s1 * vx + c1 * vy;
    const double wx = a.wx[i], wy = a.wy[i];
    a.wx[i] = c2 * wx - s2 * wy;
    a.wy[i] = s2 * wx + c2 * wy;
  }
}

void drift(Particles& p, const Box& box, double dt, std::size_t begin, std::size_t end) {
  const Arrays a(p);
  for (std::size_t i = begin; i < end; ++i) {
    const double dti = a.fixed[i] ? 0.0 : dt;
    a.x[i] += dti * a.vx[i];
    a.y[i] += dti * a.vy[i];
    a.z[i] += dti * a.vz[i];
  }
  // Few particles cross a face in a step: a well-predicted compare for the others.
  const Vec3 L = box.length();
  double* coordinate[3] = {a.x, a.y, a.z};
  const double lo[3] = {box.lo.x, box.lo.y, box.lo.z}, length[3] = {L.x, L.y, L.z};
  for (int d = 0; d < 3; ++d) {
    if (!box.periodic[d]) continue;
    double* __restrict c = coordinate[d];
    for (std::size_t i = begin; i < end; ++i) c[i] = Box::wrap_coordinate(c[i], lo[d], length[d]);
  }
}

}  // namespace centridem::integrator
