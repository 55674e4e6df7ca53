#include "centridem/neighbor/neighbor_list.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>

#include "centridem/core/simd.hpp"
#include "centridem/core/vector_clones.hpp"

#if defined(CENTRIDEM_HAS_AVX2_TARGET)
#include <immintrin.h>
#endif

namespace centridem {

namespace {

// One vector loop of reductions (their values do not depend on the order): the displacements'
// largest size and range, and with a field f, the largest |displacement - scale f_i|^2.
template <bool offsets>
[[gnu::always_inline]] inline NeighborList::Drift drift_pass(const Particles& p, const Box& box,
                                                            const double* __restrict x0, const double* __restrict y0,
                                                            const double* __restrict z0, std::size_t begin,
                                                            std::size_t end, const NeighborList::Field* field) {
  const Vec3 L = box.length(), half = box.image_half_lengths();
  const double* __restrict x = p.x.data();
  const double* __restrict y = p.y.data();
  const double* __restrict z = p.z.data();
  const double* __restrict sx = offsets ? field->sx.data() : nullptr;
  const double* __restrict sy = offsets ? field->sy.data() : nullptr;
  const double* __restrict sz = offsets ? field->sz.data() : nullptr;
  const double scale = offsets ? field->scale : 0.0;
  constexpr double inf = NeighborList::Drift::inf;
  double largest2 = 0, lx = inf, ly = inf, lz = inf, hx = -inf, hy = -inf, hz = -inf, offset2 = 0;
#pragma omp simd reduction(max : largest2, hx, hy, hz, offset2) reduction(min : lx, ly, lz)
  for (std::size_t i = begin; i < end; ++i) {
    const double dx = Box::nearest_wrapped_image(x[i] - x0[i], half.x, L.x);
    const double dy = Box::nearest_wrapped_image(y[i] - y0[i], half.y, L.y);
    const double dz = Box::nearest_wrapped_image(z[i] - z0[i], half.z, L.z);
    largest2 = std::max(largest2, dx * dx + dy * dy + dz * dz);
    lx = std::min(lx, dx); ly = std::min(ly, dy); lz = std::min(lz, dz);
    hx = std::max(hx, dx); hy = std::max(hy, dy); hz = std::max(hz, dz);
    if constexpr (offsets) {
      const double ex = dx - scale * sx[i], ey = dy - scale * sy[i], ez = dz - scale * sz[i];
      offset2 = std::max(offset2, ex * ex + ey * ey + ez * ez);
    }
  }
  NeighborList::Drift d;
  d.largest2 = largest2;
  d.lo = {lx, ly, lz};
  d.hi = {hx, hy, hz};
  d.offset2 = offset2;
  d.lipschitz = offsets ? std::abs(scale) * field->lipschitz : inf;
  return d;
}
// (Called only in this file: clang emits no plain symbol for a function with clones for
// other files to call.)
CENTRIDEM_VECTOR_CLONES
NeighborList::Drift drift_of(const Particles& p, const Box& box, const double* x0, const double* y0, const double* z0,
                             std::size_t begin, std::size_t end) {
  return drift_pass<false>(p, box, x0, y0, z0, begin, end, nullptr);
}
CENTRIDEM_VECTOR_CLONES
NeighborList::Drift drift_from(const Particles& p, const Box& box, const double* x0, const double* y0,
                               const double* z0, std::size_t begin, std::size_t end, const NeighborList::Field& f) {
  return drift_pass<true>(p, box, x0, y0, z0, begin, end, &f);
}

void add_to_layers(const Particles& p, const Box& box, const double* x0, const double* y0, const double* z0,
                   std::size_t begin, std::size_t end, NeighborList::Layers& layers) {
  const Vec3 L = box.length(), half = box.image_half_lengths();
  const double last = static_cast<double>(layers.sums.size() / 4 - 1);
  for (std::size_t i = begin; i < end; ++i) {
    // Truncation of a non-negative value: floor without a call to it.
    const auto l = static_cast<std::size_t>(std::clamp((y0[i] - layers.y_lo) * layers.inv_width, 0.0, last));
    double* sum = layers.sums.data() + 4 * l;
    sum[0] += Box::nearest_wrapped_image(p.x[i] - x0[i], half.x, L.x);
    sum[1] += Box::nearest_wrapped_image(p.y[i] - y0[i], half.y, L.y);
    sum[2] += Box::nearest_wrapped_image(p.z[i] - z0[i], half.z, L.z);
    sum[3] += 1.0;
  }
}

}  // namespace

void NeighborList::Layers::reset(const Box& box, double width) {
  const double height = box.length().y;
  const bool layered = !box.periodic[1] && width > 0 && std::isfinite(height);
  const auto count = layered ? static_cast<std::size_t>(std::ceil(height / width)) : 0;
  const bool usable = count >= 2 && count <= 100000;
  y_lo = usable ? box.lo.y : 0.0;
  inv_width = usable ? 1.0 / width : 0.0;
  sums.assign(usable ? 4 * count : 0, 0.0);
}

void NeighborList::Layers::merge(const Layers& o) {
  for (std::size_t k = 0; k < sums.size() && k < o.sums.size(); ++k) sums[k] += o.sums[k];
}

NeighborList::Profile NeighborList::profile_of(const Layers& layers) {
  Profile s;
  const std::size_t n = layers.sums.size() / 4;
  std::vector<std::size_t> filled;
  for (std::size_t l = 0; l < n; ++l)
    if (layers.sums[4 * l + 3] > 0) filled.push_back(l);
  if (n < 2 || filled.empty()) return s;
  s.y_lo = layers.y_lo;
  s.inv_width = layers.inv_width;
  s.sx.resize(n);
  s.sy.resize(n);
  s.sz.resize(n);
  auto mean = [&](std::size_t l, int c) { return layers.sums[4 * l + c] / layers.sums[4 * l + 3]; };
  // The layers' means; an empty layer gets the value on the line between its filled
  // neighbours (or the nearest one's beyond the filled ones), which adds no steeper slope.
  for (std::size_t l = 0; l < n; ++l) {
    const auto next = std::lower_bound(filled.begin(), filled.end(), l);
    std::size_t a = 0, b = 0;
    if (next == filled.end()) a = b = filled.back();
    else if (*next == l || next == filled.begin()) a = b = *next;
    else a = *(next - 1), b = *next;
    const double w = a == b ? 0.0 : static_cast<double>(l - a) / static_cast<double>(b - a);
    s.sx[l] = mean(a, 0) + w * (mean(b, 0) - mean(a, 0));
    s.sy[l] = mean(a, 1) + w * (mean(b, 1) - mean(a, 1));
    s.sz[l] = mean(a, 2) + w * (mean(b, 2) - mean(a, 2));
  }
  for (std::size_t l = 0; l + 1 < n; ++l) {
    const Vec3 step{s.sx[l + 1] - s.sx[l], s.sy[l + 1] - s.sy[l], s.sz[l + 1] - s.sz[l]};
    s.lipschitz = std::max(s.lipschitz, std::sqrt(norm2(step)) * s.inv_width);
  }
  return s;
}

void NeighborList::Field::resize(std::size_t n) {
  sx.resize(n);
  sy.resize(n);
  sz.resize(n);
}

void NeighborList::evaluate(const Profile& s, const double* y0, std::size_t begin, std::size_t end, Field& field) {
  if (s.empty()) {  // the zero field
    for (auto* column : {&field.sx, &field.sy, &field.sz}) std::fill(column->begin() + begin, column->begin() + end, 0.0);
    return;
  }
  const double below_top = static_cast<double>(s.sx.size() - 2);
  for (std::size_t i = begin; i < end; ++i) {
    // On the line through the centres of layers l and l + 1, the nearest pair of centres
    // (beyond the first and the last, the end segments' lines: no steeper slope).
    const double f = (y0[i] - s.y_lo) * s.inv_width - 0.5;
    const int l = static_cast<int>(std::min(std::max(f, 0.0), below_top));
    const double w = f - l;
    field.sx[i] = s.sx[l] + w * (s.sx[l + 1] - s.sx[l]);
    field.sy[i] = s.sy[l] + w * (s.sy[l + 1] - s.sy[l]);
    field.sz[i] = s.sz[l] + w * (s.sz[l + 1] - s.sz[l]);
  }
}

NeighborList::Drift NeighborList::drift_since(const Particles& p, const Box& box, const double* x0, const double* y0,
                                              const double* z0, std::size_t begin, std::size_t end,
                                              const Field* field, Layers* layers) {
  // No field, no third test.
  const Drift d = field ? drift_from(p, box, x0, y0, z0, begin, end, *field) : drift_of(p, box, x0, y0, z0, begin, end);
  if (layers && !layers->sums.empty()) add_to_layers(p, box, x0, y0, z0, begin, end, *layers);
  return d;
}

void NeighborList::Drift::merge(const Drift& o) {
  largest2 = std::max(largest2, o.largest2);
  lo = {std::min(lo.x, o.lo.x), std::min(lo.y, o.lo.y), std::min(lo.z, o.lo.z)};
  hi = {std::max(hi.x, o.hi.x), std::max(hi.y, o.hi.y), std::max(hi.z, o.hi.z)};
  offset2 = std::max(offset2, o.offset2);
  lipschitz = std::max(lipschitz, o.lipschitz);
}

NeighborList::Drift NeighborList::drift(const Particles& p, const Box& box, std::size_t begin, std::size_t end,
                                        const Field* field, Layers* layers) const {
  constexpr double inf = Drift::inf;
  if (x0_.size() != p.size()) {
    Drift d;
    d.largest2 = inf;
    d.lo = {-inf, -inf, -inf};
    d.hi = {inf, inf, inf};
    return d;
  }
  return drift_since(p, box, x0_.data(), y0_.data(), z0_.data(), begin, end, field, layers);
}

bool NeighborList::may_have_closed(const Drift& d, double from_gap, double to_gap, double r_max) {
  const double closing = from_gap - to_gap;
  const double limit2 = 0.25 * closing * closing;
  if (d.largest2 <= limit2 || 0.25 * norm2(d.hi - d.lo) <= limit2) return false;
  if (!(d.lipschitz < 1.0)) return true;
  const double room = closing - d.lipschitz * (from_gap + 2.0 * r_max);
  return !(room > 0 && 4.0 * d.offset2 < room * room);
}

double NeighborList::cutoff(const Particles& p) const {
  const double r_max = p.size() ? *std::max_element(p.radius.begin(), p.radius.end()) : 0.0;
  return 2.0 * r_max + skin_;
}

void NeighborList::build(const Particles& p, const Box& box, int t, int T) {
  const std::size_t n = p.size();
#pragma omp single
  {
    const double reach = cutoff(p);
    r_max_ = 0.5 * (reach - skin_);
    const Vec3 L = box.length();
    // A periodic direction needs at least three cells, or the 27-cell stencil would visit
    // the same neighbour cell twice; such small boxes fall back to the all-pairs search.
    bool cells_ok = n > 64;
    for (int d = 0; d < 3; ++d) {
      const double len = component(L, d);
      if (box.periodic[d] && std::floor(len / reach) < 3) cells_ok = false;
    }
    grid_.reset();
    if (cells_ok) grid_.emplace(p, box, reach);
    offsets_.assign(n + 1, 0);
    found_.resize(static_cast<std::size_t>(T));
  }
  const std::size_t begin = n * t / T, end = n * (t + 1) / T;
  std::vector<std::uint32_t>& mine = found_[t].partners;
  mine.clear();
  for (std::size_t i = begin; i < end; ++i) {
    const std::size_t before = mine.size();
    find_partners(p, box, i, mine);
    offsets_[i + 1] = static_cast<std::uint32_t>(mine.size() - before);
  }
#pragma omp barrier
#pragma omp single
  {
    for (std::size_t i = 0; i < n; ++i) offsets_[i + 1] += offsets_[i];
    partners_.resize(offsets_[n]);
    owners_.resize(offsets_[n]);
    x0_.resize(n);
    y0_.resize(n);
    z0_.resize(n);
    ++builds_;
  }
  std::copy(mine.begin(), mine.end(), partners_.begin() + offsets_[begin]);
  for (std::size_t i = begin; i < end; ++i) {
    std::fill(owners_.begin() + offsets_[i], owners_.begin() + offsets_[i + 1], static_cast<std::uint32_t>(i));
    x0_[i] = p.x[i];
    y0_[i] = p.y[i];
    z0_[i] = p.z[i];
  }
#pragma omp barrier
}

// The grid's cells taken with the longest periodic direction slowest (z on a tie, as in the
// search grid's own order): the blocks of a thread team are then slabs across that
// direction, as thick as they can be, and the fewest particles have partners in another
// thread's block, whose data moves between the cores' caches every step (docs/results/performance/log-2026-12-14-to-24.md,
// 2026-12-17, commit 8ba6c98). Within a cell, the particles' index order (counting sort):
// deterministic.
std::vector<std::uint32_t> NeighborList::spatial_order(const Particles& p, const Box& box) const {
  const Grid grid(p, box, cutoff(p));
  const Vec3 L = box.length();
  const std::array<double, 3> len{L.x, L.y, L.z};
  int slowest = 2;
  for (int d : {0, 1})
    if (box.periodic[d] && (!box.periodic[slowest] || len[d] > len[slowest])) slowest = d;
  // Then y, the height (z if y is the slowest), then the remaining direction fastest.
  const int middle = slowest == 1 ? 2 : 1, fastest = 3 - slowest - middle;
  const auto& cells = grid.cells;
  std::vector<std::uint32_t> key(p.size()), start(grid.start.size(), 0);
  for (std::size_t i = 0; i < p.size(); ++i) {
    const std::uint32_t c = grid.cell_of[i];
    const std::array<std::size_t, 3> at{c % cells[0], (c / cells[0]) % cells[1], c / (static_cast<std::size_t>(cells[0]) * cells[1])};
    key[i] = static_cast<std::uint32_t>((at[slowest] * cells[middle] + at[middle]) * cells[fastest] + at[fastest]);
    ++start[key[i] + 1];
  }
  for (std::size_t c = 0; c + 1 < start.size(); ++c) start[c + 1] += start[c];
  std::vector<std::uint32_t> order(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) order[start[key[i]]++] = static_cast<std::uint32_t>(i);
  return order;
}

// Cells of at least the cutoff in each direction; particles listed cell by cell (counting
// sort, so the order within a cell is the particles' index order: deterministic).
NeighborList::Grid::Grid(const Particles& p, const Box& box, double cutoff) {
  const std::size_t n = p.size();
  const Vec3 L = box.length();
  const std::array<double, 3> len{L.x, L.y, L.z};
  const std::array<double, 3> lo{box.lo.x, box.lo.y, box.lo.z};
  std::array<double, 3> inv_cell{};
  for (int d = 0; d < 3; ++d) {
    cells[d] = std::max(1, static_cast<int>(std::floor(len[d] / cutoff)));
    inv_cell[d] = cells[d] / len[d];
  }
  auto cell_coord = [&](double v, int d) {
    // Positions outside a bounded direction (a particle pressed into a wall) go to the edge cell.
    const int c = static_cast<int>(std::floor((v - lo[d]) * inv_cell[d]));
    return std::clamp(c, 0, cells[d] - 1);
  };
  const std::size_t n_cells = static_cast<std::size_t>(cells[0]) * cells[1] * cells[2];
  cell_of.resize(n);
  start.assign(n_cells + 1, 0);
  members.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const int cx = cell_coord(p.x[i], 0), cy = cell_coord(p.y[i], 1), cz = cell_coord(p.z[i], 2);
    cell_of[i] = static_cast<std::uint32_t>((static_cast<std::size_t>(cz) * cells[1] + cy) * cells[0] + cx);
    ++start[cell_of[i] + 1];
  }
  for (std::size_t c = 0; c < n_cells; ++c) start[c + 1] += start[c];
  std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
  for (std::size_t i = 0; i < n; ++i) members[fill[cell_of[i]]++] = static_cast<std::uint32_t>(i);
  // Padded: the candidate test reads runs in blocks of 4 and drops the lanes past a run's end.
  members.resize(n + padding);
  x.resize(n + padding);
  y.resize(n + padding);
  z.resize(n + padding);
  radius.resize(n + padding);
  fixed.resize(n + padding);
  for (std::size_t k = 0; k < n; ++k) {
    const std::uint32_t i = members[k];
    x[k] = p.x[i];
    y[k] = p.y[i];
    z[k] = p.z[i];
    radius[k] = p.radius[i];
    fixed[k] = p.fixed[i];
  }
}

