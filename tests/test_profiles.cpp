// Tests of the slab profiles, flow height and velocity averages (PHYSICS.md section 5).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <vector>

#include "centridem/measure/profiles.hpp"
#include "centridem/measure/trend.hpp"

using namespace centridem;
using namespace centridem::measure;

namespace {

constexpr double kPi = std::numbers::pi;

// Owns the arrays behind a ParticleView.
struct Cloud {
  std::vector<double> x, y, z, vx, vy, vz, r, m;
  std::vector<std::uint8_t> fixed;
  void add(double px, double py, double pz, double radius, double rho, Vec3 v = {},
           bool is_fixed = false) {
    x.push_back(px); y.push_back(py); z.push_back(pz);
    vx.push_back(v.x); vy.push_back(v.y); vz.push_back(v.z);
    r.push_back(radius);
    m.push_back(rho * 4.0 / 3.0 * kPi * radius * radius * radius);
    fixed.push_back(is_fixed ? 1 : 0);
  }
  ParticleView view() const { return {x, y, z, vx, vy, vz, r, m, fixed}; }
};

}  // namespace

TEST(ProfileGeometry, SphereSlabVolumesSumToSphere) {
  const double r = 0.37, c = 1.234, w = 0.11;  // width does not divide the diameter
  double sum = 0.0;
  for (double y0 = c - r - 0.05; y0 < c + r + w; y0 += w) sum += sphere_slab_volume(c, r, y0, y0 + w);
  EXPECT_NEAR(sum, 4.0 / 3.0 * kPi * r * r * r, 1e-14);
}

TEST(ProfileGeometry, HalfSphereAndCaps) {
  const double r = 2.0;
  EXPECT_NEAR(sphere_slab_volume(5.0, r, 5.0, 100.0), 2.0 / 3.0 * kPi * 8.0, 1e-12);
  // Unit sphere, cap of height 0.5: pi h^2 (3 r - h) / 3 = 0.625 pi / 3 = 0.654498469...
  EXPECT_NEAR(sphere_slab_volume(0.0, 1.0, 0.5, 2.0), 0.6544984694978736, 1e-13);
  // Middle slab [-0.2, 0.3] of the unit sphere: pi (0.5 - (0.027 + 0.008)/3) = 1.534144412...
  EXPECT_NEAR(sphere_slab_volume(0.0, 1.0, -0.2, 0.3), 1.5341444125030157, 1e-13);
  EXPECT_EQ(sphere_slab_volume(0.0, 1.0, 1.5, 2.0), 0.0);
}

TEST(ProfileGeometry, SegmentFractions) {
  EXPECT_DOUBLE_EQ(segment_slab_length_fraction(0.0, 1.0, 0.25, 0.5), 0.25);
  EXPECT_DOUBLE_EQ(segment_slab_length_fraction(1.0, 0.0, 0.9, 2.0), 0.1);
  // A horizontal segment on a shared boundary belongs to the upper slab only.
  EXPECT_EQ(segment_slab_length_fraction(0.5, 0.5, 0.25, 0.5), 0.0);
  EXPECT_EQ(segment_slab_length_fraction(0.5, 0.5, 0.5, 0.75), 1.0);
  double sum = 0.0;
  for (int k = 0; k < 8; ++k) sum += segment_slab_length_fraction(0.3, 1.37, 0.2 * k, 0.2 * (k + 1));
  EXPECT_NEAR(sum, 1.0, 1e-14);
}

