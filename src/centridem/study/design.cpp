// `centridem design`: inputs, the centrifuge scaling laws, warnings and the report.
#include "centridem/study/design.hpp"

#include "centridem/theory/power_law.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <numbers>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <toml++/toml.h>

#include "centridem/core/constants.hpp"
#include "centridem/core/particles.hpp"
#include "centridem/io/case.hpp"
#include "centridem/version.hpp"

namespace fs = std::filesystem;

namespace centridem::study {

namespace {

constexpr double deg = std::numbers::pi / 180.0;

[[noreturn]] void fail(const std::string& origin, const std::string& what) {
  throw io::CaseError(fmt::format("{}: {}", origin, what));
}

// ---- the design file -------------------------------------------------------------------

// The file's keys: the flags' names with '_' for '-'.
constexpr const char* file_keys[] = {"radius", "N",      "omega", "sense",           "slope",   "diameter", "depth",
                                     "length", "phi",    "inertial_number", "results", "scenario", "density"};

std::string type_of(const toml::node& n) {
  return n.is_string() ? "string" : n.is_integer() ? "integer" : n.is_floating_point() ? "float"
         : n.is_boolean() ? "boolean" : n.is_array() ? "array" : "table";
}

std::string unknown_key_message(const std::string& key) {
  const char* best = nullptr;
  std::size_t best_d = std::numeric_limits<std::size_t>::max();
  for (const char* k : file_keys) {
    const std::size_t dist = io::edit_distance(key, k);
    if (dist < best_d) {
      best_d = dist;
      best = k;
    }
  }
  std::string s = "unknown key";
  if (best && best_d <= std::max<std::size_t>(2, key.size() / 3)) s += fmt::format(" (did you mean '{}'?)", best);
  std::string all;
  for (const char* k : file_keys) all += (all.empty() ? "" : ", ") + std::string(k);
  return s + "; allowed keys: " + all;
}

// ---- CSV fields -------------------------------------------------------------------------

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

// One CSV record, with "quoted, fields" and "" for a quote (error texts of failed cases).
std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c != '"') {
        cur += c;
      } else if (i + 1 < line.size() && line[i + 1] == '"') {
        cur += '"';
        ++i;
      } else {
        quoted = false;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.push_back(trim(cur));
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(trim(cur));
  return out;
}

std::optional<double> to_number(const std::string& s) {
  if (s.empty()) return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

// ---- resolving the inputs ---------------------------------------------------------------

template <class T>
const std::optional<DesignValue<T>>& first_of(const std::optional<DesignValue<T>>& a,
                                              const std::optional<DesignValue<T>>& b) {
  return a ? a : b;
}

double required(const std::optional<DesignValue<double>>& v, const char* flag, const char* what) {
  if (!v) throw io::CaseError(fmt::format("{}: required ({})", flag, what));
  return v->value;
}

// Throws unless `ok` (and the value finite), naming the range and unit.
void check(const DesignValue<double>& v, bool ok, const char* allowed, const char* unit) {
  if (!std::isfinite(v.value) || !ok)
    fail(v.origin, fmt::format("value {:g} is out of range; allowed {} ({})", v.value, allowed, unit));
}

// ---- the report -------------------------------------------------------------------------

nlohmann::json number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }
nlohmann::json number(const std::optional<double>& v) { return v ? number(*v) : nlohmann::json(nullptr); }

double degrees(double rad) { return rad / deg; }

double max_end_deviation(const theory::CurvatureFigures& c) {
  return std::max(c.deviation_downslope_end, c.deviation_upslope_end);
}

// The power laws behind an interpolated I as flat keys prefix_a, prefix_b, ..., one array
// entry per radius used (null without the fit).
void put_fits(nlohmann::json& j, const std::string& prefix, const std::optional<InterpolatedI>& f) {
  nlohmann::json a = nlohmann::json::array(), b = a, r2 = a, points = a, N_min = a, N_max = a, R_over_h = a,
                 log_R = a, weight = a;
  if (f)
    for (std::size_t i = 0; i < f->groups.size(); ++i) {
      const RadiusFit& g = f->groups[i];
      a.push_back(number(g.fit.a));
      b.push_back(number(g.fit.b));
      r2.push_back(number(g.fit.r2));
      points.push_back(g.fit.points);
      N_min.push_back(number(g.fit.N_min));
      N_max.push_back(number(g.fit.N_max));
      R_over_h.push_back(number(g.R_over_h));
      log_R.push_back(g.log_R_over_H0 ? number(*g.log_R_over_H0) : nlohmann::json(nullptr));
      weight.push_back(number(f->weights[i]));
    }
  const auto put = [&](const char* key, const nlohmann::json& v) {
    j[prefix + "_" + key] = f ? v : nlohmann::json(nullptr);
  };
  put("a", a);
  put("b", b);
  put("r2", r2);
  put("points", points);
  put("N_min", N_min);
  put("N_max", N_max);
  put("R_over_h", R_over_h);
  put("log_R_over_H0", log_R);
  put("weight", weight);
  j[prefix + "_R_over_h_covered_min"] = f ? number(f->R_over_h_min) : nlohmann::json(nullptr);
  j[prefix + "_R_over_h_covered_max"] = f ? number(f->R_over_h_max) : nlohmann::json(nullptr);
}

// How an interpolated I was obtained, for the table.
std::string interpolation_note(const InterpolatedI& f) {
  if (!f.groups.front().log_R_over_H0) return "one fit, the cases have no radius";
  if (f.groups.size() == 2)
    return fmt::format("interpolated in ln(R/h) between R/h = {:.4g} and {:.4g}", f.groups[0].R_over_h,
                       f.groups[1].R_over_h);
  return fmt::format("at R/h = {:.4g}{}", f.groups.front().R_over_h,
                     f.R_over_h_outside ? fmt::format(", the nearest of [{:.4g}, {:.4g}]", f.R_over_h_min, f.R_over_h_max)
                                        : std::string());
}

// One table line per power law an interpolated I used.
template <class Line>
void fit_lines(Line& line, const std::string& column, const InterpolatedI& f) {
  for (std::size_t i = 0; i < f.groups.size(); ++i) {
    const RadiusFit& g = f.groups[i];
    line(g.log_R_over_H0 ? fmt::format("  {} = a N^b at R/h = {:.4g}", column, g.R_over_h)
                         : fmt::format("  {} = a N^b", column),
         fmt::format("{:.4g}, {:.4g}", g.fit.a, g.fit.b),
         fmt::format("a, b ({} rows, N in [{:g}, {:g}], R^2 = {:.3f} in log space{}{})", g.fit.points, g.fit.N_min,
                     g.fit.N_max, g.fit.r2,
                     g.log_R_over_H0 ? fmt::format(", log_R_over_H0 = {:g}", *g.log_R_over_H0) : std::string(),
                     f.groups.size() > 1 ? fmt::format(", weight {:.3f}", f.weights[i]) : std::string()));
  }
}

// Why the design's Coriolis model is the default, the constant-I local closed form.
std::string default_coriolis_model_reason(const DesignInput& in) {
  if (!in.sweep) return "no --results";
  const SweepFits& s = *in.sweep;
  if (s.coriolis_models.empty())
    return s.dropped_coriolis_models.empty() ? "results.csv has no Coriolis fits"
                                             : "no Coriolis model of results.csv is fitted at every radius";
  if (std::none_of(s.coriolis_models.begin(), s.coriolis_models.end(),
                   [](const CoriolisModelFits& m) { return m.r2_rows > 0; }))
    return "results.csv has no finite R^2 of the Coriolis fits";
  return "no row of results.csv has every model's R^2";
}

}  // namespace

