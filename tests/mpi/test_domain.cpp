// The domain split (parallel/domain.hpp) against the engine alone, under mpirun at any
// process count (ctest runs it at 1, 2 and 4): from the study's developed flow (the committed
// ng_N50 state, 8206 particles) with the spring law, so that contact states travel with the
// migrating particles. Every process also runs the whole system alone, as the reference.
#include <gtest/gtest.h>
#include <mpi.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>
#include <unordered_map>

#include "centridem/engine/engine.hpp"
#include "centridem/io/case.hpp"
#include "centridem/io/checkpoint.hpp"
#include "centridem/parallel/domain.hpp"
#include "centridem/parallel/mpi_start.hpp"
#include "centridem/parallel/split_engine.hpp"
#include "centridem/scenario/chute.hpp"
#include "centridem/scenario/column_collapse.hpp"
#include "centridem/study/chute_run.hpp"

namespace centridem {
namespace {

int process_count() {
  int size = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  return size;
}
int this_process() {
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  return rank;
}

struct Flow {
  io::Case c;
  System start;
  double skin;
};

// The study's N = 50 chute in its developed flow, in the field of `scenario`.
const Flow& flow(const std::string& scenario) {
  static std::map<std::string, Flow> made;
  auto it = made.find(scenario);
  if (it != made.end()) return it->second;
  Flow f{io::parse_case("", "test_domain", {"field.N=50", "contact.model=linear-spring", "field.scenario=" + scenario}), {}, 0};
  f.start = scenario::build_chute(f.c);
  scenario::load_packing(f.start, CENTRIDEM_SOURCE_DIR "/docs/results/paper/ng_N50/state.bin");
  scenario::apply_flow_field(f.start, f.c, 35.0 * f.c.material.diameter);
  f.skin = f.c.run.skin_d * f.c.material.diameter;
  return made.emplace(scenario, std::move(f)).first->second;
}

System alone(const Flow& f, long long steps) {
  System s = f.start;
  Engine engine(s, f.skin);
  engine.reorder();
  engine.run(steps);
  s.contact_history = engine.history();
  return s;
}

struct Split {
  Particles whole;  // on process 0
  std::vector<contact::HistoryEntry> history;
  parallel::ExchangeCounts counts;
  Vec3 base_force;  // summed over the processes
};

Split split(const Flow& f, long long steps, parallel::DomainOptions options = {}) {
  parallel::Domain domain(MPI_COMM_WORLD, f.start, f.skin, options);
  System s = domain.local_system(f.start);
  Engine engine(s, f.skin);
  engine.set_halo(&domain);
  engine.reorder();
  engine.run(steps);
  Split out;
  out.whole = domain.gather(s.particles, 0);
  out.history = domain.gather_history(s.particles, engine.history(), 0);
  out.counts = domain.counts();
  Vec3 f_base = engine.base_force();
  double b[3] = {f_base.x, f_base.y, f_base.z};
  MPI_Allreduce(MPI_IN_PLACE, b, 3, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
  out.base_force = {b[0], b[1], b[2]};
  engine.set_halo(nullptr);
  return out;
}

// Ends process 0's use of the split when it goes out of scope, however the test ends.
struct FinishSplit {
  ~FinishSplit() { parallel::finish_split(); }
};

// On every process but 0: serves process 0's split until it finishes, and says so (the test
// then ends there); process 0 goes on to drive the split.
bool serves_the_split() {
  if (this_process() == 0) return false;
  parallel::serve_split();
  return true;
}

// A column of 1000 g behind its gate on a rough floor, with the spring law: the finite
// experiment the split's bodies, walls and refreshes are tested on.
io::Case gated_column() {
  return io::parse_case("", "test_domain",
                        {"run.experiment=column-collapse", "field.scenario=Ng", "field.N=1000", "material.stiffness=100",
                         "contact.model=linear-spring", "collapse.column_length_d=10", "collapse.aspect_ratio=2",
                         "collapse.width_d=4", "collapse.floor=rough", "collapse.gate=removed"});
}

// The same particles (by id) within `tolerance` (m) of each other, velocities within
// `tolerance` per step of the time step.
void expect_same_flow(const System& reference, const Particles& whole, double tolerance) {
  const Particles& r = reference.particles;
  ASSERT_EQ(whole.size(), r.size());
  std::unordered_map<std::uint32_t, std::size_t> at;
  for (std::size_t i = 0; i < r.size(); ++i) at[r.id[i]] = i;
  double worst = 0.0, worst_v = 0.0;
  for (std::size_t k = 0; k < whole.size(); ++k) {
    ASSERT_TRUE(at.count(whole.id[k])) << "particle " << whole.id[k];
    const std::size_t i = at[whole.id[k]];
    ASSERT_EQ(whole.fixed[k], r.fixed[i]);
    worst = std::max(worst, norm(reference.box.minimum_image(whole.position(k) - r.position(i))));
    worst_v = std::max(worst_v, norm(whole.velocity(k) - r.velocity(i)));
  }
  EXPECT_LT(worst, tolerance);
  EXPECT_LT(worst_v * reference.dt, tolerance);
}

TEST(Domain, KeepsTheFlowOfTheEngineAlone) {
  for (const std::string scenario : {"Ng", "centrifugal+coriolis"}) {
    const Flow& f = flow(scenario);
    constexpr long long steps = 400;
    const System reference = alone(f, steps);
    const Split s = split(f, steps);
    EXPECT_GE(s.counts.migrations, process_count() > 1 ? 1 : 0) << scenario;
    if (this_process() != 0) continue;
    // Sums in other orders from the first step on: the flow, chaotic, parts from the
    // reference by rounding errors grown over the steps, still far below a micrometre.
    expect_same_flow(reference, s.whole, 1e-6 * f.c.material.diameter);
    // Every contact's state, travelled or not, as the engine alone has it.
    ASSERT_EQ(s.history.size(), reference.contact_history.size()) << scenario;
    for (std::size_t k = 0; k < s.history.size(); ++k) {
      ASSERT_EQ(s.history[k].key, reference.contact_history[k].key);
      EXPECT_NEAR(norm(s.history[k].state.spring - reference.contact_history[k].state.spring), 0.0,
                  1e-6 * f.c.material.diameter);
    }
  }
}

// A thin halo: the particles migrate every few steps, each time with their contacts' states.
TEST(Domain, ManyMigrationsLoseNothing) {
  const Flow& f = flow("Ng");
  constexpr long long steps = 400;
  const System reference = alone(f, steps);
  parallel::DomainOptions thin;
  thin.halo_skin = 0.01 * f.c.material.diameter;
  const Split s = split(f, steps, thin);
  if (process_count() > 1) {
    EXPECT_GT(s.counts.migrations, 10);
  }
  if (this_process() == 0) {
    expect_same_flow(reference, s.whole, 1e-6 * f.c.material.diameter);
    EXPECT_EQ(s.history.size(), reference.contact_history.size());
  }
}

TEST(Domain, TheSameBitsEveryRun) {
  const Flow& f = flow("centrifugal+coriolis");
  const Split a = split(f, 300), b = split(f, 300);
  if (this_process() != 0) return;
  ASSERT_EQ(a.whole.size(), b.whole.size());
  for (std::size_t i = 0; i < a.whole.size(); ++i) {
    ASSERT_EQ(a.whole.x[i], b.whole.x[i]);
    ASSERT_EQ(a.whole.vy[i], b.whole.vy[i]);
    ASSERT_EQ(a.whole.wz[i], b.whole.wz[i]);
  }
  EXPECT_EQ(a.base_force.x, b.base_force.x);
}

// The force on the base and the momentum: each contact counted once, whatever the split.
TEST(Domain, TheBaseForceAndTheMomentumAreTheWholes) {
  const Flow& f = flow("Ng");
  constexpr long long steps = 200;
  System s = f.start;
  Engine engine(s, f.skin);
  engine.reorder();
  engine.run(steps);
  const Split d = split(f, steps);
  if (this_process() != 0) return;
  EXPECT_LT(norm(d.base_force - engine.base_force()), 1e-9 * norm(engine.base_force()));
  Vec3 momentum{}, reference{};
  for (std::size_t i = 0; i < d.whole.size(); ++i) momentum += d.whole.mass[i] * d.whole.velocity(i);
  for (std::size_t i = 0; i < s.particles.size(); ++i) reference += s.particles.mass[i] * s.particles.velocity(i);
  EXPECT_LT(norm(momentum - reference), 1e-9 * norm(reference));
}

// What `centridem info --processes P` says a split holds (parallel::count_split on the first
// bricks of the whole) is what the split holds at its start, on every process.
TEST(Domain, HoldsWhatThePreviewCounts) {
  const Flow& f = flow("Ng");
  parallel::Domain domain(MPI_COMM_WORLD, f.start, f.skin);
  System s = domain.local_system(f.start);
  const parallel::SplitCounts expected = parallel::count_split(domain.bricks(), f.start.particles, domain.halo());
  const int rank = this_process();
  EXPECT_EQ(s.particles.size() - domain.ghost_count(), expected.own[rank]);
  EXPECT_EQ(domain.ghost_count(), expected.ghosts[rank]);
  std::size_t free_ghosts = 0;
  for (std::size_t i = 0; i < s.particles.size(); ++i) free_ghosts += s.particles.fixed[i] == particle_flags::ghost;
  EXPECT_EQ(9 * sizeof(double) * free_ghosts, expected.update_bytes[rank]);
  const parallel::Bricks first =
      parallel::first_bricks(process_count(), f.start.particles, f.start.box, domain.halo(), {0, 0, 0}, true);
  EXPECT_EQ(first.count, domain.bricks().count);
  EXPECT_EQ(first.bounds, domain.bricks().bounds);
}

// One process with a split is the engine alone, bit for bit.
TEST(Domain, OneProcessIsTheEngineAlone) {
  const Flow& f = flow("centrifugal+coriolis");
  MPI_Comm self = MPI_COMM_SELF;
  parallel::Domain domain(self, f.start, f.skin);
  System s = domain.local_system(f.start);
  Engine engine(s, f.skin);
  engine.set_halo(&domain);
  engine.reorder();
  engine.run(300);
  engine.set_halo(nullptr);
  const System reference = alone(f, 300);
  ASSERT_EQ(s.particles.size(), reference.particles.size());
  for (std::size_t i = 0; i < s.particles.size(); ++i) {
    ASSERT_EQ(s.particles.id[i], reference.particles.id[i]);
    ASSERT_EQ(s.particles.x[i], reference.particles.x[i]);
    ASSERT_EQ(s.particles.vz[i], reference.particles.vz[i]);
  }
}

// The scenario's view through a SplitEngine on process 0: the whole state after each run,
// the base force, the contacts each once, the states, a refresh after the state was changed.
TEST(Domain, ASplitEngineLooksLikeTheEngineAlone) {
  const Flow& f = flow("centrifugal+coriolis");
  if (serves_the_split()) return;
  FinishSplit finish;
  System alone_system = f.start;
  Engine alone(alone_system, f.skin);
  alone.reorder();
  System whole = f.start;
  std::optional<parallel::SplitReport> report;
  auto split = parallel::split_engines(0, [&](const parallel::SplitReport& r) { report = r; })(whole, f.skin);
  for (Stepper* e : {static_cast<Stepper*>(&alone), split.get()}) {
    e->run(150);
    // The scenario stops the flow and lets it go on (a refresh): the states stay.
    for (std::size_t i = 0; i < e->system().particles.size(); ++i) e->system().particles.set_velocity(i, {});
    e->refresh();
    e->run(50);
  }
  expect_same_flow(alone_system, whole.particles, 1e-6 * f.c.material.diameter);
  EXPECT_EQ(whole.step, alone_system.step);
  EXPECT_DOUBLE_EQ(whole.time, alone_system.time);
  EXPECT_LT(norm(split->base_force() - alone.base_force()), 1e-9 * norm(alone.base_force()));
  EXPECT_LT(norm(split->base_force_sum() - alone.base_force_sum()), 1e-9 * norm(alone.base_force_sum()));
  const auto contacts = split->contacts(), reference = alone.contacts();
  ASSERT_EQ(contacts.size(), reference.size());
  EXPECT_EQ(split->contact_count(), contacts.size());
  // The same pairs (by id) with the same forces.
  auto key = [](const Particles& p, const ContactSample& c) {
    const bool wall = c.j >= ContactSample::wall;
    return std::pair<std::uint64_t, std::uint64_t>{p.id[c.i], wall ? c.j : p.id[c.j]};
  };
  std::map<std::pair<std::uint64_t, std::uint64_t>, Vec3> forces;
  for (const ContactSample& c : reference) forces[key(alone_system.particles, c)] = c.force_on_i;
  for (const ContactSample& c : contacts) {
    auto k = key(whole.particles, c);
    Vec3 force = c.force_on_i;
    if (!forces.count(k)) {  // the same pair the other way round
      k = {k.second, k.first};
      force = -1.0 * force;
    }
    ASSERT_TRUE(forces.count(k)) << k.first << " " << k.second;
    EXPECT_LT(norm(force - forces[k]), 1e-6 * norm(forces[k]) + 1e-15) << "pair " << k.first << " " << k.second;
  }
  EXPECT_EQ(split->history().size(), alone.history().size());
  // What the split reports at its end: the two splits (the first, the refresh's), the steps
  // of both, the migrations of every step (the first's at least), the ghosts.
  split.reset();
  ASSERT_TRUE(report);
  EXPECT_EQ(report->processes, process_count());
  EXPECT_EQ(report->splits, 2);
  EXPECT_EQ(report->steps, 200);
  EXPECT_GE(report->migrations, process_count() > 1 ? 2 : 0);
  EXPECT_EQ(report->ghosts > 0, process_count() > 1);
  EXPECT_GT(report->run_seconds, report->exchange_seconds);
}

// Every array of the particles, as bytes.
std::vector<char> bits_of(const Particles& p) {
  io::BinaryWriter w;
  p.for_each_array([&](const auto& v) { w.put_vector(v); });
  return w.bytes();
}

// A SplitEngine made anew from a checkpoint's parts (the whole state, the contacts' states,
// the basal force's sum) and the split's own state goes on on the uninterrupted run's bits;
// without that state (another process count) it splits anew.
TEST(Domain, ASplitResumedFromItsStateGoesOnOnTheSameBits) {
  const Flow& f = flow("centrifugal+coriolis");
  if (serves_the_split()) return;
  FinishSplit finish;
  const auto make = parallel::split_engines();
  System whole = f.start;
  auto split = make(whole, f.skin);
  split->run(250);  // migrations on the way, at P > 1
  System saved = whole;
  saved.contact_history = split->history();
  const Vec3 saved_sum = split->base_force_sum();
  const std::vector<char> state = split->split_state();
  EXPECT_FALSE(state.empty());
  split->run(250);
  const Vec3 sum = split->base_force_sum();
  const auto history = split->history();
  split.reset();

  System again = saved;
  io::HeldForces held(again.particles);
  auto resumed = make(again, f.skin);
  held.restore(again.particles);
  resumed->set_base_force_sum(saved_sum);
  EXPECT_FALSE(resumed->restore_split_state({}));
  ASSERT_TRUE(resumed->restore_split_state(state));
  resumed->run(250);
  EXPECT_TRUE(bits_of(again.particles) == bits_of(whole.particles));
  EXPECT_EQ(again.step, whole.step);
  EXPECT_EQ(resumed->base_force_sum().x, sum.x);
  EXPECT_EQ(resumed->base_force_sum().y, sum.y);
  const auto resumed_history = resumed->history();
  ASSERT_EQ(resumed_history.size(), history.size());
  for (std::size_t k = 0; k < history.size(); ++k) {
    ASSERT_EQ(resumed_history[k].key, history[k].key);
    ASSERT_EQ(resumed_history[k].state.spring.x, history[k].state.spring.x);
  }
  // A state of another step is refused, and the engine goes on as it was.
  EXPECT_FALSE(resumed->restore_split_state(state));
}

// A finite experiment: a column collapse's particles falling (in 1000 g) onto its rough floor
// and against its gate (a body) and walls, split, as the engine alone has them: the forces
// on the gate and on every wall, each contact counted once.
TEST(Domain, AColumnBehindItsGateFeelsTheForcesOfTheEngineAlone) {
  const io::Case c = gated_column();
  const System start = scenario::build_collapse(c);
  const double skin = c.run.skin_d * c.material.diameter;
  constexpr long long steps = 3000;
  if (serves_the_split()) return;
  FinishSplit finish;
  System alone_system = start;
  Engine alone(alone_system, skin);
  alone.reorder();
  alone.run(steps);
  System whole = start;
  const auto split = parallel::split_engines()(whole, skin);
  split->run(steps);
  expect_same_flow(alone_system, whole.particles, 1e-6 * c.material.diameter);
  const Vec3 gate = alone.body_force(0);
  ASSERT_GT(norm(gate), 0.0) << "the column has not reached its gate";
  EXPECT_LT(norm(split->body_force(0) - gate), 1e-6 * norm(gate));
  EXPECT_LT(norm(split->body_torque(0) - alone.body_torque(0)), 1e-6 * norm(alone.body_torque(0)) + 1e-30);
  for (std::size_t k = 0; k < whole.walls.size(); ++k) {
    const Vec3 wall = alone.wall_force(k);
    EXPECT_LT(norm(split->wall_force(k) - wall), 1e-6 * norm(wall) + 1e-30) << "wall " << k;
  }
  // Every contact once, and every contact's state: those of a free particle with a floor
  // particle another process owns too (that process does not compute the pair).
  EXPECT_EQ(split->contact_count(), alone.contact_count());
  EXPECT_EQ(split->contacts().size(), alone.contacts().size());
  const auto history = split->history(), reference = alone.history();
  ASSERT_EQ(history.size(), reference.size());
  for (std::size_t k = 0; k < history.size(); ++k) {
    ASSERT_EQ(history[k].key, reference[k].key);
    EXPECT_LT(norm(history[k].state.spring - reference[k].state.spring), 1e-6 * c.material.diameter);
  }
}

// What an apparatus does between its steps: particles taken out (an outlet) and poured in,
// then a refresh. The split, made anew from the changed whole with the states gathered,
// goes on as the engine alone does.
TEST(Domain, ParticlesTakenOutAndPouredInKeepTheFlowOfTheEngineAlone) {
  const io::Case c = gated_column();
  const System start = scenario::build_collapse(c);
  const double d = c.material.diameter, skin = c.run.skin_d * d;
  if (serves_the_split()) return;
  FinishSplit finish;
  // Every seventh free particle out; ten in, in a row above the empty runout beyond the gate.
  const scenario::CollapseLayout l = scenario::collapse_layout(c);
  auto exchange = [&](System& s) {
    std::vector<std::uint8_t> out(s.particles.size());
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = !s.particles.fixed[i] && s.particles.id[i] % 7 == 0;
    s.particles.erase(out);
    for (int k = 0; k < 10; ++k)
      s.particles.add({l.column_length + (1.0 + 1.1 * k) * d, l.floor_top + 3 * d, 2 * d}, 0.5 * d, c.material.density,
                      false);
  };
  System alone_system = start;
  Engine alone(alone_system, skin);
  alone.reorder();
  System whole = start;
  const auto split = parallel::split_engines()(whole, skin);
  for (auto [s, e] : {std::pair<System*, Stepper*>{&alone_system, &alone}, {&whole, split.get()}}) {
    e->run(1500);
    exchange(*s);
    e->refresh();
    e->run(1500);
  }
  expect_same_flow(alone_system, whole.particles, 1e-6 * d);
  EXPECT_EQ(whole.particles.id_top, alone_system.particles.id_top);
  EXPECT_LT(norm(split->body_force(0) - alone.body_force(0)), 1e-6 * norm(alone.body_force(0)));
  EXPECT_EQ(split->contact_count(), alone.contact_count());
  EXPECT_EQ(split->history().size(), alone.history().size());
}

std::string bytes_in(const std::filesystem::path& f) {
  std::ifstream in(f, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// A chute case run over the processes, stopped in its flow and resumed from its checkpoint at
// the same process count, ends on the uninterrupted run's bits (final state and results).
TEST(Domain, AChuteRunStoppedAndResumedEndsOnTheSameBits) {
  const Flow& f = flow("Ng");
  if (serves_the_split()) return;
  FinishSplit finish;
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("centridem-test-split-resume-" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const double dt = f.start.dt;
  const io::Case c = io::parse_case(
      "", "test_domain",
      {"field.N=50", "contact.model=linear-spring",
       "run.packing=" CENTRIDEM_SOURCE_DIR "/docs/results/paper/ng_N50/state.bin", "run.steady=fixed",
       "run.steady_time=" + std::to_string(300 * dt), "run.measure_time=" + std::to_string(100 * dt),
       "run.measure_snapshots=2", "output.timeseries_interval=" + std::to_string(50 * dt)});
  study::RunOptions whole;
  whole.make_engine = parallel::split_engines();
  whole.final_state = dir / "whole.bin";
  const study::ChuteResult reference = study::run_chute(c, whole);

  study::RunOptions first = whole;
  first.checkpoint = dir / "checkpoint.bin";
  first.final_state = dir / "resumed.bin";
  int checks = 0;
  first.stop_requested = [&] { return ++checks == 3; };
  EXPECT_THROW(study::run_chute(c, first), run::Interrupted);
  ASSERT_TRUE(fs::exists(first.checkpoint));
  EXPECT_FALSE(fs::exists(first.final_state));
  study::RunOptions second = first;
  second.stop_requested = {};
  second.resume = true;
  const study::ChuteResult resumed = study::run_chute(c, second);
  EXPECT_TRUE(bytes_in(dir / "whole.bin") == bytes_in(dir / "resumed.bin")) << "the final states differ";
  EXPECT_EQ(resumed.steps, reference.steps);
  EXPECT_EQ(resumed.mu_eff, reference.mu_eff);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace centridem

int main(int argc, char** argv) {
  centridem::parallel::start_mpi(&argc, &argv);
  centridem::parallel::split_world();  // collective the first time
  ::testing::InitGoogleTest(&argc, argv);
  // Only process 0 reports; every process runs every test (they are collective).
  if (centridem::this_process() != 0) {
    auto& listeners = ::testing::UnitTest::GetInstance()->listeners();
    delete listeners.Release(listeners.default_result_printer());
  }
  const int failed = RUN_ALL_TESTS();
  int any = failed;
  MPI_Allreduce(MPI_IN_PLACE, &any, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  MPI_Finalize();
  return any;
}
