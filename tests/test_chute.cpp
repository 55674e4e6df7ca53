// The chute sample: same seed same packing, determinism, the static basal force balance,
// packing files, and an end-to-end run writing every documented output.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <nlohmann/json.hpp>
#include <omp.h>

#include "centridem/engine/engine.hpp"
#include "centridem/io/case.hpp"
#include "centridem/scenario/chute.hpp"
#include "centridem/study/case_info.hpp"
#include "centridem/study/chute_run.hpp"
#include "helpers.hpp"

#if defined(__GLIBC__)
#include <malloc.h>
#endif
// Whether AddressSanitizer (which replaces glibc's allocator) is on: GCC's macro or clang's
// feature test.
#if defined(__SANITIZE_ADDRESS__)
#define CENTRIDEM_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define CENTRIDEM_TEST_ASAN 1
#endif
#endif

using namespace centridem;

namespace {

// A small chute: 300 particles in a 6 d x 4 d box, quick to settle.
io::Case small_case(std::vector<std::string> extra = {}) {
  std::vector<std::string> sets{"domain.length_x_d=6", "domain.length_z_d=4", "domain.flowing_particles=300",
                                "domain.top_wall_d=60"};
  sets.insert(sets.end(), extra.begin(), extra.end());
  return io::parse_case("", "small.toml", sets);
}

bool same_bits(const Particles& a, const Particles& b) {
  auto eq = [](const std::vector<double>& u, const std::vector<double>& v) {
    return u.size() == v.size() && std::memcmp(u.data(), v.data(), u.size() * sizeof(double)) == 0;
  };
  return eq(a.x, b.x) && eq(a.y, b.y) && eq(a.z, b.z) && eq(a.vx, b.vx) && eq(a.vy, b.vy) && eq(a.vz, b.vz) &&
         eq(a.wx, b.wx) && eq(a.wy, b.wy) && eq(a.wz, b.wz) && eq(a.radius, b.radius);
}

}  // namespace

TEST(Chute, SameSeedSamePackingOtherSeedOtherPacking) {
  const System a = scenario::build_chute(small_case());
  const System b = scenario::build_chute(small_case());
  const System c = scenario::build_chute(small_case({"run.seed=2"}));
  EXPECT_TRUE(same_bits(a.particles, b.particles));
  EXPECT_FALSE(same_bits(a.particles, c.particles));
  EXPECT_EQ(a.particles.flowing_count(), 300u);
  // The rough base: fixed particles within [0, 1.2 d], none overlapping another.
  const double d = 1e-4;
  std::size_t base = 0;
  for (std::size_t i = 0; i < a.particles.size(); ++i) {
    if (!a.particles.fixed[i]) continue;
    ++base;
    EXPECT_GE(a.particles.y[i] - a.particles.radius[i], -1e-15);
    EXPECT_LE(a.particles.y[i] + a.particles.radius[i], 1.2 * d + 1e-15);
  }
  EXPECT_GT(base, 10u);  // 2D random sequential addition covers about 55% of the area
  for (std::size_t i = 0; i < a.particles.size(); ++i)
    for (std::size_t j = i + 1; j < a.particles.size(); ++j)
      ASSERT_GE(norm(a.box.minimum_image(a.particles.position(j) - a.particles.position(i))),
                a.particles.radius[i] + a.particles.radius[j]);
}

TEST(Chute, SettledPileWeighsItsMassOnTheBase) {
  // At rest under (0, -g cos zeta, 0) the base carries the whole weight and no shear.
  const io::Case c = small_case({"run.settle_tolerance=1e-5"});
  System s = scenario::build_chute(c);
  Engine engine(s, c.run.skin_d * c.material.diameter);
  const auto settled = scenario::settle(engine, c);
  ASSERT_TRUE(settled.converged);
  RecordProperty("settle_time", std::to_string(settled.time));
  const double weight = s.particles.flowing_mass() * standard_gravity * std::cos(scenario::slope_radians(c));
  Vec3 mean{};
  const int steps = 20000;
  for (int k = 0; k < steps; ++k) {
    engine.step();
    mean += engine.base_force() / steps;
  }
  EXPECT_NEAR(-mean.y / weight, 1.0, 1e-3);
  EXPECT_LT(std::abs(mean.x) / weight, 1e-3);
  EXPECT_LT(std::abs(mean.z) / weight, 1e-3);
}

