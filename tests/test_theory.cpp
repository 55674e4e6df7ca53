// Tests of the mu(I) theory (PHYSICS.md section 6) and the curvature figures (section 8).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "centridem/theory/curvature.hpp"
#include "centridem/theory/mu_i.hpp"

using namespace centridem;
using namespace centridem::theory;

namespace {

constexpr double deg = std::numbers::pi / 180.0;

// Numbers chosen so that the formulas can be evaluated by hand:
// g_eff = 10, h = 0.1, phi = 0.5, zeta = 60 deg (cos = 1/2), d = 0.01, omega = 2.
//   u*   = sqrt(10 * 0.1 * 0.5 * 0.5) = sqrt(0.25) = 0.5 m/s
//   u_co = omega h^2 / d = 2 * 0.01 / 0.01 = 2 m/s
// With I = 0.3: u(h) = (2/3)(0.3 * 0.1/0.01)(0.5) = (2/3)(3)(0.5) = 1 m/s, and the Coriolis
// correction factor (1/3) I phi u_co/u* = (1/3)(0.3)(0.5)(4) = 0.2.
FlowParams hand_params() {
  FlowParams p;
  p.h = 0.1;
  p.d = 0.01;
  p.phi = 0.5;
  p.slope = 60.0 * deg;
  p.g_eff = 10.0;
  p.omega = 2.0;
  return p;
}

// The study's chute: h = 37 d, d = 1e-4 m, phi = 0.57, N = 10, zeta = 24 deg, R = ratio h,
// omega = sqrt(N g / R) so that omega^2 R = N g.
FlowParams study_params(double r_over_h, int sense = +1) {
  FlowParams p;
  p.d = 1e-4;
  p.h = 37.0 * p.d;
  p.phi = 0.57;
  p.slope = 24.0 * deg;
  p.g_eff = 10.0 * standard_gravity;
  p.omega = std::sqrt(p.g_eff / (r_over_h * p.h));
  p.sense = sense;
  return p;
}

// Largest |a - b| over a profile, relative to the largest |b| (the surface velocity).
double max_rel_diff(const std::vector<double>& a, const std::vector<double>& b) {
  double diff = 0.0, scale = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    diff = std::max(diff, std::abs(a[i] - b[i]));
    scale = std::max(scale, std::abs(b[i]));
  }
  return diff / scale;
}

std::vector<double> linspace(double a, double b, std::size_t n) {
  std::vector<double> v(n);
  for (std::size_t i = 0; i < n; ++i)
    v[i] = a + (b - a) * static_cast<double>(i) / static_cast<double>(n - 1);
  return v;
}

}  // namespace

TEST(TheoryScales, UStarHandValues) {
  EXPECT_NEAR(u_star(hand_params()), 0.5, 1e-15);
  // Study chute: 98.1 * 3.7e-3 = 0.36297; * 0.57 = 0.2068929; * cos 24 deg (0.9135454576)
  // = 0.1890060690; sqrt = 0.4347482824 m/s.
  EXPECT_NEAR(u_star(study_params(20.0)), 0.4347482824, 1e-9);
  EXPECT_NEAR(coriolis_velocity_scale(hand_params()), 2.0, 1e-15);
  EXPECT_NEAR(coriolis_ratio(hand_params()), 4.0, 1e-14);
  EXPECT_DOUBLE_EQ(froude_number(0.3, 0.5), 0.6);
}