// ---- the design file -------------------------------------------------------------------

DesignSpec parse_design_toml(const std::string& text, const std::string& source, const fs::path& base_dir) {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    const auto& where = e.source().begin;
    throw io::CaseError(fmt::format("{}:{}:{}: TOML syntax error: {}", source, where.line, where.column, e.description()));
  }
  DesignSpec s;
  for (const auto& entry : root) {
    // (Named, not a structured binding: clang 14 cannot capture those in the lambdas below.)
    const toml::node& node = entry.second;
    const std::string key(entry.first.str());
    const std::string origin = fmt::format("{}: {}", source, key);
    const auto type_error = [&](const char* expected) {
      fail(origin, fmt::format("expected {}, got a value of type {}", expected, type_of(node)));
    };
    const auto real = [&](std::optional<DesignValue<double>>& slot) {
      if (!node.is_number()) type_error("a number");
      slot = DesignValue<double>{*node.value<double>(), origin};
    };
    if (key == "radius") real(s.radius);
    else if (key == "N") real(s.N);
    else if (key == "omega") real(s.omega);
    else if (key == "slope") real(s.slope_deg);
    else if (key == "diameter") real(s.diameter);
    else if (key == "depth") real(s.depth);
    else if (key == "length") real(s.length);
    else if (key == "phi") real(s.phi);
    else if (key == "inertial_number") real(s.inertial_number);
    else if (key == "density") real(s.density);
    else if (key == "sense") {
      std::string given;
      if (node.is_integer()) given = std::to_string(*node.value<long long>());
      else if (node.is_string()) given = *node.value<std::string>();
      else type_error("+1, -1, \"compressive\" or \"dilating\"");
      const std::optional<int> v = parse_sense(given);
      if (!v) fail(origin, fmt::format("value {} is not allowed; allowed +1 (\"compressive\") or -1 (\"dilating\")", given));
      s.sense = DesignValue<int>{*v, origin};
    } else if (key == "results") {
      if (!node.is_string()) type_error("a path (string)");
      const fs::path p = *node.value<std::string>();
      s.results = DesignValue<fs::path>{p.is_relative() ? base_dir / p : p, origin};
    } else if (key == "scenario") {
      if (!node.is_string()) type_error("a string");
      s.scenario = DesignValue<std::string>{*node.value<std::string>(), origin};
    } else {
      fail(origin, unknown_key_message(key));
    }
  }
  return s;
}

DesignSpec load_design_file(const fs::path& file) {
  std::ifstream in(file);
  if (!fs::exists(file)) throw io::CaseError(fmt::format("--file: design file \"{}\" does not exist", file.string()));
  if (!in) throw io::CaseError(fmt::format("--file: cannot read the design file \"{}\"", file.string()));
  std::stringstream buf;
  buf << in.rdbuf();
  return parse_design_toml(buf.str(), file.string(), file.parent_path());
}

std::optional<int> parse_sense(const std::string& text) {
  const std::string t = trim(text);
  if (t == "+1" || t == "1" || t == "compressive") return +1;
  if (t == "-1" || t == "dilating") return -1;
  return std::nullopt;
}

// ---- the I(N) power law -----------------------------------------------------------------

double PowerLawFit::at(double N) const { return a * std::pow(N, b); }

PowerLawFit fit_power_law(const std::vector<double>& N, const std::vector<double>& I) {
  if (N.size() != I.size()) throw std::invalid_argument("power-law fit: N and I have different lengths");
  const std::size_t n = N.size();
  if (n < 2) throw std::invalid_argument(fmt::format("power-law fit: needs at least 2 points, got {}", n));
  for (std::size_t i = 0; i < n; ++i)
    if (!(N[i] > 0.0) || !(I[i] > 0.0) || !std::isfinite(N[i]) || !std::isfinite(I[i]))
      throw std::invalid_argument("power-law fit: N and I must be positive and finite");
  const auto p = theory::fit_power_law(N, I);
  if (!p) throw std::invalid_argument("power-law fit: needs points at 2 or more distinct N");
  PowerLawFit f;
  f.b = p->exponent;
  f.a = p->prefactor;
  f.r2 = p->r2;
  f.points = n;
  f.N_min = *std::min_element(N.begin(), N.end());
  f.N_max = *std::max_element(N.begin(), N.end());
  return f;
}

// ---- per-radius fits and the interpolation in R/h ---------------------------------------

std::vector<RadiusFit> fit_per_radius(const std::vector<RadiusPoint>& points) {
  if (points.empty()) throw std::invalid_argument("no rows to fit");
  const bool with_radius = points.front().log_R_over_H0.has_value();
  std::vector<std::optional<double>> keys;
  for (const RadiusPoint& p : points) {
    if (p.log_R_over_H0.has_value() != with_radius)
      throw std::invalid_argument("rows with and without a radius (R_over_h) are mixed");
    if (std::find(keys.begin(), keys.end(), p.log_R_over_H0) == keys.end()) keys.push_back(p.log_R_over_H0);
  }
  std::vector<RadiusFit> fits;
  for (const auto& key : keys) {
    std::vector<double> N, I;
    double sum_ln_R_over_h = 0.0;
    for (const RadiusPoint& p : points)
      if (p.log_R_over_H0 == key) {
        N.push_back(p.N);
        I.push_back(p.I);
        sum_ln_R_over_h += std::log(p.R_over_h);
      }
    RadiusFit g;
    g.log_R_over_H0 = key;
    if (key) g.R_over_h = std::exp(sum_ln_R_over_h / static_cast<double>(N.size()));
    try {
      g.fit = fit_power_law(N, I);
    } catch (const std::invalid_argument& e) {
      if (!key) throw;
      throw std::invalid_argument(fmt::format("at log_R_over_H0 = {:g}: {}", *key, e.what()));
    }
    fits.push_back(g);
  }
  std::sort(fits.begin(), fits.end(), [](const RadiusFit& x, const RadiusFit& y) { return x.R_over_h < y.R_over_h; });
  for (std::size_t i = 1; i < fits.size(); ++i)
    if (!(fits[i].R_over_h > fits[i - 1].R_over_h))
      throw std::invalid_argument(fmt::format("log_R_over_H0 = {:g} and {:g} have the same R/h {:g}",
                                              *fits[i - 1].log_R_over_H0, *fits[i].log_R_over_H0, fits[i].R_over_h));
  return fits;
}

