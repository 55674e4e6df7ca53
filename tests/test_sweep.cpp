// Sweeps: expansion and validation, resume rules, aggregation, and tiny end-to-end sweeps
// (local pool, and under mpirun the same results).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <set>
#include <thread>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <sstream>
#include <toml++/toml.h>

#include "centridem/io/case.hpp"
#include "centridem/sweep/collect.hpp"
#include "centridem/sweep/report.hpp"
#include "centridem/sweep/runner.hpp"
#include "centridem/sweep/sweep.hpp"
#include "centridem/theory/curvature.hpp"
#include "centridem/theory/mu_i.hpp"
#include "helpers.hpp"

namespace fs = std::filesystem;
using namespace centridem;

namespace {

// Summary keys that time the run: the only ones allowed to differ between equal runs.
// What depends on the host's speed, not on the physics: the timings, and the kernel variant
// the engine picked by timing its candidates (every variant gives the same bits).
const char* const timing_keys[] = {"wall_time", "particle_steps_per_second", "loop_time",
                                   "loop_particle_steps_per_second", "kernel_isa"};


const fs::path source_dir = CENTRIDEM_SOURCE_DIR;

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream buf;
  buf << in.rdbuf();
  return buf.str();
}

void write_text(const fs::path& p, const std::string& s) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << s;
}