TEST(TheoryBagnold, HandValues) {
  const FlowParams p = hand_params();
  EXPECT_NEAR(surface_velocity_bagnold(0.3, p), 1.0, 1e-14);
  // y = 0.075 = 3h/4: y* = 1 - (1/4)^(3/2) = 1 - 1/8 = 0.875.
  EXPECT_NEAR(bagnold_velocity(0.075, 0.3, p), 0.875, 1e-14);
  // y = h/2: y* = 1 - 0.5^1.5 = 1 - 0.35355339059 = 0.64644660941.
  EXPECT_NEAR(bagnold_velocity(0.05, 0.3, p), 0.64644660941, 1e-10);
  // Clamped outside [0, h].
  EXPECT_NEAR(bagnold_velocity(0.2, 0.3, p), 1.0, 1e-14);
  EXPECT_EQ(bagnold_velocity(-0.01, 0.3, p), 0.0);
  // Mean over the depth: (2/5)(I h/d) u* = 0.4 * 3 * 0.5 = 0.6.
  EXPECT_NEAR(mean_velocity_bagnold(0.3, p), 0.6, 1e-14);
  // Study chute, I = 0.1: (2/3)(0.1 * 37)(0.4347482824) = 1.0723790965 m/s.
  EXPECT_NEAR(surface_velocity_bagnold(0.1, study_params(20.0)), 1.0723790965, 1e-9);
}

TEST(TheoryBagnold, MeanVelocityIsDepthAverage) {
  const FlowParams p = study_params(20.0);
  // Midpoint rule with many points (du/dy is singular at y = h, so no higher-order rule).
  const std::size_t n = 200001;
  double sum = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double y = p.h * (static_cast<double>(i) + 0.5) / static_cast<double>(n);
    sum += bagnold_velocity(y, 0.1, p);
  }
  EXPECT_NEAR(sum / static_cast<double>(n), mean_velocity_bagnold(0.1, p), 1e-9);
}

TEST(TheoryModels, NamesRoundTrip) {
  for (CoriolisModel m : all_coriolis_models) EXPECT_EQ(parse_coriolis_model(to_string(m)), m);
  EXPECT_EQ(to_string(CoriolisModel::local), "local");
  EXPECT_EQ(to_string(CoriolisModel::article), "article");
  EXPECT_EQ(to_string(CoriolisModel::column), "column");
  EXPECT_THROW(parse_coriolis_model("Local"), std::invalid_argument);
  EXPECT_THROW(coriolis_velocity_closed(CoriolisModel::column, 0.05, 0.3, hand_params()),
               std::invalid_argument);
  FlowParams bad = hand_params();
  bad.sense = 0;
  EXPECT_THROW(coriolis_velocity_closed(CoriolisModel::local, 0.05, 0.3, bad), std::invalid_argument);
}

TEST(TheoryClosedForms, HandValues) {
  const FlowParams p = hand_params();
  // Surface: local 1 * (1 + 0.2) = 1.2, article 1 * (1 - 0.2) = 0.8.
  EXPECT_NEAR(coriolis_velocity_closed(CoriolisModel::local, p.h, 0.3, p), 1.2, 1e-14);
  EXPECT_NEAR(coriolis_velocity_closed(CoriolisModel::article, p.h, 0.3, p), 0.8, 1e-14);
  // y = 3h/4 (y* = 0.875): local 0.875 (1 + 0.2 * 0.875) = 1.028125, article 0.721875.
  EXPECT_NEAR(coriolis_velocity_closed(CoriolisModel::local, 0.075, 0.3, p), 1.028125, 1e-14);
  EXPECT_NEAR(coriolis_velocity_closed(CoriolisModel::article, 0.075, 0.3, p), 0.721875, 1e-14);
  // Dilating sense swaps the two.
  FlowParams q = p;
  q.sense = -1;
  EXPECT_NEAR(coriolis_velocity_closed(CoriolisModel::local, 0.075, 0.3, q), 0.721875, 1e-14);
  EXPECT_NEAR(coriolis_velocity_closed(CoriolisModel::article, 0.075, 0.3, q), 1.028125, 1e-14);
  // Delta u = (2/9)(I^2 phi h/d) u_co = (2/9)(0.09 * 0.5 * 10)(2) = 0.2.
  EXPECT_NEAR(delta_u_coriolis(CoriolisModel::local, 0.3, p), 0.2, 1e-14);
  EXPECT_NEAR(delta_u_coriolis(CoriolisModel::article, 0.3, p), -0.2, 1e-14);
  EXPECT_NEAR(delta_u_coriolis(CoriolisModel::local, 0.3, q), -0.2, 1e-14);
}