#if defined(CENTRIDEM_HAS_AVX2_TARGET)
// The scalar candidate test of find_partners, on 4 of the grid's copies at a time, the kept
// ones packed to the front and stored (4 words at `found`, of which the kept count). The same
// arithmetic in the same order, so the same pairs.
CENTRIDEM_AVX2_TARGET std::uint32_t* NeighborList::near_partners_avx2(const Grid& grid, const Candidates& c,
                                                                     std::uint32_t begin, std::uint32_t end,
                                                                     std::uint32_t* found) {
  const __m256d xi = _mm256_set1_pd(c.x), yi = _mm256_set1_pd(c.y), zi = _mm256_set1_pd(c.z);
  const __m256d reach_i = _mm256_set1_pd(c.reach);
  const __m256d half[3] = {_mm256_set1_pd(c.half.x), _mm256_set1_pd(c.half.y), _mm256_set1_pd(c.half.z)};
  const __m256d minus_half[3] = {_mm256_set1_pd(-c.half.x), _mm256_set1_pd(-c.half.y), _mm256_set1_pd(-c.half.z)};
  const __m256d length[3] = {_mm256_set1_pd(c.length.x), _mm256_set1_pd(c.length.y), _mm256_set1_pd(c.length.z)};
  // owns(i, j, n) for 32-bit indices: ahead = j - i (+ n if j < i); 2 ahead < n, or 2 ahead
  // == n and i < j. (2 ahead fits a signed 32-bit lane for n below 2^30 particles, some
  // 300 GB of them.)
  const __m128i i = _mm_set1_epi32(static_cast<int>(c.i)), n = _mm_set1_epi32(static_cast<int>(c.n));
  const __m128i fixed_i = _mm_set1_epi32(c.fixed ? -1 : 0);
  for (std::uint32_t k = begin; k < end; k += 4) {
    const __m128i j = _mm_loadu_si128(reinterpret_cast<const __m128i*>(grid.members.data() + k));
    const __m128i behind = _mm_cmpgt_epi32(i, j);
    const __m128i ahead2 = _mm_slli_epi32(_mm_add_epi32(_mm_sub_epi32(j, i), _mm_and_si128(behind, n)), 1);
    const __m128i owned =
        _mm_andnot_si128(_mm_cmpeq_epi32(j, i),
                         _mm_or_si128(_mm_cmpgt_epi32(n, ahead2), _mm_andnot_si128(behind, _mm_cmpeq_epi32(ahead2, n))));
    std::int32_t fixed4;
    std::memcpy(&fixed4, grid.fixed.data() + k, 4);
    const __m128i fixed_j = _mm_cmpgt_epi32(_mm_cvtepu8_epi32(_mm_cvtsi32_si128(fixed4)), _mm_setzero_si128());
    const __m128i keep_pair = _mm_andnot_si128(_mm_and_si128(fixed_i, fixed_j), owned);
    const __m256d xyz[3] = {_mm256_sub_pd(_mm256_loadu_pd(grid.x.data() + k), xi),
                            _mm256_sub_pd(_mm256_loadu_pd(grid.y.data() + k), yi),
                            _mm256_sub_pd(_mm256_loadu_pd(grid.z.data() + k), zi)};
    __m256d d[3];
    for (int a = 0; a < 3; ++a) {  // Box::nearest_wrapped_image
      const __m256d v = _mm256_blendv_pd(xyz[a], _mm256_sub_pd(xyz[a], length[a]), _mm256_cmp_pd(xyz[a], half[a], _CMP_GT_OQ));
      d[a] = _mm256_blendv_pd(v, _mm256_add_pd(v, length[a]), _mm256_cmp_pd(v, minus_half[a], _CMP_LT_OQ));
    }
    const __m256d d2 = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(d[0], d[0]), _mm256_mul_pd(d[1], d[1])), _mm256_mul_pd(d[2], d[2]));
    const __m256d reach = _mm256_add_pd(reach_i, _mm256_loadu_pd(grid.radius.data() + k));
    const unsigned near = static_cast<unsigned>(_mm256_movemask_pd(_mm256_cmp_pd(d2, _mm256_mul_pd(reach, reach), _CMP_LT_OQ)));
    const unsigned valid = end - k >= 4 ? 0xfu : (1u << (end - k)) - 1u;
    const unsigned keep = near & valid & static_cast<unsigned>(_mm_movemask_ps(_mm_castsi128_ps(keep_pair)));
    const __m128i move = _mm_load_si128(reinterpret_cast<const __m128i*>(simd::compress_table.words[keep]));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(found), _mm_castps_si128(_mm_permutevar_ps(_mm_castsi128_ps(j), move)));
    found += __builtin_popcount(keep);
  }
  return found;
}
#endif

