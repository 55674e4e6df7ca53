#include "centridem/scenario/chute.hpp"
#include "centridem/scenario/placement.hpp"

#include <fmt/format.h>

#include <array>
#include <cmath>
#include <limits>
#include <fstream>
#include <numbers>
#include <unordered_map>

#include "centridem/contact/laws.hpp"

namespace centridem::scenario {


double slope_radians(const io::Case& c) { return c.field.slope_deg * std::numbers::pi / 180.0; }

ChuteLayout chute_layout(const io::Case& c) {
  const double d = c.material.diameter, p = c.material.polydispersity;
  const double Lx = c.domain.length_x_d * d, Lz = c.domain.length_z_d * d;
  const double mean_volume = std::numbers::pi / 6 * d * d * d * (1 + p * p);
  const double base_top = c.domain.base_thickness_d * d;
  const double fill = c.domain.flowing_particles * mean_volume / (c.domain.insertion_fraction * Lx * Lz);
  return {d, base_top, base_top + fill + d, {Lx / 2, 0, Lz / 2}};
}

double case_time_step(const io::Case& c) {
  if (c.run.dt > 0) return c.run.dt;
  return c.run.dt_fraction * io::lightest_pair_collision_time(c);
}

contact::Law contact_law(const io::Case& c) {
  contact::Law law;
  const auto& k = c.contact;
  law.model = k.model == "linear-spring"   ? contact::Model::linear_spring
              : k.model == "hertz-mindlin" ? contact::Model::hertz_mindlin
                                           : contact::Model::linear;
  law.tangential_stiffness_ratio = k.tangential_stiffness_ratio;
  law.young_modulus = k.young_modulus;
  law.poisson_ratio = k.poisson_ratio;
  law.rolling = k.rolling == "constant" ? contact::Rolling::constant
                : k.rolling == "epsd"   ? contact::Rolling::epsd
                                        : contact::Rolling::none;
  law.rolling_friction = k.rolling_friction;
  law.rolling_damping = k.rolling_damping;
  return law;
}

System chute_system(const io::Case& c) {
  const double d = c.material.diameter;
  System s;
  s.box.lo = {0, 0, 0};
  s.box.hi = {c.domain.length_x_d * d, c.domain.top_wall_d * d, c.domain.length_z_d * d};
  s.box.periodic = {true, false, true};
  s.walls = {{{0, 0, 0}, {0, 1, 0}, true}, {{0, s.box.hi.y, 0}, {0, -1, 0}, false}};
  const double alpha_n = contact::damping_ratio_from_restitution(c.material.restitution);
  s.material = {c.material.stiffness, alpha_n, c.material.tangential_damping, c.material.friction};
  s.wall_material = {c.material.stiffness, alpha_n, c.material.tangential_damping, c.material.wall_friction};
  s.law = contact_law(c);
  s.field = uniform_field(0.0, 0.0);
  s.field.uniform = {0, -standard_gravity * std::cos(slope_radians(c)), 0};
  s.dt = case_time_step(c);
  return s;
}

System build_chute(const io::Case& c, const run::Hooks& hooks) {
  const ChuteLayout layout = chute_layout(c);
  const double d = layout.diameter, p = c.material.polydispersity;
  System s = chute_system(c);
  std::mt19937_64 rng(static_cast<std::uint64_t>(c.run.seed));
  auto radius = [&] { return draw_radius(d, p, rng); };
  Placer placer(s.box, d * (1 + p));
  const Vec3 L = s.box.length();
  add_rough_layer(s.particles, placer, rng, radius, L.x, L.z, layout.base_top, c.material.density);
  PlacementWatch watch(hooks, c.domain.flowing_particles);
  for (long long placed = 0; placed < c.domain.flowing_particles;) {
    watch.at(placed);
    const double r = radius();
    if (!place_sphere(s.particles, placer, rng, r, {0.0, layout.base_top + r, 0.0},
                      {L.x, layout.fill_top - layout.base_top - 2 * r, L.z}, c.material.density))
      throw io::CaseError(fmt::format(
          "{}: domain.flowing_particles: could place only {} of {} particles without overlap at solid fraction "
          "{:g}; lower domain.insertion_fraction or the particle count",
          c.file.string(), placed, c.domain.flowing_particles, c.domain.insertion_fraction));
    ++placed;
  }
  return s;
}

double kinetic_energy_per_flowing_particle(const Particles& p) {
  double e = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.fixed[i]) continue;
    e += 0.5 * p.mass[i] * norm2(p.velocity(i)) + 0.5 * sphere_inertia(p.mass[i], p.radius[i]) * norm2(p.spin(i));
    ++n;
  }
  return n ? e / n : 0.0;
}