TEST(TheoryClosedForms, ArticleIsLocalWithFlippedCorrection) {
  for (double r : {20.0, 100.0, 1000.0}) {
    const FlowParams p = study_params(r);
    for (double y : linspace(0.0, p.h, 11)) {
      const double bag = bagnold_velocity(y, 0.1, p);
      const double loc = coriolis_velocity_closed(CoriolisModel::local, y, 0.1, p);
      const double art = coriolis_velocity_closed(CoriolisModel::article, y, 0.1, p);
      EXPECT_NEAR(art - bag, -(loc - bag), 1e-14) << "R/h " << r << " y " << y;
    }
    EXPECT_GT(delta_u_coriolis(CoriolisModel::local, 0.1, p), 0.0);
  }
}

TEST(TheoryClosedForms, DeltaUMatchesSurfaceDifference) {
  for (double r : {20.0, 100.0, 1000.0}) {
    for (int s : {+1, -1}) {
      const FlowParams p = study_params(r, s);
      const double bag = surface_velocity_bagnold(0.1, p);
      for (CoriolisModel m : {CoriolisModel::local, CoriolisModel::article}) {
        EXPECT_NEAR(delta_u_coriolis(m, 0.1, p), coriolis_velocity_closed(m, p.h, 0.1, p) - bag,
                    1e-13)
            << to_string(m) << " R/h " << r << " s " << s;
      }
    }
  }
  // R/h = 20, I = 0.1: u_co = omega h^2/d with omega = sqrt(98.1/0.074) = 36.4097 rad/s,
  // u_co = 36.4097 * 1.369e-5 / 1e-4 = 4.98449 m/s; Delta u = (2/9)(0.01 * 0.57 * 37) * 4.98449
  // = 0.233610 m/s.
  EXPECT_NEAR(delta_u_coriolis(CoriolisModel::local, 0.1, study_params(20.0)), 0.233610, 1e-5);
}

TEST(TheoryOde, LocalMatchesClosedForm) {
  for (double r : {20.0, 100.0, 1000.0}) {
    for (int s : {+1, -1}) {
      const FlowParams p = study_params(r, s);
      const VelocityProfile ode = coriolis_profile_ode(CoriolisModel::local, 0.1, p, 75);
      ASSERT_EQ(ode.y.size(), 75u);
      EXPECT_EQ(ode.y.front(), 0.0);
      EXPECT_DOUBLE_EQ(ode.y.back(), p.h);
      std::vector<double> local(ode.y.size()), article(ode.y.size());
      for (std::size_t i = 0; i < ode.y.size(); ++i) {
        local[i] = coriolis_velocity_closed(CoriolisModel::local, ode.y[i], 0.1, p);
        article[i] = coriolis_velocity_closed(CoriolisModel::article, ode.y[i], 0.1, p);
      }
      // Required: 1e-4; the smooth RK4 in y* does much better.
      EXPECT_LT(max_rel_diff(ode.u, local), 1e-10) << "R/h " << r << " s " << s;
      // ... and the printed form is not a solution of the local equation.
      if (r <= 100.0) {
        EXPECT_GT(max_rel_diff(ode.u, article), 1e-2) << "R/h " << r;
      }
      // The article ODE (sign reversed) reproduces the printed form.
      const VelocityProfile art = coriolis_profile_ode(CoriolisModel::article, 0.1, p, 75);
      EXPECT_LT(max_rel_diff(art.u, article), 1e-10) << "R/h " << r << " s " << s;
    }
  }
}