TEST(ProfileAccumulatorTest, CubicLatticeGivesPiOverSix) {
  const double a = 1e-4, rho = 2000.0, yb = 1.2e-4;
  const int nx = 6, ny = 10, nz = 4;
  Cloud c;
  // Layers offset by a/3 from the slab boundaries, so each slab takes parts of two layers.
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j)
      for (int k = 0; k < nz; ++k)
        c.add((i + 0.5) * a, yb + (j + 0.5 + 1.0 / 3.0) * a, (k + 0.5) * a, 0.5 * a, rho);
  // Fixed particles inside the grid must not count.
  for (int i = 0; i < nx; ++i) c.add((i + 0.5) * a, yb + 4.0 * a, 0.3 * a, 0.5 * a, rho, {}, true);
  ProfileAccumulator acc({yb, a, ny + 2, nx * nz * a * a, rho, a});
  acc.add_snapshot(c.view(), {});
  const Profiles p = acc.result();
  ASSERT_EQ(p.phi.size(), 12u);
  for (int k = 1; k < ny; ++k) EXPECT_NEAR(p.phi[k], kPi / 6.0, 1e-12) << "slab " << k;
  // Bottom slab [0, a] holds the first layer (centres at 5a/6) minus its cap of height a/3
  // above a; the second layer does not reach down into it.
  const double cap = kPi * (a / 3) * (a / 3) * (1.5 * a - a / 3) / 3.0;
  EXPECT_NEAR(p.phi[0], (kPi / 6.0 - cap / (a * a * a)), 1e-12);
  EXPECT_EQ(acc.snapshots(), 1);
}

TEST(ProfileAccumulatorTest, UniformShearGivesLinearProfile) {
  const double d = 1e-4, rho = 2000.0, yb = 1.2e-4, gamma = 300.0;  // 1/s
  const double lx = 10 * d, lz = 10 * d, height = 20 * d, w = 0.25 * d;
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> ux(0.0, lx), uy(0.0, height), uz(0.0, lz), ud(0.9 * d, 1.1 * d);
  ProfileAccumulator acc({yb, w, 80, lx * lz, rho, d});
  for (int s = 0; s < 5; ++s) {
    Cloud c;
    for (int i = 0; i < 20000; ++i) {
      const double y = uy(rng);
      c.add(ux(rng), yb + y, uz(rng), 0.5 * ud(rng), rho, {gamma * y, 0.0, 0.0});
    }
    acc.add_snapshot(c.view(), {});
  }
  const Profiles p = acc.result();
  for (int k = 8; k < 72; ++k)  // bulk slabs, at least 2 d from either end
    EXPECT_NEAR(p.ux[k], gamma * p.y[k], 0.05 * gamma * d) << "slab " << k;
  // Least-squares slope over the bulk.
  double sy = 0, su = 0, syy = 0, syu = 0;
  int n = 0;
  for (int k = 8; k < 72; ++k, ++n) {
    sy += p.y[k]; su += p.ux[k]; syy += p.y[k] * p.y[k]; syu += p.y[k] * p.ux[k];
  }
  const double slope = (n * syu - sy * su) / (n * syy - sy * sy);
  EXPECT_NEAR(slope, gamma, 0.005 * gamma);
  EXPECT_NEAR(p.uy[40], 0.0, 1e-15);
}

TEST(ProfileAccumulatorTest, ContactStressSumRule) {
  const double d = 1e-4, rho = 2000.0, yb = 1.2e-4, w = 0.25 * d, area = 1e-6;
  Cloud c;  // two particles at rest: no kinetic stress
  const Vec3 xi{3e-4, yb + 2.13 * d, 2e-4}, xj{3.4e-4, yb + 2.98 * d, 2.2e-4};
  c.add(xi.x, xi.y, xi.z, 0.5 * d, rho);
  c.add(xj.x, xj.y, xj.z, 0.5 * d, rho);
  const Vec3 b = xj - xi, f{-0.3e-3, -1.2e-3, 0.1e-3};  // N, force on i from j
  // Second contact with a fixed base particle: branch starts inside the base (y < y_base).
  const Vec3 xk{3e-4, yb - 0.2 * d, 2e-4}, fk{0.05e-3, 0.8e-3, 0.0};
  const Vec3 bk = xi - xk;  // listed with i = the base particle
  const ContactRecord cs[] = {{xi, b, f}, {xk, bk, fk}};
  ProfileAccumulator acc({yb, w, 40, area, rho, d});
  acc.add_snapshot(c.view(), cs);
  const Profiles p = acc.result();
  double syy = 0, sxy = 0, sxx = 0;
  for (std::size_t k = 0; k < p.syy.size(); ++k) {
    syy += p.syy[k] * area * w;
    sxy += p.sxy[k] * area * w;
    sxx += p.sxx[k] * area * w;
  }
  const double above = (xi.y - yb) / bk.y;  // part of the base contact above y_base
  EXPECT_NEAR(syy, -f.y * b.y - fk.y * bk.y * above, 1e-20);
  EXPECT_NEAR(sxy, -f.x * b.y - fk.x * bk.y * above, 1e-20);
  EXPECT_NEAR(sxx, -f.x * b.x - fk.x * bk.x * above, 1e-20);
  // A slab the first branch crosses completely (heights 2.25..2.5 d) takes w / b_y of it.
  EXPECT_NEAR(p.syy[9] * area * w, -f.y * b.y * (w / b.y), 1e-21);
  EXPECT_DOUBLE_EQ(p.pressure[9], p.syy[9]);
  EXPECT_DOUBLE_EQ(p.mu[9], std::abs(p.sxy[9]) / p.syy[9]);
  EXPECT_TRUE(std::isnan(p.mu[30]));  // no stress there
}

