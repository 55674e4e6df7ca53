#pragma once
// Power laws y = prefactor N^exponent fitted by least squares on (ln N, ln y): the scaling
// exponents of a sweep (I ~ N^a, u(h) ~ N^b) and the I(N) the design command interpolates.
#include <cstddef>
#include <optional>
#include <vector>

namespace centridem::theory {

struct PowerLaw {
  double exponent = 0, prefactor = 0;
  std::optional<double> error;              // standard error from the scatter (3 points or more)
  std::optional<double> error_from_points;  // from the points' own uncertainties, when given
  double r2 = 0;                            // in log space; NaN when every ln y is equal
  std::size_t n = 0;
};

// Points with N <= 0 or y <= 0 (or not finite) are left out; nullopt below 2 distinct N.
std::optional<PowerLaw> fit_power_law(const std::vector<double>& N, const std::vector<double>& y,
                                      const std::vector<double>& y_error = {});

}  // namespace centridem::theory
