// Whole-run benchmark: the reference study's chute (7956 flowing particles, 20 d x 10 d,
// default case) flowing at N = 50, timed over K steps for each scenario and thread count.
//
// Set-up, untimed: the chute is built and compacted once (see bench_support.hpp; ~5.8e4
// steps, one to two minutes on one core) and the packing cached in
// /tmp/centridem-bench-packing.bin for later runs (delete it to compact anew); then, per
// scenario, the flow field is switched on and the flow given W steps to get going.
// The timed part of each benchmark starts from a copy of that flowing state.
//
// Environment:
//   CENTRIDEM_BENCH_STEPS   K, steps timed per benchmark (default 2000)
//   CENTRIDEM_BENCH_WARMUP  W, flow steps before timing, per scenario (default 10000)
//   OMP_NUM_THREADS         threads for the set-up (default 1: on a shared machine one busy
//                           core stalls every OpenMP barrier, and the set-up is the long part)
// Besides Google Benchmark's table, stdout ends with one line per benchmark:
//   pss SCENARIO THREADS PARTICLE_STEPS_PER_SECOND
// On a shared machine the CPU column (whole process) tells whether the threads had their
// cores: under load, libgomp's spinning waiters take the core a late thread needs and
// 2-thread steps slow down many times; OMP_WAIT_POLICY=passive avoids that.
#include <benchmark/benchmark.h>
#include <omp.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "bench_support.hpp"
#include "centridem/engine/engine.hpp"
#include "centridem/io/case.hpp"
#include "centridem/scenario/chute.hpp"

namespace {

using namespace centridem;
using Clock = std::chrono::steady_clock;

const std::filesystem::path packing_cache = "/tmp/centridem-bench-packing.bin";
const Scenario scenarios[] = {Scenario::ng, Scenario::centrifugal_coriolis};

long long env_steps(const char* name, long long fallback) {
  const char* v = std::getenv(name);
  if (!v || !*v) return fallback;
  char* end = nullptr;
  const long long n = std::strtoll(v, &end, 10);
  if (*end || n <= 0) {
    std::fprintf(stderr, "%s=%s: expected a positive integer\n", name, v);
    std::exit(2);
  }
  return n;
}

int setup_threads = 1;  // OpenMP threads for compaction and warm-up

io::Case study_case(Scenario sc) {
  return io::parse_case("", "bench_whole_run", {"field.N=50", "field.scenario=" + std::string(scenario_name(sc))});
}

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// The particles' (radius, fixed) in a canonical order: the engine reorders the particles
// along its space-filling curve, so a saved packing holds the case's particles permuted.
std::vector<std::pair<double, std::uint8_t>> sorted_kinds(const Particles& p) {
  std::vector<std::pair<double, std::uint8_t>> kinds;
  for (std::size_t i = 0; i < p.size(); ++i) kinds.emplace_back(p.radius[i], p.fixed[i]);
  std::sort(kinds.begin(), kinds.end());
  return kinds;
}

// The cache is used only if it holds the particles build_chute gives for this case (same
// count, radii and base, in any order), so a changed case or format just rebuilds it.
bool load_cached_packing(System& s) {
  if (!std::filesystem::exists(packing_cache)) return false;
  System cached = s;
  try {
    scenario::load_packing(cached, packing_cache);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ignoring the packing cache: %s\n", e.what());
    return false;
  }
  if (sorted_kinds(cached.particles) != sorted_kinds(s.particles)) {
    std::fprintf(stderr, "ignoring the packing cache %s: made for another case\n", packing_cache.c_str());
    return false;
  }
  s.particles = std::move(cached.particles);
  return true;
}

// The compacted sample, at rest, under its compaction field.
const System& settled() {
  static const System s = [] {
    const io::Case c = study_case(Scenario::ng);
    System sys = scenario::build_chute(c);
    if (load_cached_packing(sys)) {
      std::fprintf(stderr, "packing: loaded %s (%zu particles)\n", packing_cache.c_str(), sys.particles.size());
      return sys;
    }
    omp_set_num_threads(setup_threads);
    const auto t0 = Clock::now();
    Engine engine(sys, c.run.skin_d * c.material.diameter);
    const auto r = bench::compact(engine, c, 100000, 1e-3);
    std::fprintf(stderr, "packing: compacted %zu particles in %lld steps (%.1f s, %d threads), KE %.2g m N g d\n",
                 sys.particles.size(), r.steps, seconds_since(t0), setup_threads, r.kinetic_energy);
    try {
      scenario::save_packing(sys, packing_cache);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "cannot cache the packing: %s\n", e.what());
    }
    return sys;
  }();
  return s;
}