void NeighborList::find_partners(const Particles& p, const Box& box, std::size_t i,
                                 std::vector<std::uint32_t>& out) const {
  const std::size_t first = out.size(), n = p.size();
  const Vec3 L = box.length(), half = box.image_half_lengths();
  const double xi = p.x[i], yi = p.y[i], zi = p.z[i], reach_i = p.radius[i] + skin_;
  const bool fixed_i = p.fixed[i] != 0;
  auto near = [&](double x, double y, double z, double radius) {
    const double dx = Box::nearest_wrapped_image(x - xi, half.x, L.x);
    const double dy = Box::nearest_wrapped_image(y - yi, half.y, L.y);
    const double dz = Box::nearest_wrapped_image(z - zi, half.z, L.z);
    const double reach = reach_i + radius;
    return dx * dx + dy * dy + dz * dz < reach * reach;
  };
  if (!grid_) {
    for (std::size_t j = 0; j < n; ++j) {
      if (!owns(i, j, n) || (fixed_i && p.fixed[j])) continue;
      if (near(p.x[j], p.y[j], p.z[j], p.radius[j])) out.push_back(static_cast<std::uint32_t>(j));
    }
    return;
  }
  // The 27 neighbour cells are 9 rows of 3 cells along x. A row's cells are consecutive in
  // cell order, so their members are one run of the grid's copies (two where the row wraps
  // around a periodic x), read in order and tested without branches: faster than walking
  // cell by cell, as a cell holds only a particle or two.
  const Grid& grid = *grid_;
  const auto& cells = grid.cells;
  const std::uint32_t c = grid.cell_of[i];
  const int cx = static_cast<int>(c % cells[0]);
  const int cy = static_cast<int>((c / cells[0]) % cells[1]);
  const int cz = static_cast<int>(c / (static_cast<std::size_t>(cells[0]) * cells[1]));
  // The runs [begin, end) of the grid's copies to test, and how many they hold.
  std::array<std::array<std::uint32_t, 2>, 18> runs;
  int run_count = 0;
  std::size_t candidates = 0;
  auto add_run = [&](std::size_t row, int x0, int x1) {  // cells x0..x1 of the row
    const std::uint32_t begin = grid.start[row + x0], end = grid.start[row + x1 + 1];
    runs[run_count++] = {begin, end};
    candidates += end - begin;
  };
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy) {
      std::array<int, 2> yz{cy + dy, cz + dz};
      bool inside = true;
      for (int e = 0; e < 2; ++e) {
        const int d = e + 1;
        if (yz[e] >= 0 && yz[e] < cells[d]) continue;
        if (box.periodic[d]) yz[e] = (yz[e] + cells[d]) % cells[d];
        else inside = false;
      }
      if (!inside) continue;
      const std::size_t row = (static_cast<std::size_t>(yz[1]) * cells[1] + yz[0]) * cells[0];
      if (!box.periodic[0]) {
        add_run(row, std::max(cx - 1, 0), std::min(cx + 1, cells[0] - 1));
      } else if (cx == 0) {  // a periodic x has at least 3 cells
        add_run(row, cells[0] - 1, cells[0] - 1);
        add_run(row, 0, 1);
      } else if (cx == cells[0] - 1) {
        add_run(row, cx - 1, cx);
        add_run(row, 0, 0);
      } else {
        add_run(row, cx - 1, cx + 1);
      }
    }
  out.resize(first + candidates + Grid::padding);  // the vector test stores 4 at a time
  std::uint32_t* found = out.data() + first;
#if defined(CENTRIDEM_HAS_AVX2_TARGET)
  if (simd::cpu_has_avx2()) {
    const Candidates c{xi, yi, zi, reach_i, static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(n), fixed_i, half, L};
    for (int r = 0; r < run_count; ++r) found = near_partners_avx2(grid, c, runs[r][0], runs[r][1], found);
  } else
#endif
  {
    for (int r = 0; r < run_count; ++r)
      for (std::uint32_t k = runs[r][0]; k < runs[r][1]; ++k) {
        const std::uint32_t j = grid.members[k];
        const bool both_fixed = fixed_i && grid.fixed[k];
        const unsigned keep = static_cast<unsigned>(owns(i, j, n)) & static_cast<unsigned>(!both_fixed) &
                              static_cast<unsigned>(near(grid.x[k], grid.y[k], grid.z[k], grid.radius[k]));
        *found = j;
        found += keep;
      }
  }
  out.resize(static_cast<std::size_t>(found - out.data()));
  // Sorted partners make the force summation order independent of the cell layout.
  std::sort(out.begin() + static_cast<std::ptrdiff_t>(first), out.end());
}

}  // namespace centridem
