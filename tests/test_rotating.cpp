// Known answers of the fields and the rotating-frame integrator (PHYSICS.md section 3).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "centridem/engine/engine.hpp"
#include "helpers.hpp"

using namespace centridem;
using centridem::testing::density;
using centridem::testing::diameter;

namespace {

constexpr double omega = 10.0;  // rad/s
constexpr double r0 = 0.05;     // m

// One free particle at (r0, 0, 0) from an axis through the origin, full rotating frame.
System free_particle(const Vec3& velocity, double omega_dt) {
  System s = centridem::testing::open_system();
  s.box.lo = {-10, -10, -1};
  s.box.hi = {10, 10, 1};
  s.field.scenario = Scenario::centrifugal_coriolis;
  s.field.omega = omega;
  s.field.sense = +1;
  s.field.axis = {0, 0, 0};
  s.particles.add({r0, 0, 0}, diameter / 2, density, false);
  s.particles.set_velocity(0, velocity);
  s.dt = omega_dt / omega;
  return s;
}

double jacobi(const System& s) {
  const Vec3 x = s.particles.position(0), v = s.particles.velocity(0);
  return 0.5 * norm2(v) - 0.5 * omega * omega * (x.x * x.x + x.y * x.y);
}

}  // namespace

TEST(RotatingFrame, CounterRotatingParticleStaysOnItsCircle) {
  // At rest in the inertial frame: v = -W x x = (0, -omega r0, 0) in the rotating frame.
  System s = free_particle({0, -omega * r0, 0}, 5e-5);
  Engine engine(s, 1e-5);
  const long long steps_per_turn = std::llround(2 * std::numbers::pi / (omega * s.dt));
  double worst = 0.0;
  for (int turn = 0; turn < 10; ++turn) {
    for (long long k = 0; k < steps_per_turn; k += 100) {
      engine.run(100);
      worst = std::max(worst, std::abs(std::hypot(s.particles.x[0], s.particles.y[0]) / r0 - 1.0));
    }
  }
  EXPECT_LT(worst, 1e-6);
  EXPECT_GT(s.time * omega, 10 * 2 * std::numbers::pi - 1e-3);
}

TEST(RotatingFrame, ParticleAtRestFollowsTheInertialStraightLine) {
  // At rest in the rotating frame means moving at W x x0 = (0, omega r0, 0) inertially.
  System s = free_particle({0, 0, 0}, 1e-4);
  Engine engine(s, 1e-5);
  const long long steps = std::llround(2 * std::numbers::pi / (omega * s.dt));
  double worst = 0.0;
  for (long long k = 0; k < steps; k += 50) {
    engine.run(50);
    const double t = s.time;
    const Vec3 inertial{r0, omega * r0 * t, 0};
    // Rotating-frame coordinates turn the inertial ones by -omega t.
    const double c = std::cos(omega * t), sn = std::sin(omega * t);
    const Vec3 expected{c * inertial.x + sn * inertial.y, -sn * inertial.x + c * inertial.y, 0};
    worst = std::max(worst, norm(s.particles.position(0) - expected) / norm(expected));
  }
  EXPECT_LT(worst, 1e-6);
}

// The comparison PHYSICS.md asks to keep: Coriolis as a plain force in a velocity Verlet
// kick (evaluated with the velocity at hand) instead of the exact rotation.
static double explicit_coriolis_jacobi_drift(double omega_dt, int turns) {
  const double dt = omega_dt / omega;
  Vec3 x{r0, 0, 0}, v{0, -omega * r0, 0};
  auto accel = [](const Vec3& p, const Vec3& u) {
    return Vec3{omega * omega * p.x + 2 * omega * u.y, omega * omega * p.y - 2 * omega * u.x, 0};
  };
  auto ej = [&] { return 0.5 * norm2(v) - 0.5 * omega * omega * (x.x * x.x + x.y * x.y); };
  const double e0 = ej();
  const long long steps = std::llround(turns * 2 * std::numbers::pi / omega_dt);
  for (long long k = 0; k < steps; ++k) {
    v += 0.5 * dt * accel(x, v);
    x += dt * v;
    v += 0.5 * dt * accel(x, v);
  }
  return std::abs(ej() - e0) / (omega * omega * r0 * r0) / turns;
}

TEST(RotatingFrame, JacobiIntegralKeptWithExactRotationNotWithExplicitForce) {
  const double omega_dt = 5e-5;
  System s = free_particle({0, -omega * r0, 0}, omega_dt);
  Engine engine(s, 1e-5);
  const double e0 = jacobi(s);
  const int turns = 10;
  engine.run(std::llround(turns * 2 * std::numbers::pi / omega_dt));
  const double drift_per_turn = std::abs(jacobi(s) - e0) / (omega * omega * r0 * r0) / turns;
  EXPECT_LT(drift_per_turn, 1e-8);
  const double explicit_drift = explicit_coriolis_jacobi_drift(omega_dt, turns);
  EXPECT_GT(explicit_drift, 100 * drift_per_turn);
  RecordProperty("jacobi_drift_exact_rotation", std::to_string(drift_per_turn));
  RecordProperty("jacobi_drift_explicit_force", std::to_string(explicit_drift));
}

TEST(Fields, CentrifugalAtBaseReferenceEqualsNg) {
  const double slope = 24.0 * std::numbers::pi / 180.0;
  const Vec3 C{1e-3, 0, 5e-4};
  for (double N : {1.0, 2.0, 5.0, 10.0, 20.0, 50.0}) {
    for (double R : {0.01, 0.1, 1.0, 10.0}) {
      const Field f = rotating_field(Scenario::centrifugal_coriolis, N, R, slope, +1, C);
      const Vec3 a = f.acceleration(C);
      const Vec3 expected = N * standard_gravity * Vec3{std::sin(slope), -std::cos(slope), 0};
      EXPECT_NEAR(norm(a - expected) / norm(expected), 0.0, 1e-12) << "N=" << N << " R=" << R;
      EXPECT_NEAR(f.omega * f.omega * R, N * standard_gravity, 1e-12 * N);
    }
  }
}

TEST(Fields, CoriolisTurnsDownSlopeMotionIntoTheBedForPositiveSense) {
  Field f = rotating_field(Scenario::centrifugal_coriolis, 10, 1.0, 0.4, +1, {});
  EXPECT_LT(f.coriolis_acceleration({1, 0, 0}).y, 0.0);  // compressive
  f.sense = -1;
  EXPECT_GT(f.coriolis_acceleration({1, 0, 0}).y, 0.0);  // dilating
  f.scenario = Scenario::centrifugal;
  EXPECT_EQ(f.coriolis_acceleration({1, 0, 0}).y, 0.0);
}

TEST(Fields, ParticleOnFrictionlessInclineAcceleratesAtNgSinSlope) {
  const double slope = 24.0 * std::numbers::pi / 180.0, N = 20.0, r = diameter / 2;
  System s = centridem::testing::open_system(0.88, 0.0);
  s.walls.push_back({{0, 0, 0}, {0, 1, 0}, true});
  s.field = uniform_field(N, slope);
  s.particles.add({0, r, 0}, r, density, false);
  s.particles.y[0] = r - s.particles.mass[0] * N * standard_gravity * std::cos(slope) / s.material.stiffness;
  s.dt = 1e-7;
  Engine engine(s, 0.1 * diameter);
  engine.run(20000);
  EXPECT_NEAR(s.particles.vx[0] / s.time, N * standard_gravity * std::sin(slope), 1e-9 * N * standard_gravity);
  EXPECT_DOUBLE_EQ(s.particles.wz[0], 0.0);
}