// A fresh folder per test (ctest may run tests side by side).
fs::path scratch(const std::string& name) {
  const fs::path dir = centridem::testing::test_path(name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

const sweep::SweepCase* find_case(const sweep::Sweep& s, const std::string& name) {
  for (const auto& c : s.cases)
    if (c.name == name) return &c;
  return nullptr;
}

std::string sweep_error(const std::string& text, const fs::path& file) {
  try {
    sweep::parse_sweep(text, file);
  } catch (const sweep::SweepError& e) {
    return e.what();
  }
  return "";
}

// The tiny chute of tests/test_chute.cpp (about a second a case), compaction shortened.
const char* tiny_set = R"([sweep.set]
"domain.flowing_particles" = 150
"domain.length_x_d" = 5
"domain.length_z_d" = 3
"domain.top_wall_d" = 60
"run.settle_tolerance" = 1e-3
"run.steady_time" = 0.004
"run.measure_time" = 0.002
"run.measure_snapshots" = 4
"output.vtu_interval" = 0.0
"output.plots" = false
)";

int run_command(const std::string& cmd, const fs::path& log) {
  const int status = std::system((cmd + " > '" + log.string() + "' 2>&1").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// results.csv as rows of column -> cell.
std::vector<std::map<std::string, std::string>> read_results(const fs::path& file) {
  std::istringstream in(read_text(file));
  std::string line;
  std::getline(in, line);
  const auto head = sweep::split_csv_line(line);
  std::vector<std::map<std::string, std::string>> rows;
  while (std::getline(in, line)) {
    const auto cells = sweep::split_csv_line(line);
    std::map<std::string, std::string> row;
    for (std::size_t k = 0; k < head.size() && k < cells.size(); ++k) row[head[k]] = cells[k];
    rows.push_back(row);
  }
  return rows;
}

nlohmann::json fake_summary(const io::Case& c, double I, double u) {
  return {{"scenario", std::string(scenario_name(c.field.scenario))}, {"N", c.field.N},
          {"log_R_over_H0", c.field.log_R_over_H0}, {"slope_deg", 24.0}, {"I_fit", I}, {"I_fit_error", 0.01 * I},
          {"I_fit_model", "bagnold"}, {"surface_velocity", u}, {"u_star", 1.0}, {"flow_height_d", 10.0},
          {"R_over_h", 100.0 * c.field.log_R_over_H0}, {"basal_force_ratio", 1.0}, {"mu_eff", 0.44},
          {"phi_star", 0.58}, {"steady", true}, {"basal_force", {1.0, -2.0, 0.0}},
          {"fits", {{{"model", "bagnold"}, {"I", I}, {"I_error", 0.01 * I}, {"r2", 0.99}}}},
          {"case_toml", io::case_to_toml(c)}};
}

}  // namespace

TEST(SweepExpansion, PaperSweepIsTheStudysMatrix) {
  const auto s = sweep::load_sweep(source_dir / "examples/paper/sweep.toml");
  ASSERT_EQ(s.cases.size(), 66u);  // 6 N x 5 log R x 2 rotating + 6 Ng
  std::map<std::string, int> per_scenario;
  std::set<std::string> names;
  for (const auto& c : s.cases) {
    ++per_scenario[std::string(scenario_name(c.c.field.scenario))];
    names.insert(c.name);
    EXPECT_EQ(sweep::filesystem_safe(c.name), c.name);
  }
  EXPECT_EQ(names.size(), 66u);
  EXPECT_EQ(per_scenario["centrifugal"], 30);
  EXPECT_EQ(per_scenario["centrifugal+coriolis"], 30);
  EXPECT_EQ(per_scenario["Ng"], 6);
  const auto* c = find_case(s, "centrifugal+coriolis_N10_L3");
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->c.field.scenario, Scenario::centrifugal_coriolis);
  EXPECT_EQ(c->c.field.N, 10);
  EXPECT_EQ(c->c.field.log_R_over_H0, 3);
  const auto* ng = find_case(s, "ng_N50");
  ASSERT_NE(ng, nullptr);
  EXPECT_EQ(ng->c.field.scenario, Scenario::ng);
  EXPECT_EQ(ng->c.field.N, 50);
  EXPECT_EQ(ng->c.domain.flowing_particles, 7956);  // the study's sample, from the base case
  EXPECT_EQ(s.cases.front().name, "ng_N50");
  EXPECT_EQ(s.cases[6].name, "centrifugal_N1_L7");
  EXPECT_EQ(s.cases[7].name, "centrifugal_N1_L6");  // log R varies fastest
  // Only ng_N50 starts from rest; the others from a neighbour's steady state.
  EXPECT_EQ(ng->start_from, "");
  EXPECT_EQ(find_case(s, "ng_N20")->start_from, "ng_N50");
  EXPECT_DOUBLE_EQ(find_case(s, "ng_N20")->start_velocity_scale, std::sqrt(20.0 / 50.0));
  EXPECT_EQ(find_case(s, "ng_N1")->start_from, "ng_N2");
  EXPECT_EQ(find_case(s, "centrifugal+coriolis_N10_L7")->start_from, "ng_N10");
  EXPECT_EQ(c->start_from, "centrifugal+coriolis_N10_L4");
  EXPECT_EQ(c->start_velocity_scale, 1.0);
  // With Coriolis at N = 2 and 1 the largest radius starts from the Coriolis flow one N up.
  EXPECT_EQ(find_case(s, "centrifugal+coriolis_N2_L7")->start_from, "centrifugal+coriolis_N5_L7");
  EXPECT_DOUBLE_EQ(find_case(s, "centrifugal+coriolis_N2_L7")->start_velocity_scale, std::sqrt(2.0 / 5.0));
  EXPECT_EQ(find_case(s, "centrifugal+coriolis_N1_L7")->start_from, "centrifugal+coriolis_N2_L7");
  EXPECT_EQ(find_case(s, "centrifugal+coriolis_N1_L6")->start_from, "centrifugal+coriolis_N1_L7");
  EXPECT_EQ(find_case(s, "centrifugal_N1_L7")->start_from, "ng_N1");

  const auto q = sweep::load_sweep(source_dir / "examples/paper/sweep-quick.toml");
  EXPECT_EQ(q.cases.size(), 21u);
  for (const auto& k : q.cases) {
    EXPECT_EQ(k.c.domain.flowing_particles, 1000);
    EXPECT_EQ(k.c.output.vtu_interval, 0.0);
  }
  // Every case of a sweep that varies only the field shares one packing.
  for (const auto* sw : {&s, &q})
    for (const auto& k : sw->cases) EXPECT_EQ(sweep::packing_id(k.c), sweep::packing_id(sw->cases.front().c));
}

TEST(SweepPlan, OnlyKeepsTheMatchingCasesAndTheirPacking) {
  const auto s = sweep::load_sweep(source_dir / "examples/paper/sweep.toml");
  const fs::path dir = centridem::testing::test_path("sweep-only");
  fs::remove_all(dir);
  const auto plan = sweep::plan_sweep(s, dir, {1, false});
  ASSERT_EQ(plan.tasks.size(), 67u);  // the shared packing and 66 cases
  // A case comes with the unfinished cases it starts from, down to the packing.
  const auto only = sweep::only_cases(plan, {"ng_N50", "*coriolis_N20_L6"});
  std::vector<std::string> names;
  for (const auto& t : only.tasks) names.push_back(t.name);
  const std::vector<std::string> expected{"packing-" + sweep::packing_id(s.cases[0].c), "ng_N50", "ng_N20",
                                          "centrifugal+coriolis_N20_L7", "centrifugal+coriolis_N20_L6"};
  EXPECT_EQ(names, expected);
  EXPECT_EQ(only.tasks[0].kind, sweep::Task::Kind::packing);
  for (std::size_t t = 1; t < only.tasks.size(); ++t) EXPECT_EQ(only.tasks[t].depends_on, static_cast<int>(t) - 1) << names[t];
  const auto& l6 = only.tasks.back().args;
  const auto start = std::find(l6.begin(), l6.end(), "run.start_state=" + sweep::toml_string((dir / "centrifugal+coriolis_N20_L7/state.bin").string()));
  EXPECT_NE(start, l6.end());
  EXPECT_NE(std::find(l6.begin(), l6.end(), "run.start_velocity_scale=1.0"), l6.end());
  try {
    sweep::only_cases(plan, {"nothing_*"});
    ADD_FAILURE() << "a pattern matching no case was accepted";
  } catch (const io::CaseError& e) {
    EXPECT_NE(std::string(e.what()).find("nothing_*"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

TEST(SweepExpansion, SetCrossAndExplicitCases) {
  const fs::path dir = scratch("sweep-expansion");
  write_text(dir / "base.toml", "[field]\nN = 3\n[run]\nseed = 7\n");
  const std::string text = R"(
[sweep]
base = "base.toml"
[sweep.set]
run.measure_time = 0.1          # a nested table works as well as a quoted dotted key
"field.slope_deg" = 30
[[sweep.cross]]
"field.N" = [2.5, 40]
"field.slope_deg" = [20, 28]    # a block value wins over [sweep.set]
[[sweep.cross]]
"field.scenario" = "Ng"
"field.g_extra" = [[0.0, 0.0, 1.0], [0.0, 0.0, 2.0]]
[[sweep.case]]
name = "special"
field = { N = 7, scenario = "centrifugal" }
[[sweep.case]]
"run.seed" = 9
)";
  const auto s = sweep::parse_sweep(text, dir / "sweep.toml");
  std::vector<std::string> names;
  for (const auto& c : s.cases) names.push_back(c.name);
  const std::vector<std::string> expected{"N2.5_zeta20", "N2.5_zeta28", "N40_zeta20", "N40_zeta28",
                                          "ng_g_extra=0,0,1", "ng_g_extra=0,0,2", "special", "seed9"};
  EXPECT_EQ(names, expected);
  const auto* a = find_case(s, "N2.5_zeta28");
  ASSERT_NE(a, nullptr);
  EXPECT_EQ(a->c.field.N, 2.5);
  EXPECT_EQ(a->c.field.slope_deg, 28);
  EXPECT_EQ(a->c.run.measure_time, 0.1);
  EXPECT_EQ(a->c.run.seed, 7);  // from the base
  EXPECT_EQ(a->origin, "cross block 1");
  EXPECT_EQ(a->overrides.front(), "field.slope_deg=30");  // [sweep.set] first, the block after
  EXPECT_EQ(a->overrides.back(), "field.slope_deg=28");
  const auto* g = find_case(s, "ng_g_extra=0,0,2");
  ASSERT_NE(g, nullptr);
  EXPECT_EQ(g->c.field.g_extra[2], 2.0);
  EXPECT_EQ(g->c.field.N, 3);
  EXPECT_EQ(g->c.field.slope_deg, 30);
  const auto* sp = find_case(s, "special");
  ASSERT_NE(sp, nullptr);
  EXPECT_EQ(sp->c.field.scenario, Scenario::centrifugal);
  EXPECT_EQ(sp->c.field.N, 7);
  EXPECT_EQ(find_case(s, "seed9")->c.run.seed, 9);
  // The packing follows the seed and the slope, not the field.
  EXPECT_EQ(sweep::packing_id(find_case(s, "N2.5_zeta20")->c), sweep::packing_id(find_case(s, "N40_zeta20")->c));
  EXPECT_NE(sweep::packing_id(find_case(s, "N2.5_zeta20")->c), sweep::packing_id(a->c));
  EXPECT_NE(sweep::packing_id(find_case(s, "seed9")->c), sweep::packing_id(find_case(s, "ng_g_extra=0,0,1")->c));
  EXPECT_EQ(sweep::case_name({{"field.scenario", "'centrifugal+coriolis'"}, {"field.N", "10"}, {"field.log_R_over_H0", "3.0"}}),
            "centrifugal+coriolis_N10_L3");
  EXPECT_EQ(sweep::filesystem_safe("a/b c*"), "a-b-c-");
  fs::remove_all(dir);
}

TEST(SweepExpansion, ErrorsNameTheSweepFileAndTheCase) {
  const fs::path dir = scratch("sweep-errors");
  write_text(dir / "base.toml", "[field]\nN = 3\n");
  const fs::path file = dir / "my-sweep.toml";
  const std::string head = "[sweep]\nbase = \"base.toml\"\n";

  const std::string bad_value = sweep_error(head + "[sweep.cross]\n\"field.N\" = [-1, 5]\n", file);
  EXPECT_NE(bad_value.find("my-sweep.toml"), std::string::npos) << bad_value;
  EXPECT_NE(bad_value.find("case N-1"), std::string::npos) << bad_value;
  EXPECT_NE(bad_value.find("field.N"), std::string::npos) << bad_value;
  EXPECT_EQ(bad_value.find("case N5"), std::string::npos) << bad_value;  // the good case is not blamed

  EXPECT_NE(sweep_error(head + "[sweep.cross]\n\"field.n\" = [1]\n", file).find("did you mean field.N"), std::string::npos);
  EXPECT_NE(sweep_error(head + "[sweep.crosss]\n\"field.N\" = [1]\n", file).find("did you mean sweep.cross"), std::string::npos);
  EXPECT_NE(sweep_error(head + "[sweep.cross]\n\"field.N\" = []\n", file).find("empty list"), std::string::npos);
  // A clock continued from a start: only with a start, and not past the measurement's start.
  const std::string first = head + "[[sweep.case]]\nname = \"a\"\n\"run.steady\" = \"fixed\"\n";
  EXPECT_NE(sweep_error(first + "\"run.start_time\" = 0.5\n", file).find("run.start_time: value 0.5 needs run.start_state"),
            std::string::npos);
  const std::string later = first + "[[sweep.case]]\nname = \"b\"\nstart_from = \"a\"\n\"run.steady\" = \"fixed\"\n";
  EXPECT_NE(sweep_error(later + "\"run.start_time\" = 0.5\n\"run.steady_time\" = 0.4\n", file)
                .find("run.steady_time: value 0.4 is before run.start_time = 0.5"),
            std::string::npos);
  EXPECT_NE(sweep_error(later + "\"run.start_time\" = -1\n\"run.steady_time\" = 0.4\n", file).find("run.start_time"),
            std::string::npos);
  EXPECT_NO_THROW(sweep::parse_sweep(later + "\"run.start_time\" = 0.5\n\"run.steady_time\" = 0.5\n", file));
  // The same rules when the base file sets the clock.
  write_text(dir / "clock.toml", "[run]\nsteady = \"fixed\"\nstart_time = 0.5\nsteady_time = 0.4\n");
  const std::string clocked = "[sweep]\nbase = \"clock.toml\"\n[[sweep.case]]\nname = \"a\"\n\"run.start_time\" = 0\n"
                              "[[sweep.case]]\nname = \"b\"\nstart_from = \"a\"\n";
  EXPECT_NE(sweep_error(clocked, file).find("run.steady_time: value 0.4 is before run.start_time = 0.5"), std::string::npos)
      << sweep_error(clocked, file);
  EXPECT_NE(sweep_error(head + "[[sweep.case]]\n\"field.N\" = 1\n[[sweep.case]]\n\"field.N\" = 1\n", file).find("same folder name"),
            std::string::npos);
  EXPECT_NE(sweep_error(head + "[[sweep.case]]\nname = \"a b\"\n", file).find("name:"), std::string::npos);
  EXPECT_NE(sweep_error("[sweep]\nbase = \"nowhere.toml\"\n[sweep.cross]\n\"field.N\" = [1]\n", file).find("does not exist"),
            std::string::npos);
  EXPECT_NE(sweep_error(head + "[field]\nN = 1\n", file).find("unknown table"), std::string::npos);
  EXPECT_NE(sweep_error(head, file).find("no cases"), std::string::npos);
  EXPECT_NE(sweep_error("[sweep\n", file).find("TOML syntax error"), std::string::npos);
  // Every problem at once, not only the first.
  const std::string two = sweep_error(head + "[sweep.cross]\n\"field.N\" = [-1, -2]\n", file);
  EXPECT_NE(two.find("2 problems"), std::string::npos) << two;
  // A sweep error is a case error: the CLI exits with status 2 before running anything.
  EXPECT_THROW(sweep::parse_sweep(head + "[sweep.cross]\n\"field.N\" = [-1]\n", file), io::CaseError);
  fs::remove_all(dir);
}

TEST(SweepExpansion, ChainsAndStartsFromOtherCases) {
  const fs::path dir = scratch("sweep-chain");
  write_text(dir / "base.toml", "[field]\nN = 3\n");
  const std::string head = "[sweep]\nbase = \"base.toml\"\n";
  const auto s = sweep::parse_sweep(head + R"(
[[sweep.cross]]
"field.scenario" = "Ng"
"field.N" = [40, 10]
chain = "field.N"
[[sweep.cross]]
"field.scenario" = "centrifugal"
"field.N" = [10, 40]
"field.log_R_over_H0" = [6, 4, 3]
chain = "field.log_R_over_H0"
start_from = "ng_N{field.N}"
[[sweep.case]]
name = "slower"
"field.N" = 2.5
start_from = "ng_N10"
"run.start_velocity_scale" = 0.3
[[sweep.case]]
name = "same-field"
"field.scenario" = "Ng"
"field.N" = 40
start_from = "{field.scenario}_N{field.N}"
)", dir / "sweep.toml");
  auto from = [&](const std::string& name) { return find_case(s, name)->start_from; };
  auto scale = [&](const std::string& name) { return find_case(s, name)->start_velocity_scale; };
  EXPECT_EQ(from("ng_N40"), "");
  EXPECT_EQ(from("ng_N10"), "ng_N40");
  EXPECT_DOUBLE_EQ(scale("ng_N10"), 0.5);  // sqrt(10 / 40)
  EXPECT_EQ(from("centrifugal_N40_L6"), "ng_N40");
  EXPECT_EQ(from("centrifugal_N40_L4"), "centrifugal_N40_L6");  // the list's order, not the values'
  EXPECT_EQ(from("centrifugal_N10_L3"), "centrifugal_N10_L4");
  EXPECT_EQ(scale("centrifugal_N10_L3"), 1.0);
  EXPECT_EQ(from("slower"), "ng_N10");
  EXPECT_EQ(scale("slower"), 0.3);  // given, so not sqrt(N / N_from)
  EXPECT_EQ(from("same-field"), "ng_N40");  // a value as in names: the scenario in lower case

  const fs::path file = dir / "sweep.toml";
  auto error = [&](const std::string& body) { return sweep_error(head + body, file); };
  EXPECT_NE(error("[sweep.cross]\n\"field.N\" = [1, 2]\nchain = \"field.n\"\n").find("chain: \"field.n\" is not a key"),
            std::string::npos);
  EXPECT_NE(error("[sweep.cross]\n\"field.N\" = [1, 2]\nstart_from = \"ng_N{field.N}\"\n").find("no case named \"ng_N1\""),
            std::string::npos);
  EXPECT_NE(error("[sweep.cross]\n\"field.N\" = [1, 2]\nstart_from = \"N{field.slope_deg}\"\n").find("{field.slope_deg} is not a key"),
            std::string::npos);
  EXPECT_NE(error("[sweep.cross]\n\"field.N\" = [1, 2]\nstart_from = \"N{field.N\"\n").find("without its"), std::string::npos);
  EXPECT_NE(error("[[sweep.case]]\nname = \"a\"\nstart_from = \"b\"\n[[sweep.case]]\nname = \"b\"\nstart_from = \"a\"\n")
                .find("leads back to itself"),
            std::string::npos);
  EXPECT_NE(error("[[sweep.case]]\nname = \"a\"\nchain = \"field.N\"\n").find("only for [[sweep.cross]]"), std::string::npos);
  write_text(dir / "x.bin", "a state");
  write_text(dir / "p.bin", "a packing");
  EXPECT_NE(error("[[sweep.case]]\nname = \"a\"\n[[sweep.case]]\nname = \"b\"\nstart_from = \"a\"\n\"run.start_state\" = \"x.bin\"\n\"run.packing\" = \"p.bin\"\n")
                .find("keep one"),
            std::string::npos);
  fs::remove_all(dir);
}

TEST(SweepPlan, ACaseWaitsForTheCaseItStartsFrom) {
  const fs::path dir = scratch("sweep-plan-chain");
  write_text(dir / "sweep.toml", std::string("[sweep]\nbase = \"") + (source_dir / "examples/quick.toml").string() +
                                     "\"\n[sweep.cross]\n\"field.N\" = [50, 20, 5]\nchain = \"field.N\"\n"
                                     "[[sweep.case]]\nname = \"other\"\n\"field.N\" = 7\n");
  const auto s = sweep::load_sweep(dir / "sweep.toml");
  const fs::path out = dir / "out";
  auto plan = sweep::plan_sweep(s, out, {1, false});
  ASSERT_EQ(plan.tasks.size(), 5u);
  EXPECT_EQ(plan.tasks[1].depends_on, 0);  // N50 waits for the packing, N20 for N50, N5 for N20
  EXPECT_EQ(plan.tasks[2].depends_on, 1);
  EXPECT_EQ(plan.tasks[3].depends_on, 2);

  // A finished start is not waited for: its state.bin is there. Its result is kept although it
  // ran from rest before the sweep gave it a start (the start only shortens the transient).
  io::Case from_rest = s.cases[1].c;
  from_rest.run.start_state = "/elsewhere/state.bin";
  write_text(out / "N50/summary.json", fake_summary(s.cases[0].c, 0.1, 1.0).dump());
  write_text(out / "N20/summary.json", fake_summary(from_rest, 0.1, 1.0).dump());
  plan = sweep::plan_sweep(s, out, {1, false});  // no N20/state.bin yet: N5 cannot start
  ASSERT_EQ(plan.blocked.size(), 1u);
  EXPECT_EQ(plan.blocked[0].first, "N5");
  EXPECT_NE(plan.blocked[0].second.find("--force --only N20"), std::string::npos) << plan.blocked[0].second;
  EXPECT_EQ(sweep::only_cases(plan, {"N5"}).blocked.size(), 1u);
  EXPECT_TRUE(sweep::only_cases(plan, {"other"}).blocked.empty());  // the rest of the sweep still runs
  write_text(out / "N20/state.bin", "a state");
  plan = sweep::plan_sweep(s, out, {1, false});
  EXPECT_EQ(plan.finished, (std::vector<std::string>{"N50", "N20"}));
  EXPECT_TRUE(plan.blocked.empty());
  ASSERT_EQ(plan.tasks.size(), 3u);
  EXPECT_EQ(plan.tasks[1].name, "N5");
  EXPECT_EQ(plan.tasks[1].depends_on, 0);  // the packing only
  fs::remove_all(dir);
}

TEST(SweepRun, LastLogLineIsTheLatestProgressLine) {
  const fs::path dir = scratch("sweep-last-log-line");
  std::string log = "centridem 0.1.0: case.toml (7956 flowing particles)\n";
  // Longer than the tail read, so that the line is found past a cut.
  for (int k = 0; k < 100; ++k)
    log += fmt::format("flow         t =   {:.4f} s of 3 s    1.0%   1.5e+03 steps/s\n", 0.001 * k);
  log += "measurement  t =   0.0820 s of 0.2 s   41.0%  u_surface = 1.193 m/s\r\n\n";
  write_text(dir / "run.log", log);
  EXPECT_EQ(sweep::last_log_line(dir / "run.log"), "measurement t = 0.0820 s of 0.2 s 41.0% u_surface = 1.193 m/s");
  write_text(dir / "one.log", "  no newline at the end");
  EXPECT_EQ(sweep::last_log_line(dir / "one.log"), "no newline at the end");
  write_text(dir / "redrawn.log", "flow t = 0.1 s\rflow t = 0.2 s\rflow t =  0.3 s\n");
  EXPECT_EQ(sweep::last_log_line(dir / "redrawn.log"), "flow t = 0.3 s");
  write_text(dir / "empty.log", "\n \n");
  EXPECT_EQ(sweep::last_log_line(dir / "empty.log"), "");
  EXPECT_EQ(sweep::last_log_line(dir / "missing.log"), "");
  fs::remove_all(dir);
}

TEST(SweepRun, ProgressNamesEveryRunningTaskAtItsInterval) {
  const fs::path dir = scratch("sweep-progress");
  sweep::Plan plan;
  for (const char* name : {"a", "b", "c"}) {
    sweep::Task t;
    t.name = name;
    t.log = dir / (std::string(name) + ".log");
    plan.tasks.push_back(t);
  }
  write_text(plan.tasks[0].log, "header\nflow t = 0.5 s\n");
  std::vector<std::pair<std::size_t, std::string>> seen;
  sweep::Events events;
  events.progress = [&](std::size_t t, const std::string& line, double seconds) {
    EXPECT_GE(seconds, 0.0);
    seen.emplace_back(t, line);
  };
  events.progress_interval = 0.05;
  sweep::Scheduler sched(plan, events);
  ASSERT_EQ(sched.next(), std::optional<std::size_t>(0));
  ASSERT_EQ(sched.next(), std::optional<std::size_t>(1));
  sched.report_progress();  // too soon
  EXPECT_TRUE(seen.empty());
  std::this_thread::sleep_for(std::chrono::milliseconds(60));
  sched.report_progress();  // the two running tasks, not the waiting one; b has written nothing
  EXPECT_EQ(seen, (std::vector<std::pair<std::size_t, std::string>>{{0, "flow t = 0.5 s"}, {1, ""}}));
  sched.report_progress();  // the interval starts again
  EXPECT_EQ(seen.size(), 2u);
  sched.finish(0, {true, "", 1.0, 0});
  std::this_thread::sleep_for(std::chrono::milliseconds(60));
  sched.report_progress();
  ASSERT_EQ(seen.size(), 3u);
  EXPECT_EQ(seen[2].first, 1u);
  events.progress_interval = 0;  // never
  std::this_thread::sleep_for(std::chrono::milliseconds(60));
  sched.report_progress();
  EXPECT_EQ(seen.size(), 3u);
  fs::remove_all(dir);
}

// Of the ready tasks, the head of the longest chain of waiting tasks starts first, so that a
// long chain of radii does not run alone at the end; equal chains keep the plan's order. Here
// with one slot: a, c (alone) and b1 -> b2 -> b3, in that plan order.
TEST(SweepRun, TheLongestChainOfWaitingTasksStartsFirst) {
  sweep::Plan plan;
  for (const auto& [name, start] : std::vector<std::pair<std::string, int>>{{"a", -1}, {"c", -1}, {"b1", -1}, {"b2", 2}, {"b3", 3}}) {
    sweep::Task t;
    t.name = name;
    t.depends_on = start;
    plan.tasks.push_back(t);
  }
  const sweep::Events events;  // the scheduler keeps a reference
  sweep::Scheduler sched(plan, events);
  std::vector<std::string> order;
  while (const auto t = sched.next()) {
    order.push_back(plan.tasks[*t].name);
    sched.finish(*t, {true, "", 1.0, 0});
  }
  EXPECT_EQ(order, (std::vector<std::string>{"b1", "b2", "a", "c", "b3"}));
  EXPECT_TRUE(sched.done());

  // With two slots, the chain's head and then the first of the equal ones; the chain goes on
  // as soon as its head is done.
  sweep::Scheduler two(plan, events);
  EXPECT_EQ(two.next(), std::optional<std::size_t>(2));
  EXPECT_EQ(two.next(), std::optional<std::size_t>(0));
  two.finish(2, {true, "", 1.0, 0});
  EXPECT_EQ(two.next(), std::optional<std::size_t>(3));
}

TEST(SweepPlan, FinishedCasesAreKeptBrokenAndStaleOnesRerun) {
  const fs::path dir = scratch("sweep-plan");
  write_text(dir / "sweep.toml", std::string("[sweep]\nbase = \"") + (source_dir / "examples/quick.toml").string() +
                                     "\"\n[sweep.cross]\n\"field.N\" = [5, 10, 20, 50]\n");
  const auto s = sweep::load_sweep(dir / "sweep.toml");
  const fs::path out = dir / "out";
  auto plan = sweep::plan_sweep(s, out, {1, false});
  ASSERT_EQ(plan.tasks.size(), 5u);  // one shared packing, then the four cases
  EXPECT_EQ(plan.tasks[0].kind, sweep::Task::Kind::packing);
  for (std::size_t k = 1; k < 5; ++k) EXPECT_EQ(plan.tasks[k].depends_on, 0);

  write_text(out / "N5/summary.json", fake_summary(s.cases[0].c, 0.1, 1.0).dump());
  write_text(out / "N10/summary.json", fake_summary(s.cases[1].c, 0.1, 1.0).dump().substr(0, 50));  // interrupted write
  write_text(out / "N20/summary.json", fake_summary(s.cases[0].c, 0.1, 1.0).dump());                // another case's
  plan = sweep::plan_sweep(s, out, {4, false});  // other thread counts do not make a case stale
  EXPECT_EQ(plan.finished, std::vector<std::string>{"N5"});
  ASSERT_EQ(plan.rerun.size(), 2u);
  EXPECT_EQ(plan.rerun[0].first, "N10");
  EXPECT_NE(plan.rerun[0].second.find("does not parse"), std::string::npos);
  EXPECT_EQ(plan.rerun[1].first, "N20");
  EXPECT_NE(plan.rerun[1].second.find("another case"), std::string::npos);
  EXPECT_EQ(plan.tasks.size(), 4u);  // the packing and N10, N20, N50

  // An interrupted run of the same case (a checkpoint, its case.toml) resumes; another case's does not.
  write_text(out / "N50/checkpoint.bin", "a checkpoint");
  write_text(out / "N50/case.toml", "# centridem\n" + io::case_to_toml(s.cases[3].c));
  write_text(out / "N20/checkpoint.bin", "a checkpoint");
  write_text(out / "N20/case.toml", io::case_to_toml(s.cases[0].c));
  plan = sweep::plan_sweep(s, out, {1, false});
  ASSERT_EQ(plan.tasks.size(), 4u);
  const auto& n50 = plan.tasks[3];
  EXPECT_EQ(n50.name, "N50");
  EXPECT_EQ(n50.args, (std::vector<std::string>{"run", "--resume", (out / "N50").string()}));
  ASSERT_FALSE(n50.fallback_args.empty());  // from the start if the checkpoint is refused
  EXPECT_EQ(n50.fallback_args.front(), "run");
  EXPECT_EQ(plan.tasks[2].name, "N20");
  EXPECT_EQ(plan.tasks[2].args[1], s.base.string());
  EXPECT_TRUE(plan.tasks[2].fallback_args.empty());
  EXPECT_EQ(plan.rerun.back(), (std::pair<std::string, std::string>{"N50", "interrupted: resumes from its checkpoint"}));
  write_text(out / "N50/run.log", "centridem ...\ninterrupted at t = 0.366 s of flow; checkpoint written\n");
  EXPECT_EQ(sweep::plan_sweep(s, out, {1, false}).rerun.back().second,
            "interrupted: resumes from its checkpoint (its log ends: interrupted at t = 0.366 s of flow; checkpoint written)");
  const auto round_trip = sweep::task_from_json(sweep::to_json(n50));  // as sent to MPI ranks
  EXPECT_EQ(round_trip.args, n50.args);
  EXPECT_EQ(round_trip.fallback_args, n50.fallback_args);
  EXPECT_EQ(round_trip.depends_on, n50.depends_on);
  fs::remove(out / "N50/checkpoint.bin");

  // A complete packing file is reused: no packing task.
  const fs::path packing = plan.packing_of[1];
  fs::create_directories(packing.parent_path());
  {
    std::ofstream f(packing, std::ios::binary);
    const std::uint64_t n = 2;
    f.write("CDEMPK02", 8);
    f.write(reinterpret_cast<const char*>(&n), 8);
    f << std::string(n * (11 * 8 + 1), '\0');
  }
  EXPECT_TRUE(sweep::packing_file_ok(packing));
  plan = sweep::plan_sweep(s, out, {1, false});
  ASSERT_EQ(plan.tasks.size(), 3u);
  for (const auto& t : plan.tasks) {
    EXPECT_EQ(t.kind, sweep::Task::Kind::case_run);
    EXPECT_EQ(t.depends_on, -1);
  }
  fs::resize_file(packing, 100);  // truncated: rebuilt
  EXPECT_FALSE(sweep::packing_file_ok(packing));
  EXPECT_EQ(sweep::plan_sweep(s, out, {1, false}).tasks.size(), 4u);
  // --force reruns everything.
  EXPECT_EQ(sweep::plan_sweep(s, out, {1, true}).tasks.size(), 5u);
  fs::remove_all(dir);
}

TEST(SweepCollect, PowerLawFits) {
  const std::vector<double> N{1, 2, 5, 10, 20, 50};
  std::vector<double> y, noisy;
  for (double n : N) y.push_back(0.3 * std::pow(n, 1.0 / 6));
  auto p = sweep::fit_power_law(N, y);
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->exponent, 1.0 / 6, 1e-12);
  EXPECT_NEAR(p->prefactor, 0.3, 1e-12);
  EXPECT_NEAR(*p->error, 0.0, 1e-10);
  EXPECT_FALSE(p->error_from_points);  // no uncertainties given
  for (std::size_t k = 0; k < N.size(); ++k) noisy.push_back(y[k] * (k % 2 ? 1.05 : 0.95));
  p = sweep::fit_power_law(N, noisy, std::vector<double>(N.size(), 0.01));
  ASSERT_TRUE(p);
  EXPECT_GT(*p->error, 0.005);
  EXPECT_GT(*p->error_from_points, 0.0);
  // Two points: a slope but no scatter; one distinct N, or non-positive values: no fit.
  p = sweep::fit_power_law({1, 4}, {1, 2});
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->exponent, 0.5, 1e-12);
  EXPECT_FALSE(p->error);
  EXPECT_FALSE(sweep::fit_power_law({2, 2}, {1, 2}));
  EXPECT_FALSE(sweep::fit_power_law({1, 2}, {1, -2}));
}

TEST(SweepCollect, ResultsExponentsFiguresAndReport) {
  const fs::path dir = scratch("sweep-collect");
  write_text(dir / "sweep.toml", std::string("[sweep]\nbase = \"") + (source_dir / "examples/quick.toml").string() +
                                     "\"\n[[sweep.cross]]\n\"field.scenario\" = \"centrifugal\"\n\"field.N\" = [5, 10, 20]\n"
                                     "\"field.log_R_over_H0\" = [3, 7]\n[[sweep.cross]]\n\"field.scenario\" = \"Ng\"\n"
                                     "\"field.N\" = [5, 20]\n[[sweep.case]]\nname = \"lost\"\n");
  const auto s = sweep::load_sweep(dir / "sweep.toml");
  const fs::path out = dir / "out";
  const auto plan = sweep::plan_sweep(s, out, {1, false});
  sweep::write_manifest(s, plan, out, {{"jobs", 1}});
  for (const auto& c : s.cases) {
    if (c.name == "lost" || c.name == "centrifugal_N20_L3") continue;
    const double N = c.c.field.N;
    auto summary = fake_summary(c.c, 0.2 * std::pow(N, 0.25), 0.01 * std::pow(N, 0.7));
    // One as the first builds that said how a run was measured wrote it: without the time asked for.
    if (c.name == "ng_N5") {
      summary["measurement_start"] = "fixed";
      summary["steady"] = nullptr;
    }
    write_text(out / c.name / "summary.json", summary.dump(2));
    write_text(out / c.name / "profiles.csv", "# test\ny,y_d,phi,ux,ux_ustar,ux_bagnold\n0,0,0.5,0,0,0\n1e-4,1,0.6,0.1,0.1,0.1\n");
  }
  sweep::write_failures(out, {{"lost", "case", "exploded, on purpose", "lost/run.log"}});
  const auto c = sweep::collect(out);
  EXPECT_EQ(c.cases, 9u);
  EXPECT_EQ(c.ok, 7u);
  EXPECT_EQ(c.failed, 1u);
  EXPECT_EQ(c.missing, 1u);
  const auto rows = read_results(out / "results.csv");
  ASSERT_EQ(rows.size(), 9u);
  EXPECT_EQ(rows[0].at("case"), "centrifugal_N5_L3");
  EXPECT_EQ(rows[0].at("status"), "ok");
  EXPECT_EQ(rows[0].at("field.N"), "5");
  EXPECT_EQ(rows[0].at("field.scenario"), "centrifugal");
  EXPECT_EQ(std::stod(rows[0].at("I_fit")), 0.2 * std::pow(5.0, 0.25));  // full precision
  EXPECT_EQ(rows[0].at("basal_force_y"), "-2.0");
  EXPECT_EQ(rows[0].at("fit_bagnold_r2"), "0.99");
  EXPECT_EQ(rows[0].count("case_toml"), 0u);
  // These summaries are written as runs before measurement_start were: quick.toml measures from
  // a fixed time, so collect says so and takes back their "steady": true.
  EXPECT_EQ(rows[0].at("measurement_start"), "fixed");
  EXPECT_EQ(rows[0].at("steady"), "");
  const double asked = io::load_case(source_dir / "examples/quick.toml").run.steady_time;
  EXPECT_EQ(std::stod(rows[0].at("measured_from_fixed_time")), asked);
  const auto ng5 = std::find_if(rows.begin(), rows.end(), [](const auto& r) { return r.at("case") == "ng_N5"; });
  ASSERT_NE(ng5, rows.end());
  EXPECT_EQ(std::stod(ng5->at("measured_from_fixed_time")), asked);
  // Each I also with the u* of the study's figure captions, without phi: I sqrt(phi*).
  EXPECT_DOUBLE_EQ(std::stod(rows[0].at("I_fit_u_star_without_phi")), 0.2 * std::pow(5.0, 0.25) * std::sqrt(0.58));
  EXPECT_DOUBLE_EQ(std::stod(rows[0].at("fit_bagnold_I_u_star_without_phi_error")),
                   0.01 * 0.2 * std::pow(5.0, 0.25) * std::sqrt(0.58));
  const auto lost = std::find_if(rows.begin(), rows.end(), [](const auto& r) { return r.at("case") == "lost"; });
  EXPECT_EQ(lost->at("status"), "failed");
  EXPECT_EQ(lost->at("error"), "exploded, on purpose");
  const auto j = nlohmann::json::parse(read_text(out / "exponents.json"));
  int headline = 0;
  for (const auto& f : j["fits"]) {
    if (f["quantity"] == "I_fit") {
      EXPECT_NEAR(f["exponent"].get<double>(), 0.25, 1e-9) << f.dump();
    }
    if (f["quantity"] == "surface_velocity") {
      EXPECT_NEAR(f["exponent"].get<double>(), 0.7, 1e-9) << f.dump();
    }
    if (f["quantity"] == "I_fit" && f["largest_R"].get<bool>()) {
      ++headline;
      if (f["scenario"] == "centrifugal") {
        EXPECT_EQ(f["log_R_over_H0"], 7.0);
        EXPECT_EQ(f["n"], 3);
      }
    }
  }
  EXPECT_EQ(headline, 2);  // Ng, and centrifugal at log R = 7
  EXPECT_NE(c.text.find("I ~ N^a"), std::string::npos);

  if (std::system("/usr/bin/python3 -c 'import matplotlib, numpy' > /dev/null 2>&1") == 0) {
    const std::string cmd = "/usr/bin/python3 " + (source_dir / "tools/plot_study.py").string() + " " + out.string();
    ASSERT_EQ(run_command(cmd, dir / "plot.log"), 0) << read_text(dir / "plot.log");
    for (const char* f : {"fig03_theory", "fig05_snapshot", "fig13_coriolis_slowdown", "fig06_profiles", "fig07_flow_height", "fig08_inertial_number", "fig09_surface_velocity",
                          "fig10_surface_velocity_R", "fig11_basal_force", "fig12_mu_eff"})
      EXPECT_TRUE(fs::exists(out / "figures" / (std::string(f) + ".png"))) << f;
    const std::string compare = "/usr/bin/python3 " + (source_dir / "tools/compare_study.py").string() + " " + out.string();
    ASSERT_EQ(run_command(compare, dir / "compare.log"), 0) << read_text(dir / "compare.log");
    const std::string table = read_text(out / "comparison.md");
    EXPECT_NE(table.find("| phi*, Ng | 0.58 +/- 0 (sd of 2 cases) | 0.57 | 2 Ng cases |"), std::string::npos) << table;
    EXPECT_NE(table.find("| I at N = 1, Ng, Bagnold fit, u* of Eq. 9 (with phi) | not run yet |"), std::string::npos) << table;
    // phi* is the same in every case here, so the captions' u* leaves the exponent as it is.
    EXPECT_NE(table.find("| I ~ N^a, centrifugal, log(R/H0) = 7, measured from 0.05 s of flow (fixed), u* without phi | "
                         "0.250 +/- 0.000 |"),
              std::string::npos) << table;
  }
  const auto report = read_text(sweep::write_report(out));
  EXPECT_NE(report.find("<html"), std::string::npos);
  EXPECT_NE(report.find("exploded, on purpose"), std::string::npos);
  EXPECT_NE(report.find("centrifugal_N10_L7"), std::string::npos);
  EXPECT_NE(report.find("field.log_R_over_H0"), std::string::npos);  // the sweep file
  if (fs::exists(out / "figures")) {
    EXPECT_NE(report.find("data:image/png;base64,"), std::string::npos);
  }
  if (fs::exists(out / "comparison.md")) {
    EXPECT_NE(report.find("<tr><td class=l>phi*, Ng</td><td class=l>0.58 +/- 0 (sd of 2 cases)</td>"), std::string::npos);
  }
  EXPECT_EQ(report.find("src=\"figures/"), std::string::npos);  // nothing outside the page
  EXPECT_EQ(sweep::base64("Man"), "TWFu");
  EXPECT_EQ(sweep::base64("Ma"), "TWE=");
  EXPECT_EQ(sweep::base64("M"), "TQ==");
  fs::remove_all(dir);
}

// The columns collect works out from pairs of cases and the theory: the Coriolis slow-down
// (centrifugal minus centrifugal+coriolis at the same N and radius), what the models predict
// for it, the field's curvature over the box; and the slow-down's decay exponent in R/h.
TEST(SweepCollect, CoriolisSlowDownAndCurvatureFromThePairedCases) {
  const fs::path dir = scratch("sweep-collect-pairs");
  write_text(dir / "sweep.toml", std::string("[sweep]\nbase = \"") + (source_dir / "examples/quick.toml").string() +
                                     "\"\n[[sweep.cross]]\n\"field.scenario\" = [\"centrifugal\", \"centrifugal+coriolis\"]\n"
                                     "\"field.N\" = 10\n\"field.log_R_over_H0\" = [3, 5, 7]\n");
  const auto s = sweep::load_sweep(dir / "sweep.toml");
  const fs::path out = dir / "out";
  sweep::write_manifest(s, sweep::plan_sweep(s, out, {1, false}), out, {{"jobs", 1}});
  const double d = s.cases[0].c.material.diameter, h_d = 10.0, slope = 24 * std::numbers::pi / 180;
  auto R_over_h = [](double L) { return std::exp(L) * 0.9; };
  for (const auto& c : s.cases) {
    const bool coriolis = c.c.field.scenario == Scenario::centrifugal_coriolis;
    const double x = R_over_h(c.c.field.log_R_over_H0);
    auto j = fake_summary(c.c, coriolis ? 0.05 : 0.1, coriolis ? 2.0 - 0.8 * std::pow(x, -0.4) : 2.0);
    j["R_over_h"] = x;
    j["R"] = x * h_d * d;
    j["omega"] = std::sqrt(10 * 9.81 / j["R"].get<double>());
    j["surface_velocity_error"] = coriolis ? 0.003 : 0.004;
    write_text(out / c.name / "summary.json", j.dump(2));
  }
  const auto c = sweep::collect(out);
  ASSERT_EQ(c.ok, 6u);
  const auto rows = read_results(out / "results.csv");
  for (const auto& r : rows) {
    const double x = std::stod(r.at("R_over_h")), R = x * h_d * d;
    const auto curvature = theory::curvature_figures(R, h_d * d, s.cases[0].c.domain.length_x_d * d, slope);
    EXPECT_NEAR(std::stod(r.at("acf_deviation_deg")),
                std::max(curvature.deviation_downslope_end, curvature.deviation_upslope_end) * 180 / std::numbers::pi, 1e-12);
    EXPECT_NEAR(std::stod(r.at("acf_change_along_flume")), curvature.change_along_flume, 1e-15);
    if (r.at("scenario") == "centrifugal") {
      EXPECT_EQ(r.at("delta_u_over_u_star"), "");
      continue;
    }
    EXPECT_NEAR(std::stod(r.at("delta_u_over_u_star")), 0.8 * std::pow(x, -0.4), 1e-12);  // u* = 1
    EXPECT_NEAR(std::stod(r.at("delta_u_over_u_star_error")), 0.005, 1e-12);             // hypot(0.003, 0.004)
    theory::FlowParams fp{h_d * d, d, 0.58, slope, 10 * 9.81, std::sqrt(10 * 9.81 / R), 1};
    for (const auto m : theory::all_coriolis_models) {
      const std::string name(theory::to_string(m));
      EXPECT_NEAR(std::stod(r.at("delta_u_over_u_star_" + name)), -theory::delta_u_coriolis(m, 0.1, fp), 1e-9) << name;
      EXPECT_NEAR(std::stod(r.at("u_surface_over_u_star_" + name)), theory::coriolis_velocity(m, fp.h, 0.1, fp), 1e-9) << name;
    }
  }
  const auto j = nlohmann::json::parse(read_text(out / "exponents.json"));
  ASSERT_EQ(j["delta_u_decay"].size(), 1u);
  EXPECT_NEAR(j["delta_u_decay"][0]["exponent"].get<double>(), -0.4, 1e-9);
  EXPECT_EQ(j["delta_u_decay"][0]["N"], 10.0);
  EXPECT_TRUE(fs::exists(out / "theory_profiles.csv"));
  fs::remove_all(dir);
}

// A tiny sweep end to end: one shared packing, two cases, one case that fails at run time
// (its packing file is not a packing); then a resume after one summary is damaged.
TEST(SweepRun, ResumeSkipsFinishedCasesAndRerunsABrokenOne) {
  const fs::path dir = scratch("sweep-resume");
  write_text(dir / "junk.bin", "not a packing");
  write_text(dir / "sweep.toml", std::string("[sweep]\nbase = \"") + (source_dir / "examples/quick.toml").string() +
                                     "\"\n" + tiny_set + "[sweep.cross]\n\"field.scenario\" = \"Ng\"\n\"field.N\" = [5, 20]\n"
                                     "[[sweep.case]]\nname = \"broken\"\n\"run.packing\" = \"junk.bin\"\n");
  const fs::path out = dir / "out";
  const std::string cmd = std::string(CENTRIDEM_EXE) + " sweep " + (dir / "sweep.toml").string() + " --out " +
                          out.string() + " --jobs 1 --threads 1 --no-plots";
  EXPECT_EQ(run_command(cmd, dir / "first.log"), 1) << read_text(dir / "first.log");  // one case failed
  const auto failures = nlohmann::json::parse(read_text(out / "failures.json"));
  ASSERT_EQ(failures.size(), 1u) << failures.dump();
  EXPECT_EQ(failures[0]["name"], "broken");
  EXPECT_NE(failures[0]["error"].get<std::string>().find("not a centridem packing file"), std::string::npos);
  EXPECT_NE(read_text(dir / "first.log").find("FAILED case broken"), std::string::npos);
  auto rows = read_results(out / "results.csv");
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0].at("case"), "ng_N5");
  EXPECT_EQ(rows[0].at("status"), "ok");
  EXPECT_EQ(rows[1].at("status"), "ok");
  EXPECT_EQ(rows[2].at("status"), "failed");
  // The packing was built once and loaded by both cases.
  int packings = 0;
  for (const auto& e : fs::directory_iterator(out / "packings")) packings += e.path().extension() == ".bin";
  EXPECT_EQ(packings, 1);
  for (const char* c : {"ng_N5", "ng_N20"}) {
    const auto j = nlohmann::json::parse(read_text(out / c / "summary.json"));
    EXPECT_TRUE(j["packing_loaded"].get<bool>()) << c;
    EXPECT_EQ(j["N"].get<double>(), c == std::string("ng_N5") ? 5.0 : 20.0);
  }
  EXPECT_EQ(rows[0].at("H0_d"), rows[1].at("H0_d"));

  const std::string kept = read_text(out / "ng_N5/summary.json");
  const auto kept_time = fs::last_write_time(out / "ng_N5/summary.json");
  const std::string redone = read_text(out / "ng_N20/summary.json");
  write_text(out / "ng_N20/summary.json", redone.substr(0, redone.size() / 2));
  EXPECT_EQ(run_command(cmd, dir / "second.log"), 1) << read_text(dir / "second.log");
  const std::string second = read_text(dir / "second.log");
  EXPECT_NE(second.find("1 finished earlier, 1 ran now, 1 failed"), std::string::npos) << second;
  EXPECT_EQ(second.find("start  packing"), std::string::npos) << second;  // reused
  EXPECT_EQ(second.find("start  ng_N5"), std::string::npos) << second;
  EXPECT_NE(second.find("start  ng_N20"), std::string::npos) << second;
  EXPECT_EQ(read_text(out / "ng_N5/summary.json"), kept);
  EXPECT_EQ(fs::last_write_time(out / "ng_N5/summary.json"), kept_time);
  const auto again = nlohmann::json::parse(read_text(out / "ng_N20/summary.json"));  // whole again
  const auto before = nlohmann::json::parse(redone);
  EXPECT_EQ(again["I_fit"], before["I_fit"]);  // same packing, same case, same bits
  EXPECT_EQ(again["surface_velocity"], before["surface_velocity"]);
  rows = read_results(out / "results.csv");
  EXPECT_EQ(rows[1].at("status"), "ok");

  // A case without its summary but with its checkpoint (as an interrupted one) continues from
  // the checkpoint, to the same result.
  ASSERT_TRUE(fs::exists(out / "ng_N5/checkpoint.bin"));
  fs::remove(out / "ng_N5/summary.json");
  EXPECT_EQ(run_command(cmd, dir / "third.log"), 1) << read_text(dir / "third.log");
  const std::string third = read_text(dir / "third.log");
  EXPECT_NE(third.find("rerun ng_N5: interrupted: resumes from its checkpoint"), std::string::npos) << third;
  EXPECT_NE(read_text(out / "ng_N5/run.log").find("resum"), std::string::npos) << read_text(out / "ng_N5/run.log");
  auto resumed = nlohmann::json::parse(read_text(out / "ng_N5/summary.json"));
  auto original = nlohmann::json::parse(kept);
  for (auto* j : {&resumed, &original})
    for (const char* k : timing_keys) j->erase(k);
  EXPECT_EQ(resumed, original);
  fs::remove_all(dir);
}

