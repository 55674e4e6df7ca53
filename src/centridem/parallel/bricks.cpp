#include "centridem/parallel/bricks.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "centridem/engine/halo.hpp"

namespace centridem::parallel {

namespace {

constexpr double inf = std::numeric_limits<double>::infinity();

// The work along axis a of the particles that are not ghosts, in bins of equal width over [lo, hi).
std::vector<double> work_histogram(const Particles& p, const std::vector<double>& work, const Bricks& b, int a, double lo,
                                   double hi, std::size_t bins) {
  std::vector<double> h(bins, 0.0);
  const double L = component(b.box.length(), a);
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (particle_flags::is_ghost(p.fixed[i])) continue;
    double v = component(p.position(i), a);
    if (b.box.periodic[a]) {
      if (v < lo) v += L;
      if (v >= hi) v -= L;
    }
    const double f = (v - lo) / (hi - lo) * static_cast<double>(bins);
    const auto k = static_cast<std::size_t>(std::clamp(f, 0.0, static_cast<double>(bins - 1)));
    h[k] += particle_work(p, work, i);
  }
  return h;
}

// The particles' extent (m) and their mean |v| along each axis over the free ones (m/s).
struct Extent {
  Vec3 lo{inf, inf, inf}, hi{-inf, -inf, -inf}, speed{};
};
Extent extent_of(const Particles& p) {
  Extent e;
  std::size_t moving = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    e.lo = {std::min(e.lo.x, p.x[i]), std::min(e.lo.y, p.y[i]), std::min(e.lo.z, p.z[i])};
    e.hi = {std::max(e.hi.x, p.x[i]), std::max(e.hi.y, p.y[i]), std::max(e.hi.z, p.z[i])};
    if (p.fixed[i]) continue;
    e.speed += Vec3{std::abs(p.vx[i]), std::abs(p.vy[i]), std::abs(p.vz[i])};
    ++moving;
  }
  if (moving > 0) e.speed = (1.0 / static_cast<double>(moving)) * e.speed;
  return e;
}

}  // namespace

double halo_reach(const Particles& p, double skin) {
  double r = 0.0;
  for (double v : p.radius) r = std::max(r, v);
  return 2.0 * r + skin;
}

double particle_work(const Particles& p, const std::vector<double>& work, std::size_t i) {
  return i < work.size() ? work[i] : p.fixed[i] ? 1.0 : 2.0;
}

int Bricks::index_along(int a, double v) const {
  const auto& b = bounds[a];
  if (box.periodic[a]) {
    const double L = component(box.length(), a);
    if (v < b.front()) v += L;
    if (v >= b.back()) v -= L;
  }
  // The interior planes at or below v.
  return static_cast<int>(std::upper_bound(b.begin() + 1, b.end() - 1, v) - (b.begin() + 1));
}

double Bricks::distance_along(int a, int k, double v) const {
  const double lo = bounds[a][k], hi = bounds[a][k + 1];
  if (!box.periodic[a]) return v < lo ? lo - v : v >= hi ? v - hi : 0.0;
  const double L = component(box.length(), a);
  if (v < bounds[a].front()) v += L;
  if (v >= bounds[a].back()) v -= L;
  if (v >= lo && v < hi) return 0.0;
  const double below = v < lo ? lo - v : lo + L - v;  // up to the brick's lower plane
  const double above = v >= hi ? v - hi : v + L - hi;  // down to its upper plane
  return std::min(below, above);
}

double Bricks::distance_to_cut(int a, double v) const {
  const auto& b = bounds[a];
  double nearest = inf;
  if (box.periodic[a]) {
    if (count[a] < 2) return inf;
    const double L = component(box.length(), a);
    for (int k = 0; k < count[a]; ++k) {
      const double d = std::abs(v - b[k]);
      nearest = std::min({nearest, d, std::abs(L - d)});
    }
    return nearest;
  }
  for (int k = 1; k < count[a]; ++k) nearest = std::min(nearest, std::abs(v - b[k]));
  return nearest;
}