TEST(TheoryColumn, ReducesToBagnoldWithoutRotation) {
  FlowParams p = study_params(20.0);
  p.omega = 0.0;
  const ColumnSolution sol(0.1, p);
  EXPECT_LE(sol.iterations(), 2);
  for (double y : linspace(0.0, p.h, 37)) {
    EXPECT_NEAR(sol.velocity(y), bagnold_velocity(y, 0.1, p), 1e-8 * surface_velocity_bagnold(0.1, p));
    EXPECT_NEAR(sol.du_dI(y), bagnold_velocity(y, 1.0, p), 1e-8 * surface_velocity_bagnold(1.0, p));
  }
  p.omega = 1e-9;  // omega -> 0 at fixed g_eff
  EXPECT_NEAR(coriolis_velocity(CoriolisModel::column, p.h, 0.1, p), surface_velocity_bagnold(0.1, p),
              1e-8 * surface_velocity_bagnold(0.1, p));
  EXPECT_NEAR(delta_u_coriolis(CoriolisModel::column, 0.1, p), 0.0, 1e-8);
}

TEST(TheoryColumn, SmallRotationIsEightFifthsOfLocal) {
  // First order in omega the column's pressure carries the mean of u above y, (2/5) sigma^3
  // below the surface value in sigma = sqrt(1 - y/h) units, which gives
  //   Delta u_column = (4/5) omega B^2 / (g_eff cos zeta), B = u_Bagnold(h),
  // against (1/2) omega B^2 / (g_eff cos zeta) for local: a ratio of 8/5.
  FlowParams p = study_params(20.0);
  p.omega = 1e-4;  // correction ~ 1e-6 of u(h)
  const double ratio = delta_u_coriolis(CoriolisModel::column, 0.1, p) /
                       delta_u_coriolis(CoriolisModel::local, 0.1, p);
  EXPECT_NEAR(ratio, 1.6, 1e-4);
}

TEST(TheoryColumn, ConvergesAndLiesBetweenBounds) {
  for (double r : {20.0, 100.0, 1000.0}) {
    const FlowParams p = study_params(r);
    const ColumnSolution sol(0.1, p);
    EXPECT_GE(sol.iterations(), 2);
    EXPECT_LT(sol.iterations(), 20);
    EXPECT_EQ(sol.velocity(0.0), 0.0);
    // Grid converged: a 4x finer grid changes nothing visible.
    const ColumnSolution fine(0.1, p, 4097);
    for (double y : linspace(0.0, p.h, 23))
      EXPECT_NEAR(sol.velocity(y), fine.velocity(y), 1e-10 * fine.velocity(p.h)) << "R/h " << r;
    // The column above y moves faster than y itself, so its pressure exceeds the local
    // model's; it is at most the pressure of a column moving everywhere at u(h), which
    // is a Bagnold flow under g' = g_eff cos zeta + 2 omega u(h).
    const double u_col = sol.velocity(p.h);
    const double u_loc = coriolis_velocity_closed(CoriolisModel::local, p.h, 0.1, p);
    const double g_upper = p.g_eff * std::cos(p.slope) + 2.0 * p.omega * u_col;
    const double u_upper = (2.0 / 3.0) * (0.1 / p.d) * std::pow(p.h, 1.5) * std::sqrt(p.phi * g_upper);
    EXPECT_GT(u_col, u_loc) << "R/h " << r;
    EXPECT_LT(u_col, u_upper) << "R/h " << r;
    // Through the sampled profile and the cached point-wise path alike.
    const VelocityProfile prof = coriolis_profile_ode(CoriolisModel::column, 0.1, p, 38);
    for (std::size_t i = 0; i < prof.y.size(); ++i)
      EXPECT_DOUBLE_EQ(prof.u[i], coriolis_velocity(CoriolisModel::column, prof.y[i], 0.1, p));
  }
  // Dilating sense: slower than Bagnold.
  EXPECT_LT(delta_u_coriolis(CoriolisModel::column, 0.1, study_params(20.0, -1)), 0.0);
}

