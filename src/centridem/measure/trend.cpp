#include "centridem/measure/trend.hpp"

#include <cmath>
#include <cstddef>

namespace centridem::measure {

std::optional<Trend> block_trend(const std::vector<double>& t, const std::vector<double>& y, int blocks) {
  const std::size_t n = t.size(), B = blocks > 0 ? static_cast<std::size_t>(blocks) : 0;
  if (B < 3 || y.size() != n || n < B) return std::nullopt;
  std::vector<double> bt(B, 0.0), by(B, 0.0);
  Trend tr;
  for (std::size_t b = 0; b < B; ++b) {
    const std::size_t first = b * n / B, last = (b + 1) * n / B;
    for (std::size_t k = first; k < last; ++k) {
      bt[b] += t[k] / static_cast<double>(last - first);
      by[b] += y[k] / static_cast<double>(last - first);
    }
  }
  for (std::size_t k = 0; k < n; ++k) tr.mean += y[k] / static_cast<double>(n);
  tr.duration = t.back() - t.front();
  double mt = 0, my = 0;
  for (std::size_t b = 0; b < B; ++b) {
    mt += bt[b] / static_cast<double>(B);
    my += by[b] / static_cast<double>(B);
  }
  double stt = 0, sty = 0;
  for (std::size_t b = 0; b < B; ++b) {
    stt += (bt[b] - mt) * (bt[b] - mt);
    sty += (bt[b] - mt) * (by[b] - my);
  }
  if (!(stt > 0)) return std::nullopt;
  tr.slope = sty / stt;
  double ssr = 0;
  for (std::size_t b = 0; b < B; ++b) ssr += std::pow(by[b] - my - tr.slope * (bt[b] - mt), 2);
  tr.slope_error = std::sqrt(ssr / static_cast<double>(B - 2) / stt);
  return tr;
}

}  // namespace centridem::measure
