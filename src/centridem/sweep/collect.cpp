#include "centridem/sweep/collect.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <tuple>
#include <set>
#include <sstream>

#include <numbers>
#include <optional>

#include "centridem/core/constants.hpp"
#include "centridem/io/case.hpp"
#include "centridem/io/outputs.hpp"
#include "centridem/measure/trend.hpp"
#include "centridem/scenario/chute.hpp"
#include "centridem/study/chute_run.hpp"
#include "centridem/theory/curvature.hpp"
#include "centridem/theory/mu_i.hpp"
#include "centridem/version.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace centridem::sweep {

namespace {

std::optional<json> read_json(const fs::path& p) {
  if (!fs::exists(p)) return std::nullopt;
  try {
    return json::parse(io::read_text_file(p));
  } catch (const json::parse_error&) {
    return std::nullopt;
  }
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char ch : s) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return q + "\"";
}

std::string cell(const json& v) {
  if (v.is_null()) return "";
  if (v.is_string()) return v.get<std::string>();
  return v.dump();  // numbers in their shortest round-trip form, booleans as true/false
}

// The scalars of a summary as CSV columns: every top-level scalar, the basal force by
// component, and each profile fit by model.
std::vector<std::pair<std::string, json>> summary_columns(const json& s) {
  std::vector<std::pair<std::string, json>> out;
  for (const auto& [k, v] : s.items())
    if (v.is_primitive() && k != "case_toml") out.emplace_back(k, v);
  if (s.contains("basal_force") && s["basal_force"].is_array() && s["basal_force"].size() == 3)
    for (int c = 0; c < 3; ++c) out.emplace_back(std::string("basal_force_") + "xyz"[c], s["basal_force"][c]);
  if (s.contains("fits") && s["fits"].is_array())
    for (const auto& f : s["fits"]) {
      if (!f.contains("model")) continue;
      const std::string m = f["model"].get<std::string>();
      for (const char* q : {"I", "I_error", "r2"})
        if (f.contains(q)) out.emplace_back(fmt::format("fit_{}_{}", m, q), f[q]);
    }
  // Each I as it would be with the u* the reference study's figure captions write, without phi.
  if (s.contains("phi_star") && s["phi_star"].is_number()) {
    const double phi = s["phi_star"].get<double>();
    std::vector<std::pair<std::string, json>> without_phi;
    for (const auto& [k, v] : out) {
      const bool error = k.ends_with("_error");
      const std::string base = error ? k.substr(0, k.size() - 6) : k;
      if (!v.is_number() || !(base == "I_fit" || (base.rfind("fit_", 0) == 0 && base.ends_with("_I")))) continue;
      without_phi.emplace_back(base + "_u_star_without_phi" + (error ? "_error" : ""),
                               theory::inertial_number_with_u_star_without_phi(v.get<double>(), phi));
    }
    out.insert(out.end(), without_phi.begin(), without_phi.end());
  }
  return out;
}

struct Row {
  std::string name, status, error;
  std::map<std::string, std::string> params;  // swept key -> value as written in the sweep
  std::optional<json> summary;
};

double number_or_nan(const json& s, const char* key) {
  return s.contains(key) && s[key].is_number() ? s[key].get<double>() : std::nan("");
}

std::string format_fit(const PowerLaw& p) {
  std::string err;
  if (p.error) err = fmt::format(" +/- {:.3f} (scatter)", *p.error);
  if (p.error_from_points) err += fmt::format("{} +/- {:.3f} (from the cases' own errors)", p.error ? "," : "", *p.error_from_points);
  if (err.empty()) err = " (no error bar: 2 points)";
  return fmt::format("{:.3f}{}, {} cases", p.exponent, err, p.n);
}

json power_law_json(const PowerLaw& p) {
  return {{"exponent", p.exponent},
          {"prefactor", p.prefactor},
          {"error", p.error ? json(*p.error) : json(nullptr)},
          {"error_from_points", p.error_from_points ? json(*p.error_from_points) : json(nullptr)},
          {"n", p.n}};
}