TEST(SweepRun, AChainedCaseStartsFromTheFinalStateOfTheOneBefore) {
  const fs::path dir = scratch("sweep-chain-run");
  write_text(dir / "sweep.toml", std::string("[sweep]\nbase = \"") + (source_dir / "examples/quick.toml").string() +
                                     "\"\n" + tiny_set + "\"output.timeseries_interval\" = 1e-4\n"  // 21 samples measured
                                     "[sweep.cross]\n\"field.scenario\" = \"Ng\"\n\"field.N\" = [20, 5]\n"
                                     "chain = \"field.N\"\n");
  const fs::path out = dir / "out";
  const std::string cmd = std::string(CENTRIDEM_EXE) + " sweep " + (dir / "sweep.toml").string() + " --out " +
                          out.string() + " --jobs 2 --threads 1 --no-plots";
  ASSERT_EQ(run_command(cmd, dir / "run.log"), 0) << read_text(dir / "run.log");
  const auto j = nlohmann::json::parse(read_text(out / "ng_N5/summary.json"));
  const toml::table recorded = toml::parse(j["case_toml"].get<std::string>());
  const auto run = recorded["run"];
  EXPECT_EQ(run["start_state"].value<std::string>(), (out / "ng_N20/state.bin").string());
  EXPECT_DOUBLE_EQ(*run["start_velocity_scale"].value<double>(), 0.5);  // sqrt(5 / 20)
  // Started from the N = 20 flow, the N = 5 one is moving at its first step; from rest it is not.
  const auto first_u = [&](const std::string& c) {
    std::istringstream in(read_text(out / c / "timeseries.csv"));
    std::string head, row;
    while (std::getline(in, head) && head.rfind('#', 0) == 0) {
    }
    std::getline(in, row);
    const auto names = sweep::split_csv_line(head), cells = sweep::split_csv_line(row);
    const auto at = std::find(names.begin(), names.end(), "surface_velocity");
    return at == names.end() ? -1.0 : std::stod(cells[static_cast<std::size_t>(at - names.begin())]);
  };
  EXPECT_GT(first_u("ng_N5"), 2 * first_u("ng_N20")) << "ng_N5 did not start from ng_N20's flow";

  // Each run says how much its top layer drifted over the measurement; collect works out the
  // same figure from timeseries.csv for a summary that lacks it (written by an older run).
  const double drift = j["surface_velocity_drift"].get<double>(), drift_error = j["surface_velocity_drift_error"].get<double>();
  EXPECT_TRUE(std::isfinite(drift) && drift_error > 0) << drift << " +/- " << drift_error;
  nlohmann::json older = j;
  older.erase("surface_velocity_drift");
  older.erase("surface_velocity_drift_error");
  write_text(out / "ng_N5/summary.json", older.dump(2));
  sweep::collect(out);
  const auto rows = read_results(out / "results.csv");
  const auto n5 = std::find_if(rows.begin(), rows.end(), [](const auto& r) { return r.at("case") == "ng_N5"; });
  ASSERT_NE(n5, rows.end());
  EXPECT_NEAR(std::stod(n5->at("surface_velocity_drift")), drift, 1e-6 * std::abs(drift) + 1e-9);
  EXPECT_NEAR(std::stod(n5->at("surface_velocity_drift_error")), drift_error, 1e-6 * drift_error);
  fs::remove_all(dir);
}

