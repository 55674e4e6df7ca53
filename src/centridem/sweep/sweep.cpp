#include "centridem/sweep/sweep.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <toml++/toml.h>

namespace fs = std::filesystem;

namespace centridem::sweep {

namespace {

using Params = std::vector<std::pair<std::string, std::string>>;

// Names: the usual parameters first, in the study's order, then the others alphabetically.
int key_rank(const std::string& key) {
  if (key == "field.scenario") return 0;
  if (key == "field.N") return 1;
  if (key == "field.log_R_over_H0") return 2;
  return 3;
}
bool key_before(const std::string& a, const std::string& b) {
  const int ra = key_rank(a), rb = key_rank(b);
  return ra != rb ? ra < rb : a < b;
}

// TOML text of a value, floats in their shortest round-trip form (toml++ prints 17 digits).
std::string value_text(const toml::node& n) {
  if (auto v = n.as_floating_point()) {
    std::string s = fmt::format("{}", v->get());
    if (s.find_first_of(".eEn") == std::string::npos) s += ".0";  // 3 -> 3.0, keep "inf"/"nan"
    return s;
  }
  if (auto v = n.as_integer()) return std::to_string(v->get());
  if (auto v = n.as_boolean()) return v->get() ? "true" : "false";
  if (auto a = n.as_array()) {
    std::string s = "[";
    for (std::size_t i = 0; i < a->size(); ++i) s += (i ? ", " : "") + value_text(*a->get(i));
    return s + "]";
  }
  toml::table t;
  t.insert("v", n);
  std::ostringstream os;
  os << t;
  return os.str().substr(4);  // drop "v = "
}

// A value as it reads in a folder name.
std::string value_label(const std::string& toml_value) {
  toml::table t;
  try {
    t = toml::parse("v = " + toml_value);
  } catch (const toml::parse_error&) {
    return toml_value;
  }
  const toml::node& n = *t["v"].node();
  if (auto s = n.value<std::string>()) return *s;
  if (auto a = n.as_array()) {
    std::string s;
    for (std::size_t i = 0; i < a->size(); ++i) s += (i ? "," : "") + value_label(value_text(*a->get(i)));
    return s;
  }
  if (auto v = n.as_floating_point()) return fmt::format("{}", v->get());  // 3.0 -> 3
  return value_text(n);
}

// A value as it reads in a folder name, scenarios in lower case ("Ng" -> "ng").
std::string name_value(const std::string& key, const std::string& value) {
  std::string v = value_label(value);
  if (key == "field.scenario")
    std::transform(v.begin(), v.end(), v.begin(), [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
  return v;
}

std::string key_label(const std::string& key, const std::string& value) {
  const std::string v = name_value(key, value);
  if (key == "field.scenario") return v;
  static const std::map<std::string, std::string> short_names{
      {"field.N", "N"}, {"field.log_R_over_H0", "L"}, {"field.sense", "s"}, {"field.slope_deg", "zeta"},
      {"run.seed", "seed"}};
  if (auto it = short_names.find(key); it != short_names.end()) return it->second + v;
  return key.substr(key.find('.') + 1) + "=" + v;
}

struct Collector {
  std::string source;
  std::vector<std::string> errors;
  void add(const std::string& where, const std::string& what) {
    errors.push_back(fmt::format("{}: {}: {}", source, where, what));
  }
};

std::string suggest_key(const std::string& key) {
  std::string best;
  std::size_t best_d = 4;
  for (const auto& k : io::case_keys())
    if (const auto d = io::edit_distance(key, k.key); d < best_d) { best_d = d; best = k.key; }
  return best.empty() ? "" : fmt::format(" (did you mean {}?)", best);
}

bool known_key(const std::string& key) {
  const auto& keys = io::case_keys();
  return std::any_of(keys.begin(), keys.end(), [&](const io::KeyInfo& k) { return k.key == key; });
}

// Tables of overrides accept both "field.N" = 1 and field.N = 1 (a nested table).
void flatten(const toml::table& t, const std::string& prefix, std::vector<std::pair<std::string, const toml::node*>>& out) {
  for (const auto& [k, node] : t) {
    const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (const auto* sub = node.as_table()) flatten(*sub, key, out);
    else out.emplace_back(key, &node);
  }
}

// Paths in a sweep file are relative to the sweep file.
std::string resolve_paths(const std::string& key, const toml::node& n, const fs::path& folder) {
  if ((key == "run.packing" || key == "run.start_state") && n.is_string()) {
    const std::string p = *n.value<std::string>();
    if (!p.empty() && fs::path(p).is_relative()) {
      return toml_string((folder / p).lexically_normal().string());
    }
  }
  return value_text(n);
}

bool check_key(const std::string& key, const std::string& where, Collector& errs) {
  if (known_key(key)) return true;
  errs.add(where, fmt::format("unknown case key \"{}\"{}", key, suggest_key(key)));
  return false;
}

Params read_overrides(const toml::table& t, const std::string& where, const fs::path& folder, Collector& errs,
                      const std::set<std::string>& reserved = {}) {
  std::vector<std::pair<std::string, const toml::node*>> flat;
  flatten(t, "", flat);
  Params out;
  for (const auto& [key, node] : flat) {
    if (reserved.count(key)) continue;
    if (check_key(key, where, errs)) out.emplace_back(key, resolve_paths(key, *node, folder));
  }
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return key_before(a.first, b.first); });
  return out;
}

// The sweep keys of a block or explicit case that are not case keys.
const std::set<std::string> start_keys{"start_from", "chain"};

// A string-valued sweep key of a block or case ("" when absent).
std::string sweep_string(const toml::table& t, const char* key, const std::string& where, Collector& errs) {
  const toml::node* n = t.get(key);
  if (!n) return "";
  if (auto v = n->value<std::string>(); v && !v->empty()) return *v;
  errs.add(where, fmt::format("{}: expected a non-empty string", key));
  return "";
}

// start_from with "{key}" replaced by the case's own value of that key, as in its name:
// "ng_N{field.N}" -> "ng_N50".
std::string expand_start_from(const std::string& pattern, const Params& params, const std::string& where,
                              Collector& errs) {
  std::string out;
  for (std::size_t k = 0; k < pattern.size();) {
    if (pattern[k] != '{') {
      out += pattern[k++];
      continue;
    }
    const auto close = pattern.find('}', k);
    if (close == std::string::npos) {
      errs.add(where, fmt::format("start_from \"{}\": a '{{' without its '}}'", pattern));
      return "";
    }
    const std::string key = pattern.substr(k + 1, close - k - 1);
    const auto it = std::find_if(params.begin(), params.end(), [&](const auto& p) { return p.first == key; });
    if (it == params.end()) {
      errs.add(where, fmt::format("start_from \"{}\": {{{}}} is not a key this block or case gives", pattern, key));
      return "";
    }
    out += filesystem_safe(name_value(key, it->second));
    k = close + 1;
  }
  return out;
}

struct Combo {
  Params params;
  std::string start_from;  // the case whose final state this one starts from ("" = from rest)
};

// Every combination of one value per key, the first key varying slowest. With `chain = KEY`,
// each case starts from the one before it along KEY (the first from `start_from`, if given).
std::vector<Combo> cross(const toml::table& block, const std::string& where, const fs::path& folder, Collector& errs) {
  std::vector<std::pair<std::string, const toml::node*>> flat;
  flatten(block, "", flat);
  std::erase_if(flat, [](const auto& kv) { return start_keys.count(kv.first) > 0; });
  std::sort(flat.begin(), flat.end(), [](const auto& a, const auto& b) { return key_before(a.first, b.first); });
  if (flat.empty()) {
    errs.add(where, "has no keys to cross");
    return {};
  }
  const std::string start_from = sweep_string(block, "start_from", where, errs);
  const std::string chain = sweep_string(block, "chain", where, errs);
  std::vector<std::pair<std::string, std::vector<std::string>>> axes;
  for (const auto& [key, node] : flat) {
    if (!check_key(key, where, errs)) continue;
    std::vector<std::string> values;
    if (const auto* a = node->as_array(); a && key != "field.g_extra") {
      for (const auto& v : *a) values.push_back(resolve_paths(key, v, folder));
    } else if (const auto* a2 = node->as_array(); a2 && !a2->empty() && a2->front().is_array()) {
      for (const auto& v : *a2) values.push_back(value_text(v));  // a list of vectors
    } else {
      values.push_back(resolve_paths(key, *node, folder));
    }
    if (values.empty()) {
      errs.add(where, fmt::format("\"{}\" is an empty list: give at least one value", key));
      continue;
    }
    axes.emplace_back(key, std::move(values));
  }
  std::vector<Params> combos{{}};
  for (const auto& [key, values] : axes) {
    std::vector<Params> next;
    for (const auto& p : combos)
      for (const auto& v : values) {
        Params q = p;
        q.emplace_back(key, v);
        next.push_back(std::move(q));
      }
    combos = std::move(next);
  }
  const auto chain_axis = std::find_if(axes.begin(), axes.end(), [&](const auto& a) { return a.first == chain; });
  if (!chain.empty() && chain_axis == axes.end())
    errs.add(where, fmt::format("chain: \"{}\" is not a key of this block", chain));
  std::vector<Combo> out;
  for (auto& p : combos) {
    std::string from = start_from.empty() ? "" : expand_start_from(start_from, p, where, errs);
    Combo c{std::move(p), std::move(from)};
    if (chain_axis != axes.end()) {
      auto& value = std::find_if(c.params.begin(), c.params.end(), [&](const auto& kv) { return kv.first == chain; })->second;
      const auto& values = chain_axis->second;
      const auto at = std::find(values.begin(), values.end(), value);
      if (at != values.begin()) {
        const std::string own = value;
        value = *(at - 1);
        c.start_from = case_name(c.params);
        value = own;
      }
    }
    out.push_back(std::move(c));
  }
  return out;
}

// Checks every start_from against the sweep's cases and sets its velocity scale.
void link_starts(Sweep& s, Collector& errs) {
  std::map<std::string, std::size_t> index;
  for (std::size_t i = 0; i < s.cases.size(); ++i) index.emplace(s.cases[i].name, i);
  for (SweepCase& sc : s.cases) {
    if (sc.start_from.empty()) continue;
    const std::string where = fmt::format("case {} ({})", sc.name, sc.origin);
    const auto it = index.find(sc.start_from);
    if (it == index.end()) {
      errs.add(where, fmt::format("start_from: no case named \"{}\" in this sweep", sc.start_from));
      continue;
    }
    if (!sc.c.run.start_state.empty()) {
      errs.add(where, "start_from and run.start_state both give the start: keep one");
      continue;
    }
    const io::Case& from = s.cases[it->second].c;
    const bool scale_given = std::any_of(sc.params.begin(), sc.params.end(),
                                         [](const auto& p) { return p.first == "run.start_velocity_scale"; }) ||
                             std::any_of(s.set.begin(), s.set.end(),
                                         [](const auto& p) { return p.first == "run.start_velocity_scale"; });
    sc.start_velocity_scale = scale_given ? sc.c.run.start_velocity_scale : std::sqrt(sc.c.field.N / from.field.N);
  }
  for (const SweepCase& sc : s.cases) {  // a start must not lead back to the case itself
    std::string at = sc.start_from;
    for (std::size_t steps = 0; !at.empty() && index.count(at); ++steps) {
      if (at == sc.name || steps > s.cases.size()) {
        errs.add(fmt::format("case {} ({})", sc.name, sc.origin), "start_from: its chain of starts leads back to itself");
        break;
      }
      at = s.cases[index.at(at)].start_from;
    }
  }
}

}  // namespace

std::string filesystem_safe(const std::string& s) {
  std::string out = s;
  for (char& ch : out)
    if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '+' || ch == '.' || ch == '_' || ch == '=' || ch == '-' || ch == ','))
      ch = '-';
  if (out == "." || out == "..") out = "case";
  return out;
}

