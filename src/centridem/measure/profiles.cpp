#include "centridem/measure/profiles.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace centridem::measure {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Range of slab indices [k0, k1] touched by the height interval [lo, hi], clipped to the
// grid; k0 > k1 when the interval misses it.
struct SlabRange {
  int k0, k1;
};
SlabRange slab_range(double lo, double hi, double w, int n) {
  const double top = w * n;
  if (hi < 0.0 || lo >= top) return {0, -1};
  const int k0 = std::max(0, static_cast<int>(std::floor(lo / w)));
  const int k1 = std::min(n - 1, static_cast<int>(std::floor(hi / w)));
  return {k0, k1};
}

bool finite(double v) { return std::isfinite(v); }

// Linear interpolation of h between slab centres: the first slab from the top with
// phi > thr, and the slab above it (phi <= thr).
double scan_height(const Profiles& p, double thr) {
  const int n = static_cast<int>(p.phi.size());
  const double w = p.slab_width;
  for (int k = n - 1; k >= 0; --k) {
    if (p.phi[k] > thr) {
      if (k == n - 1) return p.y[k] + 0.5 * w;  // full to the top of the grid
      const double t = (p.phi[k] - thr) / (p.phi[k] - p.phi[k + 1]);
      return p.y[k] + t * w;
    }
  }
  return 0.0;
}

// Mean phi over slabs with centres in [0.25 h, 0.75 h]; `fallback` when none.
double band_phi(const Profiles& p, double h, double fallback) {
  double sum = 0.0;
  int count = 0;
  for (std::size_t k = 0; k < p.phi.size(); ++k) {
    if (p.y[k] >= 0.25 * h && p.y[k] <= 0.75 * h) {
      sum += p.phi[k];
      ++count;
    }
  }
  return count > 0 ? sum / count : fallback;
}

// phi * overlap weighted mean of u_x over the height band [b0, b1].
double band_velocity(const Profiles& p, double b0, double b1) {
  const double hw = 0.5 * p.slab_width;
  double wsum = 0.0, usum = 0.0;
  for (std::size_t k = 0; k < p.phi.size(); ++k) {
    const double overlap = std::min(p.y[k] + hw, b1) - std::max(p.y[k] - hw, b0);
    const double wgt = p.phi[k] * overlap;
    if (overlap <= 0.0 || wgt <= 0.0 || !finite(p.ux[k])) continue;
    wsum += wgt;
    usum += wgt * p.ux[k];
  }
  return wsum > 0.0 ? usum / wsum : kNaN;
}

}  // namespace

double sphere_slab_volume(double centre_y, double radius, double y0, double y1) {
  if (radius <= 0.0) return 0.0;
  // Cross-section area pi (r^2 - t^2) integrated over t = y - centre in the overlap.
  const double a = std::max(y0, centre_y - radius) - centre_y;
  const double b = std::min(y1, centre_y + radius) - centre_y;
  if (b <= a) return 0.0;
  const double r2 = radius * radius;
  const auto prim = [r2](double t) { return r2 * t - t * t * t / 3.0; };
  return std::numbers::pi * (prim(b) - prim(a));
}

double segment_slab_length_fraction(double ya, double yb, double y0, double y1) {
  if (ya == yb) return (ya >= y0 && ya < y1) ? 1.0 : 0.0;
  const double lo = std::min(ya, yb), hi = std::max(ya, yb);
  const double overlap = std::min(hi, y1) - std::max(lo, y0);
  return overlap > 0.0 ? overlap / (hi - lo) : 0.0;
}

ProfileAccumulator::ProfileAccumulator(ProfileGrid grid) : grid_(grid) {
  if (!(grid.slab_width > 0.0) || grid.slab_count <= 0 || !(grid.area > 0.0) ||
      !(grid.rho > 0.0) || !(grid.diameter > 0.0))
    throw std::invalid_argument(
        "ProfileGrid: slab_width, slab_count, area, rho and diameter must be positive");
  const auto n = static_cast<std::size_t>(grid.slab_count);
  for (auto* v : {&phi_sum_, &w_sum_, &wvx_, &wvy_, &wvz_, &wdv2_}) v->assign(n, 0.0);
  for (auto& s : s_sum_) s.assign(n, 0.0);
}

