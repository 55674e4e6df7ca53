#pragma once
// How a domain split cuts the box: a grid of bricks, count[a] along each axis a, bounded by
// planes that need not be evenly spaced (they move to balance the work). Pure geometry: which
// brick holds a point, which bricks' halos reach it; parallel/domain.hpp does the messages.
#include <array>
#include <cstddef>
#include <functional>
#include <vector>

#include "centridem/core/box.hpp"
#include "centridem/core/particles.hpp"

namespace centridem::parallel {

struct Bricks {
  std::array<int, 3> count{1, 1, 1};
  // Per axis, count[a] + 1 planes (m), increasing: brick k spans [bounds[k], bounds[k+1]).
  // Along a periodic axis the last is the first plus the box's length, and the last brick
  // goes round through the periodic face; along a bounded axis the outer two are -inf and
  // +inf, so that every point is in a brick.
  std::array<std::vector<double>, 3> bounds;
  Box box;

  int size() const { return count[0] * count[1] * count[2]; }
  int rank_of(const std::array<int, 3>& brick) const { return (brick[0] * count[1] + brick[1]) * count[2] + brick[2]; }
  std::array<int, 3> brick_of_rank(int rank) const {
    return {rank / (count[1] * count[2]), rank / count[2] % count[1], rank % count[2]};
  }
  // The brick along axis a that holds coordinate v.
  int index_along(int a, double v) const;
  // The rank whose brick holds point p.
  int owner(const Vec3& p) const {
    return rank_of({index_along(0, p.x), index_along(1, p.y), index_along(2, p.z)});
  }
  // How far coordinate v is from brick k along axis a (0 inside), through the periodic face
  // where there is one.
  double distance_along(int a, int k, double v) const;
  // How far v is from the nearest plane between two bricks along axis a (infinite if none).
  double distance_to_cut(int a, double v) const;
  // Appends to `ranks` every rank other than `self` whose brick, widened by `reach` on every
  // side, holds p (each once, in increasing order).
  void ranks_reaching(const Vec3& p, double reach, int self, std::vector<int>& ranks) const;
  // The axes that are cut (count above one).
  std::vector<int> cut_axes() const;
};

// The grid for `processes` bricks over `box` whose cuts cost least, among those whose bricks
// are at least `min_thickness` thick; [lo, hi] is the particles' extent (m) (a bounded axis
// is cut across the particles, not the box). A cut costs its area (the ghosts' volume) times
// 1 + s_a / s_min, where s_a is the particles' mean speed |v_a| along its normal (`speed`,
// m/s) and s_min the least of the three: a plane across a mean flow has particles crossing
// it all the time, each time a migration, while a plane along it sees only the fluctuations.
// Evenly spaced planes; throws std::invalid_argument if no grid fits.
Bricks choose_bricks(int processes, const Box& box, const Vec3& lo, const Vec3& hi, double min_thickness,
                     const Vec3& speed = {});

// count[a] bricks along each axis a, evenly spaced over the box (periodic axes) or over the
// particles' extent [lo, hi] (bounded ones, whose outer bricks reach to infinity).
Bricks even_bricks(const std::array<int, 3>& count, const Box& box, const Vec3& lo, const Vec3& hi);

// Planes along axis a of `bricks` at the quantiles of a histogram of the work along it:
// `histogram` holds the work of bins of equal width from `lo` (m) to `hi`; brick k gets the
// work between the quantiles k / count and (k + 1) / count. Planes keep at least
// `min_thickness` between them.
void place_planes(Bricks& bricks, int a, const std::vector<double>& histogram, double lo, double hi, double min_thickness);

// How far a split's ghosts reach from a brick (m): the contact reach 2 r_max of the
// particles p, plus `skin`.
double halo_reach(const Particles& p, double skin);

// The doubles of a ghost's update each step: its position, velocity and spin.
inline constexpr int ghost_update_words = 9;

// The work of particle i of p: work[i], the engine's estimate, if it gave one (Engine::
// work_estimate); else two for a free particle and one for a fixed one.
double particle_work(const Particles& p, const std::vector<double>& work, std::size_t i);

// The planes of every cut axis of `bricks` at the quantiles of the work of the particles in
// `p` that are not ghosts (particle_work), in histograms of bins a tenth of `halo` wide.
// Where the particles are spread over several processes, `sum` and `max` reduce a vector over
// them, in place (alike on every process: the same planes everywhere); for a whole system
// they do nothing.
using Reduction = std::function<void(std::vector<double>&)>;
void place_planes_by_work(Bricks& bricks, const Particles& p, const std::vector<double>& work, double halo,
                          const Reduction& sum = {}, const Reduction& max = {});

// The bricks a split of the whole system `whole` (particles and box; no ghosts) over
// `processes` starts from: `counts` bricks per axis evenly spaced (all zero: the grid of
// choose_bricks, bricks at least two halos thick, cuts along the particles' mean motion
// preferred), then, with `balance`, the planes at the quantiles of the particles' count (two
// per free particle, one per fixed). `halo` (m): how far ghosts reach, 2 r_max plus a skin.
// Throws std::invalid_argument if the counts do not multiply to `processes` or no grid fits.
Bricks first_bricks(int processes, const Particles& whole, const Box& box, double halo, const std::array<int, 3>& counts,
                    bool balance);

// The most processes, up to `processes`, whose grid of bricks at least two halos thick fits
// the whole system (choose_bricks); 1 if none of two or more does.
int most_bricks(int processes, const Particles& whole, const Box& box, double halo);

// What each process of a split of the whole system `whole` by `bricks` holds: the particles
// it owns, its ghosts (the others' particles within `halo` of its brick), the bytes of their
// update each step (ghost_update_words doubles per free ghost) and the processes it receives
// them from.
struct SplitCounts {
  std::vector<std::size_t> own, ghosts, update_bytes, peers;  // per rank
};
SplitCounts count_split(const Bricks& bricks, const Particles& whole, double halo);

}  // namespace centridem::parallel