TEST(ProfileAccumulatorTest, TemperatureOfKnownVariance) {
  const double d = 1e-4, rho = 2000.0, yb = 0.0, w = 0.25 * d, sv = 0.02;  // m/s
  const double lx = 20 * d, lz = 20 * d;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> ux(0.0, lx), uy(0.0, 4 * d), uz(0.0, lz);
  std::normal_distribution<double> nv(0.0, sv);
  ProfileAccumulator acc({yb, w, 16, lx * lz, rho, d});
  Cloud c;
  for (int i = 0; i < 40000; ++i)
    c.add(ux(rng), uy(rng), uz(rng), 0.5 * d, rho, {0.5 + nv(rng), nv(rng), nv(rng)});
  acc.add_snapshot(c.view(), {});
  const Profiles p = acc.result();
  for (int k = 4; k < 12; ++k) {
    EXPECT_NEAR(p.temperature[k], sv * sv, 0.04 * sv * sv) << "slab " << k;
    EXPECT_NEAR(p.ux[k], 0.5, 0.01);
    // Kinetic stress trace = 3 rho phi T exactly for consistent masses.
    EXPECT_NEAR(p.sxx[k] + p.syy[k] + p.szz[k], 3.0 * rho * p.phi[k] * p.temperature[k],
                1e-10 * rho * sv * sv);
    EXPECT_NEAR(p.sxx[k], rho * p.phi[k] * sv * sv, 0.06 * rho * p.phi[k] * sv * sv);
  }
}

TEST(ProfileAccumulatorTest, VelocityIsMassWeightedAcrossSnapshots) {
  const double d = 1e-4, rho = 2000.0, w = d;
  ProfileAccumulator acc({0.0, w, 3, 1e-6, rho, d});
  Cloud c1;
  c1.add(0, 1.5 * d, 0, 0.5 * d, rho, {1.0, 0, 0});
  Cloud c2;
  c2.add(0, 1.5 * d, 0, 0.5 * d, rho, {4.0, 0, 0});
  c2.add(5 * d, 1.5 * d, 0, 0.5 * d, rho, {4.0, 0, 0});
  acc.add_snapshot(c1.view(), {});
  acc.add_snapshot(c2.view(), {});
  const Profiles p = acc.result();
  EXPECT_NEAR(p.ux[1], 3.0, 1e-12);  // (1*1 + 2*4) / 3, not the snapshot mean 2.5
  EXPECT_NEAR(p.temperature[1], 0.0, 1e-20);  // each snapshot's own slab mean
  const double phi1 = kPi / 6 * d * d * d / (1e-6 * w);
  EXPECT_NEAR(p.phi[1], 1.5 * phi1, 1e-12);  // plain mean of 1 and 2 spheres
  EXPECT_TRUE(std::isnan(p.ux[0]));
}