// The article's protocol as a sweep (examples/paper/sweep-protocol.toml, small): each N from
// rest measured from a fixed time, then continued from its final state with the clock going on
// (run.start_time) and measured again at once. The continuation says when it measured in flow
// time from rest, and collect fits the two windows apart.
TEST(SweepRun, AContinuedCaseKeepsItsClockAndEachWindowIsFittedApart) {
  const fs::path dir = scratch("sweep-windows");
  std::string text = std::string("[sweep]\nbase = \"") + (source_dir / "examples/quick.toml").string() + "\"\n" + tiny_set +
                     "\"output.timeseries_interval\" = 1e-4\n"
                     "[sweep.cross]\n\"field.scenario\" = \"Ng\"\n\"field.N\" = [20, 5]\n";
  for (const char* n : {"20", "5"})
    text += fmt::format("[[sweep.case]]\nname = \"ng_N{0}_later\"\n\"field.scenario\" = \"Ng\"\n\"field.N\" = {0}\n"
                        "\"run.start_time\" = 0.006\n\"run.steady_time\" = 0.006\n\"run.start_velocity_scale\" = 1.0\n"
                        "start_from = \"ng_N{0}\"\n", n);
  write_text(dir / "sweep.toml", text);
  const fs::path out = dir / "out";
  const std::string cmd = std::string(CENTRIDEM_EXE) + " sweep " + (dir / "sweep.toml").string() + " --out " +
                          out.string() + " --jobs 2 --threads 1 --no-plots";
  ASSERT_EQ(run_command(cmd, dir / "run.log"), 0) << read_text(dir / "run.log");
  const auto later = nlohmann::json::parse(read_text(out / "ng_N5_later/summary.json"));
  const double dt = later["dt"].get<double>();
  // The first window ended where the second's clock starts, within one time-series sample (a
  // fixed start falls on a sample).
  const auto first = nlohmann::json::parse(read_text(out / "ng_N5/summary.json"));
  EXPECT_NEAR(first["flow_time"].get<double>(), 0.006, 1e-4 + 0.6 * dt);
  EXPECT_EQ(first["measured_from_fixed_time"], 0.004);
  EXPECT_NEAR(later["steady_time"].get<double>(), 0.006, 0.6 * dt);
  EXPECT_NEAR(later["flow_time"].get<double>(), 0.008, 0.6 * dt);  // 0.006 s before, 0.002 s measured
  EXPECT_EQ(later["measurement_start_text"].get<std::string>().rfind("fixed at 0.006 s of flow", 0), 0u)
      << later["measurement_start_text"];
  {
    std::istringstream in(read_text(out / "ng_N5_later/timeseries.csv"));
    std::string head, row;
    while (std::getline(in, head) && head.rfind('#', 0) == 0) {
    }
    std::getline(in, row);
    EXPECT_NEAR(std::stod(sweep::split_csv_line(row).at(0)), 0.006, 0.6 * dt) << "the clock restarted";
  }
  const auto expo = nlohmann::json::parse(read_text(out / "exponents.json"));
  std::vector<double> windows;
  for (const auto& f : expo["fits"])
    if (f["quantity"] == "I_fit" && f["scenario"] == "Ng") {
      EXPECT_EQ(f["n"], 2);
      windows.push_back(f["measured_from_fixed_time"].get<double>());
    }
  ASSERT_EQ(windows.size(), 2u);
  std::sort(windows.begin(), windows.end());
  EXPECT_DOUBLE_EQ(windows[0], 0.004);  // each window by the time its cases asked for
  EXPECT_DOUBLE_EQ(windows[1], 0.006);
  fs::remove_all(dir);
}