InterpolatedI interpolate_I(const std::vector<RadiusFit>& fits, double N, double R_over_h) {
  if (fits.empty()) throw std::invalid_argument("interpolate_I: no fits");
  InterpolatedI out;
  const bool with_radius = fits.front().log_R_over_H0.has_value();
  if (with_radius) {
    out.R_over_h_min = fits.front().R_over_h;
    out.R_over_h_max = fits.back().R_over_h;
    out.R_over_h_outside = R_over_h < out.R_over_h_min || R_over_h > out.R_over_h_max;
  }
  // The first group at or above R/h; the bracket is [upper - 1, upper].
  const auto upper = std::find_if(fits.begin(), fits.end(), [&](const RadiusFit& g) { return g.R_over_h >= R_over_h; });
  if (!with_radius || upper == fits.begin()) {
    out.groups = {fits.front()};
  } else if (upper == fits.end()) {
    out.groups = {fits.back()};
  } else if (upper->R_over_h == R_over_h) {
    out.groups = {*upper};
  } else {
    out.groups = {*(upper - 1), *upper};
  }
  if (out.groups.size() == 1) {
    out.weights = {1.0};
  } else {
    const double lo = out.groups[0].R_over_h, hi = out.groups[1].R_over_h;
    const double t = std::log(R_over_h / lo) / std::log(hi / lo);
    out.weights = {1.0 - t, t};
  }
  double ln_I = 0.0;
  out.N_min = 0.0;
  out.N_max = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < out.groups.size(); ++i) {
    const PowerLawFit& f = out.groups[i].fit;
    ln_I += out.weights[i] * std::log(f.at(N));
    out.N_min = std::max(out.N_min, f.N_min);
    out.N_max = std::min(out.N_max, f.N_max);
  }
  out.I = std::exp(ln_I);
  out.N_outside = N < out.N_min || N > out.N_max;
  return out;
}

const CoriolisModelFits* best_coriolis_model(const std::vector<CoriolisModelFits>& models) {
  const CoriolisModelFits* best = nullptr;
  for (const CoriolisModelFits& m : models)
    if (std::isfinite(m.compared_mean_r2) && (!best || m.compared_mean_r2 > best->compared_mean_r2)) best = &m;
  return best;
}

// ---- results.csv ------------------------------------------------------------------------