std::string toml_string(const std::string& s) {
  toml::table t;
  t.insert("v", s);
  return value_text(*t["v"].node());
}

std::string case_name(const Params& params) {
  std::string name;
  for (const auto& [key, value] : params) name += (name.empty() ? "" : "_") + key_label(key, value);
  return filesystem_safe(name.empty() ? "base" : name);
}

Sweep parse_sweep(const std::string& text, const fs::path& file) {
  const std::string source = file.empty() ? std::string("sweep") : file.string();
  const fs::path folder = file.empty() ? fs::current_path() : fs::absolute(file).parent_path();
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    const auto& where = e.source().begin;
    throw SweepError(fmt::format("{}:{}:{}: TOML syntax error: {}", source, where.line, where.column, e.description()));
  }
  Collector errs{source, {}};
  for (const auto& [k, node] : root)
    if (k.str() != "sweep")
      errs.add(std::string(k.str()), "unknown table: a sweep file has only [sweep] and its sub-tables "
                                     "(case keys go under [sweep.set], [sweep.cross] or [[sweep.case]])");
  const toml::table* sw = root["sweep"].as_table();
  if (!sw) throw SweepError(fmt::format("{}: no [sweep] table (see docs/sweep.md)", source));
  static const std::vector<std::string> allowed{"base", "set", "cross", "case"};
  for (const auto& [k, node] : *sw) {
    const std::string key(k.str());
    if (std::find(allowed.begin(), allowed.end(), key) != allowed.end()) continue;
    std::string hint;
    for (const auto& a : allowed)
      if (io::edit_distance(key, a) <= 2) hint = fmt::format(" (did you mean sweep.{}?)", a);
    errs.add("sweep." + key, "unknown key; allowed: base, set, cross, case" + hint);
  }

  Sweep s;
  s.file = file;
  s.text = text;
  const auto base = (*sw)["base"].value<std::string>();
  if (!base || base->empty()) throw SweepError(fmt::format("{}: sweep.base: missing: the base case file (TOML), relative to the sweep file", source));
  s.base = (folder / *base).lexically_normal();
  if (!fs::is_regular_file(s.base))
    throw SweepError(fmt::format("{}: sweep.base: file \"{}\" does not exist", source, s.base.string()));

  if (const toml::node* set = sw->get("set")) {
    if (const auto* t = set->as_table()) s.set = read_overrides(*t, "sweep.set", folder, errs);
    else errs.add("sweep.set", "expected a table of case keys");
  }

  std::vector<std::tuple<std::string, Params, std::string, std::string>> raw;  // origin, params, explicit name, start_from
  if (const toml::node* c = sw->get("cross")) {
    std::vector<const toml::table*> blocks;
    if (const auto* t = c->as_table()) blocks.push_back(t);
    else if (const auto* a = c->as_array()) {
      for (const auto& b : *a) {
        if (const auto* t = b.as_table()) blocks.push_back(t);
        else errs.add("sweep.cross", "expected tables [[sweep.cross]] of key = [values]");
      }
    } else {
      errs.add("sweep.cross", "expected a table of key = [values], or an array of them [[sweep.cross]]");
    }
    for (std::size_t b = 0; b < blocks.size(); ++b) {
      const std::string origin = fmt::format("cross block {}", b + 1);
      for (auto& c : cross(*blocks[b], origin == "cross block 1" && blocks.size() == 1 ? "sweep.cross" : origin, folder, errs))
        raw.emplace_back(origin, std::move(c.params), "", std::move(c.start_from));
    }
  }
  if (const toml::node* c = sw->get("case")) {
    const auto* a = c->as_array();
    if (!a) errs.add("sweep.case", "expected an array of tables [[sweep.case]]");
    for (std::size_t k = 0; a && k < a->size(); ++k) {
      const std::string origin = fmt::format("case {}", k + 1);
      const auto* t = a->get(k)->as_table();
      if (!t) {
        errs.add("sweep.case", fmt::format("entry {} is not a table", k + 1));
        continue;
      }
      std::string name;
      if (const toml::node* n = t->get("name")) {
        if (auto v = n->value<std::string>(); v && !v->empty() && filesystem_safe(*v) == *v) name = *v;
        else errs.add(origin, "name: expected a non-empty string of letters, digits and + . _ = - ,");
      }
      if (t->get("chain")) errs.add(origin, "chain: only for [[sweep.cross]] blocks; give an explicit case its start_from");
      Params params = read_overrides(*t, origin, folder, errs, {"name", "start_from", "chain"});
      std::string from = sweep_string(*t, "start_from", origin, errs);
      if (!from.empty()) from = expand_start_from(from, params, origin, errs);
      raw.emplace_back(origin, std::move(params), name, std::move(from));
    }
  }
  if (raw.empty() && errs.errors.empty())
    errs.add("sweep", "no cases: give [sweep.cross] lists or [[sweep.case]] tables");

  std::map<std::string, std::string> seen;  // name -> origin
  for (auto& [origin, params, name, start_from] : raw) {
    SweepCase sc;
    sc.origin = origin;
    sc.params = params;
    sc.name = name.empty() ? case_name(params) : name;
    sc.start_from = start_from;
    for (const auto& [k, v] : s.set) sc.overrides.push_back(k + "=" + v);
    for (const auto& [k, v] : params) sc.overrides.push_back(k + "=" + v);
    if (auto [it, fresh] = seen.emplace(sc.name, origin); !fresh) {
      errs.add(fmt::format("case {} ({})", sc.name, origin),
               fmt::format("same folder name as the case from {}; give one of them a name = \"...\"", it->second));
      continue;
    }
    try {
      // A start_from case gets its start state when it runs: a clock continued from it
      // (run.start_time) is checked now all the same.
      sc.c = io::load_case(s.base, sc.overrides,
                           sc.start_from.empty() ? io::StartState::as_given : io::StartState::from_sweep);
    } catch (const io::CaseError& e) {
      errs.add(fmt::format("case {} ({})", sc.name, origin), e.what());
      continue;
    }
    s.cases.push_back(std::move(sc));
  }
  link_starts(s, errs);
  if (!errs.errors.empty()) {
    std::string msg = fmt::format("{}: {} problem{} found before running anything:", source, errs.errors.size(),
                                  errs.errors.size() == 1 ? "" : "s");
    const std::size_t shown = std::min<std::size_t>(errs.errors.size(), 20);
    for (std::size_t k = 0; k < shown; ++k) msg += "\n  " + errs.errors[k];
    if (shown < errs.errors.size()) msg += fmt::format("\n  ... and {} more", errs.errors.size() - shown);
    throw SweepError(msg);
  }
  return s;
}

Sweep load_sweep(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw SweepError(fmt::format("{}: cannot read the sweep file", file.string()));
  std::stringstream buf;
  buf << in.rdbuf();
  return parse_sweep(buf.str(), file);
}

}  // namespace centridem::sweep
