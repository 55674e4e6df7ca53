#pragma once
// Does a quantity that the steady-state detector called steady still drift? A straight line
// fitted to a time series by block means: the samples, in time order, are cut into `blocks`
// runs of (nearly) equal length, each run's mean time and mean value is one point, and the
// line is the least-squares fit through those points. Block means a good deal longer than the
// series' correlation time are close to independent, so the scatter of the points about the
// line gives an honest standard error for the slope, where the raw samples would not.
#include <cmath>
#include <optional>
#include <vector>

namespace centridem::measure {

struct Trend {
  double slope = 0;        // units of y per unit of t
  double slope_error = 0;  // standard error of the slope from the block means' scatter
  double mean = 0;         // mean of y over the samples
  double duration = 0;     // from the first to the last sample, units of t
  // The change the line makes over the series, relative to the mean (and its error).
  double relative_change() const { return slope * duration / mean; }
  double relative_change_error() const { return slope_error * duration / std::abs(mean); }
};

// nullopt with fewer than 3 blocks, fewer samples than blocks, or t and y of different lengths.
std::optional<Trend> block_trend(const std::vector<double>& t, const std::vector<double>& y, int blocks);

}  // namespace centridem::measure