TEST(ProfileAccumulatorTest, InertialNumberAndFriction) {
  // Uniform shear plus one vertical contact per slab giving a known uniform stress.
  const double d = 1e-4, rho = 2000.0, yb = 0.0, w = 0.25 * d, gamma = 200.0, F = 1e-3;
  const double area = 5 * d * 5 * d;
  const int n = 24;
  Cloud c;
  for (int j = 0; j < 4 * n; ++j)  // layers every w/4, particles at the same height
    for (int i = 0; i < 4; ++i) {
      const double y = (j + 0.5) * 0.25 * w;
      c.add(i * d, yb + y, 0, 0.5 * d, rho, {gamma * y, 0, 0});
    }
  std::vector<ContactRecord> cs;
  for (int k = 0; k < n; ++k)  // branch of length w/2 inside slab k; f_x = -0.5 F resists
    cs.push_back({{0, yb + (k + 0.25) * w, 0}, {0, 0.5 * w, 0}, {-0.5 * F, -F, 0}});
  ProfileAccumulator acc({yb, w, n, area, rho, d});
  acc.add_snapshot(c.view(), cs);
  const Profiles p = acc.result();
  const double p_expect = F * 0.5 * w / (area * w);
  for (int k = 6; k < n - 6; ++k) {
    EXPECT_NEAR(p.pressure[k], p_expect, 1e-9 * p_expect);  // v'_y = 0: no kinetic syy
    EXPECT_NEAR(p.mu[k], 0.5, 1e-9);
    EXPECT_NEAR(p.inertial_number[k], gamma * d / std::sqrt(p_expect / rho),
                1e-6 * gamma * d / std::sqrt(p_expect / rho));
  }
}

namespace {
Profiles synthetic(double w, int n, auto phi_of_y) {
  Profiles p;
  p.slab_width = w;
  for (int k = 0; k < n; ++k) {
    p.y.push_back((k + 0.5) * w);
    p.phi.push_back(phi_of_y(p.y.back()));
    p.ux.push_back(2.0 * p.y.back());
  }
  return p;
}
}  // namespace

TEST(ProfileFlowHeight, StepProfile) {
  const double w = 0.25, h0 = 30.0;
  const Profiles p = synthetic(w, 200, [&](double y) { return y < h0 ? 0.6 : 0.0; });
  const FlowHeight fh = flow_height(p);
  EXPECT_NEAR(fh.h, h0, w);
  EXPECT_NEAR(fh.h, h0, 1e-12);  // boundary-aligned step: interpolation is exact
  EXPECT_NEAR(fh.phi_star, 0.6, 1e-12);
  EXPECT_EQ(fh.iterations, 2);
}

TEST(ProfileFlowHeight, StepInsideSlab) {
  const double w = 0.25, h0 = 30.1;  // slab [30, 30.25] filled 40%
  Profiles p = synthetic(w, 200, [&](double y) { return y < h0 - 0.5 * w ? 0.6 : 0.0; });
  p.phi[120] = 0.6 * 0.4;
  const FlowHeight fh = flow_height(p);
  EXPECT_NEAR(fh.h, h0, w);
  EXPECT_NEAR(fh.phi_star, 0.6, 1e-12);
}

TEST(ProfileFlowHeight, IteratesFromMedian) {
  // Loose 0.4 below y = 10, dense 0.6 on [10, 30], linear ramp 0.6 -> 0 on [30, 50]. The
  // median start (about 0.45) puts h near 42.5; the fixed point is h = 40, whose band
  // [10, 30] has phi* = 0.6 and where the ramp crosses 0.3.
  const double w = 0.25;
  const Profiles p = synthetic(w, 240, [](double y) {
    if (y < 10.0) return 0.4;
    if (y < 30.0) return 0.6;
    return y < 50.0 ? 0.6 * (50.0 - y) / 20.0 : 0.0;
  });
  const FlowHeight fh = flow_height(p);
  EXPECT_NEAR(fh.h, 40.0, w);
  EXPECT_NEAR(fh.phi_star, 0.6, 2e-3);
  EXPECT_GE(fh.iterations, 3);
  EXPECT_LE(fh.iterations, 50);
}

