#pragma once
#include "centridem/core/constants.hpp"
// Continuum mu(I) theory for a steady chute flow at constant inertial number I
// (PHYSICS.md section 6): the Bagnold profile, its three Coriolis-corrected variants and
// the least-squares fits that turn a measured u_x(y) into I. SI units throughout; y is the
// height above the top of the rough base (y - y_b), 0 <= y <= h.
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace centridem::theory {

/// What the profile formulas need to know about one flow.
struct FlowParams {
  double h = 0.0;      ///< flow height, m
  double d = 0.0;      ///< mean particle diameter, m
  double phi = 0.0;    ///< solid fraction phi* of the bulk (dimensionless)
  double slope = 0.0;  ///< slope angle zeta, rad
  double g_eff = 0.0;  ///< normal-acceleration scale: N g (uniform field) or omega^2 R, m/s^2
  double omega = 0.0;  ///< frame angular speed, rad/s (0: no Coriolis)
  int sense = +1;      ///< +1: Coriolis compresses a down-slope flow; -1: dilates it
};

/// Characteristic velocity u* = sqrt(g_eff h phi cos(zeta)), m/s: the velocity scale set by
/// the weight of the column, against which all profiles are normalised.
double u_star(const FlowParams& p);

/// Bagnold profile u(y) = (2/3)(I h/d) u* y*, y* = 1 - (1 - y/h)^(3/2), m/s. y (m) is
/// clamped to [0, h] so that callers can pass raw slab centres.
double bagnold_velocity(double y, double I, const FlowParams& p);

/// Bagnold surface velocity u(h) = (2/3)(I h/d) u*, m/s.
double surface_velocity_bagnold(double I, const FlowParams& p);

/// Depth-averaged Bagnold velocity <u> = (2/5)(I h/d) u*, m/s (the mean of y* over [0, h]
/// is 3/5), so the Bagnold Froude number is (2/5) I h/d.
double mean_velocity_bagnold(double I, const FlowParams& p);

/// Coriolis velocity scale u_co = omega h^2 / d, m/s.
double coriolis_velocity_scale(const FlowParams& p);

/// u_co / u*: the size of the Coriolis correction relative to the Bagnold velocity is
/// (1/3) I phi u_co/u* at the surface (dimensionless).
double coriolis_ratio(const FlowParams& p);

/// An I fitted with this module's u* (with phi, the reference study's Eq. 9) as it would be
/// with u* = sqrt(g_eff h cos zeta), without phi (the captions of the study's Figs. 9-10):
/// I sqrt(phi). The profiles are linear in I u*, so this is exact for the Bagnold form; for the
/// Coriolis forms it leaves out the change of their (small) correction term.
double inertial_number_with_u_star_without_phi(double I, double phi);

/// Froude number Fr = <u> / u* (dimensionless); <u> the depth-averaged velocity over [0, h].
double froude_number(double mean_velocity, double u_star);

/// The three Coriolis-corrected profile models of PHYSICS.md section 6.
enum class CoriolisModel {
  local,    ///< pressure from the local velocity; exact closed form (+ correction for s = +1)
  article,  ///< the closed form as printed in the reference study (- correction for s = +1)
  column,   ///< pressure from the weight of the column above; solved numerically
};

/// All models, in the order reports list them.
inline constexpr CoriolisModel all_coriolis_models[] = {
    CoriolisModel::local, CoriolisModel::article, CoriolisModel::column};

/// The model's name as used in files and on the command line: "local", "article", "column".
std::string_view to_string(CoriolisModel m);

/// Inverse of to_string; throws std::invalid_argument (listing the valid names) otherwise.
CoriolisModel parse_coriolis_model(std::string_view name);

/// Closed-form Coriolis profile, m/s, for `local` or `article`:
///   u = (2/3)(I h/d) u* y* (1 + c (1/3) I phi (u_co/u*) y*),
/// c = +sense for local, -sense for article. y is clamped to [0, h]. Throws
/// std::invalid_argument for `column` (no closed form; use coriolis_velocity). With a negative
/// correction (article at s = +1, local at s = -1) the form describes the local equation
/// only while its pressure stays positive, i.e. (1/3) I phi (u_co/u*) <= 1/2; beyond, the
/// form lets u fall with height, whereas the equation's solution stops at zero pressure
/// (u = g_eff cos zeta / (2 omega)), as coriolis_profile_ode gives.
double coriolis_velocity_closed(CoriolisModel model, double y, double I, const FlowParams& p);

/// A velocity profile sampled at heights y (m), velocities u (m/s).
struct VelocityProfile {
  std::vector<double> y;
  std::vector<double> u;
};

/// Numerical solution of a model's governing equation at n >= 2 heights evenly spaced over
/// [0, h] — an independent check on the closed forms and the only route for `column`.
///  local:   du/dy = (I/d) sqrt(phi (g_eff cos zeta + 2 s omega u)(h - y)), u(0) = 0, by RK4
///           in y*, where the equation is smooth (du/dy ~ sqrt(h - y) is not, at the top).
///  article: the same equation with the Coriolis sign reversed, the one whose exact
///           solution is the printed form.
///  column:  p/rho = phi int_y^h (g_eff cos zeta + 2 s omega u) dy', du/dy = (I/d) sqrt(p/rho),
///           u(0) = 0, see ColumnSolution.
/// A negative pressure (possible only for s = -1 with a large correction) is taken as zero.
VelocityProfile coriolis_profile_ode(CoriolisModel model, double I, const FlowParams& p,
                                     std::size_t n);

/// The `column` model solved once for given I >= 0 and flow, then evaluated at any height.
/// The pressure at y depends on u above y, so the problem is a boundary-value one (p = 0 at
/// the surface, u = 0 at the base). It is solved by shooting on the surface velocity: from
/// the surface down, (u, p) is an initial-value problem, integrated by RK4 on a grid uniform
/// in sigma = sqrt(1 - y/h), where p ~ sigma^2 and both equations are smooth (first step by
/// the series solution); Newton on the base velocity, with the variational equations for
/// its derivative, converges to 1e-13 relative in a few iterations. Grid error ~2e-12
/// relative with the default nodes (3rd order). Cubic interpolation in sigma between nodes.
/// Also carries du/dI at fixed flow (from the same variational equations), which the fits
/// use as their Jacobian.
/// For s = -1 a layer whose Coriolis lift exceeds its weight gains no pressure; if that
/// leaves no steady solution (surface faster than g_eff cos zeta / (2 omega)), the
/// constructor throws std::runtime_error.
class ColumnSolution {
 public:
  /// nodes >= 8 grid points from surface to base. Throws std::invalid_argument for I < 0
  /// or h, d <= 0, std::runtime_error if no steady solution exists.
  ColumnSolution(double I, const FlowParams& p, std::size_t nodes = 2049);

  double velocity(double y) const;  ///< u(y), m/s; y (m) clamped to [0, h]
  double du_dI(double y) const;     ///< du/dI at fixed flow, m/s; y clamped likewise
  int iterations() const { return iterations_; }  ///< Newton iterations of the shooting
  double I() const { return I_; }
  const FlowParams& params() const { return p_; }

 private:
  double interpolate(const std::vector<double>& f, double y) const;
  double I_;
  FlowParams p_;
  std::vector<double> u_;   // u at sigma_j = j / (nodes - 1): j = 0 the surface, last the base
  std::vector<double> dI_;  // du/dI at the same nodes
  int iterations_ = 0;
};

/// Model velocity at any y (m), m/s: the closed form for local/article; for column the
/// numerical solution, cached per thread for the last (I, p), so a loop over y at one I
/// solves once.
double coriolis_velocity(CoriolisModel model, double y, double I, const FlowParams& p);

/// Surface-velocity change caused by Coriolis, u(h) - u_Bagnold(h), m/s. Closed forms:
/// +sense (2/9)(I^2 phi h/d) u_co for local, -sense for article; column from its solution.
double delta_u_coriolis(CoriolisModel model, double I, const FlowParams& p);

/// Result of fitting one profile model to a measured profile.
struct FitResult {
  double I = 0.0;        ///< fitted inertial number
  double I_error = 0.0;  ///< 1-sigma standard error from the residuals (NaN if one point)
  double r2 = 0.0;       ///< 1 - SS_res/SS_tot (NaN if the data are constant)
  std::string model;     ///< "bagnold", "local", "article" or "column"
};

/// Least-squares Bagnold fit. u is linear in I, so the fit is exact linear least squares
/// through the origin. Only points with 0 <= y <= h are used; throws std::invalid_argument if
/// sizes differ or no point with y > 0 is in range. sigma^2 = SS_res/(n-1),
/// var(I) = sigma^2 / sum (du/dI)^2.
FitResult fit_bagnold(const std::vector<double>& y, const std::vector<double>& u,
                      const FlowParams& p);

/// Least-squares fit of one Coriolis model (one parameter, nonlinear): Gauss-Newton with an
/// exact Jacobian and step halving, started from the Bagnold fit, converged to 1e-10
/// relative in I. `column` solves the model once per trial I (~1 ms each). Same point
/// selection, errors and exceptions as fit_bagnold; throws std::runtime_error if it does not
/// converge or (column) the model has no solution at the starting I.
FitResult fit_coriolis(CoriolisModel model, const std::vector<double>& y,
                       const std::vector<double>& u, const FlowParams& p);

}  // namespace centridem::theory