// The flowing state of a scenario after the warm-up, made on first use.
const System& flowing(Scenario sc) {
  static std::map<Scenario, System> states;
  if (auto it = states.find(sc); it != states.end()) return it->second;
  const io::Case c = study_case(sc);
  System s = settled();
  const double H0 = bench::flow_height(c, s);
  scenario::apply_flow_field(s, c, H0);
  s.time = 0;
  s.step = 0;
  omp_set_num_threads(setup_threads);
  const long long warmup = env_steps("CENTRIDEM_BENCH_WARMUP", 10000);
  const auto t0 = Clock::now();
  {
    Engine engine(s, c.run.skin_d * c.material.diameter);
    engine.run(warmup);
  }
  double ux = 0.0;
  for (std::size_t i = 0; i < s.particles.size(); ++i)
    if (!s.particles.fixed[i]) ux += s.particles.vx[i];
  ux /= static_cast<double>(s.particles.flowing_count());
  std::fprintf(stderr, "%s: H0 = %.2f d, warm-up %lld steps (%.2g s simulated) in %.1f s, mean u_x %.3g m/s\n",
               std::string(scenario_name(sc)).c_str(), H0 / c.material.diameter, warmup, s.time, seconds_since(t0), ux);
  return states.emplace(sc, std::move(s)).first->second;
}

void BM_WholeRun(benchmark::State& state, Scenario sc) {
  const io::Case c = study_case(sc);
  System s = flowing(sc);
  const int threads = static_cast<int>(state.range(0));
  omp_set_num_threads(threads);
  Engine engine(s, c.run.skin_d * c.material.diameter);
  for (auto _ : state) engine.step();
  const double flowing_count = static_cast<double>(s.particles.flowing_count());
  const double particle_steps = static_cast<double>(state.iterations()) * flowing_count;
  state.SetLabel(std::string(scenario_name(sc)));
  state.counters["threads"] = threads;
  state.counters["particle_steps"] = benchmark::Counter(particle_steps, benchmark::Counter::kIsRate);
  // Inverted rate: seconds per particle-step, shown as e.g. "150ns".
  state.counters["time_per_particle_step"] =
      benchmark::Counter(particle_steps, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["contacts_per_particle"] = static_cast<double>(engine.contact_count()) / flowing_count;
}

// The console table, plus the results kept for the `pss` lines.
class Reporter : public benchmark::ConsoleReporter {
 public:
  struct Row {
    std::string scenario;
    int threads;
    double pss;
  };
  std::vector<Row> rows;

  // No colour codes when stdout is a pipe or a file.
  Reporter() : ConsoleReporter(isatty(STDOUT_FILENO) ? OO_Color : OO_None) {}
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& r : runs) {
      if (r.error_occurred || r.run_type != Run::RT_Iteration) continue;
      rows.push_back({r.report_label, static_cast<int>(r.counters.at("threads").value), r.counters.at("particle_steps").value});
    }
  }
};

}  // namespace

int main(int argc, char** argv) {
  if (std::getenv("OMP_NUM_THREADS")) setup_threads = omp_get_max_threads();
  const long long steps = env_steps("CENTRIDEM_BENCH_STEPS", 2000);
  for (Scenario sc : scenarios) {
    const std::string name = "whole_run/" + std::string(scenario_name(sc));
    // Rates use real time: the main thread's CPU time would miss the other thread's work.
    // The CPU column is the whole process's (see the note at the top).
    benchmark::RegisterBenchmark(name.c_str(), BM_WholeRun, sc)
        ->ArgName("threads")
        ->Arg(1)
        ->Arg(2)
        ->Iterations(steps)
        ->UseRealTime()
        ->MeasureProcessCPUTime()
        ->Unit(benchmark::kMillisecond);
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  Reporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  for (const auto& r : reporter.rows) std::printf("pss %s %d %.0f\n", r.scenario.c_str(), r.threads, r.pss);
  return 0;
}