// Exponents of I_fit, u(h) and u(h)/(I u*) against N: per scenario, radius and measurement
// window (cases measured from a fixed time are fitted apart from those measured once steady,
// and apart from each other by that time), the headline at each scenario's largest radius
// (the study's Fig. 8 and 9).
std::optional<io::Case> recorded_case(const json& s);

// The fixed time a case was measured from (as it asked for it), -1 once steady: cases are
// paired and fitted only with cases measured alike.
double measurement_window(const json& s) {
  if (s.value("measurement_start", "") != "fixed") return -1;
  return s.contains("measured_from_fixed_time") && s["measured_from_fixed_time"].is_number()
             ? s["measured_from_fixed_time"].get<double>()
             : number_or_nan(s, "steady_time");
}

json exponents(const std::vector<Row>& rows, std::string& text) {
  struct Group {
    std::string scenario;
    std::optional<double> log_R;
    std::optional<double> fixed_from;  // s of flow: measured from this fixed time; none: once steady
    std::vector<double> N, I, I_err, u, u_err, u_norm;
  };
  std::vector<Group> groups;
  for (const Row& r : rows) {
    if (!r.summary) continue;
    const json& s = *r.summary;
    const std::string scen = s.value("scenario", "");
    std::optional<double> log_R;
    if (scen != "Ng" && s.contains("log_R_over_H0") && s["log_R_over_H0"].is_number()) log_R = s["log_R_over_H0"].get<double>();
    std::optional<double> fixed_from;  // as the case asked for it: the start itself falls on a sample
    if (const double w = measurement_window(s); w >= 0) fixed_from = w;
    auto g = std::find_if(groups.begin(), groups.end(), [&](const Group& x) {
      return x.scenario == scen && x.log_R == log_R && x.fixed_from == fixed_from;
    });
    if (g == groups.end()) g = groups.insert(groups.end(), Group{scen, log_R, fixed_from, {}, {}, {}, {}, {}, {}});
    const double I = number_or_nan(s, "I_fit"), u = number_or_nan(s, "surface_velocity"), us = number_or_nan(s, "u_star");
    g->N.push_back(number_or_nan(s, "N"));
    g->I.push_back(I);
    g->I_err.push_back(number_or_nan(s, "I_fit_error"));
    g->u.push_back(u);
    g->u_err.push_back(number_or_nan(s, "surface_velocity_error"));  // block-average error, when the run gives one
    g->u_norm.push_back(u / (I * us));
  }
  std::sort(groups.begin(), groups.end(), [](const Group& a, const Group& b) {
    if (a.scenario != b.scenario) return a.scenario < b.scenario;
    if (a.fixed_from != b.fixed_from) return a.fixed_from.value_or(-1) < b.fixed_from.value_or(-1);
    return a.log_R.value_or(-1) < b.log_R.value_or(-1);
  });
  // The headline radius of each scenario and measurement window.
  std::map<std::pair<std::string, double>, double> largest;
  const auto window_of = [](const Group& g) { return g.fixed_from.value_or(-1); };
  for (const Group& g : groups) {
    const auto [it, fresh] = largest.emplace(std::pair{g.scenario, window_of(g)}, g.log_R.value_or(-1));
    if (!fresh) it->second = std::max(it->second, g.log_R.value_or(-1));
  }
  json fits = json::array();
  text.clear();
  const std::vector<std::tuple<const char*, const char*, double>> quantities{
      {"I_fit", "I ~ N^a", 1.0 / 6}, {"surface_velocity", "u(h) ~ N^b", 2.0 / 3}, {"surface_velocity_over_I_ustar", "u(h)/(I u*) ~ N^c", 0.0}};
  for (const auto& [q, label, study] : quantities) {
    text += fmt::format("{} (the study: {:.3f}):\n", label, study);
    bool any = false;
    for (const Group& g : groups) {
      const std::string_view qv(q);
      const auto& y = qv == "I_fit" ? g.I : qv == "surface_velocity" ? g.u : g.u_norm;
      const auto p = fit_power_law(g.N, y, qv == "I_fit" ? g.I_err : qv == "surface_velocity" ? g.u_err : std::vector<double>{});
      if (!p) continue;
      any = true;
      const bool headline = g.log_R.value_or(-1) == largest[{g.scenario, window_of(g)}];
      json f = power_law_json(*p);
      f["quantity"] = q;
      f["scenario"] = g.scenario;
      f["log_R_over_H0"] = g.log_R ? json(*g.log_R) : json(nullptr);
      f["largest_R"] = headline;
      f["measured_from_fixed_time"] = g.fixed_from ? json(*g.fixed_from) : json(nullptr);
      f["study"] = study;
      fits.push_back(f);
      text += fmt::format("  {:<22} {:<18} {}{}{}\n", g.scenario, g.log_R ? fmt::format("log(R/H0) = {:g}", *g.log_R) : "",
                          format_fit(*p), g.fixed_from ? fmt::format("  (measured from {:g} s of flow, fixed)", *g.fixed_from) : "",
                          headline ? "" : "  (not the largest R)");
    }
    if (!any) text += "  (no scenario has cases at 2 or more values of N)\n";
  }
  return {{"study", {{"I_fit", 1.0 / 6}, {"surface_velocity", 2.0 / 3}, {"surface_velocity_over_I_ustar", 0.0}}},
          {"fits", fits},
          {"note", "least squares on (ln N, ln y); error: standard error of the slope from the scatter (3 or more "
                   "points); error_from_points: propagated from each case's own uncertainty (I_fit_error, "
                   "surface_velocity_error)"}};
}

