#include "centridem/sweep/report.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <vector>

#include <nlohmann/json.hpp>

#include "centridem/io/outputs.hpp"
#include "centridem/sweep/collect.hpp"
#include "centridem/version.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace centridem::sweep {

namespace {

json read_json_or(const fs::path& p, json fallback) {
  try {
    return fs::exists(p) ? json::parse(io::read_text_file(p)) : fallback;
  } catch (const json::parse_error&) {
    return fallback;
  }
}

// The study's figure each file stands for (tools/plot_study.py writes them).
const std::map<std::string, std::string>& captions() {
  static const std::map<std::string, std::string> c{
      {"fig03_theory", "Fig. 3: the theory's profiles u/u* against y/h, each Coriolis model at several R/h, without Coriolis dashed"},
      {"fig05_snapshot", "Fig. 5: a flowing sample's final state seen along z, coloured by u_x"},
      {"fig13_coriolis_slowdown", "The Coriolis slow-down of the surface, delta_u/u*, against R/h with its power-law fit per N; the models' predictions at constant I"},
      {"fig06_profiles", "Fig. 6: velocity u/u* (with the fitted model, dashed) and solid fraction phi against height, for each N, at the largest radius"},
      {"fig07_flow_height", "Fig. 7: flow height h/d and solid fraction phi* against R/h (Ng: horizontal lines, no radius)"},
      {"fig08_inertial_number", "Fig. 8: fitted inertial number I against N at the largest radius, with the power-law fit"},
      {"fig09_surface_velocity", "Fig. 9: surface velocity u(h) against N, and normalised by I u*"},
      {"fig10_surface_velocity_R", "Fig. 10: u(h)/u* against R/h, with each Coriolis model's prediction at the centrifugal case's I"},
      {"fig11_basal_force", "Fig. 11: basal force f_b/(m N g) against R/h"},
      {"fig12_mu_eff", "Fig. 12: effective basal friction mu_eff against R/h, with tan zeta"}};
  return c;
}

std::string num(const json& v, const char* f = "{:.3f}") {
  return v.is_number() ? fmt::format(fmt::runtime(f), v.get<double>()) : "-";
}

}  // namespace