SweepFits fit_results_csv(const fs::path& file, const std::string& scenario, const std::string& origin) {
  std::ifstream in(file);
  if (!fs::exists(file)) fail(origin, fmt::format("file \"{}\" does not exist (a sweep's results.csv is expected)", file.string()));
  if (!in) fail(origin, fmt::format("cannot read \"{}\"", file.string()));
  const std::string name = file.string();
  std::string line;
  std::vector<std::string> header;
  while (header.empty() && std::getline(in, line)) {
    const std::string t = trim(line);
    if (!t.empty() && t[0] != '#') header = split_csv(t);
  }
  auto column = [&](std::initializer_list<std::string> names) -> std::optional<std::size_t> {
    for (const std::string& n : names) {
      const auto it = std::find(header.begin(), header.end(), n);
      if (it != header.end()) return static_cast<std::size_t>(it - header.begin());
    }
    return std::nullopt;
  };
  const auto col_N = column({"N"}), col_I = column({"I_fit"});
  const auto col_scenario = column({"scenario", "field.scenario"});
  const auto col_R_over_h = column({"R_over_h"}), col_log_R = column({"log_R_over_H0", "field.log_R_over_H0"});
  const auto col_start = column({"measurement_start"}), col_fixed_from = column({"measured_from_fixed_time"});
  if (!col_N || !col_I) {
    std::string cols;
    for (const auto& h : header) cols += (cols.empty() ? "" : ", ") + h;
    fail(origin, fmt::format("\"{}\" has no column {}{}; found: {}", name, !col_N ? "'N'" : "'I_fit'",
                             !col_N && !col_I ? " nor 'I_fit'" : "", cols.empty() ? "(no header)" : cols));
  }
  if (!scenario.empty() && !col_scenario)
    fail(origin, fmt::format("\"{}\" has no scenario column to select '{}' from", name, scenario));
  if (col_R_over_h && !col_log_R)
    fail(origin, fmt::format("\"{}\" has a column 'R_over_h' but no 'log_R_over_H0' to group the radii by", name));
  // Each Coriolis model's fitted I and R^2, as a pair.
  struct ModelColumns {
    theory::CoriolisModel model;
    std::size_t I, r2;
  };
  std::vector<ModelColumns> model_columns;
  for (const theory::CoriolisModel m : theory::all_coriolis_models) {
    const std::string I_name = fmt::format("fit_{}_I", theory::to_string(m));
    const std::string r2_name = fmt::format("fit_{}_r2", theory::to_string(m));
    const auto I_col = column({I_name}), r2_col = column({r2_name});
    if (I_col && r2_col) model_columns.push_back({m, *I_col, *r2_col});
    else if (I_col || r2_col)
      fail(origin, fmt::format("\"{}\" has a column '{}' but not '{}'", name, I_col ? I_name : r2_name,
                               I_col ? r2_name : I_name));
  }

  // One data row as the fits see it.
  struct Row {
    RadiusPoint point;
    std::string scenario, measurement_start;
    std::vector<std::optional<double>> model_I, model_r2;  // per model_columns; positive I, finite R^2
  };
  std::vector<Row> used;
  SweepFits out;
  std::size_t rows = 0;
  while (std::getline(in, line)) {
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    ++rows;
    const auto f = split_csv(t);
    const auto text = [&](std::optional<std::size_t> col) { return col && *col < f.size() ? f[*col] : std::string(); };
    const auto field = [&](std::optional<std::size_t> col) { return to_number(text(col)); };
    const auto positive = [&](std::optional<std::size_t> col) {
      const auto v = field(col);
      return v && *v > 0.0 ? v : std::nullopt;
    };
    Row row;
    row.scenario = text(col_scenario);
    if (!scenario.empty() && row.scenario != scenario) continue;
    const auto N = positive(col_N), I = positive(col_I);
    if (!N || !I) continue;  // a failed or unfinished case
    row.measurement_start = text(col_start);
    // Measured from a fixed time, the flow may still be accelerating: its I is no steady
    // flow's, and a steady flow's I(N) is what the design needs.
    if (row.measurement_start == "fixed" || field(col_fixed_from)) {
      ++out.fixed_start_rows_left_out;
      continue;
    }
    row.point = {std::nullopt, 0.0, *N, *I};
    if (const auto R_over_h = positive(col_R_over_h)) {
      row.point.log_R_over_H0 = field(col_log_R);
      if (!row.point.log_R_over_H0)
        fail(origin, fmt::format("\"{}\": data row {} has R_over_h {:g} but no log_R_over_H0", name, rows, *R_over_h));
      row.point.R_over_h = *R_over_h;
    }
    for (const ModelColumns& m : model_columns) {
      row.model_I.push_back(positive(m.I));
      row.model_r2.push_back(field(m.r2));
    }
    used.push_back(std::move(row));
  }

  // Rows without a radius (Ng) have no R/h to interpolate at: beside rows with one they are left out.
  const auto without_radius = [](const Row& r) { return !r.point.log_R_over_H0; };
  if (!std::all_of(used.begin(), used.end(), without_radius))
    out.rows_without_radius_left_out = std::erase_if(used, without_radius);
  std::vector<RadiusPoint> I_points;
  for (const Row& r : used) {
    I_points.push_back(r.point);
    if (col_scenario && std::find(out.scenarios.begin(), out.scenarios.end(), r.scenario) == out.scenarios.end())
      out.scenarios.push_back(r.scenario);
    if (r.measurement_start == "max_flow_time") ++out.unsteady_rows;
  }
  const std::string requirement = "needed at 2 or more distinct N at each radius";
  try {
    out.I_fit = fit_per_radius(I_points);
  } catch (const std::invalid_argument& e) {
    fail(origin, fmt::format("\"{}\": {} usable rows of {}{} for I_fit (N > 0 and I_fit > 0 {}{}): {}", name,
                             I_points.size(), rows, scenario.empty() ? "" : " with scenario " + scenario, requirement,
                             out.fixed_start_rows_left_out == 0
                                 ? std::string()
                                 : fmt::format("; {} rows measured from a fixed time (measurement_start = fixed) "
                                               "were left out: no steady flows", out.fixed_start_rows_left_out),
                             e.what()));
  }

  // Each model's I per radius. A model that cannot be fitted at one of I_fit's radii would
  // be interpolated between other radii than I_fit: it leaves the choice, the others stay.
  std::vector<std::vector<std::optional<double>>> candidate_r2;  // per candidate, per row used
  for (std::size_t m = 0; m < model_columns.size(); ++m) {
    const std::string I_name = fmt::format("fit_{}_I", theory::to_string(model_columns[m].model));
    std::vector<RadiusPoint> points;
    CoriolisModelFits fits;
    fits.model = model_columns[m].model;
    std::vector<std::optional<double>> r2;
    double r2_sum = 0.0;
    for (const Row& r : used) {
      if (r.model_I[m]) points.push_back({r.point.log_R_over_H0, r.point.R_over_h, r.point.N, *r.model_I[m]});
      r2.push_back(r.model_r2[m]);
      if (r.model_r2[m]) {
        r2_sum += *r.model_r2[m];
        ++fits.r2_rows;
      }
    }
    if (points.empty() && fits.r2_rows == 0) continue;  // e.g. only cases without Coriolis
    fits.mean_r2 = fits.r2_rows == 0 ? std::numeric_limits<double>::quiet_NaN()
                                     : r2_sum / static_cast<double>(fits.r2_rows);
    const auto drop = [&](const std::string& reason) {
      out.dropped_coriolis_models.push_back(
          {fits.model, fmt::format("{}: {} (N > 0 and {} > 0 {})", I_name, reason, I_name, requirement)});
    };
    if (points.empty()) {
      drop(fmt::format("no usable rows of {}", used.size()));
      continue;
    }
    try {
      fits.I = fit_per_radius(points);
    } catch (const std::invalid_argument& e) {
      drop(e.what());
      continue;
    }
    if (fits.I.size() < out.I_fit.size()) {
      const auto missing = std::find_if(out.I_fit.begin(), out.I_fit.end(), [&](const RadiusFit& g) {
        return std::none_of(fits.I.begin(), fits.I.end(),
                            [&](const RadiusFit& h) { return h.log_R_over_H0 == g.log_R_over_H0; });
      });
      drop(fmt::format("at log_R_over_H0 = {:g} (R/h = {:.4g}): no usable rows", *missing->log_R_over_H0,
                       missing->R_over_h));
      continue;
    }
    if (fits.r2_rows > 0) candidate_r2.push_back(std::move(r2));
    out.coriolis_models.push_back(std::move(fits));
  }

  // The candidates compared on the same rows: on rows of their own a model could win by
  // having left out the cases it fits worst.
  std::vector<double> compared_sum(candidate_r2.size(), 0.0);
  for (std::size_t i = 0; i < used.size() && !candidate_r2.empty(); ++i) {
    if (!std::all_of(candidate_r2.begin(), candidate_r2.end(), [&](const auto& r2) { return r2[i].has_value(); }))
      continue;
    ++out.compared_rows;
    for (std::size_t c = 0; c < candidate_r2.size(); ++c) compared_sum[c] += *candidate_r2[c][i];
  }
  if (out.compared_rows > 0) {
    std::size_t c = 0;
    for (CoriolisModelFits& fits : out.coriolis_models)
      if (fits.r2_rows > 0) fits.compared_mean_r2 = compared_sum[c++] / static_cast<double>(out.compared_rows);
  }
  return out;
}

// ---- resolving the inputs ---------------------------------------------------------------

