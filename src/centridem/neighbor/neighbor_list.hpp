#pragma once
// Verlet neighbour list built from a cell grid: a half list (each pair once, under the
// particle that owns it) of all pairs closer than r_i + r_j + skin, valid until the
// displacements since the build could have closed a gap of the skin (may_have_closed: by
// the largest displacement, by the spread about a common shift, or by the offsets from a
// sheared profile). Pairs of two fixed particles are left out: they never interact.
#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include "centridem/core/box.hpp"
#include "centridem/core/particles.hpp"

namespace centridem {

class NeighborList {
 public:
  explicit NeighborList(double skin) : skin_(skin) {}

  // Whether i owns its pair with j among n particles: j is one of the n/2 indices that follow
  // i on the ring 0, 1, ..., n-1, 0, ... (a tie at exactly n/2 goes to the lower index).
  // The particles are in spatial order along a periodic direction, so a plain j > i rule
  // would give the first block of particles the pairs across both of its faces (the second
  // through the periodic wrap) and a thread team uneven work; on the ring each block owns
  // the pairs across one face.
  // Written without branches: the list build tests it on every candidate, where j > i is a
  // coin toss the branch predictor loses.
  static constexpr bool owns(std::size_t i, std::size_t j, std::size_t n) {
    const std::size_t ahead = j - i + static_cast<std::size_t>(j < i) * n;
    return (j != i) & ((2 * ahead < n) | ((2 * ahead == n) & (i < j)));
  }

  // A displacement field s(y0) of the height at the reference time (the chute's flow is
  // sheared in y): piecewise linear between the mean displacements of layers of particles,
  // with its Lipschitz constant, |s(y) - s(y')| <= lipschitz |y - y'|. Any such field bounds
  // how far a pair can have closed (may_have_closed); the layers' means make it tight.
  struct Profile {
    double y_lo = 0, inv_width = 0;  // layer l is [y_lo + l / inv_width, y_lo + (l + 1) / inv_width)
    std::vector<double> sx, sy, sz;  // m: s at the layers' centres
    double lipschitz = 0;
    bool empty() const { return sx.empty(); }
  };
  // A profile's values at the particles' reference heights, scale s(y0_i) per particle i,
  // as the drift passes read them: looking the profile up per particle and per step costs
  // six scattered loads, evaluating it once per profile costs them only then.
  struct Field {
    std::vector<double> sx, sy, sz;  // m: s(y0_i), unscaled
    double scale = 1, lipschitz = 0;  // the factor, and s's Lipschitz constant (unscaled)
    void resize(std::size_t n);
  };
  // field.sx, sy, sz over [begin, end) from s at the heights y0 (nothing else of the field;
  // zeros for an empty profile).
  static void evaluate(const Profile& s, const double* y0, std::size_t begin, std::size_t end, Field& field);
  // The sums a drift pass gathers for the next profile: per layer, the displacements' x, y
  // and z and the particle count (4 numbers per layer).
  struct Layers {
    double y_lo = 0, inv_width = 0;
    std::vector<double> sums;
    // Zero sums for layers of width `width` (m) over the box's height, or none if y is
    // periodic; reuses the storage, so a drift pass that gathers allocates nothing.
    void reset(const Box&, double width);
    void merge(const Layers&);
  };
  static Profile profile_of(const Layers&);