// Numeric columns of one of a case's CSV files (timeseries.csv, profiles.csv), by header name;
// nothing if the file, a column or a number is missing or damaged.
std::optional<std::map<std::string, std::vector<double>>> read_csv_columns(const fs::path& file,
                                                                          const std::vector<std::string>& names) {
  std::ifstream in(file);
  if (!in) return std::nullopt;
  std::string line;
  std::vector<std::size_t> index;
  std::map<std::string, std::vector<double>> out;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    const auto cells = split_csv_line(line);
    if (index.empty()) {
      for (const auto& n : names) {
        const auto at = std::find(cells.begin(), cells.end(), n);
        if (at == cells.end()) return std::nullopt;
        index.push_back(static_cast<std::size_t>(at - cells.begin()));
      }
      continue;
    }
    try {
      for (std::size_t k = 0; k < names.size(); ++k) out[names[k]].push_back(std::stod(cells.at(index[k])));
    } catch (const std::exception&) {
      return std::nullopt;
    }
  }
  if (index.empty()) return std::nullopt;
  return out;
}

// The case a summary records (its case_toml), or nothing if it has none that parses. Its input
// files are blanked: in a copied sweep folder the packing and start state may be gone, and
// the analysis needs only the material, box and field.
std::optional<io::Case> recorded_case(const json& s) {
  if (!s.contains("case_toml") || !s["case_toml"].is_string()) return std::nullopt;
  try {
    return io::parse_case(s["case_toml"].get<std::string>(), "summary.json case_toml",
                          {"run.packing=''", "run.start_state=''", "run.start_time=0"});
  } catch (const io::CaseError&) {
    return std::nullopt;
  }
}

