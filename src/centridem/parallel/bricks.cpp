#include "centridem/parallel/bricks.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace centridem::parallel {

namespace {

constexpr double inf = std::numeric_limits<double>::infinity();

}  // namespace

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

}  // namespace centridem::parallel