// A run ends with its profile fits: one that cannot be made costs that model's I, never the
// run's summary (a flow measured far from steady made the article model's Gauss-Newton give up).
TEST(ProfileFit, AFitThatFailsIsReportedAsNaNInsteadOfThrowing) {
  theory::FlowParams fp;
  fp.h = 36e-3;
  fp.d = 1e-3;
  fp.phi = 0.57;
  fp.slope = 24.0 * std::numbers::pi / 180.0;
  fp.g_eff = 50 * 9.81;
  fp.omega = 84.0;
  std::vector<double> y, u;
  for (int k = 1; k <= 30; ++k) {
    y.push_back(fp.h * k / 30.0);
    u.push_back(theory::bagnold_velocity(y.back(), 0.17, fp));
  }
  const theory::FitResult fitted = study::fit_profile("bagnold", y, u, fp);
  EXPECT_NEAR(fitted.I, 0.17, 1e-9);
  EXPECT_NEAR(fitted.r2, 1.0, 1e-12);

  // Every point above the flow: no model can be fitted.
  const std::vector<double> above{2 * fp.h, 3 * fp.h}, speeds{1.0, 1.1};
  for (const char* model : {"bagnold", "local", "article", "column"}) {
    SCOPED_TRACE(model);
    const theory::FitResult f = study::fit_profile(model, above, speeds, fp);
    EXPECT_EQ(f.model, model);
    EXPECT_TRUE(std::isnan(f.I));
    EXPECT_TRUE(std::isnan(f.I_error));
    EXPECT_TRUE(std::isnan(f.r2));
  }
  // A name that is no model is the caller's error, not the profile's.
  EXPECT_THROW(study::fit_profile("linear", y, u, fp), std::invalid_argument);
}

// The balance the runs report (study::body_force_balance): the field at the flowing mass's
// centre plus Coriolis at its mean velocity. In the rotating frame the axis is at distance R
// above the base centre C, perpendicular to the slope, so a centre at height y above C feels
// omega^2 (R sin zeta, y - R cos zeta) in slope axes, and a velocity V down the slope adds
// -2 omega V to a_y.
TEST(BodyForce, BalanceOfTheFieldAtTheCentreOfMass) {
  const double zeta = 24 * std::numbers::pi / 180, H0 = 0.003, N = 20;
  const auto ng = study::body_force_balance(small_case({"field.scenario=Ng", "field.N=20"}), H0, {1e-3, 2e-3, 0}, {3, 0, 0});
  EXPECT_NEAR(ng.force_ratio, 1.0, 1e-14);
  EXPECT_NEAR(ng.mu, std::tan(zeta), 1e-14);
  for (const char* scenario : {"centrifugal", "centrifugal+coriolis"}) {
    const io::Case c = small_case({std::string("field.scenario=") + scenario, "field.N=20", "field.log_R_over_H0=2"});
    const double R = H0 * std::exp(2.0), y = 0.4 * H0, V = 1.5;
    const Vec3 C = scenario::chute_layout(c).base_centre;
    const auto b = study::body_force_balance(c, H0, C + Vec3{0, y, 0}, {V, 0, 0});
    const double omega = std::sqrt(N * standard_gravity / R);
    const double coriolis = c.field.scenario == Scenario::centrifugal_coriolis ? 2 * omega * V : 0.0;
    const double ax = omega * omega * R * std::sin(zeta), ay = omega * omega * (y - R * std::cos(zeta)) - coriolis;
    EXPECT_NEAR(b.force_ratio, std::hypot(ax, ay) / (N * standard_gravity), 1e-12) << scenario;
    EXPECT_NEAR(b.mu, ax / std::abs(ay), 1e-12) << scenario;
  }
}