DesignInput resolve_design(const DesignSpec& flags, const DesignSpec& file) {
  DesignInput in;

  in.radius = required(first_of(flags.radius, file.radius), "--radius", "m, from the rotation axis to the flume's reference point");
  check(*first_of(flags.radius, file.radius), in.radius > 0.0, "> 0", "m");

  // N and omega are one choice: the source (flags, else file) that gives either gives both.
  const DesignSpec& acc = flags.N || flags.omega ? flags : file;
  if (acc.N && acc.omega)
    fail(acc.N->origin + " and " + acc.omega->origin, "give exactly one of them (omega = sqrt(N g / R))");
  if (acc.N) {
    check(*acc.N, acc.N->value > 0.0, "> 0", "-");
    in.N = acc.N->value;
    in.omega = std::sqrt(in.N * standard_gravity / in.radius);
  } else if (acc.omega) {
    check(*acc.omega, acc.omega->value > 0.0, "> 0", "rad/s");
    in.omega = acc.omega->value;
    in.N = in.omega * in.omega * in.radius / standard_gravity;
  } else {
    throw io::CaseError("--N or --omega: one is required (acceleration factor at the flume's reference point, or rad/s)");
  }

  if (const auto& v = first_of(flags.sense, file.sense)) {
    if (v->value != 1 && v->value != -1) fail(v->origin, fmt::format("value {} is not allowed; allowed +1 or -1", v->value));
    in.sense = v->value;
  }
  if (const auto& v = first_of(flags.slope_deg, file.slope_deg)) {
    check(*v, v->value > 0.0 && v->value < 90.0, "0 < slope < 90", "deg");
    in.slope_deg = v->value;
  }
  in.diameter = required(first_of(flags.diameter, file.diameter), "--diameter", "m, mean particle diameter");
  check(*first_of(flags.diameter, file.diameter), in.diameter > 0.0, "> 0", "m");
  const auto& depth = first_of(flags.depth, file.depth);
  in.depth = required(depth, "--depth", "m, flow depth h");
  check(*depth, in.depth > 0.0, "> 0", "m");
  if (!(in.depth > in.diameter))
    fail(depth->origin, fmt::format("value {:g} m is not above the particle diameter {:g} m; the theory needs a flow "
                                    "many grains deep", in.depth, in.diameter));
  if (!(in.depth < in.radius))
    fail(depth->origin, fmt::format("value {:g} m is not below the radius {:g} m; the flow must lie between the flume "
                                    "and the rotation axis", in.depth, in.radius));
  in.length = required(first_of(flags.length, file.length), "--length", "m, flume length");
  check(*first_of(flags.length, file.length), in.length > 0.0, "> 0", "m");
  if (const auto& v = first_of(flags.phi, file.phi)) {
    check(*v, v->value > 0.0 && v->value <= 0.74, "0 < phi <= 0.74", "-");
    in.phi = v->value;
  }
  if (const auto& v = first_of(flags.density, file.density)) {
    check(*v, v->value > 0.0, "> 0", "kg/m^3");
    in.density = v->value;
  }

  // inertial_number and results are one choice, like N and omega.
  const DesignSpec& src = flags.inertial_number || flags.results ? flags : file;
  if (src.inertial_number && src.results)
    fail(src.inertial_number->origin + " and " + src.results->origin,
         "give one of them: I itself, or a sweep's results.csv to fit I(N) from");
  const auto& scenario = first_of(flags.scenario, file.scenario);
  if (scenario && !src.results)
    fail(scenario->origin, "selects rows of a results.csv; give --results too");
  if (src.inertial_number) {
    check(*src.inertial_number, src.inertial_number->value > 0.0, "> 0", "-");
    in.inertial_number = src.inertial_number->value;
    in.inertial_number_source = "given";
  } else if (src.results) {
    in.results = src.results->value;
    in.sweep = fit_results_csv(in.results, scenario ? scenario->value : "", src.results->origin);
    in.results_scenario = scenario ? scenario->value : "";
    // A centrifuge always rotates: of a sweep with several fields, the rows with Coriolis
    // describe the experiment, unless --scenario says otherwise.
    const auto& found = in.sweep->scenarios;
    if (!scenario && found.size() > 1 &&
        std::find(found.begin(), found.end(), design_default_scenario) != found.end()) {
      in.sweep = fit_results_csv(in.results, design_default_scenario, src.results->origin);
      in.results_scenario = design_default_scenario;
      in.results_scenario_is_default = true;
    }
    in.inertial_number_fit = interpolate_I(in.sweep->I_fit, in.N, in.radius / in.depth);
    in.inertial_number = in.inertial_number_fit->I;
    in.inertial_number_source = "results.csv fit";
  }
  return in;
}

// ---- the report -------------------------------------------------------------------------

bool DesignReport::has_warning(const std::string& code) const {
  return std::any_of(warnings.begin(), warnings.end(), [&](const DesignWarning& w) { return w.code == code; });
}