void Bricks::ranks_reaching(const Vec3& p, double reach, int self, std::vector<int>& ranks) const {
  std::array<std::vector<int>, 3> near;  // per axis: the bricks in reach
  for (int a = 0; a < 3; ++a)
    for (int k = 0; k < count[a]; ++k)
      if (distance_along(a, k, component(p, a)) < reach) near[a].push_back(k);
  const auto first = static_cast<std::ptrdiff_t>(ranks.size());
  for (int i : near[0])
    for (int j : near[1])
      for (int k : near[2])
        if (const int r = rank_of({i, j, k}); r != self) ranks.push_back(r);
  std::sort(ranks.begin() + first, ranks.end());
  ranks.erase(std::unique(ranks.begin() + first, ranks.end()), ranks.end());
}

std::vector<int> Bricks::cut_axes() const {
  std::vector<int> axes;
  for (int a = 0; a < 3; ++a)
    if (count[a] > 1) axes.push_back(a);
  return axes;
}

Bricks choose_bricks(int processes, const Box& box, const Vec3& lo, const Vec3& hi, double min_thickness,
                     const Vec3& speed) {
  if (processes < 1) throw std::invalid_argument("a domain split needs at least one process");
  double extent[3], crossing[3];
  const double slowest = std::min({speed.x, speed.y, speed.z});
  for (int a = 0; a < 3; ++a) {
    extent[a] = box.periodic[a] ? component(box.length(), a) : std::max(0.0, component(hi, a) - component(lo, a));
    const double s = component(speed, a);
    crossing[a] = s <= 0.0 ? 1.0 : slowest > 0.0 ? 1.0 + s / slowest : 1e9;
  }
  double best = inf;
  std::array<int, 3> chosen{0, 0, 0};
  for (int px = 1; px <= processes; ++px) {
    if (processes % px) continue;
    for (int py = 1; py <= processes / px; ++py) {
      if ((processes / px) % py) continue;
      const std::array<int, 3> n{px, py, processes / (px * py)};
      double area = 0.0;
      bool fits = true;
      for (int a = 0; a < 3; ++a) {
        if (n[a] == 1) continue;
        fits = fits && extent[a] / n[a] >= min_thickness;
        const int planes = box.periodic[a] ? n[a] : n[a] - 1;
        area += planes * extent[(a + 1) % 3] * extent[(a + 2) % 3] * crossing[a];
      }
      if (fits && area < best) {
        best = area;
        chosen = n;
      }
    }
  }
  if (chosen[0] == 0)
    throw std::invalid_argument("the box cannot be cut into " + std::to_string(processes) +
                                " bricks at least one halo thick: use fewer processes");
  return even_bricks(chosen, box, lo, hi);
}

Bricks even_bricks(const std::array<int, 3>& count, const Box& box, const Vec3& lo, const Vec3& hi) {
  Bricks b;
  b.box = box;
  b.count = count;
  for (int a = 0; a < 3; ++a) {
    const bool periodic = box.periodic[a];
    const double start = periodic ? component(box.lo, a) : component(lo, a);
    const double extent = periodic ? component(box.length(), a) : component(hi, a) - component(lo, a);
    auto& planes = b.bounds[a];
    for (int k = 0; k <= count[a]; ++k) planes.push_back(start + extent * k / count[a]);
    if (!periodic) {
      planes.front() = -inf;
      planes.back() = inf;
    }
  }
  return b;
}

void place_planes(Bricks& bricks, int a, const std::vector<double>& histogram, double lo, double hi, double min_thickness) {
  const int n = bricks.count[a];
  if (n < 2 || histogram.empty()) return;
  double total = 0.0;
  for (double w : histogram) total += w;
  if (!(total > 0.0)) return;
  const double width = (hi - lo) / static_cast<double>(histogram.size());
  auto& planes = bricks.bounds[a];
  const bool periodic = bricks.box.periodic[a];
  double below = 0.0;  // the work of the bins before bin `bin`
  std::size_t bin = 0;
  for (int k = 1; k < n; ++k) {
    const double target = total * k / n;
    while (bin + 1 < histogram.size() && below + histogram[bin] < target) below += histogram[bin++];
    const double inside = histogram[bin] > 0 ? std::clamp((target - below) / histogram[bin], 0.0, 1.0) : 0.5;
    planes[k] = lo + width * (static_cast<double>(bin) + inside);
  }
  // No brick thinner than min_thickness: the interior planes pushed apart from the first one
  // (a periodic axis's, which stays) or from each other.
  for (int k = 1; k < n; ++k) {
    const double floor = periodic || k > 1 ? planes[k - 1] + min_thickness : -inf;
    planes[k] = std::max(planes[k], floor);
  }
  if (periodic)
    for (int k = n - 1; k >= 1; --k) planes[k] = std::min(planes[k], planes[k + 1] - min_thickness);
}