TEST(ProfileFlowHeight, EmptyProfile) {
  const Profiles p = synthetic(0.25, 10, [](double) { return 0.0; });
  const FlowHeight fh = flow_height(p);
  EXPECT_EQ(fh.h, 0.0);
  EXPECT_EQ(fh.iterations, 0);
}

TEST(ProfileVelocity, SurfaceAndDepthAverage) {
  const double w = 0.25, h = 10.0;  // u_x = 2 y, phi uniform below h
  const Profiles p = synthetic(w, 80, [&](double y) { return y < h ? 0.5 : 0.0; });
  EXPECT_NEAR(surface_velocity(p, h, 1.0), 2.0 * 9.5, 1e-12);
  EXPECT_NEAR(depth_averaged_velocity(p, h), 2.0 * 5.0, 1e-12);
  // Band [9.1, 10.1]: slab [9, 9.25] counts 0.15 of its width, [10, 10.25] has phi 0.
  const double num = 0.15 * 2 * 9.125 + 0.25 * 2 * (9.375 + 9.625 + 9.875);
  EXPECT_NEAR(surface_velocity(p, 10.1, 1.0), num / (0.15 + 0.75), 1e-12);
}

// The drift test of a measured flow (measure::block_trend): exact on a straight line, zero on
// a series whose blocks all look alike, and an error bar that covers the true slope as often
// as Student's t with blocks - 2 degrees of freedom says it should.
TEST(BlockTrend, StraightLineExactly) {
  std::vector<double> t, y;
  for (int k = 0; k <= 200; ++k) {
    t.push_back(0.3 + 0.001 * k);
    y.push_back(2.0 + 0.5 * t.back());
  }
  const auto tr = block_trend(t, y, 10);
  ASSERT_TRUE(tr);
  EXPECT_NEAR(tr->slope, 0.5, 1e-12);
  EXPECT_NEAR(tr->slope_error, 0.0, 1e-12);
  EXPECT_NEAR(tr->duration, 0.2, 1e-12);
  EXPECT_NEAR(tr->mean, 2.0 + 0.5 * 0.4, 1e-12);
  EXPECT_NEAR(tr->relative_change(), 0.5 * 0.2 / 2.2, 1e-12);
}

TEST(BlockTrend, PeriodicWiggleWithinEachBlockIsNoDrift) {
  std::vector<double> t, y;
  for (int k = 0; k < 100; ++k) {
    t.push_back(k);
    y.push_back(3.0 + (k % 10 < 5 ? 0.1 : -0.1));  // every block of 10 has the same mean
  }
  const auto tr = block_trend(t, y, 10);
  ASSERT_TRUE(tr);
  EXPECT_NEAR(tr->slope, 0.0, 1e-12);
  EXPECT_NEAR(tr->slope_error, 0.0, 1e-12);
}

TEST(BlockTrend, ErrorBarCoversTheTrueSlopeAsOftenAsStudentsT) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 0.05);
  constexpr int trials = 2000;
  int covered = 0;
  for (int trial = 0; trial < trials; ++trial) {
    std::vector<double> t, y;
    for (int k = 0; k < 100; ++k) {
      t.push_back(0.002 * k);
      y.push_back(1.0 - 0.3 * t.back() + noise(rng));
    }
    const auto tr = block_trend(t, y, 10);
    ASSERT_TRUE(tr);
    covered += std::abs(tr->slope + 0.3) < 2 * tr->slope_error;
  }
  // P(|t_8| < 2) = 0.9195; the binomial spread over 2000 trials is 0.006.
  EXPECT_NEAR(static_cast<double>(covered) / trials, 0.9195, 0.025);
}

TEST(BlockTrend, TooFewSamplesOrBlocksGiveNothing) {
  const std::vector<double> t{0, 1, 2, 3, 4}, y{1, 2, 3, 4, 5};
  EXPECT_FALSE(block_trend(t, y, 10));
  EXPECT_FALSE(block_trend(t, y, 2));
  EXPECT_FALSE(block_trend(t, {1, 2}, 3));
  EXPECT_TRUE(block_trend(t, y, 5));
}