// A pile settled in a strongly curved centrifugal field (R = 7.4 H0) weighs on the base what
// body_force_balance says from its centre of mass: a few percent less than m N g, and leaning
// further down the slope than tan(zeta). It still creeps a little after the field changed,
// so the balance counts the change of its momentum P too: F_base = m a - dP/dt.
TEST(BodyForce, SettledPileInACurvedFieldWeighsWhatItsCentreOfMassSays) {
  const io::Case c = small_case({"run.settle_tolerance=1e-5", "field.slope_deg=10", "field.scenario=centrifugal",
                                 "field.N=1", "field.log_R_over_H0=2"});
  System s = scenario::build_chute(c);
  Engine engine(s, c.run.skin_d * c.material.diameter);
  ASSERT_TRUE(scenario::settle(engine, c).converged);
  const double H0 = 20 * c.material.diameter;
  scenario::apply_flow_field(s, c, H0);
  engine.refresh();
  engine.run(20000);  // settles again under the new field
  const double mass = s.particles.flowing_mass();
  const Vec3 p0 = mass * study::flowing_centre(s.particles).second;
  Vec3 force{}, centre{};
  const int steps = 20000, every = 50;
  for (int k = 0; k < steps; ++k) {
    if (k % every == 0) centre += study::flowing_centre(s.particles).first / (steps / every);
    engine.step();
    force += engine.base_force() / steps;
  }
  const Vec3 momentum_rate = (mass * study::flowing_centre(s.particles).second - p0) / (steps * s.dt);
  const auto b = study::body_force_balance(c, H0, centre, {});
  const Vec3 expected = b.force_ratio * mass * c.field.N * standard_gravity *
                        Vec3{b.mu, -1.0, 0.0} / std::hypot(b.mu, 1.0) - momentum_rate;
  EXPECT_LT(b.force_ratio, 0.99);  // far from the uniform field's 1: the test means something
  EXPECT_GT(b.mu, std::tan(10 * std::numbers::pi / 180) * 1.005);
  EXPECT_NEAR(norm(force) / norm(expected), 1.0, 1e-3);
  EXPECT_NEAR(force.x / std::abs(force.y), expected.x / std::abs(expected.y), 1e-3);
  EXPECT_LT(std::abs(force.z) / norm(expected), 1e-3);
}

// By dimensional analysis a chute in any of the three fields depends on N only through the
// stiffness number kappa = k d / (m N g), restitution, friction, slope and dt / t_c being fixed:
// the case (N, k) and the case (N / a, k / a) are one flow, its times stretched by sqrt(a) and
// its velocities shrunk by it. So the engine must hold no scale of its own (a speed threshold,
// a length in metres): the same steps from the same packing give the same positions. This is
// also why, in the Ng field, any change of the rheology with N is a change with kappa.
TEST(Scaling, TheFlowDependsOnNOnlyThroughTheStiffnessNumber) {
  const io::Case settle_case = small_case({"run.settle_tolerance=1e-3"});
  System packed = scenario::build_chute(settle_case);
  {
    Engine engine(packed, settle_case.run.skin_d * settle_case.material.diameter);
    ASSERT_TRUE(scenario::settle(engine, settle_case).converged);
  }
  for (std::size_t i = 0; i < packed.particles.size(); ++i) {  // at rest in both cases' units
    packed.particles.set_velocity(i, {});
    packed.particles.set_spin(i, {});
  }
  const auto packing = centridem::testing::test_path("scaling-packing.bin");
  scenario::save_packing(packed, packing);
  const double a = 50, H0 = 15 * settle_case.material.diameter;
  for (const char* field : {"Ng", "centrifugal", "centrifugal+coriolis"}) {
    auto flow = [&](double N, double k) {
      const io::Case c = small_case({std::string("field.scenario=") + field, "field.N=" + std::to_string(N),
                                     "material.stiffness=" + std::to_string(k), "field.log_R_over_H0=3"});
      System s = scenario::chute_system(c);
      scenario::load_packing(s, packing);
      scenario::apply_flow_field(s, c, H0);
      Engine engine(s, c.run.skin_d * c.material.diameter);
      engine.run(4000);
      return std::pair{s.dt, s.particles};
    };
    const auto [dt_strong, strong] = flow(a, 100);
    const auto [dt_weak, weak] = flow(1, 100 / a);
    EXPECT_NEAR(dt_weak / dt_strong, std::sqrt(a), 1e-12 * std::sqrt(a)) << field;
    double dx = 0, dv = 0, v = 0;
    for (std::size_t i = 0; i < strong.size(); ++i) {
      dx = std::max(dx, norm(strong.position(i) - weak.position(i)));
      dv = std::max(dv, norm(strong.velocity(i) - std::sqrt(a) * weak.velocity(i)));
      v = std::max(v, norm(strong.velocity(i)));
    }
    EXPECT_GT(v, 1e-3) << field;  // the pile has started to flow
    EXPECT_LT(dx / settle_case.material.diameter, 1e-9) << field;  // rounding: measured 1e-12
    EXPECT_LT(dv / v, 1e-8) << field;                              // measured 1e-10
  }
  std::filesystem::remove(packing);
}

