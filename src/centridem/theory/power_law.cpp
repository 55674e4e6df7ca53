#include "centridem/theory/power_law.hpp"

#include <algorithm>
#include <cmath>
#include <set>

namespace centridem::theory {

std::optional<PowerLaw> fit_power_law(const std::vector<double>& N, const std::vector<double>& y,
                                      const std::vector<double>& y_error) {
  std::vector<double> xs, ys, ws;
  for (std::size_t k = 0; k < N.size() && k < y.size(); ++k) {
    if (!(N[k] > 0 && y[k] > 0 && std::isfinite(N[k]) && std::isfinite(y[k]))) continue;
    xs.push_back(std::log(N[k]));
    ys.push_back(std::log(y[k]));
    const double e = k < y_error.size() ? y_error[k] / y[k] : std::nan("");
    ws.push_back(std::isfinite(e) && e > 0 ? 1 / (e * e) : std::nan(""));
  }
  const std::size_t n = xs.size();
  if (n < 2 || std::set<double>(xs.begin(), xs.end()).size() < 2) return std::nullopt;
  double mx = 0, my = 0;
  for (std::size_t k = 0; k < n; ++k) { mx += xs[k] / n; my += ys[k] / n; }
  double sxx = 0, sxy = 0;
  for (std::size_t k = 0; k < n; ++k) { sxx += (xs[k] - mx) * (xs[k] - mx); sxy += (xs[k] - mx) * (ys[k] - my); }
  PowerLaw p;
  p.n = n;
  p.exponent = sxy / sxx;
  p.prefactor = std::exp(my - p.exponent * mx);
  double ssr = 0, syy = 0;
  for (std::size_t k = 0; k < n; ++k) {
    ssr += std::pow(ys[k] - (my + p.exponent * (xs[k] - mx)), 2);
    syy += (ys[k] - my) * (ys[k] - my);
  }
  p.r2 = syy > 0 ? 1 - ssr / syy : std::nan("");
  if (n > 2) p.error = std::sqrt(ssr / static_cast<double>(n - 2) / sxx);
  // The OLS slope is sum c_k y_k with c_k = (x_k - mean x) / Sxx: its variance from the
  // points' own variances is sum c_k^2 / w_k.
  if (std::all_of(ws.begin(), ws.end(), [](double w) { return std::isfinite(w); })) {
    double var = 0;
    for (std::size_t k = 0; k < n; ++k) var += std::pow((xs[k] - mx) / sxx, 2) / ws[k];
    p.error_from_points = std::sqrt(var);
  }
  return p;
}

}  // namespace centridem::theory
