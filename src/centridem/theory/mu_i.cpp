// mu(I) profiles, the Coriolis models and the profile fits (PHYSICS.md section 6).
#include "centridem/theory/mu_i.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>

namespace centridem::theory {

namespace {

constexpr double nan_value = std::numeric_limits<double>::quiet_NaN();

// The Coriolis sense as +/-1; anything else is a caller's mistake we should not guess at.
int sense_of(const FlowParams& p) {
  if (p.sense == 1 || p.sense == -1) return p.sense;
  throw std::invalid_argument("FlowParams.sense must be +1 (compressive) or -1 (dilating), got " +
                              std::to_string(p.sense));
}

// y* = 1 - (1 - y/h)^(3/2) with y clamped to [0, h].
double y_star(double y, double h) {
  const double eta = 1.0 - std::clamp(y / h, 0.0, 1.0);
  return 1.0 - eta * std::sqrt(eta);
}

// Sign of the closed form's Coriolis correction: the article's form is the local one with
// the sign flipped, and the dilating sense flips both.
double correction_sign(CoriolisModel model, const FlowParams& p) {
  switch (model) {
    case CoriolisModel::local: return +sense_of(p);
    case CoriolisModel::article: return -sense_of(p);
    case CoriolisModel::column: break;
  }
  throw std::invalid_argument("the column model has no closed form; use coriolis_velocity");
}

bool same_params(const FlowParams& a, const FlowParams& b) {
  return a.h == b.h && a.d == b.d && a.phi == b.phi && a.slope == b.slope &&
         a.g_eff == b.g_eff && a.omega == b.omega && a.sense == b.sense;
}

// The points of a measured profile that a fit may use: 0 <= y <= h.
struct FitData {
  std::vector<double> y, u;
};

FitData select_points(const std::vector<double>& y, const std::vector<double>& u,
                      const FlowParams& p) {
  if (y.size() != u.size())
    throw std::invalid_argument("profile fit: y and u have different lengths");
  if (!(p.h > 0.0) || !(p.d > 0.0)) throw std::invalid_argument("profile fit: needs h > 0, d > 0");
  FitData data;
  bool any_above_base = false;
  for (std::size_t i = 0; i < y.size(); ++i) {
    if (y[i] >= 0.0 && y[i] <= p.h && std::isfinite(u[i])) {
      data.y.push_back(y[i]);
      data.u.push_back(u[i]);
      any_above_base = any_above_base || y[i] > 0.0;
    }
  }
  if (!any_above_base)
    throw std::invalid_argument("profile fit: no point with 0 < y <= h to fit");
  return data;
}

// R^2 and the standard error of I from the residuals and the Jacobian du/dI.
FitResult finish_fit(double I, const FitData& data, const std::vector<double>& model_u,
                     const std::vector<double>& jac, std::string name) {
  const std::size_t n = data.u.size();
  double mean = 0.0;
  for (double v : data.u) mean += v;
  mean /= static_cast<double>(n);
  double ss_res = 0.0, ss_tot = 0.0, jj = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double r = data.u[i] - model_u[i];
    ss_res += r * r;
    ss_tot += (data.u[i] - mean) * (data.u[i] - mean);
    jj += jac[i] * jac[i];
  }
  FitResult f;
  f.I = I;
  f.I_error = n > 1 ? std::sqrt(ss_res / static_cast<double>(n - 1) / jj) : nan_value;
  f.r2 = ss_tot > 0.0 ? 1.0 - ss_res / ss_tot : nan_value;
  f.model = std::move(name);
  return f;
}

}  // namespace

double u_star(const FlowParams& p) { return std::sqrt(p.g_eff * p.h * p.phi * std::cos(p.slope)); }

double bagnold_velocity(double y, double I, const FlowParams& p) {
  return surface_velocity_bagnold(I, p) * y_star(y, p.h);
}

double surface_velocity_bagnold(double I, const FlowParams& p) {
  return (2.0 / 3.0) * (I * p.h / p.d) * u_star(p);
}

double mean_velocity_bagnold(double I, const FlowParams& p) {
  return (2.0 / 5.0) * (I * p.h / p.d) * u_star(p);
}