DesignReport compute_design(const DesignInput& in) {
  using theory::CoriolisModel;
  DesignReport r;
  r.in = in;
  const double slope = in.slope_deg * deg;
  const double I = in.inertial_number;
  theory::FlowParams& p = r.flow;
  p = {in.depth, in.diameter, in.phi, slope, in.N * standard_gravity, in.omega, in.sense};

  r.u_star = theory::u_star(p);
  r.surface_velocity = theory::surface_velocity_bagnold(I, p);
  r.mean_velocity = theory::mean_velocity_bagnold(I, p);
  r.froude = theory::froude_number(r.mean_velocity, r.u_star);

  r.u_co = theory::coriolis_velocity_scale(p);
  r.u_co_over_u_star = theory::coriolis_ratio(p);
  r.surface_velocity_coriolis = theory::coriolis_velocity_closed(CoriolisModel::local, p.h, I, p);
  r.surface_velocity_coriolis_article = theory::coriolis_velocity_closed(CoriolisModel::article, p.h, I, p);
  r.delta_u_coriolis = theory::delta_u_coriolis(CoriolisModel::local, I, p);
  r.coriolis_correction = std::abs(r.delta_u_coriolis) / r.surface_velocity;  // k = (1/3) I phi u_co/u*
  try {
    const double u_h = theory::ColumnSolution(I, p).velocity(p.h);
    r.surface_velocity_coriolis_ode = u_h;
    r.coriolis_surface_ratio = 2.0 * p.omega * u_h / (p.g_eff * std::cos(slope));
  } catch (const std::runtime_error&) {
    // No steady column (dilating lift-off): reported as absent, and warned about below.
  }
  // The design's Coriolis figure: the model that fits the simulated profiles best, at the I
  // the simulations gave that model; without simulations, the local closed form at I.
  r.coriolis_model = CoriolisModel::local;
  r.coriolis_model_I = I;
  if (in.sweep)
    if (const CoriolisModelFits* best = best_coriolis_model(in.sweep->coriolis_models)) {
      r.coriolis_model_fits = *best;
      r.coriolis_model = best->model;
      r.coriolis_model_I_fit = interpolate_I(best->I, in.N, in.radius / in.depth);
      r.coriolis_model_I = r.coriolis_model_I_fit->I;
    }
  try {
    r.surface_velocity_coriolis_model = theory::coriolis_velocity(r.coriolis_model, p.h, r.coriolis_model_I, p);
  } catch (const std::runtime_error&) {
    // The column model without a steady flow at that I: reported as absent.
  }

  r.R_over_h = in.radius / in.depth;
  r.curvature_ok = r.R_over_h >= design_min_R_over_h;
  r.curvature = theory::curvature_figures(in.radius, in.depth, in.length, slope);

  r.flow_duration = in.length / r.surface_velocity;
  r.particle_weight = sphere_mass(0.5 * in.diameter, in.density) * p.g_eff;
  // Steady uniform flow: the column's weight normal to the base, and tan zeta times it along.
  r.basal_normal_stress = in.density * in.phi * p.g_eff * in.depth * std::cos(slope);
  r.basal_shear_stress = r.basal_normal_stress * std::tan(slope);

  const double k = r.coriolis_correction;
  auto warn = [&](const char* code, std::string text) { r.warnings.push_back({code, std::move(text)}); };
  if (!r.curvature_ok)
    warn("curvature", fmt::format("R/h = {:.4g} is below {:g}: the centrifugal field is curved across the flow "
                                  "(|a_cf| changes by {:.2g}% over the depth, its direction by {:.2g} deg at the flume "
                                  "ends); the uniform-field theory and the prototype comparison lose accuracy",
                                  r.R_over_h, design_min_R_over_h, 100 * r.curvature.change_over_depth,
                                  degrees(max_end_deviation(r.curvature))));
  if (degrees(max_end_deviation(r.curvature)) > design_max_end_deviation_deg)
    warn("slope-variation",
         fmt::format("a_cf turns by {:.3g} deg (up-slope end) and {:.3g} deg (down-slope end) from its direction at "
                     "the reference point, so the effective slope runs from {:.4g} to {:.4g} deg along the flume "
                     "(more than {:g} deg off): the flow accelerates down the flume and is not uniform; shorten the "
                     "flume or increase R", degrees(r.curvature.deviation_upslope_end),
                     degrees(r.curvature.deviation_downslope_end), in.slope_deg - degrees(r.curvature.deviation_upslope_end),
                     in.slope_deg + degrees(r.curvature.deviation_downslope_end), design_max_end_deviation_deg));
  if (k > design_coriolis_dominates_k)
    warn("coriolis-dominates",
         fmt::format("Coriolis dominates: k = (1/3) I phi u_co/u* = {:.3g} > {:g}, i.e. 2 omega u(h) of the Bagnold flow exceeds "
                     "g_eff cos(zeta) at the surface; the surface velocity differs from the prototype's by {:.0f}% and "
                     "the Coriolis models disagree (local {:.4g} m/s, column {}); reduce omega h^2/d",
                     k, design_coriolis_dominates_k, 100 * k, r.surface_velocity_coriolis,
                     r.surface_velocity_coriolis_ode ? fmt::format("{:.4g} m/s", *r.surface_velocity_coriolis_ode)
                                                     : std::string("no steady flow")));
  if (in.sense == -1 && k > design_dilating_closed_form_k)
    warn("dilating-closed-form",
         fmt::format("dilating flow beyond the dense regime: k = {:.3g} > {:g}, so the local model's pressure "
                     "reaches zero below the surface; its closed form (surface_velocity_coriolis) no longer solves "
                     "its equation, and the top of the flow is no longer a dense flow", k, design_dilating_closed_form_k));
  if (in.sense == -1 && (k >= design_dilating_liftoff_k || !r.surface_velocity_coriolis_ode))
    warn("dilating-liftoff",
         fmt::format("dilating flow lifts off: k = {:.3g} >= {:g}, the Coriolis lift 2 omega u(h) reaches "
                     "g_eff cos(zeta) at the surface and the column model has no steady flow; the surface layer "
                     "leaves the bed (a dilute, collisional flow no theory here covers)", k, design_dilating_liftoff_k));
  if (r.froude > design_max_froude)
    warn("supercritical", fmt::format("Froude number {:.3g} > {:g}: supercritical flow; surface waves cannot travel "
                                      "up the flume and roll waves may grow, so a steady uniform flow needs a long "
                                      "flume (the prototype has the same Froude number)", r.froude, design_max_froude));
  const double R_over_h = r.R_over_h;
  const auto warn_extrapolated = [&](const std::string& column, const InterpolatedI& f) {
    std::vector<std::string> notes;
    if (f.R_over_h_outside)
      notes.push_back(fmt::format("R/h = {:.4g} is outside the range of the sweep's radii [{:.4g}, {:.4g}]: I is "
                                  "that of the nearest radius, R/h = {:.4g}", R_over_h, f.R_over_h_min,
                                  f.R_over_h_max, f.groups.front().R_over_h));
    if (f.N_outside)
      notes.push_back(fmt::format("N = {:.4g} is outside the sweep's N range [{:g}, {:g}]: I is extrapolated from "
                                  "the power law", in.N, f.N_min, f.N_max));
    if (notes.empty()) return;
    std::string text;
    for (const auto& n : notes) text += (text.empty() ? "" : "; ") + n;
    warn("results-extrapolated", fmt::format("{} (I = {:.4g}): {}", column, f.I, text));
  };
  if (in.inertial_number_fit) warn_extrapolated("I_fit", *in.inertial_number_fit);
  if (r.coriolis_model_I_fit)
    warn_extrapolated(fmt::format("fit_{}_I", theory::to_string(r.coriolis_model)), *r.coriolis_model_I_fit);
  if (in.sweep && in.sweep->scenarios.size() > 1) {
    std::string list;
    for (const auto& s : in.sweep->scenarios) list += (list.empty() ? "" : ", ") + s;
    warn("mixed-scenarios",
         fmt::format("the I(N) fits mix the scenarios {} of results.csv; choose one with --scenario", list));
  }
  if (in.sweep && in.sweep->rows_without_radius_left_out > 0)
    warn("results-without-radius",
         fmt::format("{} rows of results.csv without a radius (no R_over_h, e.g. Ng) are left out of the I(N) fits: "
                     "beside the rows with one they have no R/h to be interpolated at", in.sweep->rows_without_radius_left_out));
  if (in.sweep && in.sweep->fixed_start_rows_left_out > 0)
    warn("results-not-steady-rows-left-out",
         fmt::format("{} rows of results.csv measured from a fixed time (measurement_start = fixed) are left out of the "
                     "I(N) fits and the model choice: their steadiness was never tested, the flow may still have been "
                     "accelerating, and the design needs a steady flow's I", in.sweep->fixed_start_rows_left_out));
  if (in.sweep && in.sweep->unsteady_rows > 0)
    warn("results-unsteady-rows",
         fmt::format("{} rows of results.csv used never became steady (measurement_start = max_flow_time: measured when "
                     "the run's max_flow_time was reached); they stay in the I(N) fits, but their I may not be a steady "
                     "flow's", in.sweep->unsteady_rows));
  if (in.sweep)
    for (const DroppedCoriolisModel& d : in.sweep->dropped_coriolis_models)
      warn("results-model-dropped", fmt::format("the {} model is left out of the Coriolis model choice: {}",
                                                theory::to_string(d.model), d.reason));
  if (in.sweep && in.sweep->compared_rows == 0 &&
      std::any_of(in.sweep->coriolis_models.begin(), in.sweep->coriolis_models.end(),
                  [](const CoriolisModelFits& m) { return m.r2_rows > 0; }))
    warn("results-models-not-compared",
         "no row of results.csv used has a finite fit_<model>_r2 for every Coriolis model with one, so the models "
         "cannot be compared on the same cases; the design's u(h) is the constant-I local closed form");
  return r;
}