void ProfileAccumulator::add_snapshot(const ParticleView& pv,
                                      std::span<const ContactRecord> contacts) {
  const std::size_t np = pv.y.size();
  for (std::size_t len : {pv.x.size(), pv.z.size(), pv.vx.size(), pv.vy.size(),
                          pv.vz.size(), pv.radius.size(), pv.mass.size()})
    if (len != np) throw std::invalid_argument("ParticleView: spans of different lengths");
  if (!pv.fixed.empty() && pv.fixed.size() != np)
    throw std::invalid_argument("ParticleView: fixed flags of a different length");

  const int n = grid_.slab_count;
  const double w = grid_.slab_width;
  const double vslab = grid_.area * w;  // m^3

  // Pass 1: volumes and mass weights of every (particle, slab) piece; slab mean velocity.
  struct Piece {
    std::size_t i;
    int k;
    double weight;  // m_i V_ik / V_i, kg
  };
  std::vector<Piece> pieces;
  pieces.reserve(np * 2);
  std::vector<double> vol(n, 0.0), wk(n, 0.0), px(n, 0.0), py(n, 0.0), pz(n, 0.0);
  for (std::size_t i = 0; i < np; ++i) {
    if (!pv.fixed.empty() && pv.fixed[i] != 0) continue;
    const double r = pv.radius[i];
    if (!(r > 0.0)) throw std::invalid_argument("ParticleView: radius must be positive");
    const double hc = pv.y[i] - grid_.y_base;
    const double vi = 4.0 / 3.0 * std::numbers::pi * r * r * r;
    const auto [k0, k1] = slab_range(hc - r, hc + r, w, n);
    for (int k = k0; k <= k1; ++k) {
      const double v = sphere_slab_volume(hc, r, k * w, (k + 1) * w);
      if (v <= 0.0) continue;
      const double wt = pv.mass[i] * v / vi;
      pieces.push_back({i, k, wt});
      vol[k] += v;
      wk[k] += wt;
      px[k] += wt * pv.vx[i];
      py[k] += wt * pv.vy[i];
      pz[k] += wt * pv.vz[i];
    }
  }

  // Pass 2: fluctuations about this snapshot's slab mean -> T and kinetic stress.
  std::vector<double> sig[6];
  for (auto& s : sig) s.assign(n, 0.0);
  for (const Piece& pc : pieces) {
    const int k = pc.k;
    const double dx = pv.vx[pc.i] - px[k] / wk[k];
    const double dy = pv.vy[pc.i] - py[k] / wk[k];
    const double dz = pv.vz[pc.i] - pz[k] / wk[k];
    wdv2_[k] += pc.weight * (dx * dx + dy * dy + dz * dz);
    sig[0][k] += pc.weight * dx * dx;
    sig[1][k] += pc.weight * dy * dy;
    sig[2][k] += pc.weight * dz * dz;
    sig[3][k] += pc.weight * dx * dy;
    sig[4][k] += pc.weight * dx * dz;
    sig[5][k] += pc.weight * dy * dz;
  }

  // Contacts: -f_a b_b shared among slabs by the branch length inside each.
  for (const ContactRecord& c : contacts) {
    const double ya = c.position_i.y - grid_.y_base;
    const double yb = ya + c.branch.y;
    const Vec3& f = c.force_on_i;
    const Vec3& b = c.branch;
    const double comp[6] = {f.x * b.x, f.y * b.y, f.z * b.z, f.x * b.y, f.x * b.z, f.y * b.z};
    const auto [k0, k1] = slab_range(std::min(ya, yb), std::max(ya, yb), w, n);
    for (int k = k0; k <= k1; ++k) {
      const double frac = segment_slab_length_fraction(ya, yb, k * w, (k + 1) * w);
      if (frac <= 0.0) continue;
      for (int a = 0; a < 6; ++a) sig[a][k] -= comp[a] * frac;
    }
  }

  for (int k = 0; k < n; ++k) {
    phi_sum_[k] += vol[k] / vslab;
    w_sum_[k] += wk[k];
    wvx_[k] += px[k];
    wvy_[k] += py[k];
    wvz_[k] += pz[k];
    for (int a = 0; a < 6; ++a) s_sum_[a][k] += sig[a][k] / vslab;
  }
  ++snapshots_;
}

