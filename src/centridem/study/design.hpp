#pragma once
// `centridem design`: what a planned centrifuge experiment on a granular chute flow will see
// (PHYSICS.md sections 3, 6, 8), before it is built. The flow and curvature formulas come
// from theory/; this layer adds the centrifuge scaling laws, the warning thresholds, the
// inputs (flags, a small TOML file, a sweep's results.csv) and the report. docs/design.md
// documents every key and threshold.
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "centridem/theory/curvature.hpp"
#include "centridem/theory/mu_i.hpp"

namespace centridem::study {

// Warning thresholds, in k = (1/3) I phi u_co/u*, the relative Coriolis correction of the
// surface velocity, unless named otherwise (derivations in docs/design.md).
inline constexpr double design_min_R_over_h = 50.0;          // curvature_ok: R/h >= this
inline constexpr double design_coriolis_dominates_k = 0.25;  // 2 omega u_B(h) = g_eff cos zeta
inline constexpr double design_dilating_closed_form_k = 0.5; // local closed form: p(h) = 0
inline constexpr double design_dilating_liftoff_k = 1.0;     // column model: no steady flow
inline constexpr double design_max_froude = 1.0;             // supercritical above
inline constexpr double design_max_end_deviation_deg = 1.0;  // local slope change at the ends
// With --results and no --scenario, of a sweep with several fields: the rows of this one.
inline constexpr const char* design_default_scenario = "centrifugal+coriolis";

/// One value of the design as given, with where it came from ("--radius" or "file: radius"),
/// so that an error names what the user typed.
template <class T>
struct DesignValue {
  T value{};
  std::string origin;
};

/// The design's inputs as given, every one optional (flags and the file each fill one).
struct DesignSpec {
  std::optional<DesignValue<double>> radius, N, omega, slope_deg, diameter, depth, length, phi,
      inertial_number, density;
  std::optional<DesignValue<int>> sense;
  std::optional<DesignValue<std::filesystem::path>> results;
  std::optional<DesignValue<std::string>> scenario;
};

/// Parses a design file: flat TOML keys named as the flags with '_' for '-' (radius, N,
/// omega, sense, slope, diameter, depth, length, phi, inertial_number, results, scenario,
/// density). `results` is taken relative to the file's folder `base_dir`. Throws
/// io::CaseError naming the file and key (syntax, unknown key, wrong type).
DesignSpec parse_design_toml(const std::string& text, const std::string& source,
                             const std::filesystem::path& base_dir = {});
DesignSpec load_design_file(const std::filesystem::path& file);

/// "+1", "1", "compressive" -> +1; "-1", "dilating" -> -1; nullopt otherwise.
std::optional<int> parse_sense(const std::string& text);

/// I(N) = a N^b fitted by least squares of ln I on ln N.
struct PowerLawFit {
  double a = 0.0, b = 0.0;
  double r2 = 0.0;  ///< in log space (NaN if every ln I is equal)
  std::size_t points = 0;
  double N_min = 0.0, N_max = 0.0;
  double at(double N) const;
};

/// Throws std::invalid_argument unless there are >= 2 points, all positive and finite,
/// at >= 2 distinct N.
PowerLawFit fit_power_law(const std::vector<double>& N, const std::vector<double>& I);

/// One case of a sweep as the per-radius fits see it: its radius (if it has one), N and one
/// fitted I (I_fit or a model's fit_<model>_I).
struct RadiusPoint {
  std::optional<double> log_R_over_H0;  ///< the sweep's radius parameter; none without a radius (Ng)
  double R_over_h = 0.0;                ///< the case's own R/h (its h is measured); unused without a radius
  double N = 0.0;
  double I = 0.0;
};

/// The cases of a sweep at one radius, I(N) = a N^b fitted over their N. With Coriolis, I
/// changes several-fold across radii at one N, so each radius has its own fit.
struct RadiusFit {
  std::optional<double> log_R_over_H0;  ///< none: the cases have no radius (Ng)
  /// exp of the mean ln(R_over_h) of the cases (R/h varies a little with N as h does): the
  /// group's abscissa for the interpolation in R/h; NaN without a radius.
  double R_over_h = std::numeric_limits<double>::quiet_NaN();
  PowerLawFit fit;
};

/// Groups the points by log_R_over_H0 and fits each group; sorted by R_over_h. Points
/// without a radius form one group, alone. Throws std::invalid_argument (naming the group)
/// if there are no points, if points with and without a radius are mixed, if a group has too
/// few points for fit_power_law or if two groups share one R_over_h.
std::vector<RadiusFit> fit_per_radius(const std::vector<RadiusPoint>& points);

/// I at a design's N and R/h from per-radius fits: each group's power law at N, ln I
/// interpolated linearly in ln(R/h) between the two groups that bracket R/h. Outside the
/// groups' R/h range (or with one group) the nearest group alone; outside a used group's N
/// range its power law is extrapolated. Both are flagged so that the report can warn.
struct InterpolatedI {
  double I = 0.0;
  std::vector<RadiusFit> groups;  ///< the 1 or 2 groups used
  std::vector<double> weights;    ///< their weights in ln I, summing to 1
  /// R/h range the sweep's groups cover (NaN without a radius)
  double R_over_h_min = std::numeric_limits<double>::quiet_NaN();
  double R_over_h_max = std::numeric_limits<double>::quiet_NaN();
  double N_min = 0.0, N_max = 0.0;  ///< N range inside every used group's fit
  bool R_over_h_outside = false;    ///< R/h outside [R_over_h_min, R_over_h_max]
  bool N_outside = false;           ///< N outside [N_min, N_max]
};

/// Throws std::invalid_argument if `fits` is empty.
InterpolatedI interpolate_I(const std::vector<RadiusFit>& fits, double N, double R_over_h);

/// One Coriolis model's profile fits in a sweep (columns fit_<model>_I and fit_<model>_r2).
struct CoriolisModelFits {
  theory::CoriolisModel model = theory::CoriolisModel::local;
  double mean_r2 = 0.0;       ///< mean of fit_<model>_r2 over the rows used where it is finite
  std::size_t r2_rows = 0;    ///< the rows in that mean
  /// mean of fit_<model>_r2 over the rows where every candidate model's is finite
  /// (SweepFits::compared_rows), the figure the models are compared by; NaN if the model is
  /// no candidate (no finite R^2) or no row has every candidate's
  double compared_mean_r2 = std::numeric_limits<double>::quiet_NaN();
  std::vector<RadiusFit> I;   ///< fit_<model>_I per radius, at every radius of I_fit
};

/// The model whose profiles fit the simulations best: the largest finite compared_mean_r2;
/// nullptr if no model has one.
const CoriolisModelFits* best_coriolis_model(const std::vector<CoriolisModelFits>& models);

/// A Coriolis model with R^2 values whose fit_<model>_I could not be fitted at every radius.
struct DroppedCoriolisModel {
  theory::CoriolisModel model = theory::CoriolisModel::local;
  std::string reason;  ///< names the radius
};

/// What the design takes from a sweep's results.csv.
struct SweepFits {
  std::vector<RadiusFit> I_fit;                     ///< column I_fit, per radius
  /// the models fitted at every radius, in all_coriolis_models order: the candidates of the
  /// model choice, those with a finite R^2
  std::vector<CoriolisModelFits> coriolis_models;
  std::vector<DroppedCoriolisModel> dropped_coriolis_models;  ///< left out of the model choice
  std::size_t compared_rows = 0;  ///< rows used where every candidate's R^2 is finite
  std::vector<std::string> scenarios;  ///< distinct values of the scenario column among the rows used
  /// rows without a radius (Ng) left out because rows with one are used too (no R/h to place them at)
  std::size_t rows_without_radius_left_out = 0;
  /// rows measured from a fixed time (measurement_start "fixed"), left out: no steady flow
  std::size_t fixed_start_rows_left_out = 0;
  /// rows used that never became steady (measurement_start "max_flow_time")
  std::size_t unsteady_rows = 0;
};

/// Reads a sweep's results.csv: columns N and I_fit; R_over_h and log_R_over_H0 (or
/// field.log_R_over_H0) for the radius of a case, which has one if its R_over_h is a positive
/// number; fit_<model>_I and fit_<model>_r2 for the Coriolis models, optional as pairs;
/// measurement_start and measured_from_fixed_time, optional. '#' lines are comments; rows
/// whose N or I_fit is not a positive number (failed cases) are skipped, and so are rows
/// measured from a fixed time (measurement_start "fixed", or a number in
/// measured_from_fixed_time), which are counted. With a non-empty `scenario` only rows whose
/// `scenario` (or `field.scenario`) column equals it. A model whose fit_<model>_I has too few
/// usable rows at some radius is dropped (dropped_coriolis_models). Throws io::CaseError
/// naming `origin` and the file if it cannot be read, lacks a column (or half a pair), or a
/// radius has too few usable rows for I_fit.
SweepFits fit_results_csv(const std::filesystem::path& file, const std::string& scenario,
                          const std::string& origin);

/// The validated inputs, SI units except slope_deg.
struct DesignInput {
  double radius = 0.0;  ///< R, axis to the flume's reference point C, m
  double N = 0.0;       ///< acceleration factor at C: omega^2 R = N g
  double omega = 0.0;   ///< rad/s
  int sense = +1;
  double slope_deg = 24.0;
  double diameter = 0.0, depth = 0.0, length = 0.0;  ///< d, h, L, m
  double phi = 0.6;
  double inertial_number = 0.1;
  std::string inertial_number_source = "default";  ///< "default", "given" or "results.csv fit"
  double density = 2000.0;                         ///< kg/m^3 (the case file's default)
  std::filesystem::path results;
  std::optional<SweepFits> sweep;                  ///< with --results
  std::string results_scenario;                    ///< the rows' scenario; "" = all rows
  bool results_scenario_is_default = false;        ///< chosen as design_default_scenario, not by --scenario
  std::optional<InterpolatedI> inertial_number_fit;  ///< I from sweep->I_fit at N and R/h
};

/// Flags first, then the file, then defaults; N/omega and inertial_number/results are taken
/// as pairs from the first of flags or file that gives either. Throws io::CaseError naming
/// the flag or key, its value and the allowed range.
DesignInput resolve_design(const DesignSpec& flags, const DesignSpec& file = {});

struct DesignWarning {
  std::string code;  ///< "curvature", "coriolis-dominates", ...: see docs/design.md
  std::string text;
};

/// Every figure of the report, SI units unless named otherwise.
struct DesignReport {
  DesignInput in;
  theory::FlowParams flow;  ///< g_eff = N g, omega and sense of the rotating frame
  // flow scales
  double u_star = 0.0, surface_velocity = 0.0, mean_velocity = 0.0, froude = 0.0;
  // Coriolis
  double u_co = 0.0, u_co_over_u_star = 0.0;
  double coriolis_correction = 0.0;  ///< k = (1/3) I phi u_co/u*
  double surface_velocity_coriolis = 0.0, surface_velocity_coriolis_article = 0.0;
  double delta_u_coriolis = 0.0;
  std::optional<double> surface_velocity_coriolis_ode;  ///< column model; none: no steady flow
  std::optional<double> coriolis_surface_ratio;         ///< 2 omega u_column(h) / (g_eff cos zeta)
  /// The design's Coriolis-corrected u(h): with --results the model that fits the simulated
  /// profiles best, at its own fitted I; without, the constant-I local closed form at I.
  theory::CoriolisModel coriolis_model = theory::CoriolisModel::local;
  std::optional<CoriolisModelFits> coriolis_model_fits;  ///< its fits in the sweep; none without
  double coriolis_model_I = 0.0;                       ///< the I it is evaluated at
  std::optional<InterpolatedI> coriolis_model_I_fit;  ///< that I from fit_<model>_I; none without
  std::optional<double> surface_velocity_coriolis_model;  ///< m/s; none: column model without steady flow
  // curvature
  double R_over_h = 0.0;
  bool curvature_ok = true;
  theory::CurvatureFigures curvature;
  // prototype (uniform gravity g, everything N times larger)
  double flow_duration = 0.0;  ///< L / surface_velocity, s
  double particle_weight = 0.0, basal_normal_stress = 0.0, basal_shear_stress = 0.0;
  std::vector<DesignWarning> warnings;

  bool has_warning(const std::string& code) const;
};

DesignReport compute_design(const DesignInput& in);

/// The grouped table printed by `centridem design` (units on every line).
std::string design_table(const DesignReport& r);

/// The flat object printed by `centridem design --json`; NaN and absent values are null.
nlohmann::json design_json(const DesignReport& r);

}  // namespace centridem::study