std::string design_table(const DesignReport& r) {
  const DesignInput& in = r.in;
  const double N = in.N;
  const auto& c = r.curvature;
  std::string s;
  auto num = [](double v) { return std::isfinite(v) ? fmt::format("{:.4g}", v) : std::string("-"); };
  auto line = [&](const std::string& label, const std::string& value, const std::string& unit) {
    s += fmt::format("  {:<50} {:>11}  {}\n", label, value, unit);
  };
  auto pair = [&](const std::string& label, double model, double prototype, const std::string& unit) {
    s += fmt::format("  {:<38} {:>11} {:>11}  {}\n", label, num(model), num(prototype), unit);
  };

  s += fmt::format("centridem design ({})\n", version);
  s += "inputs\n";
  line("radius R (axis to the flume's reference point)", num(in.radius), "m");
  line("acceleration factor N at R", num(N), "-");
  line("angular velocity omega = sqrt(N g / R)", num(in.omega),
       fmt::format("rad/s ({:.4g} rpm)", in.omega * 30 / std::numbers::pi));
  line("sense of rotation", fmt::format("{:+d}", in.sense), "-");
  line("slope zeta", num(in.slope_deg), "deg");
  line("particle diameter d", num(in.diameter), "m");
  line("flow depth h", num(in.depth), fmt::format("m ({:.4g} d)", in.depth / in.diameter));
  line("flume length L", num(in.length), "m");
  line("solid fraction phi", num(in.phi), "-");
  line("particle density rho", num(in.density), "kg/m^3");
  line("inertial number I", num(in.inertial_number),
       in.inertial_number_fit ? fmt::format("- (I_fit of {}, {})", in.results.filename().string(),
                                            interpolation_note(*in.inertial_number_fit))
                              : fmt::format("- ({})", in.inertial_number_source));
  if (in.inertial_number_fit) fit_lines(line, "I_fit", *in.inertial_number_fit);
  if (in.sweep)
    line("rows of results.csv used", in.results_scenario.empty() ? std::string("all") : in.results_scenario,
         in.results_scenario_is_default ? "(scenario with Coriolis, the centrifuge's field; --scenario for another)"
                                        : (in.results_scenario.empty() ? "(every scenario)" : "(--scenario)"));
  s += "flow scales (no Coriolis)\n";
  line("g_eff = omega^2 R = N g", num(r.flow.g_eff), "m/s^2");
  line("u* = sqrt(N g h phi cos zeta)", num(r.u_star), "m/s");
  line("surface velocity u(h), Bagnold", num(r.surface_velocity), "m/s");
  line("depth-averaged velocity <u>, Bagnold", num(r.mean_velocity), "m/s");
  line("Froude number <u>/u*", num(r.froude), "-");

  s += fmt::format("Coriolis ({}: {} the flow)\n", in.sense > 0 ? "compressive" : "dilating",
                   in.sense > 0 ? "presses down on" : "lifts");
  line("u_co = omega h^2 / d", num(r.u_co), "m/s");
  line("u_co / u*", num(r.u_co_over_u_star), "-");
  line("k = (1/3) I phi u_co/u*", num(r.coriolis_correction), "- (the local model's relative change of u(h))");
  const std::string model = std::string(theory::to_string(r.coriolis_model));
  const auto model_velocity = [&](const std::optional<double>& u) { return u ? num(*u) : std::string("none"); };
  if (r.coriolis_model_fits) {
    // The comparison's figures, the chosen model first; each model's own rows only if they differ.
    std::string compared = fmt::format("{} {:.4f}", model, r.coriolis_model_fits->compared_mean_r2), own;
    bool own_rows_differ = false;
    for (const auto& m : in.sweep->coriolis_models) {
      if (m.model != r.coriolis_model && std::isfinite(m.compared_mean_r2))
        compared += fmt::format(", {} {:.4f}", theory::to_string(m.model), m.compared_mean_r2);
      if (m.r2_rows == 0) continue;
      own += fmt::format("{}{} {:.4f} ({} rows)", own.empty() ? "" : ", ", theory::to_string(m.model), m.mean_r2, m.r2_rows);
      own_rows_differ = own_rows_differ || m.r2_rows != in.sweep->compared_rows;
    }
    line("model fitting the simulated profiles best", model,
         fmt::format("(mean R^2 over the {} rows with every model's R^2: {})", in.sweep->compared_rows, compared));
    if (own_rows_differ) line("  mean R^2 of each model over its own rows", "", own);
    line(fmt::format("I of the {} model, fit_{}_I", model, model), num(r.coriolis_model_I),
         fmt::format("- ({})", interpolation_note(*r.coriolis_model_I_fit)));
    fit_lines(line, fmt::format("fit_{}_I", model), *r.coriolis_model_I_fit);
    line(fmt::format("u(h), {} model at its I (the design's u(h))", model),
         model_velocity(r.surface_velocity_coriolis_model),
         r.surface_velocity_coriolis_model ? "m/s" : "(no steady flow)");
    s += fmt::format("  the models at the constant I = {:.4g} (I_fit, the local model's fitted I):\n", in.inertial_number);
  } else {
    line("model of the design's u(h)", model,
         fmt::format("({}: the constant-I closed form)", default_coriolis_model_reason(in)));
  }
  line("u(h), local model (closed form)", num(r.surface_velocity_coriolis),
       r.coriolis_model_fits && r.coriolis_model == theory::CoriolisModel::article
           ? "m/s (its correction has the opposite sign to the simulations')"
           : "m/s");
  line("u(h), column model (ODE)", model_velocity(r.surface_velocity_coriolis_ode),
       r.surface_velocity_coriolis_ode ? "m/s" : "(no steady flow)");
  line("u(h), the article's printed form", num(r.surface_velocity_coriolis_article), "m/s");
  line("Delta u_co = u(h) local - u(h) Bagnold", num(r.delta_u_coriolis), "m/s");
  line("2 omega u(h) / (g_eff cos zeta), column model",
       r.coriolis_surface_ratio ? num(*r.coriolis_surface_ratio) : "none", "-");

  s += "curvature\n";
  line("R / h", num(r.R_over_h), r.curvature_ok ? "- (>= 50: ok)" : "- (< 50: curvature matters)");
  line("a_cf deviation at the up-slope end (-L/2)", num(degrees(c.deviation_upslope_end)),
       fmt::format("deg (local slope {:.4g} deg)", in.slope_deg - degrees(c.deviation_upslope_end)));
  line("a_cf deviation at the down-slope end (+L/2)", num(degrees(c.deviation_downslope_end)),
       fmt::format("deg (local slope {:.4g} deg)", in.slope_deg + degrees(c.deviation_downslope_end)));
  line("a_cf deviation at the flow surface", num(degrees(c.deviation_surface)), "deg");
  line("change of |a_cf| across the depth", num(100 * c.change_over_depth), "%");
  line("change of |a_cf| along the flume", num(100 * c.change_along_flume), "%");

  s += "prototype equivalents (length x N, time x N, velocity 1:1, force x N^2, stress 1:1)\n";
  s += fmt::format("  {:<38} {:>11} {:>11}\n", "", "model", "prototype");
  pair("flow depth", in.depth, N * in.depth, "m");
  pair("flume length", in.length, N * in.length, "m");
  pair("particle diameter", in.diameter, N * in.diameter, "m");
  pair("flow duration over the flume, L / u(h)", r.flow_duration, N * r.flow_duration, "s");
  pair("surface velocity u(h), Bagnold", r.surface_velocity, r.surface_velocity, "m/s");
  pair("particle weight", r.particle_weight, N * N * r.particle_weight, "N");
  pair("basal normal stress", r.basal_normal_stress, r.basal_normal_stress, "Pa");
  pair("basal shear stress", r.basal_shear_stress, r.basal_shear_stress, "Pa");

  s += "warnings\n";
  if (r.warnings.empty()) s += "  none\n";
  for (const auto& w : r.warnings) s += fmt::format("  [{}] {}\n", w.code, w.text);
  return s;
}