// Summaries written before the runs measured them get, from the case's own files and by the
// same functions as the run:
//  - measurement_start and measured_from_fixed_time from the recorded case (runs of the first
//    builds that said how they were measured wrote only the former); a fixed start also
//    loses the "steady": true that older runs gave it (no test was made);
//  - surface_velocity_drift (timeseries.csv, the samples from steady_time on);
//  - body_force_ratio and mu_body from profiles.csv and the recorded case, at mid-box and the
//    profiles' mean height and velocity (body_force_source "profiles"). The profiles leave out
//    the parts of particles below the base's top, slow ones, so their mean velocity is 0.3-2%
//    above the particles' own, and with Coriolis the ratio comes out high by up to ~0.1%.
void add_missing_measurements(json& s, const fs::path& case_dir) {
  if (!s.contains("measurement_start") || !s.contains("measured_from_fixed_time")) {
    if (const auto c = recorded_case(s)) {
      const bool fixed = c->run.steady == "fixed";
      if (!s.contains("measurement_start")) {
        s["measurement_start"] = fixed ? "fixed" : s.value("steady", false) ? "detected" : "max_flow_time";
        if (fixed) s["steady"] = nullptr;
      }
      s["measured_from_fixed_time"] = fixed ? json(c->run.steady_time) : json(nullptr);
    }
  }
  if (!s.contains("surface_velocity_drift")) {
    const double t0 = number_or_nan(s, "steady_time"), dt = number_or_nan(s, "dt");
    if (const auto ts = read_csv_columns(case_dir / "timeseries.csv", {"t", "surface_velocity"});
        ts && std::isfinite(t0) && std::isfinite(dt)) {
      std::vector<double> t, u;
      for (std::size_t k = 0; k < ts->at("t").size(); ++k)
        if (ts->at("t")[k] >= t0 - 0.5 * dt) {
          t.push_back(ts->at("t")[k]);
          u.push_back(ts->at("surface_velocity")[k]);
        }
      if (const auto trend = measure::block_trend(t, u, study::error_blocks)) {
        s["surface_velocity_drift"] = trend->relative_change();
        s["surface_velocity_drift_error"] = trend->relative_change_error();
      }
    }
  }
  if (!s.contains("body_force_ratio")) {
    const auto c = recorded_case(s);
    const double H0 = number_or_nan(s, "H0_d") * (c ? c->material.diameter : std::nan(""));
    if (auto p = read_csv_columns(case_dir / "profiles.csv", {"y", "phi", "ux", "uy", "uz"}); p && std::isfinite(H0)) {
      measure::Profiles prof;
      prof.y = std::move(p->at("y"));
      prof.phi = std::move(p->at("phi"));
      prof.ux = std::move(p->at("ux"));
      prof.uy = std::move(p->at("uy"));
      prof.uz = std::move(p->at("uz"));
      const auto centre = measure::mass_centre(prof);
      const auto layout = scenario::chute_layout(*c);
      const Vec3 position{layout.base_centre.x, layout.base_top + centre.height, layout.base_centre.z};
      const auto b = study::body_force_balance(*c, H0, position, centre.velocity);
      s["body_force_ratio"] = b.force_ratio;
      s["mu_body"] = b.mu;
      s["body_force_source"] = "profiles";
    }
  }
}