// Under mpirun the cases go to the ranks; results must match the local pool bit for bit
// (same seed, one thread each), the cost columns aside. Rank 0 only coordinates here, so the
// test runs one simulation at a time on shared 2-core machines; the assignment and the
// results still travel over MPI.
TEST(SweepMpi, SameResultsAsTheLocalPool) {
#ifndef CENTRIDEM_HAVE_MPI
  GTEST_SKIP() << "built without MPI";
#endif
  if (std::system("mpirun --version > /dev/null 2>&1") != 0) GTEST_SKIP() << "no mpirun";
  const fs::path dir = scratch("sweep-mpi");
  write_text(dir / "sweep.toml", std::string("[sweep]\nbase = \"") + (source_dir / "examples/quick.toml").string() +
                                     "\"\n" + tiny_set +
                                     "[sweep.cross]\n\"field.scenario\" = \"centrifugal+coriolis\"\n\"field.N\" = [5, 20]\n");
  const std::string args = " sweep " + (dir / "sweep.toml").string() + " --threads 1 --no-plots --out ";
  ASSERT_EQ(run_command(std::string(CENTRIDEM_EXE) + args + (dir / "local").string() + " --jobs 1", dir / "local.log"), 0)
      << read_text(dir / "local.log");
  // Oversubscription allowed for machines with a single core. In a sanitized build the
  // ranks check no leaks: Open MPI's allocations outlive MPI_Finalize, many in components it
  // has unloaded by then, which no suppression can name (the domain split's tests likewise).
  const std::string mpirun = "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1 "
                             "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 mpirun -np 2 ";
  ASSERT_EQ(run_command(mpirun + CENTRIDEM_EXE + args + (dir / "mpi").string() + " --rank0-jobs 0", dir / "mpi.log"), 0)
      << read_text(dir / "mpi.log");
  const std::string log = read_text(dir / "mpi.log");
  EXPECT_NE(log.find("under MPI: 2 ranks"), std::string::npos) << log;
  EXPECT_NE(log.find("(rank 1)"), std::string::npos) << log;
  const auto local = read_results(dir / "local" / "results.csv");
  const auto mpi = read_results(dir / "mpi" / "results.csv");
  ASSERT_EQ(local.size(), 2u);
  ASSERT_EQ(mpi.size(), 2u);
  for (std::size_t r = 0; r < 2; ++r) {
    EXPECT_EQ(local[r].at("status"), "ok");
    EXPECT_EQ(local[r].size(), mpi[r].size());
    for (const auto& [k, v] : local[r])
      if (std::find(std::begin(timing_keys), std::end(timing_keys), k) == std::end(timing_keys)) {
        EXPECT_EQ(mpi[r].at(k), v) << local[r].at("case") << " " << k;
      }
  }
  EXPECT_GT(std::stod(local[0].at("I_fit")), 0.0);
  fs::remove_all(dir);
}

