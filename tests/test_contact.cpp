// Known answers of the contact law: restitution, collision time, 5/7 rolling, conservation.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "centridem/engine/engine.hpp"
#include "helpers.hpp"

using namespace centridem;
using centridem::testing::density;
using centridem::testing::diameter;

TEST(ContactLaw, DampingRatioOfReferenceRestitution) {
  // PHYSICS.md: c = 0.88 gives alpha_n = 0.040657.
  EXPECT_NEAR(contact::damping_ratio_from_restitution(0.88), 0.040657, 5e-7);
  EXPECT_DOUBLE_EQ(contact::damping_ratio_from_restitution(1.0), 0.0);
}

struct CollisionOutcome {
  double restitution;
  double duration;     // s
  double expected_tc;  // s
};

// Two spheres approach head-on along x; the run ends once they have separated.
static CollisionOutcome head_on(double restitution, double d_i, double d_j) {
  System s = centridem::testing::open_system(restitution);
  const double r_i = d_i / 2, r_j = d_j / 2, gap = 1e-7, speed = 0.01;
  s.particles.add({-r_i - gap, 0, 0}, r_i, density, false);
  s.particles.add({r_j + gap, 0, 0}, r_j, density, false);
  s.particles.set_velocity(0, {speed / 2, 0, 0});
  s.particles.set_velocity(1, {-speed / 2, 0, 0});
  const double m_eff = contact::reduced_mass(s.particles.inv_mass[0], s.particles.inv_mass[1]);
  const double tc = contact::collision_time(s.material.stiffness, m_eff, s.material.damping_ratio);
  s.dt = tc / 500;
  Engine engine(s, 0.1 * diameter);
  long long in_contact = 0;
  while (s.time < 20 * tc) {
    engine.step();
    if (engine.contact_count() > 0) ++in_contact;
  }
  const double separation_speed = s.particles.vx[1] - s.particles.vx[0];
  return {separation_speed / speed, in_contact * s.dt, tc};
}

class HeadOnCollision : public ::testing::TestWithParam<double> {};

TEST_P(HeadOnCollision, ReboundRatioEqualsRestitutionEqualSizes) {
  const double c = GetParam();
  const auto out = head_on(c, diameter, diameter);
  EXPECT_NEAR(out.restitution, c, 0.01 * c);
  EXPECT_NEAR(out.duration, out.expected_tc, 0.02 * out.expected_tc);
}

TEST_P(HeadOnCollision, ReboundRatioEqualsRestitutionUnequalSizes) {
  const double c = GetParam();
  const auto out = head_on(c, 0.9 * diameter, 1.1 * diameter);
  EXPECT_NEAR(out.restitution, c, 0.01 * c);
  EXPECT_NEAR(out.duration, out.expected_tc, 0.02 * out.expected_tc);
}

INSTANTIATE_TEST_SUITE_P(Restitutions, HeadOnCollision, ::testing::Values(0.5, 0.88, 0.99));

TEST(ContactLaw, SlidingSphereEndsRollingAtFiveSevenths) {
  System s = centridem::testing::open_system();
  const double r = diameter / 2, v0 = 0.01;
  s.walls.push_back({{0, 0, 0}, {0, 1, 0}, true});
  s.field = uniform_field(1.0, 0.0);  // g straight into the plane
  s.particles.add({0, r, 0}, r, density, false);
  // Start at the static overlap m g / k, so the sphere neither bounces nor sinks.
  const double m = s.particles.mass[0];
  s.particles.y[0] = r - m * standard_gravity / s.material.stiffness;
  s.particles.set_velocity(0, {v0, 0, 0});
  const double tc = contact::collision_time(s.material.stiffness, m, s.material.damping_ratio);
  s.dt = tc / 50;
  Engine engine(s, 0.1 * diameter);
  // Sliding lasts (2/7) v0 / (mu g); run well past it.
  const double sliding_time = 2.0 / 7.0 * v0 / (0.5 * standard_gravity);
  engine.run(static_cast<long long>(3 * sliding_time / s.dt));
  EXPECT_NEAR(s.particles.vx[0] / v0, 5.0 / 7.0, 0.01 * 5.0 / 7.0);
  // Rolling without slip: v = -w_z r at the contact point.
  EXPECT_NEAR(-s.particles.wz[0] * r / s.particles.vx[0], 1.0, 1e-3);
}

TEST(ContactLaw, ObliqueImpactConservesLinearAndAngularMomentum) {
  System s = centridem::testing::open_system();
  s.particles.add({0, 0, 0}, 0.55 * diameter, density, false);
  s.particles.add({0.96 * diameter, 0.3 * diameter, 0.05 * diameter}, 0.45 * diameter, density, false);
  s.particles.set_velocity(0, {0.02, 0.003, -0.001});
  s.particles.set_velocity(1, {-0.01, -0.002, 0.004});
  s.particles.set_spin(0, {100, -50, 300});
  s.particles.set_spin(1, {-200, 80, 10});
  const double tc = contact::collision_time(s.material.stiffness,
                                            contact::reduced_mass(s.particles.inv_mass[0], s.particles.inv_mass[1]),
                                            s.material.damping_ratio);
  s.dt = tc / 50;
  auto momenta = [&] {
    Vec3 P{}, L{};
    for (std::size_t i = 0; i < s.particles.size(); ++i) {
      const double m = s.particles.mass[i];
      P += m * s.particles.velocity(i);
      L += m * cross(s.particles.position(i), s.particles.velocity(i)) +
           sphere_inertia(m, s.particles.radius[i]) * s.particles.spin(i);
    }
    return std::pair{P, L};
  };
  const auto [P0, L0] = momenta();
  Engine engine(s, 0.1 * diameter);
  long long touched = 0;
  for (int k = 0; k < 1000; ++k) {
    engine.step();
    touched += engine.contact_count();
  }
  ASSERT_GT(touched, 10);  // the spheres did collide
  const auto [P1, L1] = momenta();
  EXPECT_LT(norm(P1 - P0), 1e-14 * norm(P0));
  EXPECT_LT(norm(L1 - L0), 1e-13 * norm(L0));
  // The collision did exchange momentum and spin, so the conservation is not trivial.
  EXPECT_GT(norm(s.particles.spin(0) - Vec3{100, -50, 300}), 1.0);
}