// Columns worked out from several cases and the theory module, beside each case's own:
//  - rotating cases: how far the field departs from uniform over the box (PHYSICS.md
//    section 8): the deviation of a_cf's direction at the box's ends (the larger one) and at
//    the flow surface, deg, and the relative change of |a_cf| along the box and over the depth;
//  - centrifugal+coriolis cases, paired with the centrifugal case of the same N and radius:
//    the Coriolis slow-down of the surface, delta_u = u(h)[centrifugal] - u(h)[coriolis], over
//    u* (the Coriolis case's), with its error from both cases' block errors; and what each
//    Coriolis model predicts, at the centrifugal case's I (the flow without Coriolis), for
//    that slow-down and for u(h)/u*.
std::vector<std::map<std::string, json>> derived_columns(const std::vector<Row>& rows) {
  std::vector<std::map<std::string, json>> out(rows.size());
  auto key_of = [](const json& s) {
    return std::tuple{number_or_nan(s, "N"), number_or_nan(s, "log_R_over_H0"), measurement_window(s)};
  };
  std::map<std::tuple<double, double, double>, const json*> centrifugal;
  for (const Row& r : rows)
    if (r.summary && r.summary->value("scenario", "") == "centrifugal") centrifugal[key_of(*r.summary)] = &*r.summary;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    if (!rows[k].summary) continue;
    const json& s = *rows[k].summary;
    const std::string scen = s.value("scenario", "");
    if (scen == "Ng" || scen.empty()) continue;
    const std::optional<io::Case> c = recorded_case(s);
    const double d = c ? c->material.diameter : std::nan("");
    const theory::FlowParams fp =
        c ? study::flow_params(number_or_nan(s, "flow_height_d") * d, number_or_nan(s, "phi_star"),
                               number_or_nan(s, "omega"), *c)
          : theory::FlowParams{.h = std::nan("")};
    const double R = number_or_nan(s, "R");
    if (c && std::isfinite(R) && R > 0 && std::isfinite(fp.h)) {
      const auto curv = theory::curvature_figures(R, fp.h, c->domain.length_x_d * d, fp.slope);
      constexpr double deg = 180 / std::numbers::pi;
      out[k]["acf_deviation_deg"] = std::max(curv.deviation_downslope_end, curv.deviation_upslope_end) * deg;
      out[k]["acf_deviation_surface_deg"] = curv.deviation_surface * deg;
      out[k]["acf_change_along_flume"] = curv.change_along_flume;
      out[k]["acf_change_over_depth"] = curv.change_over_depth;
    }
    if (scen != "centrifugal+coriolis") continue;
    const auto pair = centrifugal.find(key_of(s));
    if (pair == centrifugal.end()) continue;
    const json& cf = *pair->second;
    const double u_star = number_or_nan(s, "u_star");
    const double du = number_or_nan(cf, "surface_velocity") - number_or_nan(s, "surface_velocity");
    const double e1 = number_or_nan(cf, "surface_velocity_error"), e2 = number_or_nan(s, "surface_velocity_error");
    out[k]["delta_u"] = du;
    out[k]["delta_u_over_u_star"] = du / u_star;
    if (std::isfinite(e1) && std::isfinite(e2)) out[k]["delta_u_over_u_star_error"] = std::hypot(e1, e2) / u_star;
    const double I = number_or_nan(cf, "I_fit");
    if (!(I > 0) || !std::isfinite(fp.h) || !(fp.omega > 0)) continue;
    out[k]["I_without_coriolis"] = I;
    out[k]["u_surface_over_u_star_bagnold"] = theory::surface_velocity_bagnold(I, fp) / u_star;
    for (const auto m : theory::all_coriolis_models) {
      const std::string name(theory::to_string(m));
      try {
        out[k]["delta_u_over_u_star_" + name] = -theory::delta_u_coriolis(m, I, fp) / u_star;
        out[k]["u_surface_over_u_star_" + name] = theory::coriolis_velocity(m, fp.h, I, fp) / u_star;
      } catch (const std::exception&) {  // no steady solution of the model at this I: no prediction
      }
    }
  }
  return out;
}

// The decay of the Coriolis slow-down with the radius: delta_u/u* ~ (R/h)^e per N (the study
// measured e = -0.3 against the -0.5 that a constant I gives).
json delta_u_decay(const std::vector<Row>& rows, const std::vector<std::map<std::string, json>>& derived,
                   std::string& text) {
  std::map<std::pair<double, double>, std::tuple<std::vector<double>, std::vector<double>, std::vector<double>>> by_N;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    if (!rows[k].summary || !derived[k].count("delta_u_over_u_star")) continue;
    auto& [x, y, e] = by_N[{number_or_nan(*rows[k].summary, "N"), measurement_window(*rows[k].summary)}];
    x.push_back(number_or_nan(*rows[k].summary, "R_over_h"));
    y.push_back(derived[k].at("delta_u_over_u_star").get<double>());
    e.push_back(derived[k].count("delta_u_over_u_star_error") ? derived[k].at("delta_u_over_u_star_error").get<double>()
                                                               : std::nan(""));
  }
  json fits = json::array();
  text += "delta_u/u* ~ (R/h)^e, Coriolis slow-down of the surface (the study: -0.3 measured, -0.5 at constant I):\n";
  for (const auto& [key, xs] : by_N) {
    const auto& [N, window] = key;
    const auto& [x, y, e] = xs;
    const auto p = fit_power_law(x, y, e);
    if (!p) continue;
    json f = power_law_json(*p);
    f["quantity"] = "delta_u_over_u_star";
    f["against"] = "R_over_h";
    f["N"] = N;
    f["measured_from_fixed_time"] = window >= 0 ? json(window) : json(nullptr);
    fits.push_back(f);
    text += fmt::format("  N = {:<6g} {}{}\n", N, format_fit(*p),
                        window >= 0 ? fmt::format("  (measured from {:g} s of flow, fixed)", window) : "");
  }
  if (fits.empty()) text += "  (no N has paired centrifugal and Coriolis cases at 2 or more radii)\n";
  return fits;
}