std::string base64(const std::string& in) {
  static const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const unsigned v = (static_cast<unsigned char>(in[i]) << 16) | (static_cast<unsigned char>(in[i + 1]) << 8) |
                       static_cast<unsigned char>(in[i + 2]);
    for (int s = 18; s >= 0; s -= 6) out += table[(v >> s) & 63];
  }
  if (i < in.size()) {
    unsigned v = static_cast<unsigned char>(in[i]) << 16;
    if (i + 1 < in.size()) v |= static_cast<unsigned char>(in[i + 1]) << 8;
    out += table[(v >> 18) & 63];
    out += table[(v >> 12) & 63];
    out += i + 1 < in.size() ? table[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}


fs::path write_report(const fs::path& dir) {
  const json manifest = read_json_or(dir / "sweep.json", json::object());
  const json expo = read_json_or(dir / "exponents.json", json::object());
  const json failures = read_json_or(dir / "failures.json", json::array());

  std::vector<std::vector<std::string>> table;
  if (fs::exists(dir / "results.csv")) {
    std::istringstream in(io::read_text_file(dir / "results.csv"));
    for (std::string line; std::getline(in, line);)
      if (!line.empty()) table.push_back(split_csv_line(line));
  }
  const auto column = [&](const std::string& name) -> int {
    if (table.empty()) return -1;
    const auto it = std::find(table[0].begin(), table[0].end(), name);
    return it == table[0].end() ? -1 : static_cast<int>(it - table[0].begin());
  };

  std::string h;
  const std::time_t now = std::time(nullptr);
  char date[64];
  std::strftime(date, sizeof date, "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
  h += "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n";
  h += fmt::format("<title>centridem sweep: {}</title>\n", io::xml_escape(fs::absolute(dir).filename().string()));
  h += "<style>body{font-family:sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;color:#222}"
       "table{border-collapse:collapse;font-size:13px;margin:1em 0}td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}"
       "th{background:#eee}td.l,th.l{text-align:left}tr.failed td{background:#fdd}tr.missing td{background:#ffd}"
       "figure{margin:1.5em 0}figure img{max-width:100%;border:1px solid #ddd}pre{background:#f6f6f6;padding:1em;overflow:auto;font-size:12px}"
       ".scroll{overflow-x:auto}</style></head><body>\n";
  h += fmt::format("<h1>centridem sweep: {}</h1>\n", io::xml_escape(fs::absolute(dir).filename().string()));

  // Versions: the report's build, and every build that produced a case.
  std::set<std::string> commits;
  const int commit_col = column("git_commit"), version_col = column("centridem_version");
  for (std::size_t r = 1; r < table.size(); ++r)
    if (commit_col >= 0 && static_cast<std::size_t>(commit_col) < table[r].size() && !table[r][commit_col].empty())
      commits.insert((version_col >= 0 ? table[r][version_col] + " " : std::string()) + "(commit " + table[r][commit_col] + ")");
  h += fmt::format("<p>Report written {} by {}.<br>Cases run by: {}.<br>Sweep file: <code>{}</code>; base case: <code>{}</code>.</p>\n",
                   date, io::xml_escape(io::build_stamp()),
                   commits.empty() ? std::string("-") : io::xml_escape(fmt::format("centridem {}", fmt::join(commits, "; centridem "))),
                   io::xml_escape(manifest.value("sweep_file", "-")), io::xml_escape(manifest.value("base", "-")));

  std::size_t ok = 0, failed = 0, missing = 0;
  const int status_col = column("status");
  for (std::size_t r = 1; r < table.size(); ++r) {
    const std::string st = status_col >= 0 && static_cast<std::size_t>(status_col) < table[r].size() ? table[r][status_col] : "";
    ok += st == "ok";
    failed += st == "failed";
    missing += st == "missing";
  }
  h += fmt::format("<p><b>{}</b> cases: {} finished, {} failed, {} not run.</p>\n", table.empty() ? 0 : table.size() - 1, ok, failed, missing);

  // Exponents against the study's.
  h += "<h2>Power laws in N</h2>\n";
  if (expo.contains("fits") && !expo["fits"].empty()) {
    h += "<table><tr><th class=l>quantity</th><th class=l>scenario</th><th>log(R/H0)</th><th>cases</th><th>exponent</th>"
         "<th>error (scatter)</th><th>error (from fits)</th><th>the study</th></tr>\n";
    for (const auto& f : expo["fits"]) {
      const bool headline = f.value("largest_R", false);
      h += fmt::format("<tr{}><td class=l>{}</td><td class=l>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
                       headline ? " style=\"font-weight:bold\"" : "", io::xml_escape(f.value("quantity", "")),
                       io::xml_escape(f.value("scenario", "")), num(f["log_R_over_H0"], "{:g}"), f.value("n", 0),
                       num(f["exponent"]), num(f["error"]), num(f["error_from_points"]), num(f["study"]));
    }
    h += "</table>\n<p>Bold: each scenario's largest radius (the study's Fig. 8 and 9). " +
         io::xml_escape(expo.value("note", "")) + ".</p>\n";
  } else {
    h += "<p>No scenario has finished cases at two or more values of N: no exponent fitted.</p>\n";
  }

  // comparison.md (tools/compare_study.py): Markdown tables, shown as tables.
  if (fs::exists(dir / "comparison.md")) {
    h += "<h2>Against the study</h2>\n";
    std::istringstream in(io::read_text_file(dir / "comparison.md"));
    bool open = false, head = false;
    for (std::string line; std::getline(in, line);) {
      if (line.rfind("|", 0) != 0) {
        if (open) h += "</table>\n";
        open = false;
        continue;
      }
      if (line.rfind("|---", 0) == 0) continue;
      if (!open) h += "<table>\n";
      head = !open;
      open = true;
      std::vector<std::string> cells;
      for (std::size_t a = 1, b; (b = line.find('|', a)) != std::string::npos; a = b + 1) {
        const auto first = line.find_first_not_of(' ', a), last = line.find_last_not_of(' ', b - 1);
        cells.push_back(first < b ? line.substr(first, last - first + 1) : "");
      }
      const char* tag = head ? "th" : "td";
      h += "<tr>";
      for (const auto& c : cells) h += fmt::format("<{0} class=l>{1}</{0}>", tag, io::xml_escape(c));
      h += "</tr>\n";
    }
    if (open) h += "</table>\n";
  }

  if (!failures.empty()) {
    h += "<h2>Failures</h2>\n<table><tr><th class=l>case</th><th class=l>kind</th><th class=l>error</th><th class=l>log</th></tr>\n";
    for (const auto& f : failures)
      h += fmt::format("<tr class=failed><td class=l>{}</td><td class=l>{}</td><td class=l>{}</td><td class=l><code>{}</code></td></tr>\n",
                       io::xml_escape(f.value("name", "")), io::xml_escape(f.value("kind", "")),
                       io::xml_escape(f.value("error", "")), io::xml_escape(f.value("log", "")));
    h += "</table>\n";
  }

  h += "<h2>Figures</h2>\n";
  std::vector<fs::path> figures;
  if (fs::is_directory(dir / "figures"))
    for (const auto& e : fs::directory_iterator(dir / "figures"))
      if (e.path().extension() == ".png") figures.push_back(e.path());
  std::sort(figures.begin(), figures.end());
  if (figures.empty()) h += "<p>No figures (run <code>centridem collect</code> with /usr/bin/python3 and matplotlib).</p>\n";
  for (const auto& f : figures) {
    const std::string stem = f.stem().string();
    const auto cap = captions().count(stem) ? captions().at(stem) : stem;
    h += fmt::format("<figure><img alt=\"{0}\" src=\"data:image/png;base64,{1}\"><figcaption>{0}</figcaption></figure>\n",
                     io::xml_escape(cap), base64(io::read_text_file(f)));
  }

  h += "<h2>Results</h2>\n";
  if (table.size() > 0) {
    static const std::vector<std::string> shown{
        "case", "status", "scenario", "N", "log_R_over_H0", "R_over_h", "H0_d", "flow_height_d", "phi_star", "I_fit",
        "I_fit_error", "I_fit_r2", "surface_velocity", "u_star", "froude", "basal_force_ratio", "mu_eff",
        "measurement_start", "steady", "steady_time", "wall_time", "error"};
    std::vector<int> cols;
    for (const auto& s : shown)
      if (const int c = column(s); c >= 0) cols.push_back(c);
    h += "<div class=scroll><table><tr>";
    for (int c : cols) h += fmt::format("<th class=l>{}</th>", io::xml_escape(table[0][c]));
    h += "</tr>\n";
    for (std::size_t r = 1; r < table.size(); ++r) {
      const std::string st = status_col >= 0 && static_cast<std::size_t>(status_col) < table[r].size() ? table[r][status_col] : "";
      h += fmt::format("<tr class=\"{}\">", io::xml_escape(st));
      for (int c : cols) {
        std::string v = static_cast<std::size_t>(c) < table[r].size() ? table[r][c] : "";
        char* end = nullptr;
        const double x = std::strtod(v.c_str(), &end);
        const bool numeric = !v.empty() && end && *end == '\0';
        if (numeric && v.find_first_of(".eE") != std::string::npos) v = fmt::format("{:.5g}", x);
        h += fmt::format("<td{}>{}</td>", numeric ? "" : " class=l", io::xml_escape(v));
      }
      h += "</tr>\n";
    }
    h += "</table></div>\n";
    h += fmt::format("<p>Every column: <a download=\"results.csv\" href=\"data:text/csv;base64,{}\">results.csv</a> "
                     "(one row per case, every scalar of its summary.json; docs/outputs.md).</p>\n",
                     base64(io::read_text_file(dir / "results.csv")));
  } else {
    h += "<p>No results.csv.</p>\n";
  }

  if (fs::exists(dir / "sweep.toml"))
    h += "<h2>The sweep</h2>\n<pre>" + io::xml_escape(io::read_text_file(dir / "sweep.toml")) + "</pre>\n";
  if (fs::exists(dir / "base.toml"))
    h += "<h2>The base case</h2>\n<pre>" + io::xml_escape(io::read_text_file(dir / "base.toml")) + "</pre>\n";
  h += "</body></html>\n";
  const fs::path out = dir / "report.html";
  io::write_file_atomic(out, h);
  return out;
}

}  // namespace centridem::sweep