SettleResult settle_to_rest(Stepper& engine, const RestCheck& rest, const run::Hooks& hooks,
                            const std::function<void()>& check) {
  System& s = engine.system();
  const long long check_every = std::max<long long>(1, std::llround(1e-3 / s.dt));
  const double start = s.time;
  double ke = 0.0;
  bool converged = false;
  run::Events checker = run::every(check_every, [&](long long) {
    ke = kinetic_energy_per_flowing_particle(s.particles);
    if (check) check();
    converged = s.time - start > rest.free_fall && ke < rest.kinetic_energy;
    return !converged && s.time - start < rest.max_time;
  });
  run::Phase phase;
  phase.name = "compaction";
  phase.expected_duration = rest.max_time;
  phase.max_steps = std::numeric_limits<long long>::max();
  phase.observers = {&checker};
  phase.elapsed = [&] { return s.time - start; };
  phase.readings = [&] { return std::vector<run::Reading>{{"KE", ke, "J"}}; };
  phase.report_at = [&](long long k) { return k % check_every == 0; };
  if (rest.max_time > 0) run::Loop(engine, hooks).run(phase);
  return {s.time - start, ke, converged};
}

SettleResult settle(Stepper& engine, const io::Case& c, const run::Hooks& hooks, const std::function<void()>& check) {
  const ChuteLayout layout = chute_layout(c);
  const double d = c.material.diameter;
  const double g = standard_gravity * std::cos(slope_radians(c));
  // All particles start at rest: wait until the top of the placement has had time to fall.
  const RestCheck rest{std::sqrt(2 * (layout.fill_top - layout.base_top) / g),
                       c.run.settle_tolerance * sphere_mass(0.5 * d, c.material.density) * g * d, c.run.settle_max_time};
  return settle_to_rest(engine, rest, hooks, check);
}

Field flow_field(const io::Case& c, double H0) {
  const Vec3 g_extra{c.field.g_extra[0], c.field.g_extra[1], c.field.g_extra[2]};
  const double slope = slope_radians(c);
  if (c.field.scenario == Scenario::ng) return uniform_field(c.field.N, slope, g_extra);
  const double R = H0 * std::exp(c.field.log_R_over_H0);
  return rotating_field(c.field.scenario, c.field.N, R, slope, c.field.sense, chute_layout(c).base_centre, g_extra);
}

void apply_flow_field(System& s, const io::Case& c, double H0) { s.field = flow_field(c, H0); }

namespace {
constexpr char packing_magic[8] = {'C', 'D', 'E', 'M', 'P', 'K', '0', '2'};
// The contact history after the particles, when there is one.
constexpr char history_magic[8] = {'C', 'D', 'E', 'M', 'H', 'I', '0', '1'};
}