double coriolis_velocity_scale(const FlowParams& p) { return p.omega * p.h * p.h / p.d; }

double coriolis_ratio(const FlowParams& p) { return coriolis_velocity_scale(p) / u_star(p); }

double inertial_number_with_u_star_without_phi(double I, double phi) { return I * std::sqrt(phi); }

double froude_number(double mean_velocity, double u_star) { return mean_velocity / u_star; }

std::string_view to_string(CoriolisModel m) {
  switch (m) {
    case CoriolisModel::local: return "local";
    case CoriolisModel::article: return "article";
    case CoriolisModel::column: return "column";
  }
  return "unknown";
}

CoriolisModel parse_coriolis_model(std::string_view name) {
  for (CoriolisModel m : all_coriolis_models)
    if (to_string(m) == name) return m;
  throw std::invalid_argument("unknown Coriolis model '" + std::string(name) +
                              "' (expected local, article or column)");
}

double coriolis_velocity_closed(CoriolisModel model, double y, double I, const FlowParams& p) {
  const double c = correction_sign(model, p);
  const double ys = y_star(y, p.h);
  // (2/3)(I h/d) u* y* (1 + c (1/3) I phi (u_co/u*) y*), written without dividing by u*.
  const double correction = (2.0 / 9.0) * (I * I * p.phi * p.h / p.d) * coriolis_velocity_scale(p);
  return surface_velocity_bagnold(I, p) * ys + c * correction * ys * ys;
}