Profiles ProfileAccumulator::result() const {
  const int n = grid_.slab_count;
  const double w = grid_.slab_width;
  const auto un = static_cast<std::size_t>(n);
  Profiles p;
  p.slab_width = w;
  p.y.resize(un);
  for (auto* v : {&p.phi, &p.sxx, &p.syy, &p.szz, &p.sxy, &p.sxz, &p.syz, &p.pressure})
    v->assign(un, 0.0);
  for (auto* v : {&p.ux, &p.uy, &p.uz, &p.temperature, &p.mu, &p.inertial_number})
    v->assign(un, kNaN);
  const double inv_snap = snapshots_ > 0 ? 1.0 / snapshots_ : 0.0;
  std::vector<double>* s_out[6] = {&p.sxx, &p.syy, &p.szz, &p.sxy, &p.sxz, &p.syz};
  for (int k = 0; k < n; ++k) {
    p.y[k] = (k + 0.5) * w;
    p.phi[k] = phi_sum_[k] * inv_snap;
    for (int a = 0; a < 6; ++a) (*s_out[a])[k] = s_sum_[a][k] * inv_snap;
    p.pressure[k] = p.syy[k];
    if (w_sum_[k] > 0.0) {
      p.ux[k] = wvx_[k] / w_sum_[k];
      p.uy[k] = wvy_[k] / w_sum_[k];
      p.uz[k] = wvz_[k] / w_sum_[k];
      p.temperature[k] = wdv2_[k] / (3.0 * w_sum_[k]);
    }
    if (p.syy[k] > 0.0) p.mu[k] = std::abs(p.sxy[k]) / p.syy[k];
  }
  for (int k = 0; k < n; ++k) {
    if (!(p.pressure[k] > 0.0) || !finite(p.ux[k])) continue;
    const bool lo = k > 0 && finite(p.ux[k - 1]);
    const bool hi = k + 1 < n && finite(p.ux[k + 1]);
    double grad = kNaN;
    if (lo && hi) grad = (p.ux[k + 1] - p.ux[k - 1]) / (2.0 * w);
    else if (hi) grad = (p.ux[k + 1] - p.ux[k]) / w;
    else if (lo) grad = (p.ux[k] - p.ux[k - 1]) / w;
    if (finite(grad))
      p.inertial_number[k] = std::abs(grad) * grid_.diameter / std::sqrt(p.pressure[k] / grid_.rho);
  }
  return p;
}

FlowHeight flow_height(const Profiles& p) {
  std::vector<double> occ;
  for (double v : p.phi)
    if (v > 0.0) occ.push_back(v);
  if (occ.empty() || p.y.size() != p.phi.size() || !(p.slab_width > 0.0)) return {0.0, 0.0, 0};
  // Median of the occupied slabs (mean of the middle two for an even count).
  const std::size_t m = occ.size() / 2;
  std::nth_element(occ.begin(), occ.begin() + m, occ.end());
  double phi_star = occ[m];
  if (occ.size() % 2 == 0) phi_star = 0.5 * (phi_star + *std::max_element(occ.begin(), occ.begin() + m));

  constexpr int kMaxIter = 50;
  double h_prev = 0.0, h = 0.0;
  for (int it = 1; it <= kMaxIter; ++it) {
    h = scan_height(p, 0.5 * phi_star);
    phi_star = band_phi(p, h, phi_star);
    if (it > 1 && std::abs(h - h_prev) < p.slab_width) return {h, phi_star, it};
    h_prev = h;
  }
  return {h, phi_star, kMaxIter};
}

double surface_velocity(const Profiles& p, double h, double d) {
  return band_velocity(p, std::max(0.0, h - d), h);
}

double depth_averaged_velocity(const Profiles& p, double h) { return band_velocity(p, 0.0, h); }

MassCentre mass_centre(const Profiles& p) {
  double mass = 0, height = 0;
  Vec3 momentum{};
  for (std::size_t k = 0; k < p.y.size(); ++k) {
    if (!(p.phi[k] > 0) || !std::isfinite(p.ux[k])) continue;
    mass += p.phi[k];
    height += p.phi[k] * p.y[k];
    momentum += p.phi[k] * Vec3{p.ux[k], p.uy[k], p.uz[k]};
  }
  if (!(mass > 0)) return {std::nan(""), {}};
  return {height / mass, momentum / mass};
}

std::vector<std::vector<double>> ProfileAccumulator::sums() const {
  std::vector<std::vector<double>> out{phi_sum_, w_sum_, wvx_, wvy_, wvz_, wdv2_};
  for (const auto& s : s_sum_) out.push_back(s);
  return out;
}

void ProfileAccumulator::restore(int snapshots, std::vector<std::vector<double>> sums) {
  std::vector<double>* mine[] = {&phi_sum_, &w_sum_, &wvx_, &wvy_, &wvz_, &wdv2_, &s_sum_[0], &s_sum_[1],
                                 &s_sum_[2], &s_sum_[3], &s_sum_[4], &s_sum_[5]};
  if (snapshots < 0 || sums.size() != std::size(mine))
    throw std::invalid_argument("profile sums: expected 12 arrays and a snapshot count >= 0");
  for (std::size_t k = 0; k < sums.size(); ++k)
    if (sums[k].size() != mine[k]->size()) throw std::invalid_argument("profile sums: made for another slab grid");
  for (std::size_t k = 0; k < sums.size(); ++k) *mine[k] = std::move(sums[k]);
  snapshots_ = snapshots;
}

}  // namespace centridem::measure