void save_packing(const System& s, const std::filesystem::path& file, const std::vector<contact::HistoryEntry>& history) {
  const auto tmp = std::filesystem::path(file.string() + ".tmp");
  {
    std::ofstream out(tmp, std::ios::binary);
    const std::uint64_t n = s.particles.size();
    out.write(packing_magic, sizeof packing_magic);
    out.write(reinterpret_cast<const char*>(&n), sizeof n);
    const Particles& p = s.particles;
    for (const auto* v : {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.wx, &p.wy, &p.wz, &p.radius, &p.mass})
      out.write(reinterpret_cast<const char*>(v->data()), static_cast<std::streamsize>(n * sizeof(double)));
    out.write(reinterpret_cast<const char*>(s.particles.fixed.data()), static_cast<std::streamsize>(n));
    if (!history.empty()) {
      // The file's order is the particles' present order, and load_packing numbers them so.
      std::unordered_map<std::uint32_t, std::uint32_t> place;
      for (std::size_t i = 0; i < n; ++i) place[p.id[i]] = static_cast<std::uint32_t>(i);
      std::vector<contact::HistoryEntry> renamed;
      for (const auto& e : history) {
        const auto a = static_cast<std::uint32_t>(e.key >> 32), b = static_cast<std::uint32_t>(e.key & 0xFFFFFFFFu);
        const auto pa = place.find(a), pb = place.find(b);
        if (pa == place.end()) continue;
        // A wall's id is above every particle's and stays; the state keeps its orientation,
        // from the lower id to the higher, only if the order of the two ids does.
        const std::uint32_t new_b = pb != place.end() ? pb->second : b;
        const bool turned = pb != place.end() && pa->second > new_b;
        const contact::ContactState st = turned ? contact::ContactState{-1.0 * e.state.spring, -1.0 * e.state.rolling} : e.state;
        renamed.push_back({contact::contact_key(pa->second, new_b), st});
      }
      const std::uint64_t count = renamed.size();
      out.write(history_magic, sizeof history_magic);
      out.write(reinterpret_cast<const char*>(&count), sizeof count);
      out.write(reinterpret_cast<const char*>(renamed.data()), static_cast<std::streamsize>(count * sizeof(contact::HistoryEntry)));
    }
    if (!out) throw std::runtime_error("cannot write the packing " + tmp.string());
  }
  std::filesystem::rename(tmp, file);
}

void load_packing(System& s, const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  char magic[8];
  std::uint64_t n = 0;
  in.read(magic, sizeof magic);
  in.read(reinterpret_cast<char*>(&n), sizeof n);
  if (!in || !std::equal(magic, magic + 8, packing_magic) || n > (1ull << 32))
    throw std::runtime_error(file.string() + ": not a centridem packing file");
  std::vector<double> x(n), y(n), z(n), vx(n), vy(n), vz(n), wx(n), wy(n), wz(n), r(n), m(n);
  std::vector<std::uint8_t> fixed(n);
  for (auto* v : {&x, &y, &z, &vx, &vy, &vz, &wx, &wy, &wz, &r, &m})
    in.read(reinterpret_cast<char*>(v->data()), static_cast<std::streamsize>(n * sizeof(double)));
  in.read(reinterpret_cast<char*>(fixed.data()), static_cast<std::streamsize>(n));
  if (!in) throw std::runtime_error(file.string() + ": truncated packing file");
  s.particles = Particles{};
  for (std::size_t i = 0; i < n; ++i) {
    const double density = m[i] / sphere_mass(r[i], 1.0);
    Particles& p = s.particles;
    p.add({x[i], y[i], z[i]}, r[i], density, fixed[i] != 0);
    // The saved mass bit for bit, not one recomputed through the density.
    p.mass[i] = m[i];
    p.inv_mass[i] = fixed[i] ? 0.0 : 1.0 / m[i];
    p.inv_inertia[i] = fixed[i] ? 0.0 : 1.0 / sphere_inertia(m[i], r[i]);
    p.set_velocity(i, {vx[i], vy[i], vz[i]});
    p.set_spin(i, {wx[i], wy[i], wz[i]});
  }
  s.contact_history.clear();
  char tag[8];
  if (in.read(tag, sizeof tag)) {
    std::uint64_t count = 0;
    if (!std::equal(tag, tag + 8, history_magic) || !in.read(reinterpret_cast<char*>(&count), sizeof count) ||
        count > 64 * n + 64)
      throw std::runtime_error(file.string() + ": damaged contact history after the particles");
    s.contact_history.resize(count);
    if (!in.read(reinterpret_cast<char*>(s.contact_history.data()), static_cast<std::streamsize>(count * sizeof(contact::HistoryEntry))))
      throw std::runtime_error(file.string() + ": truncated contact history");
  }
}

}  // namespace centridem::scenario