TEST(TheoryColumn, SatisfiesItsIntegralEquation) {
  // Independent check by nested trapezoid quadrature of the definition,
  //   p(y)/rho = phi int_y^h (g_eff cos zeta + 2 s omega u) dy',  u(y) = int_0^y (I/d) sqrt(p/rho),
  // with y = h (1 - sigma^2) (dy = -2 h sigma dsigma) so that both integrands are smooth.
  for (int s : {+1, -1}) {
    const FlowParams p = study_params(20.0, s);
    const double I = 0.1;
    const ColumnSolution sol(I, p);
    const std::size_t m = 20000;
    const double ds = 1.0 / static_cast<double>(m);
    auto y_of = [&](std::size_t i) {
      const double sg = static_cast<double>(i) * ds;
      return p.h * (1.0 - sg * sg);
    };
    std::vector<double> P(m + 1, 0.0);  // from the surface (i = 0) down
    auto load = [&](std::size_t i) {
      const double sg = static_cast<double>(i) * ds;
      const double w = p.g_eff * std::cos(p.slope) + 2.0 * s * p.omega * sol.velocity(y_of(i));
      return 2.0 * p.h * sg * p.phi * w;
    };
    for (std::size_t i = 1; i <= m; ++i) P[i] = P[i - 1] + 0.5 * ds * (load(i - 1) + load(i));
    std::vector<double> u(m + 1, 0.0);  // from the base (i = m) up
    auto shear = [&](std::size_t i) {
      return (I / p.d) * 2.0 * p.h * (static_cast<double>(i) * ds) * std::sqrt(P[i]);
    };
    for (std::size_t i = m; i-- > 0;) u[i] = u[i + 1] + 0.5 * ds * (shear(i) + shear(i + 1));
    for (std::size_t i = 0; i <= m; i += 1000)
      EXPECT_NEAR(sol.velocity(y_of(i)), u[i], 1e-7 * u[0]) << "s " << s << " y " << y_of(i);
  }
}

TEST(TheoryColumn, DilatingLiftOff) {
  // s = -1: a layer faster than g_eff cos zeta / (2 omega) would weigh nothing.
  const FlowParams p = study_params(100.0, -1);
  const double lift_off = p.g_eff * std::cos(p.slope) / (2.0 * p.omega);
  const double u_h = ColumnSolution(1.0, p).velocity(p.h);
  EXPECT_LE(u_h, lift_off);
  EXPECT_GT(u_h, 0.99 * lift_off);
  // Stronger still, no steady column exists.
  EXPECT_THROW(ColumnSolution(0.6, study_params(20.0, -1)), std::runtime_error);
  EXPECT_THROW(ColumnSolution(-0.1, p), std::invalid_argument);
}

TEST(TheoryColumn, SensitivityMatchesFiniteDifference) {
  const FlowParams p = study_params(20.0);
  const double I = 0.1, dI = 1e-5;
  const ColumnSolution sol(I, p), up(I + dI, p), down(I - dI, p);
  for (double y : linspace(0.0, p.h, 9)) {
    const double fd = (up.velocity(y) - down.velocity(y)) / (2.0 * dI);
    EXPECT_NEAR(sol.du_dI(y), fd, 1e-6 * std::abs(up.du_dI(p.h)));
  }
}

TEST(TheoryFit, BagnoldRecoversI) {
  const FlowParams p = study_params(20.0);
  std::vector<double> y = linspace(0.0, p.h, 40), u;
  for (double yi : y) u.push_back(bagnold_velocity(yi, 0.123, p));
  // Points outside [0, h] must be ignored.
  y.push_back(1.5 * p.h);
  u.push_back(-100.0);
  y.push_back(-0.2 * p.h);
  u.push_back(100.0);
  const FitResult f = fit_bagnold(y, u, p);
  EXPECT_NEAR(f.I, 0.123, 1e-6 * 0.123);
  EXPECT_NEAR(f.r2, 1.0, 1e-12);
  EXPECT_LT(f.I_error, 1e-10);
  EXPECT_EQ(f.model, "bagnold");
}