// A chute packing's id does not depend on the keys of other experiments: a case file that
// sets the [collapse] keys settles the same packing under the same id.
TEST(SweepPacking, IdLeavesOutOtherExperimentsKeys) {
  const io::Case plain = io::parse_case("", "plain.toml");
  const io::Case with_collapse = io::parse_case("", "collapse-keys.toml", {"collapse.aspect_ratio=5", "collapse.floor=rough"});
  EXPECT_EQ(sweep::packing_id(plain), sweep::packing_id(with_collapse));
  EXPECT_EQ(sweep::packing_key(plain).find("collapse"), std::string::npos);
  EXPECT_EQ(sweep::packing_key(plain).find("experiment"), std::string::npos);
}

// The paper's committed packing is found under the id it was settled with, and today's ids
// hang on the packing's own keys only: a key the flow reads (or one added later) leaves them.
TEST(SweepPacking, ThePapersPackingKeepsItsIdAndNewIdsHangOnThePackingsKeysOnly) {
  std::ifstream in(std::string(CENTRIDEM_SOURCE_DIR) + "/docs/results/paper/packings/packing-b6304f3cf084a659.bin.json");
  ASSERT_TRUE(in);
  const nlohmann::json j = nlohmann::json::parse(in);
  const io::Case paper = io::parse_case(j.at("case_toml").get<std::string>(), "paper-packing.toml");
  const std::vector<std::string> legacy = sweep::legacy_packing_ids(paper);
  ASSERT_EQ(legacy.size(), 2u);
  EXPECT_EQ(legacy[0], "b6304f3cf084a659");
  EXPECT_EQ(legacy[1], "61abf93b2f5a83ec");  // what the same case hashed to from 2026-12-18 to -23
  const io::Case flow = io::parse_case(j.at("case_toml").get<std::string>(), "flow.toml",
                                       {"run.steady=fixed", "run.measure_time=0.5", "field.N=40", "output.vtu_interval=0.1"});
  EXPECT_EQ(sweep::packing_id(flow), sweep::packing_id(paper));
  const io::Case other_seed = io::parse_case(j.at("case_toml").get<std::string>(), "seed.toml", {"run.seed=2"});
  EXPECT_NE(sweep::packing_id(other_seed), sweep::packing_id(paper));
  const io::Case other_slope = io::parse_case(j.at("case_toml").get<std::string>(), "slope.toml", {"field.slope_deg=22"});
  EXPECT_NE(sweep::packing_id(other_slope), sweep::packing_id(paper));
}

