// `centridem design` (study/design.hpp): every figure against a hand computation for one
// typical beam centrifuge, the N <-> omega equivalence, the prototype scaling, each warning
// just below and just above its threshold, the per-radius I(N) power-law fits from a
// results.csv (without the rows measured from a fixed time), their interpolation in R/h, the
// Coriolis model the sweep's profiles choose over the rows every model fits (a model short of
// rows at a radius dropped), and bad inputs refused with a message naming the flag or key.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <algorithm>
#include <fstream>
#include <functional>
#include <limits>
#include <numbers>
#include <string>

#include "centridem/core/constants.hpp"
#include "centridem/io/case.hpp"
#include "centridem/study/design.hpp"
#include "centridem/theory/mu_i.hpp"
#include "helpers.hpp"

using namespace centridem;
using namespace centridem::study;

namespace fs = std::filesystem;

namespace {

constexpr double pi = std::numbers::pi;
constexpr double deg = pi / 180.0;

template <class T>
std::optional<DesignValue<T>> flag(T v, const char* name) {
  return DesignValue<T>{v, name};
}

// The typical beam centrifuge of docs/design.md: R = 4 m, N = 50, d = 1 mm, h = 37 mm,
// L = 1 m, slope 24 deg, phi 0.6, I 0.1, glass (2500 kg/m^3), compressive.
DesignSpec beam_flags() {
  DesignSpec s;
  s.radius = flag(4.0, "--radius");
  s.N = flag(50.0, "--N");
  s.diameter = flag(1e-3, "--diameter");
  s.depth = flag(0.037, "--depth");
  s.length = flag(1.0, "--length");
  s.density = flag(2500.0, "--density");
  return s;
}

DesignReport beam() { return compute_design(resolve_design(beam_flags())); }

// Hand computation of the beam (g = 9.81 m/s^2, cos 24 deg = 0.913545458, sin 24 deg =
// 0.406736643, tan 24 deg = 0.445228685):
//   omega = sqrt(50 * 9.81 / 4) = sqrt(122.625)                       = 11.0736173 rad/s
//   g_eff = 50 * 9.81                                                 = 490.5 m/s^2
//   u*^2  = 490.5 * 0.037 * 0.6 * 0.913545458                         = 9.94768784 m^2/s^2
//   u*                                                                = 3.15399554 m/s
//   u(h)  = (2/3)(0.1 * 37) u* = 2.46666667 * 3.15399554              = 7.77985566 m/s
//   <u>   = (2/5)(0.1 * 37) u* = 1.48 * 3.15399554                    = 4.66791339 m/s
//   Fr    = <u>/u* = (2/5)(0.1)(37)                                   = 1.48
//   u_co  = omega h^2 / d = 11.0736173 * 0.001369 / 0.001             = 15.1597821 m/s
//   u_co/u* = 15.1597821 / 3.15399554                                 = 4.80653251
//   k     = (1/3)(0.1)(0.6)(4.80653251)                               = 0.0961306502
//   u(h) local   = 7.77985566 * (1 + k)                               = 8.52773824 m/s
//   u(h) article = 7.77985566 * (1 - k)                               = 7.03197307 m/s
//   Delta u = (2/9)(0.1^2)(0.6)(37)(15.1597821) = 0.0493333 * 15.1597821 = 0.747882582 m/s
//   R/h   = 4 / 0.037                                                 = 108.108108
//   down-slope end: atan(1 * 0.913545458 / (8 + 0.406736643))         = 6.20189686 deg
//   up-slope end:   atan(0.913545458 / (8 - 0.406736643))             = 6.86028190 deg
//   surface: angle between (R sin, -R cos) = (1.62694657, -3.65418183) and
//            (1.62694657, 0.037 - 3.65418183); cross/dot -> atan2(0.0601970, 15.8661)
//                                                                     = 0.217400777 deg
//   |a_cf| over depth: |(1.62694657, -3.61718183)| = 3.96622737 -> (4 - 3.96622737)/4
//                                                                     = 0.00844315769
//   |a_cf| along the flume: the axis' foot is at x = -R sin = -1.627, outside [-0.5, 0.5], so
//     min at -L/2: |(1.12694657, -3.65418183)| = 3.82401012, max at +L/2:
//     |(2.12694657, -3.65418183)| = 4.22811383 -> (4.22811383 - 3.82401012)/4 = 0.101025927
//   local slope at the ends: 24 - 6.86028190 = 17.1397181, 24 + 6.20189686 = 30.2018969 deg
//   flow duration L/u(h) = 1 / 7.77985566                             = 0.128537089 s
//   particle weight: 2500 pi 1e-9 / 6 = 1.30899694e-6 kg, * 490.5     = 6.42062999e-4 N
//   basal normal stress rho phi g_eff h cos = 2500 * 9.94768784       = 24869.2196 Pa
//   basal shear stress 24869.2196 * 0.445228685                       = 11072.4900 Pa
constexpr double rel = 1e-8;  // the hand values above carry 9 digits

void expect_rel(double got, double want, double tol = rel) {
  EXPECT_NEAR(got, want, tol * std::abs(want)) << "got " << got << ", want " << want;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const io::CaseError& e) {
    return e.what();
  }
  return "";
}

void expect_mentions(const std::string& message, std::initializer_list<const char*> parts) {
  ASSERT_FALSE(message.empty()) << "the input was accepted";
  for (const char* p : parts)
    EXPECT_NE(message.find(p), std::string::npos) << "'" << p << "' missing from: " << message;
}