TEST(TheoryFit, BagnoldWithNoise) {
  const FlowParams p = study_params(20.0);
  const double I = 0.123;
  const std::vector<double> y = linspace(0.0, p.h, 60);
  std::vector<double> u;
  const double amp = 0.02 * surface_velocity_bagnold(I, p);
  for (std::size_t i = 0; i < y.size(); ++i)
    u.push_back(bagnold_velocity(y[i], I, p) + amp * std::sin(2.39996 * static_cast<double>(i) + 0.7));
  const FitResult f = fit_bagnold(y, u, p);
  EXPECT_GT(f.I_error, 0.0);
  EXPECT_LT(std::abs(f.I - I), 4.0 * f.I_error);
  EXPECT_LT(f.r2, 1.0);
  EXPECT_GT(f.r2, 0.99);
  // The standard error is what least squares says: sigma^2 / sum f_i^2, f_i = u_B(y_i; I=1).
  double ss = 0.0, ff = 0.0;
  for (std::size_t i = 0; i < y.size(); ++i) {
    const double fi = bagnold_velocity(y[i], 1.0, p);
    ss += (u[i] - f.I * fi) * (u[i] - f.I * fi);
    ff += fi * fi;
  }
  EXPECT_NEAR(f.I_error, std::sqrt(ss / 59.0 / ff), 1e-12 * f.I_error);
}

TEST(TheoryFit, CoriolisRecoversI) {
  for (double r : {20.0, 100.0}) {
    for (CoriolisModel m : all_coriolis_models) {
      const FlowParams p = study_params(r);
      const double I = 0.137;
      const std::vector<double> y = linspace(0.0, p.h, 48);
      std::vector<double> u;
      for (double yi : y) u.push_back(coriolis_velocity(m, yi, I, p));
      const FitResult f = fit_coriolis(m, y, u, p);
      EXPECT_NEAR(f.I, I, 1e-6 * I) << to_string(m) << " R/h " << r;
      EXPECT_NEAR(f.r2, 1.0, 1e-10) << to_string(m);
      EXPECT_EQ(f.model, to_string(m));
      // The Bagnold fit to the same data is biased the way the correction goes.
      const double bag = fit_bagnold(y, u, p).I;
      if (m == CoriolisModel::article) {
        EXPECT_LT(bag, I) << "R/h " << r;
      } else {
        EXPECT_GT(bag, I) << to_string(m) << " R/h " << r;
      }
    }
  }
}

TEST(TheoryFit, CoriolisWithNoiseAndDilatingSense) {
  const FlowParams p = study_params(50.0, -1);
  const double I = 0.09;
  const std::vector<double> y = linspace(0.0, p.h, 60);
  for (CoriolisModel m : all_coriolis_models) {
    std::vector<double> u;
    const double amp = 0.01 * coriolis_velocity(m, p.h, I, p);
    for (std::size_t i = 0; i < y.size(); ++i)
      u.push_back(coriolis_velocity(m, y[i], I, p) + amp * std::sin(2.39996 * static_cast<double>(i)));
    const FitResult f = fit_coriolis(m, y, u, p);
    EXPECT_GT(f.I_error, 0.0) << to_string(m);
    EXPECT_LT(std::abs(f.I - I), 4.0 * f.I_error) << to_string(m);
    EXPECT_LT(f.r2, 1.0);
    EXPECT_GT(f.r2, 0.99);
  }
}

TEST(TheoryFit, RejectsBadInput) {
  const FlowParams p = hand_params();
  EXPECT_THROW(fit_bagnold({0.01, 0.02}, {0.1}, p), std::invalid_argument);
  EXPECT_THROW(fit_bagnold({-1.0, 0.0, 2.0}, {0.0, 0.0, 0.0}, p), std::invalid_argument);
  EXPECT_THROW(fit_coriolis(CoriolisModel::local, {}, {}, p), std::invalid_argument);
}