// A sweep folder that holds a packing under its old id uses it rather than settling another.
TEST(SweepPacking, APackingUnderItsOldIdIsUsed) {
  const fs::path source_dir = CENTRIDEM_SOURCE_DIR;
  const auto s = sweep::load_sweep(source_dir / "examples/paper/sweep.toml");
  const fs::path dir = centridem::testing::test_path("sweep-legacy-packing");
  fs::remove_all(dir);
  fs::create_directories(dir / "packings");
  const std::string legacy = sweep::legacy_packing_ids(s.cases[0].c).front();
  ASSERT_NE(legacy, sweep::packing_id(s.cases[0].c));
  {
    std::ofstream out(dir / "packings" / ("packing-" + legacy + ".bin"), std::ios::binary);
    const std::uint64_t none = 0;
    out.write("CDEMPK02", 8);
    out.write(reinterpret_cast<const char*>(&none), sizeof none);
  }
  const auto plan = sweep::plan_sweep(s, dir, {1, false});
  ASSERT_EQ(plan.tasks.size(), 66u);  // no packing to settle
  const auto& args = plan.tasks.front().args;
  const std::string wanted = "run.packing=" + sweep::toml_string((dir / "packings" / ("packing-" + legacy + ".bin")).string());
  EXPECT_NE(std::find(args.begin(), args.end(), wanted), args.end());
  fs::remove_all(dir);
}