VelocityProfile coriolis_profile_ode(CoriolisModel model, double I, const FlowParams& p,
                                     std::size_t n) {
  if (n < 2) throw std::invalid_argument("coriolis_profile_ode: needs n >= 2 points");
  VelocityProfile out;
  out.y.resize(n);
  out.u.resize(n);
  for (std::size_t i = 0; i < n; ++i)
    out.y[i] = p.h * static_cast<double>(i) / static_cast<double>(n - 1);

  if (model == CoriolisModel::column) {
    const ColumnSolution sol(I, p);
    for (std::size_t i = 0; i < n; ++i) out.u[i] = sol.velocity(out.y[i]);
    return out;
  }

  // In y*, dy*/dy = (3/(2h)) sqrt(1 - y/h) cancels the sqrt(h - y) of the equation:
  //   du/dy* = (2/3)(I/d) h^(3/2) sqrt(phi (g_eff cos zeta + 2 c omega u)),
  // smooth and autonomous, so plain RK4 converges at its full 4th order up to the surface.
  const double c = correction_sign(model, p);  // article: the local equation, sign reversed
  const double k = (2.0 / 3.0) * (I / p.d) * std::pow(p.h, 1.5);
  const double g_normal = p.g_eff * std::cos(p.slope);
  const double two_omega = 2.0 * c * p.omega;
  auto rhs = [&](double u) { return k * std::sqrt(p.phi * std::max(0.0, g_normal + two_omega * u)); };

  const std::size_t substeps = std::max<std::size_t>(4, (4096 + n - 2) / (n - 1));
  double u = 0.0;
  double ys_prev = 0.0;
  out.u[0] = 0.0;
  for (std::size_t i = 1; i < n; ++i) {
    const double ys = y_star(out.y[i], p.h);
    const double dt = (ys - ys_prev) / static_cast<double>(substeps);
    for (std::size_t s = 0; s < substeps; ++s) {
      const double k1 = rhs(u);
      const double k2 = rhs(u + 0.5 * dt * k1);
      const double k3 = rhs(u + 0.5 * dt * k2);
      const double k4 = rhs(u + dt * k3);
      u += dt * (k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0;
    }
    out.u[i] = u;
    ys_prev = ys;
  }
  return out;
}

// The column model as an initial-value problem from the surface, solved by shooting on the
// surface velocity U. In sigma = sqrt(1 - y/h) (sigma = 0 at the surface, 1 at the base),
// with P = p/rho:
//   dP/dsigma = 2 h sigma phi w,   w = g_eff cos zeta + 2 s omega u,   P(0) = 0,
//   du/dsigma = -(I/d) 2 h sigma sqrt(P),                              u(0) = U,
// and U is the root of F(U) = u(sigma = 1) (no slip at the base). P ~ sigma^2 near the
// surface, so sqrt(P) and both right-hand sides are smooth in sigma, whereas in y du/dy
// ~ sqrt(h - y) is not. Still, d sqrt(P)/dP ~ 1/sigma near the surface costs RK4 one order:
// it converges at 3rd order (relative error 2e-12 at the default 2049 nodes for the study's
// flows, 1.5e-11 at 1025; checked against an independent fixed-point quadrature solution).
// The first step uses the series solution instead, whose RK4 midpoint stages would see
// P = 0. For s = +1 more U means more pressure
// and more shear: F(0) < 0 < F(large U). For s = -1 F is increasing; a layer whose
// Coriolis lift exceeds its weight (w < 0) is given no pressure gain (w taken as 0), which
// caps U at g_eff cos zeta / (2 omega), the lift-off speed.
// Derivatives with respect to U and I ride along as variational equations: d/dU gives
// Newton's step on F, and du/dI at fixed flow = du/dI|_U + du/dU|_I dU/dI with
// dU/dI = -F_I / F_U.
namespace {

struct ColumnState {
  double u, P;    // velocity, pressure / rho
  double uU, PU;  // d/dU at fixed I
  double uI, PI;  // d/dI at fixed U
};

struct ColumnRhs {
  double I, h, d, phi, g_normal, a;
  ColumnState operator()(double sig, const ColumnState& s) const {
    const double w = g_normal + a * s.u;
    const bool loaded = w > 0.0;
    const double root = std::sqrt(std::max(s.P, 0.0));
    const double k = 2.0 * h * sig / d;  // (1/d) 2 h sigma
    // d sqrt(P) = dP / (2 sqrt(P)); P ~ sigma^2 and dP ~ sigma^2, so the ratio ~ sigma -> 0.
    const double dsqrt_U = root > 0.0 ? s.PU / (2.0 * root) : 0.0;
    const double dsqrt_I = root > 0.0 ? s.PI / (2.0 * root) : 0.0;
    const double load = 2.0 * h * sig * phi;
    ColumnState r;
    r.u = -I * k * root;
    r.P = loaded ? load * w : 0.0;
    r.uU = -I * k * dsqrt_U;
    r.PU = loaded ? load * a * s.uU : 0.0;
    r.uI = -k * root - I * k * dsqrt_I;
    r.PI = loaded ? load * a * s.uI : 0.0;
    return r;
  }
};

// The state just below the surface from the series solution: with w0 = w(U), c0 = h phi w0,
// r0 = sqrt(c0), k = (I/d) 2h,
//   u = U - k r0 sigma^3/3 + h phi a k^2 sigma^6/90 + O(sigma^9),
//   P = c0 sigma^2 - (2/15) h phi a k r0 sigma^5 + O(sigma^8).
// (RK4 would start with P = 0 at its first midpoint stages, where sqrt(P) ~ sigma is not.)
ColumnState surface_series(const ColumnRhs& rhs, double U, double sig) {
  const double w0 = rhs.g_normal + rhs.a * U;
  if (!(w0 > 0.0)) return {U, 0.0, 1.0, 0.0, 0.0, 0.0};  // lifted off: no load, no shear
  const double hp = rhs.h * rhs.phi;
  const double r0 = std::sqrt(hp * w0);
  const double k1 = 2.0 * rhs.h / rhs.d;  // dk/dI
  const double k = rhs.I * k1;
  const double s2 = sig * sig, s3 = s2 * sig, s5 = s3 * s2, s6 = s3 * s3;
  const double dr0_dU = hp * rhs.a / (2.0 * r0);
  ColumnState s;
  s.u = U - k * r0 * s3 / 3.0 + hp * rhs.a * k * k * s6 / 90.0;
  s.P = hp * w0 * s2 - (2.0 / 15.0) * hp * rhs.a * k * r0 * s5;
  s.uU = 1.0 - k * dr0_dU * s3 / 3.0;
  s.PU = hp * rhs.a * s2 - (2.0 / 15.0) * hp * rhs.a * k * dr0_dU * s5;
  s.uI = -k1 * r0 * s3 / 3.0 + hp * rhs.a * 2.0 * k * k1 * s6 / 90.0;
  s.PI = -(2.0 / 15.0) * hp * rhs.a * k1 * r0 * s5;
  return s;
}

ColumnState axpy(const ColumnState& x, double t, const ColumnState& k) {
  return {x.u + t * k.u, x.P + t * k.P, x.uU + t * k.uU, x.PU + t * k.PU, x.uI + t * k.uI,
          x.PI + t * k.PI};
}

// From the surface to the base in `steps` equal steps (the series, then RK4); calls
// store(j, state) at each node sigma_j = j / steps. Returns the state at the base.
template <class Store>
ColumnState integrate_column(const ColumnRhs& rhs, double U, std::size_t steps, Store&& store) {
  const double ds = 1.0 / static_cast<double>(steps);
  store(0, ColumnState{U, 0.0, 1.0, 0.0, 0.0, 0.0});
  ColumnState s = surface_series(rhs, U, ds);
  store(1, s);
  for (std::size_t j = 1; j < steps; ++j) {
    const double sig = static_cast<double>(j) * ds;
    const ColumnState k1 = rhs(sig, s);
    const ColumnState k2 = rhs(sig + 0.5 * ds, axpy(s, 0.5 * ds, k1));
    const ColumnState k3 = rhs(sig + 0.5 * ds, axpy(s, 0.5 * ds, k2));
    const ColumnState k4 = rhs(sig + ds, axpy(s, ds, k3));
    s.u += ds * (k1.u + 2.0 * k2.u + 2.0 * k3.u + k4.u) / 6.0;
    s.P += ds * (k1.P + 2.0 * k2.P + 2.0 * k3.P + k4.P) / 6.0;
    s.uU += ds * (k1.uU + 2.0 * k2.uU + 2.0 * k3.uU + k4.uU) / 6.0;
    s.PU += ds * (k1.PU + 2.0 * k2.PU + 2.0 * k3.PU + k4.PU) / 6.0;
    s.uI += ds * (k1.uI + 2.0 * k2.uI + 2.0 * k3.uI + k4.uI) / 6.0;
    s.PI += ds * (k1.PI + 2.0 * k2.PI + 2.0 * k3.PI + k4.PI) / 6.0;
    store(j + 1, s);
  }
  return s;
}

}  // namespace

ColumnSolution::ColumnSolution(double I, const FlowParams& p, std::size_t nodes) : I_(I), p_(p) {
  if (nodes < 8) throw std::invalid_argument("ColumnSolution: needs at least 8 nodes");
  if (!(p.h > 0.0) || !(p.d > 0.0)) throw std::invalid_argument("ColumnSolution: needs h > 0, d > 0");
  if (!(I >= 0.0)) throw std::invalid_argument("ColumnSolution: needs I >= 0");
  const std::size_t steps = nodes - 1;
  const ColumnRhs rhs{I, p.h, p.d, p.phi, p.g_eff * std::cos(p.slope), 2.0 * sense_of(p) * p.omega};
  auto no_store = [](std::size_t, const ColumnState&) {};
  auto shoot = [&](double U) { return integrate_column(rhs, U, steps, no_store); };

  // Bracket the root of F(U) = u(base) between lo (F <= 0) and hi (F >= 0).
  const double u_bagnold = surface_velocity_bagnold(I, p);
  double lo = 0.0, hi = u_bagnold;
  while (shoot(hi).u < 0.0) {
    lo = hi;
    hi *= 2.0;
    if (!std::isfinite(hi) || hi > 1e12 * u_bagnold)
      throw std::runtime_error("column model: no surface velocity satisfies no slip at the base");
  }
  // Newton on F from the Bagnold guess, kept inside the bracket (bisection otherwise).
  double U = std::clamp(u_bagnold, lo, hi);
  constexpr double tol = 1e-13;
  constexpr int max_iter = 200;
  bool converged = u_bagnold == 0.0;  // I = 0 (or no gravity): the bed is at rest
  for (int it = 1; it <= max_iter && !converged; ++it) {
    iterations_ = it;
    const ColumnState base = shoot(U);
    if (base.u < 0.0) lo = U; else hi = U;
    double next = 0.5 * (lo + hi);
    if (base.uU > 0.0) {
      const double newton = U - base.u / base.uU;
      if (std::abs(newton - U) <= tol * std::abs(U)) {
        U = newton;
        converged = true;
        break;
      }
      if (newton > lo && newton < hi) next = newton;
    }
    converged = std::abs(next - U) <= tol * std::abs(next) || hi - lo <= tol * hi;
    U = next;
  }
  if (!converged) throw std::runtime_error("column model: shooting did not converge");

  // Final pass storing the profile and du/dI = du/dI|_U + du/dU|_I dU/dI.
  std::vector<ColumnState> states(nodes);
  const ColumnState base =
      integrate_column(rhs, U, steps, [&](std::size_t j, const ColumnState& s) { states[j] = s; });
  // F jumps at the lift-off speed: the bracket can close on it without a root (a dilating
  // flow whose surface Coriolis lift exceeds its weight has no steady column solution).
  if (std::abs(base.u) > 1e-9 * std::abs(U))
    throw std::runtime_error(
        "column model: no steady solution (dilating Coriolis lift exceeds the weight near the surface)");
  const double dU_dI = base.uU != 0.0 ? -base.uI / base.uU : 0.0;
  u_.resize(nodes);
  dI_.resize(nodes);
  for (std::size_t j = 0; j < nodes; ++j) {
    u_[j] = states[j].u - (j == steps ? base.u : 0.0);  // exact no slip at the base node
    dI_[j] = states[j].uI + states[j].uU * dU_dI;
  }
  if (u_bagnold == 0.0)
    for (std::size_t j = 0; j < nodes; ++j) {  // I = 0: the first-order response is Bagnold's
      const double sig = static_cast<double>(j) / static_cast<double>(steps);
      u_[j] = 0.0;
      dI_[j] = surface_velocity_bagnold(1.0, p) * (1.0 - sig * sig * sig);
    }
}

double ColumnSolution::interpolate(const std::vector<double>& f, double y) const {
  const std::size_t n = f.size();
  const double s = std::sqrt(1.0 - std::clamp(y / p_.h, 0.0, 1.0));
  const double t = s * static_cast<double>(n - 1);
  const auto j = static_cast<std::size_t>(
      std::clamp(std::floor(t), 1.0, static_cast<double>(n - 3)));
  const double x = t - static_cast<double>(j);  // local coordinate, nodes at -1, 0, 1, 2
  const double l0 = -x * (x - 1.0) * (x - 2.0) / 6.0;
  const double l1 = (x + 1.0) * (x - 1.0) * (x - 2.0) / 2.0;
  const double l2 = -(x + 1.0) * x * (x - 2.0) / 2.0;
  const double l3 = (x + 1.0) * x * (x - 1.0) / 6.0;
  return l0 * f[j - 1] + l1 * f[j] + l2 * f[j + 1] + l3 * f[j + 2];
}

double ColumnSolution::velocity(double y) const { return interpolate(u_, y); }

double ColumnSolution::du_dI(double y) const { return interpolate(dI_, y); }

double coriolis_velocity(CoriolisModel model, double y, double I, const FlowParams& p) {
  if (model != CoriolisModel::column) return coriolis_velocity_closed(model, y, I, p);
  thread_local std::optional<ColumnSolution> cache;
  if (!cache || cache->I() != I || !same_params(cache->params(), p)) cache.emplace(I, p);
  return cache->velocity(y);
}

double delta_u_coriolis(CoriolisModel model, double I, const FlowParams& p) {
  if (model == CoriolisModel::column)
    return ColumnSolution(I, p).velocity(p.h) - surface_velocity_bagnold(I, p);
  return correction_sign(model, p) * (2.0 / 9.0) * (I * I * p.phi * p.h / p.d) *
         coriolis_velocity_scale(p);
}

FitResult fit_bagnold(const std::vector<double>& y, const std::vector<double>& u,
                      const FlowParams& p) {
  const FitData data = select_points(y, u, p);
  const std::size_t n = data.y.size();
  std::vector<double> jac(n);  // du/dI, the Bagnold shape
  double jj = 0.0, ju = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    jac[i] = bagnold_velocity(data.y[i], 1.0, p);
    jj += jac[i] * jac[i];
    ju += jac[i] * data.u[i];
  }
  if (!(jj > 0.0)) throw std::invalid_argument("fit_bagnold: the model vanishes at every point");
  const double I = ju / jj;
  std::vector<double> model_u(n);
  for (std::size_t i = 0; i < n; ++i) model_u[i] = I * jac[i];
  return finish_fit(I, data, model_u, jac, "bagnold");
}

