// The domain split's geometry (parallel/bricks.hpp): which brick holds a point, whose halos
// reach it, the grid of least cut area, and planes at the work's quantiles; and the work the
// planes balance (Engine::work_estimate).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "centridem/engine/engine.hpp"
#include "centridem/engine/halo.hpp"
#include "centridem/parallel/bricks.hpp"
#include "helpers.hpp"

namespace centridem::parallel {
namespace {

// The study's chute box: 20 d by 10 d, periodic in x and z, the bed 35 d deep in y.
Box chute_box() {
  Box b;
  b.lo = {0, 0, 0};
  b.hi = {20, 100, 10};
  b.periodic = {true, false, true};
  return b;
}

TEST(Bricks, TheChuteIsCutAcrossItsDepth) {
  // Cutting y crosses 20 x 10 per plane, x 35 x 10 twice (periodic), z 35 x 20 twice.
  const Bricks two = choose_bricks(2, chute_box(), {0, 0, 0}, {20, 35, 10}, 2.5);
  EXPECT_EQ(two.count, (std::array<int, 3>{1, 2, 1}));
  EXPECT_DOUBLE_EQ(two.bounds[1][1], 17.5);
  EXPECT_EQ(two.bounds[1][0], -std::numeric_limits<double>::infinity());
  // Eight y slabs would be 4.4 thick, under the 5 asked: then two along x.
  const Bricks eight = choose_bricks(8, chute_box(), {0, 0, 0}, {20, 35, 10}, 5.0);
  EXPECT_EQ(eight.count, (std::array<int, 3>{2, 4, 1}));
  EXPECT_THROW(choose_bricks(64, chute_box(), {0, 0, 0}, {20, 35, 10}, 5.0), std::invalid_argument);
}

// A chute 220 d long and 110 d wide: an x plane crosses least (twice 35 d x 110 d), but the
// flow along x would carry particles across it all the time; z planes cross along the flow.
TEST(Bricks, PlanesGoAlongAMeanFlow) {
  Box wide = chute_box();
  wide.hi = {220, 100, 110};
  EXPECT_EQ(choose_bricks(2, wide, {0, 0, 0}, {220, 35, 110}, 2.5).count, (std::array<int, 3>{2, 1, 1}));
  const Vec3 flow{5.0, 0.3, 0.2};  // mean |v| along each axis, m/s
  EXPECT_EQ(choose_bricks(2, wide, {0, 0, 0}, {220, 35, 110}, 2.5, flow).count, (std::array<int, 3>{1, 1, 2}));
  // At rest, or moving alike along every axis, the area alone decides.
  EXPECT_EQ(choose_bricks(2, wide, {0, 0, 0}, {220, 35, 110}, 2.5, {1, 1, 1}).count, (std::array<int, 3>{2, 1, 1}));
}

TEST(Bricks, OwnersAndHalosGoRoundThePeriodicFaces) {
  Bricks b = even_bricks({2, 2, 1}, chute_box(), {0, 0, 0}, {20, 35, 10});
  // Bricks along x: [0, 10), [10, 20); along y: (-inf, 17.5), [17.5, inf).
  EXPECT_EQ(b.owner({1, 1, 1}), b.rank_of({0, 0, 0}));
  EXPECT_EQ(b.owner({19.9, 30, 5}), b.rank_of({1, 1, 0}));
  EXPECT_EQ(b.owner({-0.1, -5, 5}), b.rank_of({1, 0, 0}));  // below the box in y, across x's face
  EXPECT_DOUBLE_EQ(b.distance_along(0, 1, 0.5), 0.5);        // to x = 20 through the face
  EXPECT_DOUBLE_EQ(b.distance_along(1, 1, 16.0), 1.5);
  EXPECT_DOUBLE_EQ(b.distance_to_cut(0, 19.0), 1.0);
  EXPECT_DOUBLE_EQ(b.distance_to_cut(1, 20.0), 2.5);
  EXPECT_EQ(b.distance_to_cut(2, 3.0), std::numeric_limits<double>::infinity());
  // A point near x = 0 and y = 17.5 is within 1 of all four bricks.
  std::vector<int> ranks;
  b.ranks_reaching({0.5, 17.0, 5}, 1.0, b.rank_of({0, 0, 0}), ranks);
  EXPECT_EQ(ranks, (std::vector<int>{b.rank_of({0, 1, 0}), b.rank_of({1, 0, 0}), b.rank_of({1, 1, 0})}));
  ranks.clear();
  b.ranks_reaching({5, 5, 5}, 1.0, b.rank_of({0, 0, 0}), ranks);
  EXPECT_TRUE(ranks.empty());
}

TEST(Bricks, PlanesSplitTheWorkEvenly) {
  Bricks b = even_bricks({1, 3, 1}, chute_box(), {0, 0, 0}, {20, 30, 10});
  // Work 1 per unit of height up to 10, 2 from 10 to 20, none above: 30 in all, 10 per brick.
  std::vector<double> histogram(30, 0.0);
  for (int k = 0; k < 20; ++k) histogram[k] = k < 10 ? 1.0 : 2.0;
  place_planes(b, 1, histogram, 0.0, 30.0, 1.0);
  EXPECT_NEAR(b.bounds[1][1], 10.0, 1e-12);
  EXPECT_NEAR(b.bounds[1][2], 15.0, 1e-12);
  // No brick thinner than asked: planes pushed apart.
  std::vector<double> spike(30, 0.0);
  spike[5] = 100.0;
  place_planes(b, 1, spike, 0.0, 30.0, 2.0);
  EXPECT_GE(b.bounds[1][2] - b.bounds[1][1], 2.0);
  // Periodic: the first plane stays, the last brick keeps its thickness up to the first + L.
  Bricks x = even_bricks({4, 1, 1}, chute_box(), {0, 0, 0}, {20, 30, 10});
  std::vector<double> late(20, 0.0);
  late[19] = 1.0;
  place_planes(x, 0, late, 0.0, 20.0, 1.0);
  EXPECT_EQ(x.bounds[0][0], 0.0);
  for (int k = 0; k < 4; ++k) EXPECT_GE(x.bounds[0][k + 1] - x.bounds[0][k], 1.0 - 1e-12);
}

// A bed in the chute's box over a fixed base of 100 particles at y = 0: 100 free particles
// 0.1 apart from y = 0.1 to 10, then 100 more, 0.025 apart, up to 12.5.
Particles layered_bed() {
  Particles p;
  for (int k = 0; k < 100; ++k) p.add({0.2 * k, 0.0, 5.0}, 0.5, 1.0, true);
  for (int k = 1; k <= 200; ++k)
    p.add({0.1 * (k % 200), k <= 100 ? 0.1 * k : 10.0 + 0.025 * (k - 100), 5.0}, 0.5, 1.0, false);
  return p;
}

// Two bricks across the layered bed, the plane at the quantile of the count (two per free
// particle, one per fixed): of 500 in all, 250 lie up to the 75th free particle, at y = 7.5;
// evenly spaced, the plane would halve the extent, at 6.25.
TEST(Bricks, TheFirstSplitOfAWholeSystem) {
  const Particles p = layered_bed();
  const Bricks b = first_bricks(2, p, chute_box(), 1.2, {0, 0, 0}, true);
  EXPECT_EQ(b.count, (std::array<int, 3>{1, 2, 1}));
  EXPECT_NEAR(b.bounds[1][1], 7.5, 0.15);  // within one of the histogram's bins, 0.12 wide
  EXPECT_DOUBLE_EQ(first_bricks(2, p, chute_box(), 1.2, {0, 0, 0}, false).bounds[1][1], 6.25);
  EXPECT_EQ(first_bricks(2, p, chute_box(), 1.2, {2, 1, 1}, false).count, (std::array<int, 3>{2, 1, 1}));
  EXPECT_THROW(first_bricks(2, p, chute_box(), 1.2, {2, 2, 1}, false), std::invalid_argument);
  // No grid of 11 bricks at least two halos (2.4) thick: x is 20 long, y 12.5, z 10.
  EXPECT_THROW(first_bricks(11, p, chute_box(), 1.2, {0, 0, 0}, true), std::invalid_argument);
}

// The layered bed cut evenly at y = 6.25, with a halo of 1.2: process 0 owns the base and
// the free particles up to y = 6.2 (162), process 1 the 138 above; each holds as ghosts the
// other's 12 free particles within 1.2 of the plane (y = 6.3 to 7.4, and 5.1 to 6.2).
TEST(Bricks, WhatEachProcessOfASplitHolds) {
  const Particles p = layered_bed();
  const SplitCounts n = count_split(first_bricks(2, p, chute_box(), 1.2, {0, 0, 0}, false), p, 1.2);
  EXPECT_EQ(n.own, (std::vector<std::size_t>{162, 138}));
  EXPECT_EQ(n.ghosts, (std::vector<std::size_t>{12, 12}));
  EXPECT_EQ(n.update_bytes, (std::vector<std::size_t>{12 * 72, 12 * 72}));
  EXPECT_EQ(n.peers, (std::vector<std::size_t>{1, 1}));
}

// Along x: a and b in contact (1% overlap), c 0.05 d beyond b (inside the shortlist's margin
// of 0.1 d, out of contact), a base particle e far off; then c a ghost, as a split has it.
// Each moving particle counts one; an entry and a contact each count half to either of their
// particles, or all to the one that is not a ghost, whose owner computes the pair too.
TEST(WorkEstimate, ParticlesEntriesAndContactsAtTheirCosts) {
  for (const contact::Model model : {contact::Model::linear, contact::Model::linear_spring}) {
    for (const bool c_is_ghost : {false, true}) {
      System s = testing::open_system();
      s.law.model = model;
      const double d = testing::diameter, r = 0.5 * d;
      s.particles.add({0, 0, 0}, r, testing::density, false);
      s.particles.add({0.99 * d, 0, 0}, r, testing::density, false);
      const std::size_t c = s.particles.add({2.04 * d, 0, 0}, r, testing::density, false);
      s.particles.add({0, 10 * d, 0}, r, testing::density, true);
      if (c_is_ghost) s.particles.fixed[c] = particle_flags::ghost;
      Engine engine(s, 0.4 * d);
      const Engine::WorkCosts cost = Engine::work_costs(s.law);
      const std::vector<double> work = engine.work_estimate();
      SCOPED_TRACE(::testing::Message() << "law " << static_cast<int>(model) << ", c a ghost: " << c_is_ghost);
      ASSERT_EQ(work.size(), 4u);
      EXPECT_DOUBLE_EQ(work[0], 1 + 0.5 * (cost.entry + cost.contact));
      EXPECT_DOUBLE_EQ(work[1], 1 + 0.5 * (cost.entry + cost.contact) + (c_is_ghost ? 1.0 : 0.5) * cost.entry);
      EXPECT_DOUBLE_EQ(work[2], c_is_ghost ? 0.0 : 1 + 0.5 * cost.entry);
      EXPECT_DOUBLE_EQ(work[3], 0.0);
    }
  }
  // The contacts of the general kernel (laws with states) cost more than the linear law's.
  contact::Law linear, spring;
  spring.model = contact::Model::linear_spring;
  EXPECT_GT(Engine::work_costs(spring).contact, Engine::work_costs(linear).contact);
  EXPECT_GT(Engine::work_costs(linear).contact, Engine::work_costs(linear).entry);
}

}  // namespace
}  // namespace centridem::parallel