TEST(Chute, SameCaseSameThreadsSameBits) {
  const io::Case c = small_case();
  for (int threads : {1, 2}) {
    omp_set_num_threads(threads);
    auto run = [&] {
      System s = scenario::build_chute(c);
      Engine engine(s, c.run.skin_d * c.material.diameter);
      engine.run(3000);
      scenario::apply_flow_field(s, small_case({"field.N=20", "field.log_R_over_H0=3"}), 20 * c.material.diameter);
      engine.refresh();
      engine.run(2000);
      return s.particles;
    };
    EXPECT_TRUE(same_bits(run(), run())) << threads << " threads";
  }
  omp_set_num_threads(omp_get_num_procs());
}

TEST(MeasurementStart, OnlyTheDetectorCallsAFlowSteady) {
  study::ChuteResult r;
  r.steady_time = 0.3;
  r.surface_drift = -0.031;
  r.surface_drift_error = 0.004;
  const io::Case fixed = small_case({"run.steady=\"fixed\""});
  const io::Case detect = small_case({"run.steady=\"detect\""});
  r.steady = true;  // what a checkpoint of an older build says of a fixed start
  EXPECT_EQ(study::measurement_start(fixed, r), "fixed");
  EXPECT_EQ(study::measurement_start_text(fixed, r),
            "fixed at 0.3 s of flow, steadiness not checked (u(h) drifted -3.1% +/- 0.4% while measured)");
  EXPECT_EQ(study::measurement_start(detect, r), "detected");
  EXPECT_EQ(study::measurement_start_text(detect, r).rfind("steady (detected) at 0.3 s of flow", 0), 0u);
  r.steady = false;
  EXPECT_EQ(study::measurement_start(detect, r), "max_flow_time");
  r.surface_drift = std::nan("");
  EXPECT_EQ(study::measurement_start_text(detect, r), "NOT steady: max_flow_time reached at 0.3 s of flow");
}

TEST(Chute, PackingFileRoundTripsBitForBit) {
  const io::Case c = small_case();
  System s = scenario::build_chute(c);
  Engine engine(s, c.run.skin_d * c.material.diameter);
  engine.run(500);  // moving, so velocities and spins are not zero
  const auto file = centridem::testing::test_path("packing.bin");
  scenario::save_packing(s, file);
  System t = scenario::build_chute(small_case({"run.seed=5"}));
  scenario::load_packing(t, file);
  EXPECT_TRUE(same_bits(s.particles, t.particles));
  EXPECT_EQ(s.particles.mass, t.particles.mass);
  EXPECT_EQ(s.particles.inv_mass, t.particles.inv_mass);
  EXPECT_EQ(s.particles.fixed, t.particles.fixed);
  { std::ofstream(file, std::ios::binary) << "not a packing"; }
  EXPECT_THROW(scenario::load_packing(t, file), std::runtime_error);
  std::filesystem::remove(file);
}