  // How far particles have moved since the last build: the largest displacement, the range of
  // each component, and the largest offset from a profile's field. Found per block of
  // particles, then merged.
  struct Drift {
    // m^2: the largest |displacement|^2; m: the least and greatest displacement components
    // (an empty range for no particles). All infinite for a list built for another count.
    static constexpr double inf = std::numeric_limits<double>::infinity();
    double largest2 = 0;
    Vec3 lo{inf, inf, inf}, hi{-inf, -inf, -inf};
    // m^2: the largest |displacement - s(y0)|^2, and s's Lipschitz constant (infinite when
    // no profile was given).
    double offset2 = 0, lipschitz = inf;
    void merge(const Drift&);
  };
  // Since the last build; with a field (a profile evaluated at the heights of the build), also
  // the offsets from it; with layers, also adds the block's displacements to them (after
  // clearing nothing: the caller clears).
  Drift drift(const Particles&, const Box&, std::size_t begin, std::size_t end, const Field* = nullptr,
              Layers* = nullptr) const;
  // The same from any recorded positions (x0, y0, z0) of the particles.
  static Drift drift_since(const Particles&, const Box&, const double* x0, const double* y0, const double* z0,
                           std::size_t begin, std::size_t end, const Field* = nullptr, Layers* = nullptr);
  // The field of profile s at the heights of the last build, over [begin, end).
  void evaluate_at_build(const Profile& s, std::size_t begin, std::size_t end, Field& field) const {
    evaluate(s, y0_.data(), begin, end, field);
  }
  // Whether a pair whose gap (separation minus radii) was at least `from_gap` may now have a
  // gap below `to_gap` (m), for particles of radius at most r_max. A separation changes by at
  // most |d_i - d_j| <= |d_i - s_i| + |d_j - s_j| + |s_i - s_j| for any displacement field s.
  // It cannot have closed by c = from_gap - to_gap:
  // - if no particle has moved c/2 (s = 0);
  // - if all have moved by a common shift give or take less than c/2 (s constant, the centre
  //   of the displacements' range): this keeps a list through a sample's mean motion;
  // - if the offsets from a profile's s are below (c - lipschitz (from_gap + 2 r_max)) / 2:
  //   the gap g of a pair then shrinks by less than 2 offset + lipschitz (g + r_i + r_j),
  //   which keeps a list through a sheared flow, whose neighbours change only with the
  //   strain. The first two tests do not.
  static bool may_have_closed(const Drift&, double from_gap, double to_gap, double r_max);
  // Whether the list may miss a pair closer than r_i + r_j + margin after that drift
  // (0 <= margin < skin); margin 0: a pair in contact.
  bool stale(const Drift& d, double margin = 0) const { return may_have_closed(d, skin_, margin, r_max_); }
  double largest_radius() const { return r_max_; }  // m, at the last build
  // The particles cell by cell of the search grid, the longest periodic direction slowest,
  // then y, then the third (the chute: x, y, z): neighbours in space become neighbours in
  // memory, which keeps the force loop in cache, and a thread team's blocks are the thickest
  // slabs the box allows.
  std::vector<std::uint32_t> spatial_order(const Particles&, const Box&) const;
  // Builds the list. Called by every thread t of an OpenMP team of T (or by one caller with
  // the defaults), each searching the partners of its block of particles; it synchronises
  // the team with barriers, and the result does not depend on T.
  void build(const Particles&, const Box&, int t = 0, int T = 1);

  double skin() const { return skin_; }
  std::size_t builds() const { return builds_; }
  std::size_t pair_count() const { return partners_.size(); }
  // Partners of i: partners()[offsets()[i] .. offsets()[i+1]).
  const std::vector<std::uint32_t>& offsets() const { return offsets_; }
  const std::vector<std::uint32_t>& partners() const { return partners_; }
  // The flat form of the same list: entry k is the pair (owners()[k], partners()[k]).
  const std::vector<std::uint32_t>& owners() const { return owners_; }

 private:
  struct Grid {
    static constexpr std::size_t padding = 3;  // entries past the members' end, for reads of 4
    Grid(const Particles&, const Box&, double cutoff);
    std::array<int, 3> cells{};
    std::vector<std::uint32_t> cell_of, start, members;
    // The members' positions, radii and fixed flags, in the members' order.
    std::vector<double> x, y, z, radius;
    std::vector<std::uint8_t> fixed;
  };
  double cutoff(const Particles&) const;  // the longest pair reach: 2 r_max + skin
  // Appends the partners j that particle i owns, in increasing order, to `out`: from the
  // grid when there is one, else from all particles.
  void find_partners(const Particles&, const Box&, std::size_t i, std::vector<std::uint32_t>& out) const;
  // Particle i as find_partners tests candidates against it: its centre, radius + skin,
  // index, the particle count, whether it is fixed, and the box's image half-lengths and lengths.
  struct Candidates {
    double x, y, z, reach;
    std::uint32_t i, n;
    bool fixed;
    Vec3 half, length;
  };
  // Appends to `found` the members [begin, end) of the grid that particle c.i owns and is near.
  static std::uint32_t* near_partners_avx2(const Grid&, const Candidates& c, std::uint32_t begin, std::uint32_t end,
                                           std::uint32_t* found);

  double skin_;
  double r_max_ = 0;
  std::size_t builds_ = 0;
  std::vector<std::uint32_t> offsets_, partners_, owners_;
  // Scratch of a build: the search grid (none for the all-pairs search of small boxes) and
  // each thread's partners, in its block's order.
  std::optional<Grid> grid_;
  // (A cache line each: the threads resize theirs for every particle, and two vectors'
  // headers side by side would have the cores take the line from each other every time.)
  struct alignas(64) Found {
    std::vector<std::uint32_t> partners;
  };
  std::vector<Found> found_;
  std::vector<double> x0_, y0_, z0_;  // positions at the last build
};

}  // namespace centridem