// Sums of small integers and of the work's doubles in a fixed order of bins: the reductions
// give the same histogram on every process.
void place_planes_by_work(Bricks& b, const Particles& p, const std::vector<double>& work, double halo, const Reduction& sum,
                          const Reduction& max) {
  for (int a : b.cut_axes()) {
    double lo, hi;
    if (b.box.periodic[a]) {
      lo = b.bounds[a].front();
      hi = b.bounds[a].back();
    } else {
      std::vector<double> range{-inf, -inf};  // -min, max
      for (std::size_t i = 0; i < p.size(); ++i)
        if (!particle_flags::is_ghost(p.fixed[i])) {
          range[0] = std::max(range[0], -component(p.position(i), a));
          range[1] = std::max(range[1], component(p.position(i), a));
        }
      if (max) max(range);
      lo = -range[0];
      hi = range[1];
      if (!(hi > lo)) continue;
      hi += 1e-9 * (hi - lo);  // the topmost particle in the last bin
    }
    const auto bins = static_cast<std::size_t>(std::clamp(std::ceil((hi - lo) / (0.1 * halo)), 1.0, 1e6));
    std::vector<double> h = work_histogram(p, work, b, a, lo, hi, bins);
    if (sum) sum(h);
    place_planes(b, a, h, lo, hi, halo);
  }
}

Bricks first_bricks(int processes, const Particles& p, const Box& box, double halo, const std::array<int, 3>& counts,
                    bool balance) {
  const Extent e = extent_of(p);
  Bricks b;
  if (counts == std::array<int, 3>{0, 0, 0}) {
    b = choose_bricks(processes, box, e.lo, e.hi, 2.0 * halo, e.speed);
  } else {
    if (counts[0] * counts[1] * counts[2] != processes)
      throw std::invalid_argument("the bricks per axis multiply to " + std::to_string(counts[0] * counts[1] * counts[2]) +
                                  ", not the " + std::to_string(processes) + " processes");
    b = even_bricks(counts, box, e.lo, e.hi);
  }
  if (balance) place_planes_by_work(b, p, {}, halo);
  return b;
}

int most_bricks(int processes, const Particles& p, const Box& box, double halo) {
  const Extent e = extent_of(p);
  for (int n = processes; n > 1; --n) {
    try {
      choose_bricks(n, box, e.lo, e.hi, 2.0 * halo);
      return n;
    } catch (const std::invalid_argument&) {
    }
  }
  return 1;
}

SplitCounts count_split(const Bricks& b, const Particles& p, double halo) {
  const auto n = static_cast<std::size_t>(b.size());
  SplitCounts c{std::vector<std::size_t>(n), std::vector<std::size_t>(n), std::vector<std::size_t>(n),
                std::vector<std::size_t>(n)};
  std::vector<std::vector<char>> linked(n, std::vector<char>(n, 0));
  std::vector<int> reaching;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const int owner = b.owner(p.position(i));
    ++c.own[owner];
    reaching.clear();
    b.ranks_reaching(p.position(i), halo, owner, reaching);
    for (const int r : reaching) {
      ++c.ghosts[r];
      if (!p.fixed[i]) c.update_bytes[r] += ghost_update_words * sizeof(double);
      linked[r][owner] = 1;
    }
  }
  for (std::size_t r = 0; r < n; ++r)
    for (std::size_t q = 0; q < n; ++q) c.peers[r] += linked[r][q];
  return c;
}

}  // namespace centridem::parallel