// The study's Fig. 3 from the theory module: u/u* against y/h without Coriolis (Bagnold)
// and with each Coriolis model, at its parameters (d = 0.1 mm, h = 50 d, N = 50, phi = 0.6,
// zeta = 24 deg, I = 0.1, compressive sense) and several radii.
std::string theory_profiles_csv() {
  theory::FlowParams p;
  p.d = 1e-4;
  p.h = 50 * p.d;
  p.phi = 0.6;
  p.slope = 24 * std::numbers::pi / 180;
  constexpr double N = 50, I = 0.1;
  p.g_eff = N * standard_gravity;
  std::string csv = "# u/u* against y/h at d = 0.1 mm, h = 50 d, N = 50, phi = 0.6, zeta = 24 deg, I = 0.1, sense +1\n"
                    "R_over_h,y_over_h,bagnold";
  for (const auto m : theory::all_coriolis_models) csv += fmt::format(",{}", theory::to_string(m));
  csv += "\n";
  for (const double R_over_h : {20.0, 50.0, 150.0, 400.0, 1100.0}) {
    p.omega = std::sqrt(p.g_eff / (R_over_h * p.h));
    const double u_star = theory::u_star(p);
    for (int k = 0; k <= 50; ++k) {
      const double y = p.h * k / 50.0;
      csv += fmt::format("{},{},{}", R_over_h, y / p.h, theory::bagnold_velocity(y, I, p) / u_star);
      for (const auto m : theory::all_coriolis_models) csv += fmt::format(",{}", theory::coriolis_velocity(m, y, I, p) / u_star);
      csv += "\n";
    }
  }
  return csv;
}

}  // namespace

std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> out(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char ch = line[i];
    if (quoted) {
      if (ch == '"' && i + 1 < line.size() && line[i + 1] == '"') { out.back() += '"'; ++i; }
      else if (ch == '"') quoted = false;
      else out.back() += ch;
    } else if (ch == '"') {
      quoted = true;
    } else if (ch == ',') {
      out.emplace_back();
    } else {
      out.back() += ch;
    }
  }
  return out;
}

void write_manifest(const Sweep& s, const Plan& plan, const fs::path& dir, const json& run_info) {
  json cases = json::array();
  for (std::size_t i = 0; i < s.cases.size(); ++i) {
    const SweepCase& c = s.cases[i];
    json params = json::object();
    for (const auto& [k, v] : c.params) params[k] = v;
    cases.push_back({{"name", c.name},
                     {"origin", c.origin},
                     {"params", params},
                     {"overrides", c.overrides},
                     {"start_from", c.start_from},
                     {"start_velocity_scale", c.start_velocity_scale},
                     {"packing", i < plan.packing_of.size() && !plan.packing_of[i].empty()
                                     ? json(fs::relative(plan.packing_of[i], dir).string())
                                     : json(c.c.run.packing)}});
  }
  json set = json::object();
  for (const auto& [k, v] : s.set) set[k] = v;
  fs::create_directories(dir);
  json j{{"sweep_file", fs::absolute(s.file).string()}, {"base", s.base.string()}, {"set", set}, {"cases", cases},
         {"centridem_version", version}, {"git_commit", git_commit}, {"run", run_info}};
  io::write_file_atomic(dir / "sweep.json", j.dump(2) + "\n");
  io::write_file_atomic(dir / "sweep.toml", s.text);
  io::write_file_atomic(dir / "base.toml", io::read_text_file(s.base));
}

void write_failures(const fs::path& dir, const std::vector<Failure>& failures) {
  json j = json::array();
  for (const auto& f : failures) j.push_back({{"name", f.name}, {"kind", f.kind}, {"error", f.error}, {"log", f.log}});
  io::write_file_atomic(dir / "failures.json", j.dump(2) + "\n");
}

