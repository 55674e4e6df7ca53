#include "centridem/parallel/split_engine.hpp"

#include <stdexcept>

#include "centridem/sweep/runner.hpp"

#ifdef CENTRIDEM_HAVE_MPI
#include <mpi.h>

#include <algorithm>
#include <cstdlib>
#include <optional>
#include <type_traits>
#include <utility>
#include <unordered_map>

#include <omp.h>

#include "centridem/engine/engine.hpp"
#include "centridem/io/binary.hpp"
#include "centridem/io/checkpoint.hpp"
#include "centridem/parallel/collectives.hpp"
#include "centridem/parallel/domain.hpp"
#endif

namespace centridem::parallel {

#ifndef CENTRIDEM_HAVE_MPI

SplitWorld split_world() { return {}; }
EngineMaker split_engines(int, std::function<void(const SplitReport&)>) {
  throw std::runtime_error("this centridem was built without MPI: one process only");
}
void serve_split() {}
void finish_split() {}

#else

namespace {

// What process 0 asks of the others (and does itself at the same time).
enum class Request : int { create, restore, run, refresh_history, base_force, take_base_force_sum, base_force_sum,
                           set_base_force_sum, body_force, body_torque, wall_force, contacts, history, split_state,
                           report, destroy, finish };
struct Message {
  Request request = Request::finish;
  long long steps = 0;  // to run; the body or wall asked about
  double value[3] = {};
  double skin = 0;
  int threads = 1;  // each process's engine's, at a create
};

void broadcast(Message& m) { MPI_Bcast(&m, sizeof m, MPI_BYTE, 0, MPI_COMM_WORLD); }

// Every part of a system's state, in one order: f takes each array of the particles, then
// the other parts (each a trivially copyable value or a vector of them, or the bodies).
template <class S, class F>
void each_part(S& s, F&& f) {
  s.particles.for_each_array(f);
  f(s.particles.id_top);
  f(s.contact_history);
  f(s.box);
  f(s.walls);
  f(s.material);
  f(s.wall_material);
  f(s.law);
  f(s.field);
  f(s.dt);
  f(s.time);
  f(s.step);
  f(s.bodies);
}

void put_bodies(io::BinaryWriter& out, const std::vector<Body>& bodies) {
  out.put<std::uint64_t>(bodies.size());
  for (const Body& b : bodies) {
    out.put_string(b.name);
    out.put_vector(b.surface.triangles);
    out.put(b.material);
    out.put(b.motion);
    out.put(b.reference);
  }
}

std::vector<Body> get_bodies(io::BinaryReader& in) {
  std::vector<Body> bodies(in.get<std::uint64_t>());
  for (Body& b : bodies) {
    b.name = in.get_string();
    b.surface.triangles = in.get_vector<geometry::Triangle>();
    b.material = in.get<contact::Material>();
    b.motion = in.get<Motion>();
    b.reference = in.get<Vec3>();
  }
  return bodies;
}

template <class T>
struct is_vector : std::false_type {};
template <class T>
struct is_vector<std::vector<T>> : std::true_type {};

// The whole system from process 0 to every process (in place on process 0).
void broadcast_system(System& s) {
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  io::BinaryWriter out;
  if (rank == 0)
    each_part(std::as_const(s), [&](const auto& v) {
      using T = std::decay_t<decltype(v)>;
      if constexpr (std::is_same_v<T, std::vector<Body>>) put_bodies(out, v);
      else if constexpr (is_vector<T>::value) out.put_vector(v);
      else out.put(v);
    });
  std::vector<char> bytes = out.bytes();
  std::uint64_t n = bytes.size();
  MPI_Bcast(&n, 1, MPI_UINT64_T, 0, MPI_COMM_WORLD);
  bytes.resize(n);
  MPI_Bcast(bytes.data(), static_cast<int>(n), MPI_BYTE, 0, MPI_COMM_WORLD);
  if (rank == 0) return;
  io::BinaryReader in(std::move(bytes));
  each_part(s, [&](auto& v) {
    using T = std::decay_t<decltype(v)>;
    if constexpr (std::is_same_v<T, std::vector<Body>>) v = get_bodies(in);
    else if constexpr (is_vector<T>::value) v = in.template get_vector<typename T::value_type>();
    else v = in.template get<T>();
  });
}

Vec3 summed(const Vec3& v) {
  double b[3] = {v.x, v.y, v.z};
  MPI_Allreduce(MPI_IN_PLACE, b, 3, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
  return {b[0], b[1], b[2]};
}

// One process's part of a split run: the same on every process.
struct Part {
  Domain domain;
  System local;
  // The saved forces, held while the engine's constructor computes its own.
  std::optional<io::HeldForces> held;
  Engine engine;
  Part(const System& whole, double skin)
      : domain(MPI_COMM_WORLD, whole, skin), local(domain.local_system(whole)), engine(local, skin) {
    engine.set_halo(&domain);
    engine.reorder();
  }
  // The part state() saved, with the rest of the system (box, walls, field, clock) the
  // whole's: as a one-process run resumes, the engine made anew on the saved particles and
  // states, and the next step opening with the saved forces.
  Part(const System& whole, io::BinaryReader& saved, double skin)
      : domain(MPI_COMM_WORLD, saved), local(saved_system(whole, saved)), held(local.particles), engine(local, skin) {
    held->restore(local.particles);
    held.reset();
    engine.set_base_force_sum(saved.get<Vec3>());
    engine.set_halo(&domain);
  }
  ~Part() { engine.set_halo(nullptr); }
  Part(const Part&) = delete;
  Part& operator=(const Part&) = delete;

  // What the second constructor takes up, after the domain's own.
  std::vector<char> state() const {
    io::BinaryWriter out;
    domain.save(out);
    local.particles.for_each_array([&](const auto& v) { out.put_vector(v); });
    out.put(local.particles.id_top);
    out.put_vector(engine.history());
    out.put(engine.base_force_sum());
    return out.bytes();
  }

  // The contacts this process keeps of the split's, each pair once, with ids in place of
  // indices (a wall keeps its mark). A pair across a cut is computed on both sides, and kept
  // where its lower id is owned; but a free particle's pair with a fixed one (the base, a
  // rough floor) that another process owns is computed here only (there both are fixed or
  // ghosts, which no process pairs), and kept here.
  std::vector<ContactSample> contacts() const {
    const Particles& p = local.particles;
    std::vector<ContactSample> kept;
    auto keeps = [&](std::size_t own, std::size_t ghost) {
      return p.id[own] < p.id[ghost] || particle_flags::is_base(p.fixed[ghost]);
    };
    for (ContactSample c : engine.contacts()) {
      const bool wall = c.j == ContactSample::wall || c.j == ContactSample::base_wall;
      const bool i_own = !particle_flags::is_ghost(p.fixed[c.i]);
      const bool j_own = wall || !particle_flags::is_ghost(p.fixed[c.j]);
      const bool keep = i_own && j_own ? true : i_own ? keeps(c.i, c.j) : j_own ? keeps(c.j, c.i) : false;
      if (!keep) continue;
      c.i = p.id[c.i];
      if (!wall) c.j = p.id[c.j];
      kept.push_back(c);
    }
    return kept;
  }

 private:
  static System saved_system(const System& whole, io::BinaryReader& in) {
    System s = whole;
    s.particles.for_each_array([&](auto& v) { v = in.get_vector<typename std::decay_t<decltype(v)>::value_type>(); });
    s.particles.id_top = in.get<decltype(s.particles.id_top)>();
    s.contact_history = in.get_vector<contact::HistoryEntry>();
    return s;
  }
};

// One process's counts for a SplitReport.
struct PartCounts {
  ExchangeCounts counts;
  double own = 0, ghosts = 0;
};

// What a request brings back to process 0 (or takes from it: the parts to restore).
struct Answer {
  Vec3 sum{};
  std::vector<ContactSample>* contacts = nullptr;
  std::vector<contact::HistoryEntry>* history = nullptr;
  std::vector<std::vector<char>>* parts = nullptr;  // each process's Part::state()
  std::vector<PartCounts> counts;                     // each process's, at a report
};

// What every process does for a request; on process 0 `whole` is the scenario's system,
// elsewhere the process's copy of it (the last create's).
void serve(Message& m, std::optional<Part>& part, System& whole, Answer& answer) {
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  switch (m.request) {
    case Request::create:
      part.reset();
      omp_set_num_threads(m.threads);
      broadcast_system(whole);
      part.emplace(whole, m.skin);
      whole.contact_history.clear();  // the engines hold them now
      // Only process 0's scenario reads the whole system's particles; elsewhere the copy
      // would double each process's memory (the rest of it, box to bodies, is kept).
      if (rank != 0) whole.particles = Particles{};
      return;
    case Request::restore: {
      part.reset();
      omp_set_num_threads(m.threads);
      io::BinaryReader saved(scattered(MPI_COMM_WORLD, rank == 0 ? *answer.parts : std::vector<std::vector<char>>{}, 0));
      part.emplace(whole, saved, m.skin);
      whole.contact_history.clear();
      return;
    }
    case Request::split_state: {
      const std::vector<char> mine = part->state();
      const std::vector<std::uint64_t> sizes = gathered(MPI_COMM_WORLD, std::vector<std::uint64_t>{mine.size()}, MPI_UINT64_T, 0);
      const std::vector<char> all = gathered(MPI_COMM_WORLD, mine, MPI_BYTE, 0);
      if (rank != 0) return;
      answer.parts->clear();
      std::size_t at = 0;
      for (const std::uint64_t n : sizes) {
        answer.parts->emplace_back(all.begin() + static_cast<std::ptrdiff_t>(at), all.begin() + static_cast<std::ptrdiff_t>(at + n));
        at += n;
      }
      return;
    }
    case Request::run: {
      part->engine.run(m.steps);
      // The ghosts as their owners are now (the steps left them at the last force
      // computation's velocities), for what the scenario asks next: contacts, say.
      part->domain.update_ghosts(part->local.particles);
      Particles all = part->domain.gather(part->local.particles, 0);
      if (rank == 0) {
        whole.particles = std::move(all);
        whole.time = part->local.time;
        whole.step = part->local.step;
      }
      return;
    }
    case Request::refresh_history:
    case Request::history: {
      auto states = part->domain.gather_history(part->local.particles, part->engine.history(), 0);
      if (rank == 0) {
        if (m.request == Request::history && answer.history) *answer.history = std::move(states);
        else whole.contact_history = std::move(states);
      }
      return;
    }
    case Request::base_force: answer.sum = summed(part->engine.base_force()); return;
    case Request::take_base_force_sum: answer.sum = summed(part->engine.take_base_force_sum()); return;
    case Request::base_force_sum: answer.sum = summed(part->engine.base_force_sum()); return;
    // Bodies and walls act on own particles only (engine/halo.hpp): each contact once.
    case Request::body_force: answer.sum = summed(part->engine.body_force(static_cast<std::size_t>(m.steps))); return;
    case Request::body_torque: answer.sum = summed(part->engine.body_torque(static_cast<std::size_t>(m.steps))); return;
    case Request::wall_force: answer.sum = summed(part->engine.wall_force(static_cast<std::size_t>(m.steps))); return;
    case Request::set_base_force_sum:
      part->engine.set_base_force_sum(rank == 0 ? Vec3{m.value[0], m.value[1], m.value[2]} : Vec3{});
      return;
    case Request::contacts: {
      std::vector<ContactSample> all = gathered(MPI_COMM_WORLD, part->contacts(), bytes_of<ContactSample>(), 0);
      if (rank != 0 || !answer.contacts) return;
      std::unordered_map<std::size_t, std::size_t> index;
      for (std::size_t i = 0; i < whole.particles.size(); ++i) index[whole.particles.id[i]] = i;
      for (ContactSample& c : all) {
        c.i = index.at(c.i);
        if (c.j != ContactSample::wall && c.j != ContactSample::base_wall) c.j = index.at(c.j);
      }
      *answer.contacts = std::move(all);
      return;
    }
    case Request::report: {
      PartCounts mine{part->domain.counts(), 0, static_cast<double>(part->domain.ghost_count())};
      mine.own = static_cast<double>(part->local.particles.size()) - mine.ghosts;
      answer.counts = gathered(MPI_COMM_WORLD, std::vector<PartCounts>{mine}, bytes_of<PartCounts>(), 0);
      return;
    }
    case Request::destroy: part.reset(); return;
    case Request::finish: return;
  }
}

class SplitEngine final : public Stepper {
 public:
  SplitEngine(System& whole, double skin, int threads, std::function<void(const SplitReport&)> report)
      : whole_(whole), threads_(threads), report_(std::move(report)) {
    Message m{Request::create, 0, {}, skin, threads_};
    ask(m);
  }
  ~SplitEngine() override {
    Message m{Request::destroy};
    ask(m);
    if (report_) report_(summary_);
  }
  SplitEngine(const SplitEngine&) = delete;
  SplitEngine& operator=(const SplitEngine&) = delete;

  System& system() override { return whole_; }
  const System& system() const override { return whole_; }
  void run(long long steps) override {
    if (steps <= 0) return;
    Message m{Request::run, steps};
    const double start = MPI_Wtime();
    ask(m);
    summary_.run_seconds += MPI_Wtime() - start;
  }
  // The scenario changed the whole state: the contacts' states gathered, and all split anew
  // (the base force's sum carried over).
  void refresh() override {
    const Vec3 sum = base_force_sum();
    Message h{Request::refresh_history};
    ask(h);
    Message c{Request::create, 0, {}, part_skin_, threads_};
    ask(c);
    set_base_force_sum(sum);
  }
  void reorder() override {}  // each process's engine keeps its own particles in order
  Vec3 base_force() const override { return reduce(Request::base_force); }
  Vec3 body_force(std::size_t k) const override { return reduce(Request::body_force, k); }
  Vec3 body_torque(std::size_t k) const override { return reduce(Request::body_torque, k); }
  Vec3 wall_force(std::size_t k) const override { return reduce(Request::wall_force, k); }
  Vec3 take_base_force_sum() override { return reduce(Request::take_base_force_sum); }
  Vec3 base_force_sum() const override { return reduce(Request::base_force_sum); }
  void set_base_force_sum(const Vec3& v) override {
    Message m{Request::set_base_force_sum, 0, {v.x, v.y, v.z}};
    ask(m);
  }
  std::size_t contact_count() const override { return contacts().size(); }
  std::vector<ContactSample> contacts() const override {
    Answer a;
    std::vector<ContactSample> out;
    a.contacts = &out;
    Message m{Request::contacts};
    const_cast<SplitEngine&>(*this).ask(m, a);
    return out;
  }
  std::vector<contact::HistoryEntry> history() const override {
    Answer a;
    std::vector<contact::HistoryEntry> out;
    a.history = &out;
    Message m{Request::history};
    const_cast<SplitEngine&>(*this).ask(m, a);
    return out;
  }
  // The process count and step, then each process's part.
  std::vector<char> split_state() const override {
    Answer a;
    std::vector<std::vector<char>> parts;
    a.parts = &parts;
    Message m{Request::split_state};
    const_cast<SplitEngine&>(*this).ask(m, a);
    io::BinaryWriter out;
    out.put(static_cast<int>(parts.size()));
    out.put(whole_.step);
    for (const auto& part : parts) out.put_vector(part);
    return out.bytes();
  }
  bool restore_split_state(const std::vector<char>& saved) override {
    if (saved.empty()) return false;
    io::BinaryReader in(saved);
    const int processes = in.get<int>();
    if (processes != split_world().size || in.get<long long>() != whole_.step) return false;
    std::vector<std::vector<char>> parts(static_cast<std::size_t>(processes));
    for (auto& part : parts) part = in.get_vector<char>();
    Answer a;
    a.parts = &parts;
    Message m{Request::restore, 0, {}, part_skin_, threads_};
    ask(m, a);
    return true;
  }
  kernel::Isa kernel_isa() const override { return part_ ? part_->engine.kernel_isa() : kernel::best_isa(); }

 private:
  void ask(Message& m, Answer& a) {
    const bool ends_a_split = m.request == Request::create || m.request == Request::restore || m.request == Request::destroy;
    if (ends_a_split && part_) take_counts();
    if (m.request == Request::create) part_skin_ = m.skin;
    broadcast(m);
    serve(m, part_, whole_, a);
    if (m.request == Request::create || m.request == Request::restore) ++summary_.splits;
  }
  // The current split's counts into the summary.
  void take_counts() {
    Message m{Request::report};
    Answer a;
    broadcast(m);
    serve(m, part_, whole_, a);
    double own = 0, ghosts = 0, exchange = 0;
    for (const PartCounts& c : a.counts) {
      own += c.own;
      ghosts += c.ghosts;
      exchange = std::max(exchange, c.counts.test_seconds + c.counts.update_seconds + c.counts.migration_seconds);
    }
    const ExchangeCounts& mine = a.counts.front().counts;  // the split's decisions are every process's
    summary_.processes = static_cast<int>(a.counts.size());
    summary_.bricks = part_->domain.bricks().count;
    summary_.steps += mine.steps;
    summary_.migrations += mine.migrations;
    summary_.rebalances += mine.rebalances;
    summary_.ghosts = own > 0 ? ghosts / own : 0;
    summary_.imbalance = part_->domain.imbalance();
    summary_.exchange_seconds += exchange;
  }
  void ask(Message& m) {
    Answer a;
    ask(m, a);
  }
  Vec3 reduce(Request r, std::size_t element = 0) const {
    Message m{r, static_cast<long long>(element)};
    Answer a;
    const_cast<SplitEngine&>(*this).ask(m, a);
    return a.sum;
  }

  System& whole_;
  int threads_;
  std::optional<Part> part_;
  double part_skin_ = 0;
  std::function<void(const SplitReport&)> report_;
  SplitReport summary_;
};

}  // namespace

SplitWorld split_world() {
  // Found once, by every process together (the processes per machine take a collective call).
  static const SplitWorld world = [] {
    if (!sweep::launched_by_mpi()) return SplitWorld{};
    const sweep::MpiWorld w = sweep::mpi_init();
    std::atexit([] { sweep::mpi_finalize(); });
    return SplitWorld{w.rank, w.size, w.local_size};
  }();
  return world;
}

EngineMaker split_engines(int threads, std::function<void(const SplitReport&)> report) {
  if (threads <= 0) threads = std::max(1, omp_get_num_procs() / std::max(1, split_world().local_size));
  return [threads, report](System& whole, double skin) -> std::unique_ptr<Stepper> {
    return std::make_unique<SplitEngine>(whole, skin, threads, report);
  };
}

void serve_split() {
  std::optional<Part> part;
  System copy;
  for (;;) {
    Message m{};
    broadcast(m);
    if (m.request == Request::finish) return;
    Answer answer;
    // Every process meets the same failures (the split's decisions are everyone's): process 0
    // reports, the others wait for what it asks next.
    try {
      serve(m, part, copy, answer);
    } catch (const std::exception&) {
      part.reset();
    }
  }
}

void finish_split() {
  Message m{Request::finish};
  broadcast(m);
}

#endif

}  // namespace centridem::parallel