// A fresh folder under the system temp dir for files a test writes.
fs::path temp_dir(const std::string& name) {
  const fs::path dir = centridem::testing::test_path("design-" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void write(const fs::path& file, const std::string& text) {
  std::ofstream(file) << text;
}

// (1/3) phi u_co/u* per unit I for the beam: k = I times this.
double beam_k_per_I() {
  const double omega = std::sqrt(50 * standard_gravity / 4.0);
  const double u_star = std::sqrt(50 * standard_gravity * 0.037 * 0.6 * std::cos(24 * deg));
  return 0.6 * omega * 0.037 * 0.037 / 1e-3 / u_star / 3.0;
}

DesignReport beam_with(const std::function<void(DesignSpec&)>& change) {
  DesignSpec s = beam_flags();
  change(s);
  return compute_design(resolve_design(s));
}

}  // namespace

TEST(DesignBeam, FlowScales) {
  const DesignReport r = beam();
  expect_rel(r.in.omega, 11.0736173);
  expect_rel(r.flow.g_eff, 490.5, 1e-14);
  expect_rel(r.u_star, 3.15399554);
  expect_rel(r.surface_velocity, 7.77985566);
  expect_rel(r.mean_velocity, 4.66791339);
  expect_rel(r.froude, 1.48, 1e-12);
  EXPECT_EQ(r.in.inertial_number_source, "default");
  EXPECT_DOUBLE_EQ(r.in.inertial_number, 0.1);
  EXPECT_DOUBLE_EQ(r.in.phi, 0.6);
  EXPECT_DOUBLE_EQ(r.in.slope_deg, 24.0);
  EXPECT_EQ(r.in.sense, +1);
}

TEST(DesignBeam, Coriolis) {
  const DesignReport r = beam();
  expect_rel(r.u_co, 15.1597821);
  expect_rel(r.u_co_over_u_star, 4.80653251);
  expect_rel(r.coriolis_correction, 0.0961306502);
  expect_rel(r.surface_velocity_coriolis, 8.52773824);
  expect_rel(r.surface_velocity_coriolis_article, 7.03197307);
  expect_rel(r.delta_u_coriolis, 0.747882582);
  // The column model is numerical: the design reports the theory module's solution ...
  ASSERT_TRUE(r.surface_velocity_coriolis_ode);
  expect_rel(*r.surface_velocity_coriolis_ode, theory::ColumnSolution(0.1, r.flow).velocity(0.037), 1e-12);
  expect_rel(*r.coriolis_surface_ratio,
             2 * 11.0736173 * *r.surface_velocity_coriolis_ode / (490.5 * 0.913545458), 1e-8);
  // ... and more pressure than the local model (each layer carries the Coriolis load of
  // everything faster above it) makes it faster than the local closed form.
  EXPECT_GT(*r.surface_velocity_coriolis_ode, r.surface_velocity_coriolis);
  EXPECT_EQ(design_json(r)["coriolis_sense"], "compressive");
}

// To first order in k the column model gives u(h) = u_B (1 + 1.6 k): with u = u_B y* inside
// the pressure integral, int_y^h y* dy' = h (eta - (2/5) eta^(5/2)), eta = 1 - y/h, so
// p/rho = phi g_eff cos(zeta) h eta (1 + 4k (1 - (2/5) eta^(3/2))) (2 omega u_B = 4k g_eff cos zeta),
// and int_0^1 sqrt(eta) (1 + 2k - (4k/5) eta^(3/2)) d eta = (2/3)(1 + 2k) - 4k/15
// = (2/3)(1 + 1.6 k). The dilating sense flips the sign.
TEST(DesignBeam, ColumnModelFirstOrderInK) {
  for (int sense : {+1, -1}) {
    const double I = 1e-3 / beam_k_per_I();  // k = 1e-3
    const DesignReport r = beam_with([&](DesignSpec& s) {
      s.inertial_number = flag(I, "--inertial-number");
      s.sense = flag(sense, "--sense");
    });
    expect_rel(r.coriolis_correction, 1e-3, 1e-9);
    const double slope = (*r.surface_velocity_coriolis_ode / r.surface_velocity - 1.0) / r.coriolis_correction;
    EXPECT_NEAR(slope, 1.6 * sense, 5e-3) << "sense " << sense;
  }
}

TEST(DesignBeam, Curvature) {
  const DesignReport r = beam();
  expect_rel(r.R_over_h, 108.108108);
  EXPECT_TRUE(r.curvature_ok);
  expect_rel(r.curvature.deviation_downslope_end / deg, 6.20189686);
  expect_rel(r.curvature.deviation_upslope_end / deg, 6.86028190);
  expect_rel(r.curvature.deviation_surface / deg, 0.217400777, 1e-6);
  expect_rel(r.curvature.change_over_depth, 0.00844315769);
  expect_rel(r.curvature.change_along_flume, 0.101025927);
  const auto j = design_json(r);
  expect_rel(j["deviation_angle_deg"].get<double>(), 6.86028190);  // the larger, up-slope end
  expect_rel(j["slope_upslope_end_deg"].get<double>(), 17.1397181);
  expect_rel(j["slope_downslope_end_deg"].get<double>(), 30.2018969);
  expect_rel(j["acf_change_depth"].get<double>(), 0.00844315769);
  expect_rel(j["acf_change_length"].get<double>(), 0.101025927);
  EXPECT_EQ(j["curvature_ok"], true);
}

TEST(DesignBeam, PrototypeScaling) {
  const DesignReport r = beam();
  const auto j = design_json(r);
  // length x N, time x N, velocity 1:1, force x N^2, stress 1:1, N = 50
  expect_rel(j["prototype_depth"].get<double>(), 1.85, 1e-14);
  expect_rel(j["prototype_length"].get<double>(), 50.0, 1e-14);
  expect_rel(j["prototype_diameter"].get<double>(), 0.05, 1e-14);
  expect_rel(j["flow_duration"].get<double>(), 0.128537089);
  expect_rel(j["prototype_flow_duration"].get<double>(), 50 * 0.128537089);
  expect_rel(j["prototype_surface_velocity"].get<double>(), 7.77985566);
  expect_rel(j["particle_weight"].get<double>(), 6.42062999e-4);
  expect_rel(j["prototype_particle_weight"].get<double>(), 2500 * 6.42062999e-4);
  expect_rel(j["basal_normal_stress"].get<double>(), 24869.2196);
  expect_rel(j["prototype_basal_normal_stress"].get<double>(), 24869.2196);
  expect_rel(j["basal_shear_stress"].get<double>(), 11072.4900);
  expect_rel(j["prototype_basal_shear_stress"].get<double>(), 11072.4900);
  EXPECT_DOUBLE_EQ(j["scale_length"].get<double>(), 50);
  EXPECT_DOUBLE_EQ(j["scale_time"].get<double>(), 50);
  EXPECT_DOUBLE_EQ(j["scale_velocity"].get<double>(), 1);
  EXPECT_DOUBLE_EQ(j["scale_force"].get<double>(), 2500);
  EXPECT_DOUBLE_EQ(j["scale_stress"].get<double>(), 1);
  // The prototype grain's weight under 1 g is the model grain's under N g times N^2.
  expect_rel(j["prototype_particle_weight"].get<double>(), 2500 * pi * std::pow(50e-3, 3) / 6 * standard_gravity, 1e-12);
  // The prototype's u* under 1 g with depth N h equals the model's: velocity 1:1.
  expect_rel(std::sqrt(standard_gravity * 1.85 * 0.6 * std::cos(24 * deg)), r.u_star, 1e-12);
}

// Without --results the design's Coriolis figure is the constant-I local closed form, and the
// report says so.
TEST(DesignBeam, CoriolisModelWithoutResults) {
  const DesignReport r = beam();
  EXPECT_EQ(r.coriolis_model, theory::CoriolisModel::local);
  EXPECT_FALSE(r.coriolis_model_fits);
  expect_rel(r.coriolis_model_I, 0.1, 1e-15);
  expect_rel(*r.surface_velocity_coriolis_model, 8.52773824);
  const auto j = design_json(r);
  EXPECT_EQ(j["coriolis_model"], "local");
  EXPECT_EQ(j["coriolis_model_source"], "default: local (no --results)");
  EXPECT_TRUE(j["coriolis_model_mean_r2_article"].is_null());
  EXPECT_NE(design_table(r).find("(no --results: the constant-I closed form)"), std::string::npos);
}

TEST(DesignBeam, WarningsOfTheExample) {
  const DesignReport r = beam();
  ASSERT_EQ(r.warnings.size(), 2u);
  EXPECT_TRUE(r.has_warning("slope-variation"));  // 6.9 deg > 1 deg
  EXPECT_TRUE(r.has_warning("supercritical"));    // Fr = 1.48 > 1
  const auto j = design_json(r);
  ASSERT_EQ(j["warnings"].size(), 2u);
  EXPECT_EQ(j["warning_codes"][0], "slope-variation");
}

TEST(DesignBeam, JsonHasEveryDocumentedKeyAndNoNaN) {
  const auto j = design_json(beam());
  for (const char* key :
       {"u_star", "surface_velocity", "surface_velocity_coriolis", "surface_velocity_coriolis_ode",
        "surface_velocity_coriolis_article", "u_co_over_u_star", "coriolis_correction", "delta_u_coriolis",
        "delta_u_coriolis_ode", "froude", "omega", "N", "R_over_h", "coriolis_sense", "deviation_angle_deg",
        "acf_change_depth", "acf_change_length", "curvature_ok", "prototype_depth", "prototype_length",
        "prototype_diameter", "prototype_flow_duration", "warnings", "warning_codes", "inertial_number",
        "inertial_number_source", "results_fit_a", "results_fit_b", "results_fit_R_over_h", "coriolis_model",
        "coriolis_model_source", "coriolis_model_mean_r2", "coriolis_model_inertial_number",
        "surface_velocity_coriolis_model", "coriolis_model_fit_a"})
    EXPECT_TRUE(j.contains(key)) << key;
  for (const auto& [key, value] : j.items()) {
    EXPECT_FALSE(value.is_object()) << key << ": the object is flat";
    if (value.is_number_float()) {
      EXPECT_TRUE(std::isfinite(value.get<double>())) << key;
    }
  }
}

TEST(DesignBeam, TableHasEveryGroupWithUnits) {
  const std::string t = design_table(beam());
  for (const char* part : {"inputs\n", "flow scales", "Coriolis (compressive", "curvature\n", "prototype equivalents",
                           "warnings\n", "[supercritical]", "3.154  m/s", "108.1  -", "6.86  deg", "1.85  m"})
    EXPECT_NE(t.find(part), std::string::npos) << part << " missing from\n" << t;
}

TEST(DesignInputs, NAndOmegaAreEquivalent) {
  const DesignReport by_N = beam();
  const DesignReport by_omega = beam_with([](DesignSpec& s) {
    s.N.reset();
    s.omega = flag(std::sqrt(50 * standard_gravity / 4.0), "--omega");
  });
  expect_rel(by_omega.in.N, 50.0, 1e-14);  // N = omega^2 R / g
  expect_rel(by_omega.u_star, by_N.u_star, 1e-14);
  expect_rel(by_omega.surface_velocity_coriolis, by_N.surface_velocity_coriolis, 1e-14);
  expect_rel(*by_omega.surface_velocity_coriolis_ode, *by_N.surface_velocity_coriolis_ode, 1e-12);
  // omega = 10 rad/s at R = 4 m: N = 100 * 4 / 9.81 = 40.7747197
  const DesignReport ten = beam_with([](DesignSpec& s) {
    s.N.reset();
    s.omega = flag(10.0, "--omega");
  });
  expect_rel(ten.in.N, 40.7747197);
}

TEST(DesignInputs, FlagsOverrideTheFile) {
  const DesignSpec file = parse_design_toml("radius = 2.0\nN = 10\nslope = 30\nsense = \"dilating\"\n"
                                            "diameter = 1e-3\ndepth = 0.037\nlength = 1\ninertial_number = 0.2\n",
                                            "plan.toml");
  DesignSpec flags;
  flags.radius = flag(4.0, "--radius");
  flags.omega = flag(10.0, "--omega");  // replaces the file's N: the pair is taken from the flags
  const DesignInput in = resolve_design(flags, file);
  EXPECT_DOUBLE_EQ(in.radius, 4.0);
  EXPECT_DOUBLE_EQ(in.omega, 10.0);
  EXPECT_DOUBLE_EQ(in.slope_deg, 30.0);
  EXPECT_EQ(in.sense, -1);
  EXPECT_DOUBLE_EQ(in.inertial_number, 0.2);
  EXPECT_EQ(in.inertial_number_source, "given");
}

TEST(DesignInputs, ExampleFileIsTheBeam) {
  const DesignSpec file = load_design_file(fs::path(CENTRIDEM_SOURCE_DIR) / "examples/design-beam.toml");
  const DesignReport r = compute_design(resolve_design({}, file));
  const DesignReport b = beam();
  EXPECT_DOUBLE_EQ(r.surface_velocity_coriolis, b.surface_velocity_coriolis);
  EXPECT_DOUBLE_EQ(r.basal_normal_stress, b.basal_normal_stress);
  EXPECT_DOUBLE_EQ(r.curvature.deviation_upslope_end, b.curvature.deviation_upslope_end);
}

TEST(DesignInputs, Sense) {
  EXPECT_EQ(parse_sense("+1"), 1);
  EXPECT_EQ(parse_sense("1"), 1);
  EXPECT_EQ(parse_sense("compressive"), 1);
  EXPECT_EQ(parse_sense("-1"), -1);
  EXPECT_EQ(parse_sense("dilating"), -1);
  EXPECT_FALSE(parse_sense("0"));
  EXPECT_FALSE(parse_sense("2"));
  const DesignReport r = beam_with([](DesignSpec& s) { s.sense = flag(-1, "--sense"); });
  EXPECT_EQ(design_json(r)["coriolis_sense"], "dilating");
  expect_rel(r.surface_velocity_coriolis, 7.03197307);  // the local model takes the minus sign
  expect_rel(r.delta_u_coriolis, -0.747882582);
}

TEST(DesignInputs, BadFlagsNameTheFlag) {
  using Change = std::function<void(DesignSpec&)>;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<std::pair<Change, std::vector<const char*>>> cases = {
      {[](DesignSpec& s) { s.radius = flag(-1.0, "--radius"); }, {"--radius", "-1", "> 0", "m"}},
      {[](DesignSpec& s) { s.radius.reset(); }, {"--radius", "required"}},
      {[&](DesignSpec& s) { s.radius = flag(nan, "--radius"); }, {"--radius", "nan"}},
      {[](DesignSpec& s) { s.N = flag(0.0, "--N"); }, {"--N", "0", "> 0"}},
      {[](DesignSpec& s) { s.N.reset(); s.omega = flag(-2.0, "--omega"); }, {"--omega", "-2", "rad/s"}},
      {[](DesignSpec& s) { s.omega = flag(2.0, "--omega"); }, {"--N and --omega", "exactly one"}},
      {[](DesignSpec& s) { s.N.reset(); }, {"--N or --omega", "required"}},
      {[](DesignSpec& s) { s.sense = flag(0, "--sense"); }, {"--sense", "+1 or -1"}},
      {[](DesignSpec& s) { s.slope_deg = flag(0.0, "--slope"); }, {"--slope", "0 < slope < 90", "deg"}},
      {[](DesignSpec& s) { s.slope_deg = flag(90.0, "--slope"); }, {"--slope", "90"}},
      {[](DesignSpec& s) { s.diameter = flag(0.0, "--diameter"); }, {"--diameter", "> 0"}},
      {[](DesignSpec& s) { s.diameter.reset(); }, {"--diameter", "required"}},
      {[](DesignSpec& s) { s.depth = flag(-0.1, "--depth"); }, {"--depth", "> 0"}},
      {[](DesignSpec& s) { s.depth = flag(5e-4, "--depth"); }, {"--depth", "0.0005", "diameter"}},
      {[](DesignSpec& s) { s.depth = flag(4.0, "--depth"); }, {"--depth", "radius"}},
      {[](DesignSpec& s) { s.length = flag(0.0, "--length"); }, {"--length", "> 0"}},
      {[](DesignSpec& s) { s.length.reset(); }, {"--length", "required"}},
      {[](DesignSpec& s) { s.phi = flag(0.0, "--phi"); }, {"--phi", "0 < phi <= 0.74"}},
      {[](DesignSpec& s) { s.phi = flag(0.75, "--phi"); }, {"--phi", "0.75"}},
      {[](DesignSpec& s) { s.inertial_number = flag(0.0, "--inertial-number"); }, {"--inertial-number", "> 0"}},
      {[](DesignSpec& s) { s.density = flag(-5.0, "--density"); }, {"--density", "kg/m^3"}},
      {[](DesignSpec& s) {
         s.inertial_number = flag(0.1, "--inertial-number");
         s.results = flag(fs::path("results.csv"), "--results");
       },
       {"--inertial-number and --results"}},
      {[](DesignSpec& s) { s.scenario = flag(std::string("Ng"), "--scenario"); }, {"--scenario", "--results"}},
      {[](DesignSpec& s) { s.results = flag(fs::path("/nonexistent/results.csv"), "--results"); },
       {"--results", "/nonexistent/results.csv", "does not exist"}},
  };
  for (const auto& entry : cases) {
    const auto& change = entry.first;
    const auto& parts = entry.second;
    const std::string msg = error_of([&] { beam_with(change); });
    ASSERT_FALSE(msg.empty()) << "accepted; expected an error mentioning " << parts.front();
    for (const char* p : parts) EXPECT_NE(msg.find(p), std::string::npos) << "'" << p << "' missing from: " << msg;
  }
}

TEST(DesignInputs, BadFileNamesTheKey) {
  auto parse = [](const std::string& text) { return error_of([&] { parse_design_toml(text, "plan.toml"); }); };
  expect_mentions(parse("radus = 4\n"), {"plan.toml", "radus", "unknown key", "did you mean 'radius'"});
  expect_mentions(parse("radius = \"four\"\n"), {"plan.toml: radius", "a number", "string"});
  expect_mentions(parse("sense = 3\n"), {"plan.toml: sense", "+1"});
  expect_mentions(parse("radius = \n"), {"plan.toml", "TOML syntax error"});
  expect_mentions(parse("[design]\nradius = 4\n"), {"plan.toml: design", "unknown key"});
  // Range errors of file values name the file and key, not a flag.
  const DesignSpec file = parse_design_toml("radius = -4\n", "plan.toml");
  EXPECT_NO_THROW(resolve_design(beam_flags(), file));  // the flag wins over the bad file value
  DesignSpec flags = beam_flags();
  flags.radius.reset();
  expect_mentions(error_of([&] { resolve_design(flags, file); }), {"plan.toml: radius", "-4"});
  expect_mentions(error_of([] { load_design_file("/nonexistent/plan.toml"); }), {"--file", "does not exist"});
  // A relative results path in a file is relative to the file's folder.
  const DesignSpec rel = parse_design_toml("results = \"sweep/results.csv\"\n", "dir/plan.toml", "dir");
  EXPECT_EQ(rel.results->value, fs::path("dir/sweep/results.csv"));
  EXPECT_EQ(rel.results->origin, "dir/plan.toml: results");
}

// ---- warnings, each just below and just above its threshold ------------------------------

TEST(DesignWarnings, CurvatureAtRoverH50) {
  // h = 1/32 m is exact in binary, so R = 50 h = 1.5625 m gives R/h = 50 exactly: ok.
  auto at = [](double R) {
    return beam_with([&](DesignSpec& s) {
      s.depth = flag(0.03125, "--depth");
      s.radius = flag(R, "--radius");
    });
  };
  EXPECT_FALSE(at(1.5625).has_warning("curvature"));
  EXPECT_TRUE(at(1.5625).curvature_ok);
  EXPECT_FALSE(at(1.5625 * (1 + 1e-9)).has_warning("curvature"));
  EXPECT_TRUE(at(1.5625 * (1 - 1e-9)).has_warning("curvature"));
  EXPECT_FALSE(at(1.5625 * (1 - 1e-9)).curvature_ok);
}

TEST(DesignWarnings, SlopeVariationAtOneDegree) {
  // The up-slope end deviates more: atan(L cos / (2R - L sin)) = 1 deg at
  // L = 2 R t / (cos + t sin), t = tan(1 deg) = 0.0174550649, for R = 4 m:
  // 0.139640519 / (0.913545458 + 0.00709961) = 0.139640519 / 0.920645072 = 0.151676823 m.
  const double t = std::tan(1 * deg);
  const double L1 = 2 * 4.0 * t / (std::cos(24 * deg) + t * std::sin(24 * deg));
  expect_rel(L1, 0.151676823);
  auto at = [](double L) { return beam_with([&](DesignSpec& s) { s.length = flag(L, "--length"); }); };
  EXPECT_FALSE(at(L1 * (1 - 1e-6)).has_warning("slope-variation"));
  EXPECT_TRUE(at(L1 * (1 + 1e-6)).has_warning("slope-variation"));
}

TEST(DesignWarnings, SupercriticalAtFroude1) {
  // Fr = (2/5) I h/d = 1 at I = 2.5 / 37 = 0.0675675676.
  auto at = [](double I) { return beam_with([&](DesignSpec& s) { s.inertial_number = flag(I, "--inertial-number"); }); };
  const double I1 = 2.5 / 37;
  EXPECT_FALSE(at(I1 * (1 - 1e-9)).has_warning("supercritical"));
  EXPECT_TRUE(at(I1 * (1 + 1e-9)).has_warning("supercritical"));
}

TEST(DesignWarnings, CoriolisDominatesAtKQuarter) {
  for (int sense : {+1, -1}) {
    auto at = [&](double k) {
      return beam_with([&](DesignSpec& s) {
        s.inertial_number = flag(k / beam_k_per_I(), "--inertial-number");
        s.sense = flag(sense, "--sense");
      });
    };
    EXPECT_FALSE(at(0.25 * (1 - 1e-9)).has_warning("coriolis-dominates")) << sense;
    EXPECT_TRUE(at(0.25 * (1 + 1e-9)).has_warning("coriolis-dominates")) << sense;
  }
}

TEST(DesignWarnings, DilatingClosedFormAtKHalf) {
  auto at = [](double k, int sense) {
    return beam_with([&](DesignSpec& s) {
      s.inertial_number = flag(k / beam_k_per_I(), "--inertial-number");
      s.sense = flag(sense, "--sense");
    });
  };
  EXPECT_FALSE(at(0.5 * (1 - 1e-9), -1).has_warning("dilating-closed-form"));
  EXPECT_TRUE(at(0.5 * (1 + 1e-9), -1).has_warning("dilating-closed-form"));
  EXPECT_FALSE(at(0.5 * (1 + 1e-9), +1).has_warning("dilating-closed-form"));  // compressive: exact at any k
}

// The column model lifts off at k = 1: at the threshold U = g_eff cos zeta / (2 omega), the
// unloaded surface gives p = c z^4 with z the depth (from dp/dz = phi w, dw/dz = (2 omega I/d)
// sqrt(p)), w(z) = (2 omega I/d)^2 phi z^3 / 36, and w(h) = g_eff cos zeta reads k^2 = 1.
TEST(DesignWarnings, DilatingLiftOffAtK1) {
  auto at = [](double k, int sense) {
    return beam_with([&](DesignSpec& s) {
      s.inertial_number = flag(k / beam_k_per_I(), "--inertial-number");
      s.sense = flag(sense, "--sense");
    });
  };
  const DesignReport below = at(0.999, -1), above = at(1.001, -1);
  EXPECT_FALSE(below.has_warning("dilating-liftoff"));
  ASSERT_TRUE(below.surface_velocity_coriolis_ode);
  EXPECT_NEAR(*below.coriolis_surface_ratio, 1.0, 1e-6);  // the surface is nearly unloaded
  EXPECT_TRUE(above.has_warning("dilating-liftoff"));
  EXPECT_FALSE(above.surface_velocity_coriolis_ode);
  EXPECT_TRUE(design_json(above)["surface_velocity_coriolis_ode"].is_null());
  EXPECT_NE(design_table(above).find("no steady flow"), std::string::npos);
  EXPECT_FALSE(at(1.001, +1).has_warning("dilating-liftoff"));
  ASSERT_TRUE(at(1.001, +1).surface_velocity_coriolis_ode);
}

// ---- I(N) from a sweep's results.csv --------------------------------------------------------

TEST(DesignResults, PowerLawFitRecoversAandB) {
  // I = 0.05 N^(1/6) exactly at the study's N values.
  const std::vector<double> N{1, 2, 5, 10, 20, 50};
  std::vector<double> I;
  for (double n : N) I.push_back(0.05 * std::pow(n, 1.0 / 6));
  const PowerLawFit f = fit_power_law(N, I);
  expect_rel(f.a, 0.05, 1e-12);
  expect_rel(f.b, 1.0 / 6, 1e-12);
  expect_rel(f.r2, 1.0, 1e-12);
  EXPECT_EQ(f.points, 6u);
  EXPECT_DOUBLE_EQ(f.N_min, 1);
  EXPECT_DOUBLE_EQ(f.N_max, 50);
  // Noise symmetric in log space (factors e^(+/-0.1) in pairs at each N) leaves a, b as they are.
  std::vector<double> N2, I2;
  for (double n : N)
    for (double s : {+0.1, -0.1}) {
      N2.push_back(n);
      I2.push_back(0.05 * std::pow(n, 1.0 / 6) * std::exp(s));
    }
  const PowerLawFit g = fit_power_law(N2, I2);
  expect_rel(g.a, 0.05, 1e-12);
  expect_rel(g.b, 1.0 / 6, 1e-12);
  EXPECT_LT(g.r2, 1.0);
  EXPECT_THROW(fit_power_law({10, 10}, {0.1, 0.2}), std::invalid_argument);
  EXPECT_THROW(fit_power_law({10}, {0.1}), std::invalid_argument);
}

TEST(DesignResults, FromResultsCsvWithoutRadius) {
  const fs::path dir = temp_dir("results");
  // Comments, extra columns, a quoted error text with a comma, failed rows (empty, nan); no
  // R_over_h column, so no case has a radius and each scenario is one group.
  std::string csv = "# centridem 0.1.0 (commit test)\ncase,scenario,N,log_R_over_H0,I_fit,error\n";
  for (double n : {1.0, 2.0, 5.0, 10.0, 20.0, 50.0})
    for (const char* sc : {"centrifugal+coriolis", "Ng"})
      csv += fmt::format("N{}-{},{},{},5,{:.17g},\n", n, sc, sc, n, (sc[0] == 'N' ? 0.08 : 0.05) * std::pow(n, 1.0 / 6));
  csv += "N3-failed,Ng,3,5,,\"blow-up, at t = 0.1 s\"\nN4-failed,Ng,4,5,nan,\n";
  write(dir / "results.csv", csv);

  const SweepFits one = fit_results_csv(dir / "results.csv", "centrifugal+coriolis", "--results");
  ASSERT_EQ(one.I_fit.size(), 1u);
  EXPECT_FALSE(one.I_fit[0].log_R_over_H0);
  expect_rel(one.I_fit[0].fit.a, 0.05, 1e-12);
  expect_rel(one.I_fit[0].fit.b, 1.0 / 6, 1e-12);
  EXPECT_EQ(one.I_fit[0].fit.points, 6u);
  EXPECT_TRUE(one.coriolis_models.empty());  // no fit_<model>_I columns

  auto run = [&](const char* scenario, double N) {
    return beam_with([&](DesignSpec& s) {
      s.results = flag(dir / "results.csv", "--results");
      if (scenario) s.scenario = flag(std::string(scenario), "--scenario");
      s.N = flag(N, "--N");
    });
  };
  const DesignReport r = run("centrifugal+coriolis", 50);
  EXPECT_EQ(r.in.inertial_number_source, "results.csv fit");
  expect_rel(r.in.inertial_number, 0.05 * std::pow(50.0, 1.0 / 6), 1e-12);
  EXPECT_FALSE(r.has_warning("results-extrapolated"));  // N = 50 is the sweep's largest
  EXPECT_FALSE(r.has_warning("mixed-scenarios"));
  // No Coriolis fits: the local closed form at I, as without --results.
  EXPECT_EQ(r.coriolis_model, theory::CoriolisModel::local);
  EXPECT_FALSE(r.coriolis_model_fits);
  EXPECT_DOUBLE_EQ(*r.surface_velocity_coriolis_model, r.surface_velocity_coriolis);
  EXPECT_TRUE(run("centrifugal+coriolis", 50 * (1 + 1e-9)).has_warning("results-extrapolated"));
  EXPECT_TRUE(run("centrifugal+coriolis", 0.999).has_warning("results-extrapolated"));
  // Without --scenario, the rows with Coriolis: a centrifuge always rotates.
  const DesignReport chosen = run(nullptr, 10);
  EXPECT_FALSE(chosen.has_warning("mixed-scenarios"));
  EXPECT_TRUE(chosen.in.results_scenario_is_default);
  EXPECT_EQ(chosen.in.results_scenario, "centrifugal+coriolis");
  EXPECT_EQ(chosen.in.inertial_number_fit->groups[0].fit.points, 6u);
  expect_rel(chosen.in.inertial_number, 0.05 * std::pow(10.0, 1.0 / 6), 1e-12);
  EXPECT_NE(design_table(chosen).find("scenario with Coriolis, the centrifuge's field"), std::string::npos);
  // A sweep without Coriolis rows has no such default: every row, and a warning.
  std::string no_coriolis = csv;
  for (std::size_t at; (at = no_coriolis.find("centrifugal+coriolis")) != std::string::npos;)
    no_coriolis.replace(at, std::string("centrifugal+coriolis").size(), "centrifugal");
  write(dir / "results.csv", no_coriolis);
  const DesignReport mixed = run(nullptr, 10);
  EXPECT_TRUE(mixed.has_warning("mixed-scenarios"));
  EXPECT_FALSE(mixed.in.results_scenario_is_default);
  EXPECT_EQ(mixed.in.inertial_number_fit->groups[0].fit.points, 12u);
  write(dir / "results.csv", csv);
  const auto j = design_json(r);
  expect_rel(j["results_fit_b"][0].get<double>(), 1.0 / 6, 1e-12);
  EXPECT_EQ(j["results_fit_points"][0], 6);
  EXPECT_TRUE(j["results_fit_R_over_h"][0].is_null());
  EXPECT_EQ(j["coriolis_model"], "local");
  EXPECT_TRUE(j["coriolis_model_mean_r2"].is_null());
}

// ---- per-radius fits, the interpolation in R/h and the Coriolis model the sweep chose -----

namespace {

// Two radius groups whose I follow known power laws exactly: I_fit = a_R N^b_R, and each
// model's fit_<model>_I its own power law. Within a group R_over_h alternates between
// R_c e^(+0.02) and R_c e^(-0.02) (h varies with N), so that the group's mean ln(R_over_h)
// is ln R_c exactly. The models' R^2 alternate by +/-0.01 about their means.
struct Law {
  double a, b;
  double at(double N) const { return a * std::pow(N, b); }
};
struct SyntheticRadius {
  double log_R_over_H0, R_c;
  Law I_fit, local, article, column;
};
constexpr double synthetic_N[] = {1, 2, 5, 10, 20, 50};

const SyntheticRadius synthetic_radii[] = {
    {4, 50, {0.03, 0.08}, {0.03, 0.08}, {0.035, 0.09}, {0.029, 0.075}},
    {5, 200, {0.05, 0.05}, {0.05, 0.05}, {0.055, 0.06}, {0.048, 0.045}},
};

// What one row of a synthetic results.csv says beyond its N, radius and power laws.
struct SyntheticRow {
  std::string r2_local, r2_article, r2_column;  // "" for none
  bool column_I = true;                         // false: fit_column_I empty
  std::string measurement_start;                // "" and without the column: an older file
};

// The rows of synthetic_radii at synthetic_N (row 0 to 5 at R_c = 50, 6 to 11 at R_c = 200),
// each completed by row_of(row); with a measurement_start column if `measurement_start`.
std::string synthetic_csv(const std::function<SyntheticRow(int)>& row_of, const std::string& scenario,
                          bool measurement_start = false) {
  std::string csv = fmt::format("case,scenario,N,log_R_over_H0,R_over_h,I_fit,fit_local_I,fit_local_r2,fit_article_I,"
                                "fit_article_r2,fit_column_I,fit_column_r2{}\n",
                                measurement_start ? ",measurement_start" : "");
  int row = 0;
  for (const SyntheticRadius& g : synthetic_radii)
    for (double N : synthetic_N) {
      const SyntheticRow extra = row_of(row);
      const double sign = row++ % 2 == 0 ? +1.0 : -1.0;
      csv += fmt::format("c{},{},{},{},{:.17g},{:.17g},{:.17g},{},{:.17g},{},{},{}{}\n", row, scenario, N,
                         g.log_R_over_H0, g.R_c * std::exp(0.02 * sign), g.I_fit.at(N), g.local.at(N), extra.r2_local,
                         g.article.at(N), extra.r2_article,
                         extra.column_I ? fmt::format("{:.17g}", g.column.at(N)) : std::string(), extra.r2_column,
                         measurement_start ? "," + extra.measurement_start : std::string());
    }
  return csv;
}

std::string r2_text(double r2) { return fmt::format("{:.17g}", r2); }

// The models' mean R^2 as given, alternating by +/-0.01 about it; a failed row (no I) is
// added, which the fits skip.
std::string synthetic_results(double r2_local, double r2_article, double r2_column, const std::string& scenario) {
  return synthetic_csv(
             [&](int row) {
               const double sign = row % 2 == 0 ? +1.0 : -1.0;
               return SyntheticRow{r2_text(r2_local + 0.01 * sign), r2_text(r2_article + 0.01 * sign),
                                   r2_text(r2_column + 0.01 * sign), true, ""};
             },
             scenario) +
         "failed," + scenario + ",10,4,,,,,,,,\n";
}

// The beam of docs/design.md with I from a synthetic results.csv, at the given N and depth.
DesignReport synthetic_beam(const fs::path& file, double N, double depth = 0.037) {
  return beam_with([&](DesignSpec& s) {
    s.results = flag(file, "--results");
    s.N = flag(N, "--N");
    s.depth = flag(depth, "--depth");
  });
}

// ln I linear in ln(R/h) between the groups at R_c = 50 and 200, each at N from its law.
double log_linear_I(const Law& at_50, const Law& at_200, double N, double R_over_h) {
  const double t = (std::log(R_over_h) - std::log(50.0)) / (std::log(200.0) - std::log(50.0));
  return std::exp((1 - t) * std::log(at_50.at(N)) + t * std::log(at_200.at(N)));
}

}  // namespace

TEST(DesignResults, PerRadiusFitsRecoverEachRadiusPowerLaw) {
  const fs::path dir = temp_dir("per-radius");
  write(dir / "results.csv", synthetic_results(0.95, 0.97, 0.96, "centrifugal+coriolis"));
  const SweepFits s = fit_results_csv(dir / "results.csv", "", "--results");
  ASSERT_EQ(s.I_fit.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    const SyntheticRadius& g = synthetic_radii[i];
    const RadiusFit& f = s.I_fit[i];  // sorted by R/h: 50, then 200
    ASSERT_TRUE(f.log_R_over_H0);
    EXPECT_DOUBLE_EQ(*f.log_R_over_H0, g.log_R_over_H0);
    expect_rel(f.R_over_h, g.R_c, 1e-12);
    expect_rel(f.fit.a, g.I_fit.a, 1e-9);
    expect_rel(f.fit.b, g.I_fit.b, 1e-9);
    expect_rel(f.fit.r2, 1.0, 1e-9);
    EXPECT_EQ(f.fit.points, 6u);
    EXPECT_DOUBLE_EQ(f.fit.N_min, 1);
    EXPECT_DOUBLE_EQ(f.fit.N_max, 50);
  }
  // Each model's I per radius from its own column.
  ASSERT_EQ(s.coriolis_models.size(), 3u);
  const CoriolisModelFits& article = s.coriolis_models[1];
  EXPECT_EQ(article.model, theory::CoriolisModel::article);
  expect_rel(article.I[0].fit.a, 0.035, 1e-9);
  expect_rel(article.I[0].fit.b, 0.09, 1e-9);
  expect_rel(article.I[1].fit.a, 0.055, 1e-9);
  expect_rel(article.I[1].fit.b, 0.06, 1e-9);
  expect_rel(s.coriolis_models[2].I[1].fit.b, 0.045, 1e-9);
}

// A row without a radius (Ng) beside rows with one has no R/h to be placed at: left out, and said so.
TEST(DesignResults, RowsWithoutRadiusLeftOut) {
  const fs::path dir = temp_dir("without-radius");
  write(dir / "results.csv", synthetic_results(0.95, 0.97, 0.96, "centrifugal+coriolis") + "ng,Ng,10,7,,0.1,,,,,,\n");
  const SweepFits s = fit_results_csv(dir / "results.csv", "", "--results");
  EXPECT_EQ(s.rows_without_radius_left_out, 1u);
  EXPECT_EQ(s.scenarios, std::vector<std::string>{"centrifugal+coriolis"});
  ASSERT_EQ(s.I_fit.size(), 2u);
  EXPECT_EQ(s.I_fit[0].fit.points, 6u);
  const DesignReport r = synthetic_beam(dir / "results.csv", 20);
  EXPECT_TRUE(r.has_warning("results-without-radius"));
  EXPECT_FALSE(r.has_warning("mixed-scenarios"));
  // Alone, the Ng rows are one group without a radius.
  const SweepFits ng = fit_results_csv(fs::path(CENTRIDEM_SOURCE_DIR) / "docs/results/paper/results.csv", "Ng", "--results");
  ASSERT_EQ(ng.I_fit.size(), 1u);
  EXPECT_FALSE(ng.I_fit[0].log_R_over_H0);
  EXPECT_EQ(ng.I_fit[0].fit.points, 6u);
  EXPECT_EQ(ng.rows_without_radius_left_out, 0u);
  EXPECT_TRUE(ng.coriolis_models.empty());
}

TEST(DesignResults, InterpolationInRoverH) {
  const fs::path dir = temp_dir("interpolation");
  write(dir / "results.csv", synthetic_results(0.95, 0.97, 0.96, "centrifugal+coriolis"));
  const SweepFits s = fit_results_csv(dir / "results.csv", "", "--results");
  const Law at_50{0.03, 0.08}, at_200{0.05, 0.05};

  // Midway in ln(R/h), R/h = 100: the geometric mean of the two groups' I at N.
  const InterpolatedI mid = interpolate_I(s.I_fit, 20, 100);
  expect_rel(mid.I, std::sqrt(0.03 * std::pow(20.0, 0.08) * 0.05 * std::pow(20.0, 0.05)), 1e-9);
  ASSERT_EQ(mid.groups.size(), 2u);
  expect_rel(mid.weights[0], 0.5, 1e-12);
  EXPECT_FALSE(mid.R_over_h_outside);
  EXPECT_FALSE(mid.N_outside);
  // At a group's own R/h, that group alone.
  const InterpolatedI on = interpolate_I(s.I_fit, 7, s.I_fit[1].R_over_h);
  ASSERT_EQ(on.groups.size(), 1u);
  expect_rel(on.I, 0.05 * std::pow(7.0, 0.05), 1e-9);

  // The beam, R/h = 4 / 0.037 = 108.1, at N = 20: inside both ranges, no warning.
  const DesignReport r = synthetic_beam(dir / "results.csv", 20);
  expect_rel(r.in.inertial_number, log_linear_I(at_50, at_200, 20, 4 / 0.037), 1e-9);
  EXPECT_FALSE(r.has_warning("results-extrapolated"));
  EXPECT_FALSE(r.has_warning("mixed-scenarios"));
  EXPECT_EQ(r.in.inertial_number_fit->groups.size(), 2u);
  const auto j = design_json(r);
  ASSERT_EQ(j["results_fit_a"].size(), 2u);
  expect_rel(j["results_fit_a"][1].get<double>(), 0.05, 1e-9);
  expect_rel(j["results_fit_R_over_h"][0].get<double>(), 50, 1e-12);
  EXPECT_DOUBLE_EQ(j["results_fit_log_R_over_H0"][1].get<double>(), 5);
  expect_rel(j["results_fit_weight"][1].get<double>(), std::log(4 / 0.037 / 50) / std::log(4.0), 1e-12);
  expect_rel(j["results_fit_R_over_h_covered_max"].get<double>(), 200, 1e-12);

  // R/h = 400 (h = 1 cm) beyond the largest radius: that radius' law, and the warning with the range.
  const DesignReport far = synthetic_beam(dir / "results.csv", 20, 0.01);
  expect_rel(far.in.inertial_number, 0.05 * std::pow(20.0, 0.05), 1e-9);
  ASSERT_TRUE(far.has_warning("results-extrapolated"));
  const auto warning = std::find_if(far.warnings.begin(), far.warnings.end(),
                                    [](const DesignWarning& w) { return w.code == "results-extrapolated"; });
  expect_mentions(warning->text, {"I_fit", "R/h = 400", "[50, 200]"});
  // N = 100 beyond the sweep's N: the power laws extrapolated, and the warning with the N range.
  const DesignReport fast = synthetic_beam(dir / "results.csv", 100);
  expect_rel(fast.in.inertial_number, log_linear_I(at_50, at_200, 100, 4 / 0.037), 1e-9);
  ASSERT_TRUE(fast.has_warning("results-extrapolated"));
  EXPECT_NE(design_table(fast).find("[1, 50]"), std::string::npos);
}

TEST(DesignResults, CoriolisModelWithTheBestMeanR2) {
  const fs::path dir = temp_dir("model-choice");
  write(dir / "article.csv", synthetic_results(0.95, 0.97, 0.96, "centrifugal+coriolis"));
  write(dir / "local.csv", synthetic_results(0.99, 0.90, 0.98, "centrifugal+coriolis"));
  const SweepFits article = fit_results_csv(dir / "article.csv", "", "--results");
  ASSERT_EQ(article.coriolis_models.size(), 3u);
  expect_rel(article.coriolis_models[0].mean_r2, 0.95, 1e-12);
  expect_rel(article.coriolis_models[1].mean_r2, 0.97, 1e-12);
  expect_rel(article.coriolis_models[2].mean_r2, 0.96, 1e-12);
  EXPECT_EQ(article.coriolis_models[1].r2_rows, 12u);
  // Every model has R^2 in every row: the compared rows are all 12, the compared means the own.
  EXPECT_EQ(article.compared_rows, 12u);
  for (const CoriolisModelFits& m : article.coriolis_models) expect_rel(m.compared_mean_r2, m.mean_r2, 1e-12);
  EXPECT_EQ(best_coriolis_model(article.coriolis_models)->model, theory::CoriolisModel::article);
  EXPECT_EQ(best_coriolis_model(fit_results_csv(dir / "local.csv", "", "--results").coriolis_models)->model,
            theory::CoriolisModel::local);
  // A model without finite R^2 is not a candidate; none at all: no choice.
  std::vector<CoriolisModelFits> models = article.coriolis_models;
  models[1].compared_mean_r2 = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(best_coriolis_model(models)->model, theory::CoriolisModel::column);
  EXPECT_EQ(best_coriolis_model({}), nullptr);

  const DesignReport r = synthetic_beam(dir / "article.csv", 20);
  EXPECT_EQ(r.coriolis_model, theory::CoriolisModel::article);
  expect_rel(r.coriolis_model_I, log_linear_I({0.035, 0.09}, {0.055, 0.06}, 20, 4 / 0.037), 1e-9);
  const auto j = design_json(r);
  EXPECT_EQ(j["coriolis_model"], "article");
  expect_rel(j["coriolis_model_mean_r2"].get<double>(), 0.97, 1e-12);
  expect_rel(j["coriolis_model_mean_r2_local"].get<double>(), 0.95, 1e-12);
  expect_rel(j["coriolis_model_fit_b"][0].get<double>(), 0.09, 1e-9);
  const std::string t = design_table(r);
  EXPECT_EQ(j["coriolis_models_compared_rows"], 12);
  expect_rel(j["coriolis_model_compared_r2_column"].get<double>(), 0.96, 1e-12);
  for (const char* part : {"model fitting the simulated profiles best",
                           "over the 12 rows with every model's R^2: article 0.9700, local 0.9500, column 0.9600",
                           "opposite sign to the simulations'", "fit_article_I = a N^b at R/h = 50"})
    EXPECT_NE(t.find(part), std::string::npos) << part << " missing from\n" << t;

  const DesignReport l = synthetic_beam(dir / "local.csv", 20);
  EXPECT_EQ(l.coriolis_model, theory::CoriolisModel::local);
  expect_rel(l.coriolis_model_I, log_linear_I({0.03, 0.08}, {0.05, 0.05}, 20, 4 / 0.037), 1e-9);
  EXPECT_EQ(design_table(l).find("opposite sign"), std::string::npos);
}

namespace {

// Every row steady (measurement_start "detected"), the models' R^2 as in synthetic_results.
SyntheticRow steady_row(int row) {
  const double sign = row % 2 == 0 ? +1.0 : -1.0;
  return {r2_text(0.95 + 0.01 * sign), r2_text(0.97 + 0.01 * sign), r2_text(0.96 + 0.01 * sign), true, "detected"};
}

const CoriolisModelFits* model_in(const SweepFits& s, theory::CoriolisModel m) {
  const auto it = std::find_if(s.coriolis_models.begin(), s.coriolis_models.end(),
                               [&](const CoriolisModelFits& f) { return f.model == m; });
  return it == s.coriolis_models.end() ? nullptr : &*it;
}

std::string warning_text(const DesignReport& r, const std::string& code) {
  const auto w = std::find_if(r.warnings.begin(), r.warnings.end(), [&](const DesignWarning& x) { return x.code == code; });
  return w == r.warnings.end() ? std::string() : w->text;
}

}  // namespace

// Rows measured from a fixed time are no steady flows: left out of the fits and the model
// choice, counted, and warned about. Here two such rows at R_c = 50, with three times the
// law's I at N = 20 and 50 and the local model's R^2 0.999, would change both.
TEST(DesignResults, FixedStartRowsLeftOut) {
  const fs::path dir = temp_dir("fixed-start");
  const SyntheticRadius& g = synthetic_radii[0];
  std::string csv = synthetic_csv(steady_row, "centrifugal+coriolis", true);
  for (const double N : {20.0, 50.0})
    csv += fmt::format("f{0},centrifugal+coriolis,{0},4,50,{1:.17g},{1:.17g},0.999,{2:.17g},0.5,{3:.17g},0.5,fixed\n", N,
                       3 * g.I_fit.at(N), 3 * g.article.at(N), 3 * g.column.at(N));
  write(dir / "results.csv", csv);
  // Used, they would tilt the power law at R_c = 50: b = 0.08 becomes 0.254 ...
  std::vector<double> N(std::begin(synthetic_N), std::end(synthetic_N)), I;
  for (const double n : synthetic_N) I.push_back(g.I_fit.at(n));
  N.insert(N.end(), {20.0, 50.0});
  I.insert(I.end(), {3 * g.I_fit.at(20.0), 3 * g.I_fit.at(50.0)});
  EXPECT_NEAR(fit_power_law(N, I).b, 0.2543, 1e-4);
  // ... left out, the law is recovered exactly.
  const SweepFits s = fit_results_csv(dir / "results.csv", "", "--results");
  EXPECT_EQ(s.fixed_start_rows_left_out, 2u);
  EXPECT_EQ(s.unsteady_rows, 0u);
  ASSERT_EQ(s.I_fit.size(), 2u);
  EXPECT_EQ(s.I_fit[0].fit.points, 6u);
  expect_rel(s.I_fit[0].fit.a, 0.03, 1e-9);
  expect_rel(s.I_fit[0].fit.b, 0.08, 1e-9);
  // The model choice on the 12 steady rows: article 0.97 (local 0.95; with the fixed rows
  // local would have (12 x 0.95 + 2 x 0.999)/14 = 0.957 and the article (12 x 0.97 + 2 x 0.5)/14 = 0.903).
  EXPECT_EQ(s.compared_rows, 12u);
  expect_rel(model_in(s, theory::CoriolisModel::local)->compared_mean_r2, 0.95, 1e-12);
  EXPECT_EQ(model_in(s, theory::CoriolisModel::article)->r2_rows, 12u);

  const DesignReport r = synthetic_beam(dir / "results.csv", 20);
  expect_rel(r.in.inertial_number, log_linear_I({0.03, 0.08}, {0.05, 0.05}, 20, 4 / 0.037), 1e-9);
  EXPECT_EQ(r.coriolis_model, theory::CoriolisModel::article);
  expect_mentions(warning_text(r, "results-not-steady-rows-left-out"),
                  {"2 rows", "measured from a fixed time", "measurement_start = fixed", "left out"});
  EXPECT_FALSE(r.has_warning("results-unsteady-rows"));

  // A number in measured_from_fixed_time says the same, without measurement_start.
  write(dir / "fixed-from.csv", "N,I_fit,measured_from_fixed_time\n10,0.1,\n20,0.2,\n30,0.9,0.302\n");
  const SweepFits from = fit_results_csv(dir / "fixed-from.csv", "", "--results");
  EXPECT_EQ(from.fixed_start_rows_left_out, 1u);
  EXPECT_EQ(from.I_fit[0].fit.points, 2u);
  expect_rel(from.I_fit[0].fit.b, 1.0, 1e-12);  // I = 0.01 N through (10, 0.1) and (20, 0.2)
}

// A row that never became steady (max_flow_time reached) stays in, and is warned about; a
// file without the column (older sweeps) gets neither warning.
TEST(DesignResults, UnsteadyRowsKeptAndWarned) {
  const fs::path dir = temp_dir("unsteady");
  write(dir / "results.csv", synthetic_csv(
                                 [](int row) {
                                   SyntheticRow r = steady_row(row);
                                   if (row == 7) r.measurement_start = "max_flow_time";
                                   return r;
                                 },
                                 "centrifugal+coriolis", true));
  const SweepFits s = fit_results_csv(dir / "results.csv", "", "--results");
  EXPECT_EQ(s.unsteady_rows, 1u);
  EXPECT_EQ(s.fixed_start_rows_left_out, 0u);
  ASSERT_EQ(s.I_fit.size(), 2u);
  EXPECT_EQ(s.I_fit[1].fit.points, 6u);
  expect_rel(s.I_fit[1].fit.b, 0.05, 1e-9);
  const DesignReport r = synthetic_beam(dir / "results.csv", 20);
  expect_mentions(warning_text(r, "results-unsteady-rows"), {"1 rows", "never became steady", "max_flow_time", "stay in"});
  EXPECT_FALSE(r.has_warning("results-not-steady-rows-left-out"));

  write(dir / "older.csv", synthetic_results(0.95, 0.97, 0.96, "centrifugal+coriolis"));
  const DesignReport older = synthetic_beam(dir / "older.csv", 20);
  EXPECT_FALSE(older.has_warning("results-unsteady-rows"));
  EXPECT_FALSE(older.has_warning("results-not-steady-rows-left-out"));
}

// The models are compared on the rows where each candidate has an R^2. The article model has
// R^2 0.97 only at R_c = 50, where the local model has 0.99; at R_c = 200 the local model has
// 0.85. Over its own rows the article model is ahead (0.97 against (6 x 0.99 + 6 x 0.85)/12
// = 0.92), over the 6 common rows the local model (0.99 against 0.97). The column model has
// no R^2 at all: no candidate.
TEST(DesignResults, ModelsComparedOnCommonRows) {
  const fs::path dir = temp_dir("common-rows");
  write(dir / "results.csv", synthetic_csv(
                                 [](int row) {
                                   return row < 6 ? SyntheticRow{"0.99", "0.97", "", true, ""}
                                                  : SyntheticRow{"0.85", "", "", true, ""};
                                 },
                                 "centrifugal+coriolis"));
  const SweepFits s = fit_results_csv(dir / "results.csv", "", "--results");
  ASSERT_EQ(s.coriolis_models.size(), 3u);
  const CoriolisModelFits &local = s.coriolis_models[0], &article = s.coriolis_models[1], &column = s.coriolis_models[2];
  expect_rel(local.mean_r2, 0.92, 1e-12);
  EXPECT_EQ(local.r2_rows, 12u);
  expect_rel(article.mean_r2, 0.97, 1e-12);
  EXPECT_EQ(article.r2_rows, 6u);
  EXPECT_EQ(s.compared_rows, 6u);
  expect_rel(local.compared_mean_r2, 0.99, 1e-12);
  expect_rel(article.compared_mean_r2, 0.97, 1e-12);
  EXPECT_EQ(column.r2_rows, 0u);
  EXPECT_TRUE(std::isnan(column.compared_mean_r2));
  EXPECT_EQ(best_coriolis_model(s.coriolis_models)->model, theory::CoriolisModel::local);

  const DesignReport r = synthetic_beam(dir / "results.csv", 20);
  EXPECT_EQ(r.coriolis_model, theory::CoriolisModel::local);
  expect_rel(r.coriolis_model_I, log_linear_I({0.03, 0.08}, {0.05, 0.05}, 20, 4 / 0.037), 1e-9);
  EXPECT_FALSE(r.has_warning("results-models-not-compared"));
  const auto j = design_json(r);
  EXPECT_EQ(j["coriolis_models_compared_rows"], 6);
  expect_rel(j["coriolis_model_compared_r2_local"].get<double>(), 0.99, 1e-12);
  expect_rel(j["coriolis_model_compared_r2_article"].get<double>(), 0.97, 1e-12);
  EXPECT_TRUE(j["coriolis_model_compared_r2_column"].is_null());
  expect_rel(j["coriolis_model_mean_r2"].get<double>(), 0.92, 1e-12);  // the chosen model's own rows
  EXPECT_EQ(j["coriolis_model_r2_rows"], 12);
  expect_rel(j["coriolis_model_mean_r2_article"].get<double>(), 0.97, 1e-12);
  const std::string t = design_table(r);
  for (const char* part : {"over the 6 rows with every model's R^2: local 0.9900, article 0.9700",
                           "local 0.9200 (12 rows), article 0.9700 (6 rows)"})
    EXPECT_NE(t.find(part), std::string::npos) << part << " missing from\n" << t;

  // No row with both models' R^2: no fair comparison, the default local closed form, and a warning.
  write(dir / "apart.csv", synthetic_csv(
                               [](int row) {
                                 return row < 6 ? SyntheticRow{"0.99", "", "", true, ""} : SyntheticRow{"", "0.97", "", true, ""};
                               },
                               "centrifugal+coriolis"));
  const DesignReport apart = synthetic_beam(dir / "apart.csv", 20);
  EXPECT_EQ(apart.in.sweep->compared_rows, 0u);
  EXPECT_FALSE(apart.coriolis_model_fits);
  EXPECT_EQ(apart.coriolis_model, theory::CoriolisModel::local);
  expect_rel(apart.coriolis_model_I, apart.in.inertial_number, 1e-15);
  EXPECT_TRUE(apart.has_warning("results-models-not-compared"));
  EXPECT_EQ(design_json(apart)["coriolis_model_source"], "default: local (no row of results.csv has every model's R^2)");
}

// A model short of points at one radius leaves the choice, with a warning naming it and the
// radius; the design goes on with the others. The column model's R^2 of 0.99 would win.
TEST(DesignResults, ModelWithoutPointsAtOneRadius) {
  const fs::path dir = temp_dir("model-dropped");
  // Rows 6 to 11 are at R_c = 200: none of them, or one (row 6), with fit_column_I.
  for (const int first_without : {6, 7}) {
    write(dir / "results.csv", synthetic_csv(
                                   [&](int row) {
                                     return SyntheticRow{"0.95", "0.97", "0.99", row < first_without, ""};
                                   },
                                   "centrifugal+coriolis"));
    const SweepFits s = fit_results_csv(dir / "results.csv", "", "--results");
    ASSERT_EQ(s.dropped_coriolis_models.size(), 1u) << first_without;
    EXPECT_EQ(s.dropped_coriolis_models[0].model, theory::CoriolisModel::column);
    ASSERT_EQ(s.coriolis_models.size(), 2u);
    EXPECT_EQ(model_in(s, theory::CoriolisModel::column), nullptr);
    EXPECT_EQ(s.compared_rows, 12u);

    const DesignReport r = synthetic_beam(dir / "results.csv", 20);
    EXPECT_EQ(r.coriolis_model, theory::CoriolisModel::article);
    expect_rel(r.coriolis_model_I, log_linear_I({0.035, 0.09}, {0.055, 0.06}, 20, 4 / 0.037), 1e-9);
    ASSERT_TRUE(r.surface_velocity_coriolis_model);
    const std::string text = warning_text(r, "results-model-dropped");
    expect_mentions(text, {"the column model is left out of the Coriolis model choice", "fit_column_I",
                           "log_R_over_H0 = 5"});
    expect_mentions(text, {first_without == 6 ? "(R/h = 200): no usable rows" : "at least 2 points, got 1"});
    EXPECT_TRUE(design_json(r)["coriolis_model_mean_r2_column"].is_null());
  }
}

// PHYSICS.md section 6 at y* = 1: u(h) = (2/3)(I h/d) u* (1 -/+ (1/3) I phi u_co/u*), - for
// the article's printed form, + for the local closed form, u* = sqrt(N g h phi cos zeta),
// u_co = omega h^2 / d. The design's u(h) is the article's at its own I, the local line is
// the local form at I_fit's I.
TEST(DesignResults, CoriolisSurfaceVelocityFromTheChosenModel) {
  const fs::path dir = temp_dir("model-velocity");
  write(dir / "results.csv", synthetic_results(0.95, 0.97, 0.96, "centrifugal+coriolis"));
  const DesignReport r = synthetic_beam(dir / "results.csv", 20);
  const double N = 20, R = 4, h = 0.037, d = 1e-3, phi = 0.6, zeta = 24 * deg;
  const double u_star = std::sqrt(N * standard_gravity * h * phi * std::cos(zeta));
  const double omega = std::sqrt(N * standard_gravity / R);
  const double u_co = omega * h * h / d;
  const double I_article = log_linear_I({0.035, 0.09}, {0.055, 0.06}, N, R / h);
  const double I_local = log_linear_I({0.03, 0.08}, {0.05, 0.05}, N, R / h);
  ASSERT_TRUE(r.surface_velocity_coriolis_model);
  expect_rel(*r.surface_velocity_coriolis_model,
             (2.0 / 3) * (I_article * h / d) * u_star * (1 - I_article * phi * u_co / u_star / 3), 1e-9);
  expect_rel(r.surface_velocity_coriolis, (2.0 / 3) * (I_local * h / d) * u_star * (1 + I_local * phi * u_co / u_star / 3),
             1e-9);
  expect_rel(design_json(r)["surface_velocity_coriolis_model"].get<double>(), *r.surface_velocity_coriolis_model, 1e-15);
}

// The committed study: 30 Coriolis cases, 5 radii x 6 N; the article's printed form fits them best.
TEST(DesignResults, CommittedPaperResults) {
  const fs::path file = fs::path(CENTRIDEM_SOURCE_DIR) / "docs/results/paper/results.csv";
  const SweepFits s = fit_results_csv(file, "centrifugal+coriolis", "--results");
  ASSERT_EQ(s.I_fit.size(), 5u);
  for (const RadiusFit& g : s.I_fit) EXPECT_EQ(g.fit.points, 6u) << "log_R_over_H0 " << *g.log_R_over_H0;
  const CoriolisModelFits* best = best_coriolis_model(s.coriolis_models);
  ASSERT_NE(best, nullptr);
  EXPECT_EQ(best->model, theory::CoriolisModel::article);
  EXPECT_EQ(best->r2_rows, 30u);
  for (const RadiusFit& g : best->I) EXPECT_EQ(g.fit.points, 6u);
  for (const CoriolisModelFits& m : s.coriolis_models)
    if (m.model != best->model) {
      EXPECT_LT(m.mean_r2, best->mean_r2) << theory::to_string(m.model);
    }
  // The beam of docs/design.md (R/h = 108) lies between the radii log_R_over_H0 = 4 and 5.
  const DesignReport r = beam_with([&](DesignSpec& spec) {
    spec.results = flag(file, "--results");
    spec.scenario = flag(std::string("centrifugal+coriolis"), "--scenario");
  });
  ASSERT_EQ(r.in.inertial_number_fit->groups.size(), 2u);
  EXPECT_DOUBLE_EQ(*r.in.inertial_number_fit->groups[0].log_R_over_H0, 4);
  EXPECT_DOUBLE_EQ(*r.in.inertial_number_fit->groups[1].log_R_over_H0, 5);
  EXPECT_EQ(r.coriolis_model, theory::CoriolisModel::article);
  EXPECT_FALSE(r.has_warning("results-extrapolated"));
}

TEST(DesignResults, ClearErrors) {
  const fs::path dir = temp_dir("results-bad");
  write(dir / "no-I.csv", "N,R\n1,2\n");
  write(dir / "no-N.csv", "scenario,I_fit\nNg,0.1\n");
  write(dir / "one-N.csv", "N,I_fit\n10,0.1\n10,0.2\n20,\n");
  write(dir / "no-scenario.csv", "N,I_fit\n10,0.1\n20,0.2\n");
  write(dir / "no-log-R.csv", "N,R_over_h,I_fit\n10,50,0.1\n20,50,0.2\n");
  write(dir / "half-pair.csv", "N,I_fit,fit_article_I\n10,0.1,0.1\n20,0.2,0.2\n");
  write(dir / "one-row-radius.csv",
        "N,log_R_over_H0,R_over_h,I_fit\n10,4,50,0.1\n20,4,50,0.2\n10,5,150,0.1\n20,5,,0.2\n");
  write(dir / "no-model-I.csv",
        "N,log_R_over_H0,R_over_h,I_fit,fit_local_I,fit_local_r2\n10,4,50,0.1,,0.9\n20,4,50,0.2,,0.9\n");
  expect_mentions(error_of([&] { fit_results_csv(dir / "no-I.csv", "", "--results"); }),
                  {"--results", "no-I.csv", "I_fit", "found: N, R"});
  expect_mentions(error_of([&] { fit_results_csv(dir / "no-N.csv", "", "--results"); }), {"--results", "'N'"});
  expect_mentions(error_of([&] { fit_results_csv(dir / "one-N.csv", "", "--results"); }),
                  {"--results", "2 usable rows of 3", "distinct N"});
  expect_mentions(error_of([&] { fit_results_csv(dir / "no-scenario.csv", "Ng", "--results"); }),
                  {"--results", "no scenario column"});
  expect_mentions(error_of([&] { fit_results_csv(dir / "absent.csv", "", "plan.toml: results"); }),
                  {"plan.toml: results", "does not exist"});
  expect_mentions(error_of([&] { fit_results_csv(dir / "no-log-R.csv", "", "--results"); }),
                  {"--results", "no-log-R.csv", "'R_over_h'", "'log_R_over_H0'"});
  expect_mentions(error_of([&] { fit_results_csv(dir / "half-pair.csv", "", "--results"); }),
                  {"--results", "half-pair.csv", "'fit_article_I' but not 'fit_article_r2'"});
  // The last row has no R_over_h, so it is left out beside the rows with one; log_R_over_H0 = 5 keeps one row.
  expect_mentions(error_of([&] { fit_results_csv(dir / "one-row-radius.csv", "", "--results"); }),
                  {"--results", "one-row-radius.csv", "I_fit", "log_R_over_H0 = 5", "at least 2 points, got 1"});
  // Rows left out for a fixed measurement start: the error says so.
  write(dir / "all-fixed.csv", "N,I_fit,measurement_start\n10,0.1,fixed\n20,0.2,fixed\n30,0.3,detected\n");
  expect_mentions(error_of([&] { fit_results_csv(dir / "all-fixed.csv", "", "--results"); }),
                  {"--results", "all-fixed.csv", "1 usable rows of 3", "2 rows measured from a fixed time"});
  // A model without usable I is no error: it leaves the model choice (DesignResults.ModelWithoutPointsAtOneRadius).
  const SweepFits no_model_I = fit_results_csv(dir / "no-model-I.csv", "", "--results");
  EXPECT_TRUE(no_model_I.coriolis_models.empty());
  ASSERT_EQ(no_model_I.dropped_coriolis_models.size(), 1u);
  expect_mentions(no_model_I.dropped_coriolis_models[0].reason, {"fit_local_I", "no usable rows of 2"});
}