CollectSummary collect(const fs::path& dir) {
  if (!fs::is_directory(dir)) throw std::runtime_error(dir.string() + " is not a folder");
  std::vector<Row> rows;
  std::vector<std::string> param_keys;
  if (const auto manifest = read_json(dir / "sweep.json"); manifest && manifest->contains("cases")) {
    for (const auto& c : (*manifest)["cases"]) {
      Row r;
      r.name = c.at("name").get<std::string>();
      const json params = c.value("params", json::object());
      for (const auto& [k, v] : params.items()) {
        if (std::find(param_keys.begin(), param_keys.end(), k) == param_keys.end()) param_keys.push_back(k);
        std::string text = v.get<std::string>();
        if (text.size() >= 2 && (text.front() == '"' || text.front() == '\'')) text = text.substr(1, text.size() - 2);
        r.params[k] = text;
      }
      rows.push_back(std::move(r));
    }
  } else {
    for (const auto& e : fs::directory_iterator(dir))
      if (e.is_directory() && fs::exists(e.path() / "summary.json")) rows.push_back({e.path().filename().string(), "", "", {}, {}});
    std::sort(rows.begin(), rows.end(), [](const Row& a, const Row& b) { return a.name < b.name; });
  }
  std::map<std::string, std::string> failed;
  if (const auto f = read_json(dir / "failures.json"); f && f->is_array())
    for (const auto& x : *f)
      if (x.value("kind", "") == "case") failed[x.value("name", "")] = x.value("error", "");

  CollectSummary out;
  std::vector<std::string> columns;
  std::set<std::string> have;
  std::vector<std::map<std::string, json>> derived;
  for (Row& r : rows) {
    const auto problem = summary_problem(dir / r.name, nullptr);
    if (!problem) {
      r.summary = read_json(dir / r.name / "summary.json");
      add_missing_measurements(*r.summary, dir / r.name);
      r.status = "ok";
      ++out.ok;
      for (const auto& [k, v] : summary_columns(*r.summary))
        if (have.insert(k).second) columns.push_back(k);
    } else if (failed.count(r.name)) {
      r.status = "failed";
      r.error = failed[r.name];
      ++out.failed;
    } else {
      r.status = "missing";
      r.error = *problem == "missing" ? "" : *problem;
      ++out.missing;
    }
  }
  out.cases = rows.size();
  std::set<double> windows;
  for (const Row& r : rows)
    if (r.summary) windows.insert(measurement_window(*r.summary));
  out.measurement_windows = windows.size();
  derived = derived_columns(rows);
  for (const auto& d : derived)
    for (const auto& [k, v] : d)
      if (have.insert(k).second) columns.push_back(k);

  // Cells appended one by one ("," + field makes GCC 12 warn falsely of an overlapping
  // memcpy, -Wrestrict).
  std::string csv = "case,status";
  auto add_cell = [&csv](const std::string& text) {
    csv += ',';
    csv += csv_field(text);
  };
  for (const auto& k : param_keys) add_cell(k);
  for (const auto& k : columns) add_cell(k);
  csv += ",error\n";
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const Row& r = rows[i];
    csv += csv_field(r.name);
    add_cell(r.status);
    for (const auto& k : param_keys) add_cell(r.params.count(k) ? r.params.at(k) : "");
    std::map<std::string, json> values;
    if (r.summary)
      for (auto& [k, v] : summary_columns(*r.summary)) values[k] = v;
    for (const auto& [k, v] : derived[i]) values[k] = v;
    for (const auto& k : columns) add_cell(values.count(k) ? cell(values[k]) : "");
    add_cell(r.error);
    csv += '\n';
  }
  io::write_file_atomic(dir / "results.csv", csv);
  out.exponents = exponents(rows, out.text);
  out.exponents["delta_u_decay"] = delta_u_decay(rows, derived, out.text);
  io::write_file_atomic(dir / "exponents.json", out.exponents.dump(2) + "\n");
  io::write_file_atomic(dir / "theory_profiles.csv", theory_profiles_csv());
  return out;
}

}  // namespace centridem::sweep
