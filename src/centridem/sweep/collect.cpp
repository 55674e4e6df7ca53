#include "centridem/sweep/collect.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "centridem/io/outputs.hpp"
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

// Exponents of I_fit, u(h) and u(h)/(I u*) against N: per scenario and radius, the
// headline at each scenario's largest radius (the study's Fig. 8 and 9).
json exponents(const std::vector<Row>& rows, std::string& text) {
  struct Group {
    std::string scenario;
    std::optional<double> log_R;
    std::vector<double> N, I, I_err, u, u_err, u_norm;
  };
  std::vector<Group> groups;
  for (const Row& r : rows) {
    if (!r.summary) continue;
    const json& s = *r.summary;
    const std::string scen = s.value("scenario", "");
    std::optional<double> log_R;
    if (scen != "Ng" && s.contains("log_R_over_H0") && s["log_R_over_H0"].is_number()) log_R = s["log_R_over_H0"].get<double>();
    auto g = std::find_if(groups.begin(), groups.end(), [&](const Group& x) { return x.scenario == scen && x.log_R == log_R; });
    if (g == groups.end()) g = groups.insert(groups.end(), Group{scen, log_R, {}, {}, {}, {}, {}, {}});
    const double I = number_or_nan(s, "I_fit"), u = number_or_nan(s, "surface_velocity"), us = number_or_nan(s, "u_star");
    g->N.push_back(number_or_nan(s, "N"));
    g->I.push_back(I);
    g->I_err.push_back(number_or_nan(s, "I_fit_error"));
    g->u.push_back(u);
    g->u_err.push_back(number_or_nan(s, "surface_velocity_error"));  // block-average error, when the run gives one
    g->u_norm.push_back(u / (I * us));
  }
  std::sort(groups.begin(), groups.end(), [](const Group& a, const Group& b) {
    return a.scenario != b.scenario ? a.scenario < b.scenario : a.log_R.value_or(-1) < b.log_R.value_or(-1);
  });
  std::map<std::string, double> largest;
  for (const Group& g : groups) {
    const auto [it, fresh] = largest.emplace(g.scenario, g.log_R.value_or(-1));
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
      const bool headline = g.log_R.value_or(-1) == largest[g.scenario];
      json f = power_law_json(*p);
      f["quantity"] = q;
      f["scenario"] = g.scenario;
      f["log_R_over_H0"] = g.log_R ? json(*g.log_R) : json(nullptr);
      f["largest_R"] = headline;
      f["study"] = study;
      fits.push_back(f);
      text += fmt::format("  {:<22} {:<18} {}{}\n", g.scenario, g.log_R ? fmt::format("log(R/H0) = {:g}", *g.log_R) : "",
                          format_fit(*p), headline ? "" : "  (not the largest R)");
    }
    if (!any) text += "  (no scenario has cases at 2 or more values of N)\n";
  }
  return {{"study", {{"I_fit", 1.0 / 6}, {"surface_velocity", 2.0 / 3}, {"surface_velocity_over_I_ustar", 0.0}}},
          {"fits", fits},
          {"note", "least squares on (ln N, ln y); error: standard error of the slope from the scatter (3 or more "
                   "points); error_from_points: propagated from each case's own uncertainty (I_fit_error, "
                   "surface_velocity_error)"}};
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
  for (Row& r : rows) {
    const auto problem = summary_problem(dir / r.name, nullptr);
    if (!problem) {
      r.summary = read_json(dir / r.name / "summary.json");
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

  std::string csv = "case,status";
  for (const auto& k : param_keys) csv += "," + csv_field(k);
  for (const auto& k : columns) csv += "," + csv_field(k);
  csv += ",error\n";
  for (const Row& r : rows) {
    csv += csv_field(r.name) + "," + r.status;
    for (const auto& k : param_keys) csv += "," + csv_field(r.params.count(k) ? r.params.at(k) : "");
    std::map<std::string, json> values;
    if (r.summary)
      for (auto& [k, v] : summary_columns(*r.summary)) values[k] = v;
    for (const auto& k : columns) csv += "," + csv_field(values.count(k) ? cell(values[k]) : "");
    csv += "," + csv_field(r.error) + "\n";
  }
  io::write_file_atomic(dir / "results.csv", csv);
  out.exponents = exponents(rows, out.text);
  io::write_file_atomic(dir / "exponents.json", out.exponents.dump(2) + "\n");
  return out;
}

}  // namespace centridem::sweep