nlohmann::json design_json(const DesignReport& r) {
  const DesignInput& in = r.in;
  const double N = in.N;
  nlohmann::json j;
  j["centridem_version"] = version;
  j["git_commit"] = git_commit;
  // inputs as used
  j["radius"] = in.radius;
  j["N"] = N;
  j["omega"] = in.omega;
  j["sense"] = in.sense;
  j["slope_deg"] = in.slope_deg;
  j["diameter"] = in.diameter;
  j["depth"] = in.depth;
  j["length"] = in.length;
  j["phi"] = in.phi;
  j["density"] = in.density;
  j["inertial_number"] = in.inertial_number;
  j["inertial_number_source"] = in.inertial_number_source;
  j["results_file"] = in.sweep ? nlohmann::json(in.results.string()) : nlohmann::json(nullptr);
  j["results_scenario"] = in.sweep && !in.results_scenario.empty() ? nlohmann::json(in.results_scenario) : nlohmann::json(nullptr);
  j["results_scenario_is_default"] = in.results_scenario_is_default;
  put_fits(j, "results_fit", in.inertial_number_fit);
  // flow scales
  j["g_eff"] = r.flow.g_eff;
  j["h_over_d"] = in.depth / in.diameter;
  j["u_star"] = number(r.u_star);
  j["surface_velocity"] = number(r.surface_velocity);
  j["mean_velocity"] = number(r.mean_velocity);
  j["froude"] = number(r.froude);
  // Coriolis
  j["coriolis_sense"] = in.sense > 0 ? "compressive" : "dilating";
  j["u_co"] = number(r.u_co);
  j["u_co_over_u_star"] = number(r.u_co_over_u_star);
  j["coriolis_correction"] = number(r.coriolis_correction);
  j["surface_velocity_coriolis"] = number(r.surface_velocity_coriolis);
  j["surface_velocity_coriolis_ode"] = number(r.surface_velocity_coriolis_ode);
  j["surface_velocity_coriolis_article"] = number(r.surface_velocity_coriolis_article);
  j["delta_u_coriolis"] = number(r.delta_u_coriolis);
  j["delta_u_coriolis_ode"] =
      r.surface_velocity_coriolis_ode ? number(*r.surface_velocity_coriolis_ode - r.surface_velocity) : nlohmann::json(nullptr);
  j["coriolis_surface_ratio"] = number(r.coriolis_surface_ratio);
  j["coriolis_model"] = theory::to_string(r.coriolis_model);
  j["coriolis_model_source"] = r.coriolis_model_fits
                                   ? std::string("results.csv: best mean R^2 over the rows with every model's R^2")
                                   : fmt::format("default: local ({})", default_coriolis_model_reason(in));
  j["coriolis_model_mean_r2"] = r.coriolis_model_fits ? number(r.coriolis_model_fits->mean_r2) : nlohmann::json(nullptr);
  j["coriolis_model_r2_rows"] = r.coriolis_model_fits ? nlohmann::json(r.coriolis_model_fits->r2_rows) : nlohmann::json(nullptr);
  j["coriolis_models_compared_rows"] = in.sweep ? nlohmann::json(in.sweep->compared_rows) : nlohmann::json(nullptr);
  for (const theory::CoriolisModel m : theory::all_coriolis_models) {
    nlohmann::json mean = nullptr, compared = nullptr;
    if (in.sweep)
      for (const auto& fits : in.sweep->coriolis_models)
        if (fits.model == m) {
          mean = number(fits.mean_r2);
          compared = number(fits.compared_mean_r2);
        }
    j[fmt::format("coriolis_model_mean_r2_{}", theory::to_string(m))] = mean;
    j[fmt::format("coriolis_model_compared_r2_{}", theory::to_string(m))] = compared;
  }
  j["coriolis_model_inertial_number"] = number(r.coriolis_model_I);
  put_fits(j, "coriolis_model_fit", r.coriolis_model_I_fit);
  j["surface_velocity_coriolis_model"] = number(r.surface_velocity_coriolis_model);
  // curvature
  j["R_over_h"] = number(r.R_over_h);
  j["curvature_ok"] = r.curvature_ok;
  j["deviation_angle_deg"] = number(degrees(max_end_deviation(r.curvature)));
  j["deviation_angle_downslope_deg"] = number(degrees(r.curvature.deviation_downslope_end));
  j["deviation_angle_upslope_deg"] = number(degrees(r.curvature.deviation_upslope_end));
  j["deviation_angle_surface_deg"] = number(degrees(r.curvature.deviation_surface));
  j["slope_upslope_end_deg"] = number(in.slope_deg - degrees(r.curvature.deviation_upslope_end));
  j["slope_downslope_end_deg"] = number(in.slope_deg + degrees(r.curvature.deviation_downslope_end));
  j["acf_change_depth"] = number(r.curvature.change_over_depth);
  j["acf_change_length"] = number(r.curvature.change_along_flume);
  // prototype
  j["scale_length"] = N;
  j["scale_time"] = N;
  j["scale_velocity"] = 1.0;
  j["scale_force"] = N * N;
  j["scale_stress"] = 1.0;
  j["flow_duration"] = number(r.flow_duration);
  j["particle_weight"] = number(r.particle_weight);
  j["basal_normal_stress"] = number(r.basal_normal_stress);
  j["basal_shear_stress"] = number(r.basal_shear_stress);
  j["prototype_depth"] = N * in.depth;
  j["prototype_length"] = N * in.length;
  j["prototype_diameter"] = N * in.diameter;
  j["prototype_flow_duration"] = number(N * r.flow_duration);
  j["prototype_surface_velocity"] = number(r.surface_velocity);
  j["prototype_particle_weight"] = number(N * N * r.particle_weight);
  j["prototype_basal_normal_stress"] = number(r.basal_normal_stress);
  j["prototype_basal_shear_stress"] = number(r.basal_shear_stress);
  // warnings
  nlohmann::json texts = nlohmann::json::array(), codes = nlohmann::json::array();
  for (const auto& w : r.warnings) {
    texts.push_back(w.text);
    codes.push_back(w.code);
  }
  j["warnings"] = texts;
  j["warning_codes"] = codes;
  return j;
}

}  // namespace centridem::study