TEST(CommandLine, TinyRunWritesEveryDocumentedOutput) {
  const auto dir = centridem::testing::test_path("run");
  std::filesystem::remove_all(dir);
  const std::string cmd = std::string(CENTRIDEM_EXE) + " run " + CENTRIDEM_SOURCE_DIR +
                          "/examples/quick.toml --out " + dir.string() +
                          " --set domain.flowing_particles=150 --set domain.length_x_d=5 --set domain.length_z_d=3"
                          " --set domain.top_wall_d=60 --set run.steady_time=0.004 --set run.measure_time=0.002"
                          " --set run.measure_snapshots=4 --set output.vtu_interval=0.002 --set output.plots=false"
                          " > " + (dir.string() + ".log") + " 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << "see " << dir.string() << ".log";
  for (const char* f : {"summary.json", "profiles.csv", "timeseries.csv", "case.toml", "packing.bin", "state.bin",
                        "snapshots.pvd"})
    EXPECT_TRUE(std::filesystem::exists(dir / f)) << f;
  std::ifstream in(dir / "summary.json");
  const auto j = nlohmann::json::parse(in);
  for (const char* key : {"mu_eff", "basal_force_ratio", "phi_star", "flow_height_d", "H0_d", "surface_velocity",
                          "u_star", "I_fit", "I_fit_r2", "steady_time", "particle_steps_per_second", "git_commit"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_GT(j["H0_d"].get<double>(), 5.0);
  EXPECT_LT(j["H0_d"].get<double>(), 15.0);
  EXPECT_EQ(j["fits"].size(), 4u);  // bagnold + three Coriolis models
  // quick.toml starts measuring at a fixed time: the summary says so and calls nothing steady.
  EXPECT_EQ(j["measurement_start"], "fixed");
  EXPECT_TRUE(j["steady"].is_null());
  EXPECT_EQ(j["measurement_start_text"].get<std::string>().rfind("fixed at 0.004 s of flow, steadiness not checked", 0), 0u)
      << j["measurement_start_text"];
  {
    std::ifstream log(dir.string() + ".log");
    const std::string printed((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
    EXPECT_NE(printed.find("from t = 0.0040 s: fixed at 0.004 s of flow, steadiness not checked"), std::string::npos)
        << printed;
    EXPECT_EQ(printed.find("steady: yes"), std::string::npos);
  }
  // A second run into the same folder is refused without --force, and the folder kept.
  const std::string again = std::string(CENTRIDEM_EXE) + " run " + CENTRIDEM_SOURCE_DIR + "/examples/quick.toml --out " +
                            dir.string() + " > /dev/null 2>&1";
  const int status = std::system(again.c_str());
  EXPECT_EQ(WEXITSTATUS(status), 2);
  EXPECT_TRUE(std::filesystem::exists(dir / "summary.json"));
  std::filesystem::remove_all(dir);
}

// The study's chute in its developed flow (ng_N50's final state): the heap that a System and
// its Engine hold after some steps on one thread stays under 1 kB per particle (issue 5), and
// `centridem info`'s estimate of the engine's arrays is not above it and not more than a
// third below. The measure is glibc's count of the bytes allocated in its main arena and by
// mmap: with one thread, everything (other threads allocate in arenas of their own).
// Sanitizers replace the allocator.
TEST(Memory, TheStudysChuteHoldsUnderOneKilobytePerParticle) {
#if !defined(__GLIBC__) || defined(CENTRIDEM_TEST_ASAN)
  GTEST_SKIP() << "needs glibc's malloc";
#else
  const io::Case c = io::parse_case("", "memory.toml", {"field.scenario=Ng", "field.N=50"});
  System start = scenario::build_chute(c);
  scenario::load_packing(start, std::string(CENTRIDEM_SOURCE_DIR) + "/docs/results/paper/ng_N50/state.bin");
  scenario::apply_flow_field(start, c, 0.0);
  auto heap = [] {
    const struct mallinfo2 m = mallinfo2();
    return static_cast<double>(m.uordblks + m.hblkhd);
  };
  omp_set_num_threads(1);
  const double before = heap();
  {
    System s = start;
    Engine engine(s, c.run.skin_d * c.material.diameter);
    engine.run(200);
    const double n = static_cast<double>(s.particles.size());
    const double held = (heap() - before) / n;
    const double entries = static_cast<double>(engine.neighbors().pair_count()) / n;
    const double estimate = study::memory_per_particle_bytes(entries, 1);
    std::cout << held << " bytes per particle held, " << estimate << " estimated (" << entries
              << " list entries per particle)\n";
    EXPECT_LT(held, 1024.0);
    EXPECT_LE(estimate, held);
    EXPECT_GT(estimate, 0.67 * held);
  }
  omp_set_num_threads(omp_get_num_procs());
#endif
}

// `centridem info --processes P`: the study's chute (8,000 flowing particles in a 20 d x 10 d
// box) cut across its depth at P = 2, the bed squeezed to H0, each particle owned once; the
// ghosts of a halo 2 r_max + skin thick on each side of the plane, about 1.3 d / H0 of the bed;
// and no grid of 1024 bricks two halos (2.6 d) thick in a bed H0 ~ 35 d deep and 20 d x 10 d
// across, which 7 x 13 x 3 = 273 would fit at most.
TEST(CaseInfo, ASplitPreviewCountsEachProcesssParticles) {
  const io::Case c = io::parse_case("", "split.toml", {});
  const study::SplitPreview two = study::preview_split(c, 2);
  EXPECT_TRUE(two.squeezed);
  EXPECT_EQ(two.bricks.count, (std::array<int, 3>{1, 2, 1}));
  ASSERT_EQ(two.counts.own.size(), 2u);
  EXPECT_EQ(two.counts.own[0] + two.counts.own[1], two.particles);
  const double d = c.material.diameter;
  EXPECT_NEAR(two.halo / d, 2 * 0.5 * (1 + c.material.polydispersity) + c.run.skin_d, 0.02);
  const double ghost_share = static_cast<double>(two.counts.ghosts[0] + two.counts.ghosts[1]) / two.particles;
  EXPECT_GT(ghost_share, 0.05);
  EXPECT_LT(ghost_share, 0.10);
  const std::string text = study::split_text(two, d);
  EXPECT_NE(text.find("1 x 2 x 1"), std::string::npos) << text;
  EXPECT_NE(text.find("enough particles per process"), std::string::npos) << text;
  const study::SplitPreview many = study::preview_split(c, 1024);
  EXPECT_LE(many.most_processes, 7 * 13 * 3);
  EXPECT_GE(many.most_processes, 4 * 8 * 2);
  EXPECT_NE(study::split_text(many, d).find("cannot split"), std::string::npos);
  EXPECT_THROW(study::preview_split(c, 0), std::invalid_argument);
}

// The steps `run` and `info` estimate: compaction from the free fall of the placement to
// run.settle_max_time, then a fixed flow and the measurement; none of the compaction when a
// packing is loaded. And the estimate's durations as a reader takes them.
TEST(CaseInfo, RunCostCountsEachPhase) {
  io::Case c = io::parse_case("", "cost.toml", {"run.steady=fixed", "run.steady_time=0.2", "run.measure_time=0.1",
                                                "run.settle_max_time=1.5"});
  const double dt = scenario::case_time_step(c);
  const auto layout = scenario::chute_layout(c);
  const double free_fall = std::sqrt(2 * (layout.fill_top - layout.base_top) /
                                     (standard_gravity * std::cos(scenario::slope_radians(c))));
  const study::RunCost cost = study::run_cost(c);
  EXPECT_NEAR(cost.steps_min * dt, free_fall + 0.3, 1e-9);
  EXPECT_NEAR(cost.steps_max * dt, 1.5 + 0.3, 1e-9);
  c.run.packing = "packing.bin";
  const study::RunCost loaded = study::run_cost(c);
  EXPECT_NEAR(loaded.steps_min * dt, 0.3, 1e-9);
  EXPECT_NEAR(loaded.steps_max * dt, 0.3, 1e-9);
  EXPECT_EQ(study::duration_text(45), "45 s");
  EXPECT_EQ(study::duration_text(720), "12 min");
  EXPECT_EQ(study::duration_text(3.5 * 3600), "3.5 h");
  EXPECT_EQ(study::duration_text(40 * 86400), "40 days");
}