FitResult fit_coriolis(CoriolisModel model, const std::vector<double>& y,
                       const std::vector<double>& u, const FlowParams& p) {
  const FitData data = select_points(y, u, p);
  const std::size_t n = data.y.size();
  sense_of(p);

  // Model values and du/dI at the data for a given I.
  std::vector<double> lin(n), quad(n);  // closed forms: u = lin I + quad I^2
  if (model != CoriolisModel::column) {
    const double c = correction_sign(model, p);
    const double quad_scale = c * (2.0 / 9.0) * (p.phi * p.h / p.d) * coriolis_velocity_scale(p);
    for (std::size_t i = 0; i < n; ++i) {
      const double ys = y_star(data.y[i], p.h);
      lin[i] = surface_velocity_bagnold(1.0, p) * ys;
      quad[i] = quad_scale * ys * ys;
    }
  }
  auto evaluate = [&](double I, std::vector<double>& mu, std::vector<double>& jac) {
    mu.resize(n);
    jac.resize(n);
    if (model == CoriolisModel::column) {
      const ColumnSolution sol(I, p);
      for (std::size_t i = 0; i < n; ++i) {
        mu[i] = sol.velocity(data.y[i]);
        jac[i] = sol.du_dI(data.y[i]);
      }
    } else {
      for (std::size_t i = 0; i < n; ++i) {
        mu[i] = (lin[i] + quad[i] * I) * I;
        jac[i] = lin[i] + 2.0 * quad[i] * I;
      }
    }
    double ss = 0.0;
    for (std::size_t i = 0; i < n; ++i) ss += (data.u[i] - mu[i]) * (data.u[i] - mu[i]);
    return ss;
  };
  auto try_evaluate = [&](double I, std::vector<double>& mu, std::vector<double>& jac) {
    try {
      return evaluate(I, mu, jac);
    } catch (const std::exception&) {
      return std::numeric_limits<double>::infinity();  // out of the model's range: step back
    }
  };

  double I = fit_bagnold(y, u, p).I;
  std::vector<double> mu, jac, mu_new, jac_new;
  double ss = evaluate(I, mu, jac);
  constexpr double tol = 1e-10;
  constexpr int max_iter = 200;
  bool converged = false;
  for (int it = 0; it < max_iter && !converged; ++it) {
    double jj = 0.0, jr = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      jj += jac[i] * jac[i];
      jr += jac[i] * (data.u[i] - mu[i]);
    }
    if (!(jj > 0.0)) throw std::runtime_error("fit_coriolis: the model does not depend on I");
    double step = jr / jj;  // Gauss-Newton
    // Step halving keeps the residual sum from growing; at the minimum to rounding, a
    // vanishing step that cannot decrease it means convergence as well.
    bool accepted = false;
    for (int k = 0; k < 80 && !accepted; ++k) {
      const double ss_new = try_evaluate(I + step, mu_new, jac_new);
      if (ss_new <= ss) {
        accepted = true;
        I += step;
        ss = ss_new;
        std::swap(mu, mu_new);
        std::swap(jac, jac_new);
      } else {
        step *= 0.5;
      }
    }
    if (!accepted || std::abs(step) <= tol * std::abs(I) || step == 0.0) converged = true;
  }
  if (!converged) throw std::runtime_error("fit_coriolis: Gauss-Newton did not converge");
  return finish_fit(I, data, mu, jac, std::string(to_string(model)));
}

}  // namespace centridem::theory