TEST(TheoryCurvature, EndDeviationOfStudyBox) {
  const double d = 1e-4, h = 37.0 * d, L = 20.0 * d, slope = 24.0 * deg;
  // atan(L cos zeta / (2R + L sin zeta)): R/h = 20 -> 0.7034 deg, R/h = 50 -> 0.2823 deg.
  EXPECT_NEAR(acf_end_deviation_angle(20.0 * h, L, slope) / deg, 0.70, 0.01);
  EXPECT_NEAR(acf_end_deviation_angle(50.0 * h, L, slope) / deg, 0.28, 0.01);
  for (double r : {20.0, 50.0, 1000.0}) {
    const double R = r * h;
    EXPECT_NEAR(acf_deviation_angle({0.5 * L, 0.0, 0.0}, R, slope), acf_end_deviation_angle(R, L, slope),
                1e-12);
    // The up-slope end, atan(L cos zeta / (2R - L sin zeta)).
    EXPECT_NEAR(acf_deviation_angle({-0.5 * L, 0.0, 0.0}, R, slope),
                std::atan(L * std::cos(slope) / (2.0 * R - L * std::sin(slope))), 1e-12);
    // z does not matter; C itself does not deviate.
    EXPECT_NEAR(acf_deviation_angle({0.5 * L, 0.0, 3.0 * d}, R, slope), acf_end_deviation_angle(R, L, slope),
                1e-12);
    EXPECT_EQ(acf_deviation_angle({0.0, 0.0, 0.0}, R, slope), 0.0);
  }
}

TEST(TheoryCurvature, MagnitudeChanges) {
  const double d = 1e-4, h = 37.0 * d, L = 20.0 * d, slope = 24.0 * deg, R = 20.0 * h;
  EXPECT_NEAR(acf_relative_magnitude({0.0, 0.0, 0.0}, R, slope), 1.0, 1e-15);
  // Surface above C: distance^2 = R^2 sin^2 + (R cos - h)^2 = R^2 - 2 R h cos + h^2, i.e.
  // with R = 20 h: sqrt(1 - 0.1 cos 24 + 0.0025) = sqrt(0.91110455) = 0.95451796...
  const double top = std::sqrt(1.0 - 0.1 * std::cos(slope) + 0.0025);
  EXPECT_NEAR(acf_relative_magnitude({0.0, h, 0.0}, R, slope), top, 1e-14);
  EXPECT_NEAR(acf_change_over_depth(R, h, slope), 1.0 - top, 1e-14);
  // Along the base: distance^2 = (x + R sin)^2 + R^2 cos^2, monotonic over C +/- L/2 here.
  const double up = std::hypot(-0.5 * L + R * std::sin(slope), R * std::cos(slope)) / R;
  const double dn = std::hypot(0.5 * L + R * std::sin(slope), R * std::cos(slope)) / R;
  EXPECT_NEAR(acf_change_along_flume(R, L, slope), dn - up, 1e-14);
  EXPECT_NEAR(acf_change_along_flume(R, L, slope), L * std::sin(slope) / R, 1e-4 * L / R);
  // On a level flume the base is tangent to the circle at C: the smallest |a_cf| is inside.
  const double level = acf_change_along_flume(R, L, 0.0);
  EXPECT_NEAR(level, std::hypot(0.5 * L, R) / R - 1.0, 1e-15);

  const CurvatureFigures f = curvature_figures(R, h, L, slope);
  EXPECT_NEAR(f.deviation_downslope_end / deg, 0.7034, 1e-4);
  EXPECT_NEAR(f.deviation_upslope_end / deg, 0.7112, 1e-4);
  EXPECT_GT(f.deviation_surface, 0.0);
  EXPECT_DOUBLE_EQ(f.change_over_depth, acf_change_over_depth(R, h, slope));
}
