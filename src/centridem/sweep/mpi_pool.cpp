// Sweeps under mpirun: rank 0 hands out tasks, every rank (rank 0 too, unless told not to)
// runs them as child processes. Waits poll with a short sleep: blocking MPI calls spin and
// would take a core from the simulations.
#include <cstdlib>
#include <stdexcept>
#include <thread>

#include "centridem/sweep/runner.hpp"

#ifdef CENTRIDEM_HAVE_MPI
#include <mpi.h>

#include <deque>

#include "centridem/parallel/mpi_start.hpp"
#endif

namespace centridem::sweep {

bool launched_by_mpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"})
    if (std::getenv(v)) return true;
  return false;
}

#ifndef CENTRIDEM_HAVE_MPI

MpiWorld mpi_init() { throw std::runtime_error("launched by mpirun, but this centridem was built without MPI"); }
void mpi_finalize() {}
void mpi_release_workers(int) {}
std::vector<TaskResult> mpi_coordinate(const Plan&, const std::filesystem::path&, int, const Events&) { return {}; }
void mpi_stop_workers(int) {}
int mpi_work(const std::filesystem::path&, int) { return 1; }

#else

namespace {

constexpr int tag_ready = 1;   // worker -> 0: a free slot, with the result of its last task if any
constexpr int tag_assign = 2;  // 0 -> worker: a task, or stop
constexpr auto poll_interval = std::chrono::milliseconds(20);

void send_json(const nlohmann::json& j, int to, int tag) {
  const std::string s = j.dump();
  MPI_Send(s.data(), static_cast<int>(s.size()), MPI_CHAR, to, tag, MPI_COMM_WORLD);
}

// A message with this tag from `from` (MPI_ANY_SOURCE allowed), without blocking.
std::optional<std::pair<int, nlohmann::json>> try_receive(int from, int tag) {
  int flag = 0;
  MPI_Status st;
  MPI_Iprobe(from, tag, MPI_COMM_WORLD, &flag, &st);
  if (!flag) return std::nullopt;
  int count = 0;
  MPI_Get_count(&st, MPI_CHAR, &count);
  std::string s(static_cast<std::size_t>(count), '\0');
  MPI_Recv(s.data(), count, MPI_CHAR, st.MPI_SOURCE, tag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  return std::pair{st.MPI_SOURCE, nlohmann::json::parse(s)};
}

nlohmann::json receive(int from, int tag) {
  for (;;) {
    if (auto m = try_receive(from, tag)) return m->second;
    std::this_thread::sleep_for(poll_interval);
  }
}

int world_size() {
  int size = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  return size;
}

}  // namespace

MpiWorld mpi_init() {
  parallel::start_mpi(nullptr, nullptr);
  MpiWorld w;
  MPI_Comm_rank(MPI_COMM_WORLD, &w.rank);
  MPI_Comm_size(MPI_COMM_WORLD, &w.size);
  MPI_Comm node;
  MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, w.rank, MPI_INFO_NULL, &node);
  MPI_Comm_size(node, &w.local_size);
  MPI_Comm_free(&node);
  return w;
}

void mpi_finalize() {
  int finalised = 0;
  MPI_Finalized(&finalised);
  if (!finalised) MPI_Finalize();
}

void mpi_release_workers(int exit_code) {
  MPI_Request req;
  MPI_Ibcast(&exit_code, 1, MPI_INT, 0, MPI_COMM_WORLD, &req);
  MPI_Wait(&req, MPI_STATUS_IGNORE);
}

std::vector<TaskResult> mpi_coordinate(const Plan& plan, const std::filesystem::path& exe, int rank0_jobs,
                                       const Events& events) {
  InterruptGuard guard;
  Scheduler sched(plan, events);
  ChildSet kids;
  std::deque<int> free_slots;  // a rank per free worker slot
  const bool workers = world_size() > 1;
  if (!workers && rank0_jobs <= 0) throw std::runtime_error("no rank runs cases: --rank0-jobs 0 needs mpirun -np 2 or more");
  while (!sched.done()) {
    if (stop_if_interrupted(kids, sched)) break;
    bool busy = false;
    while (auto m = try_receive(MPI_ANY_SOURCE, tag_ready)) {
      const auto& [rank, j] = *m;
      if (j.contains("task") && j["task"].get<long long>() >= 0) {
        const auto task = j["task"].get<std::size_t>();
        TaskResult r = result_from_json(j["result"]);
        r.rank = rank;
        sched.finish(task, r);
      }
      free_slots.push_back(rank);
      busy = true;
    }
    while (auto r = kids.reap()) {
      sched.finish(r->first, r->second);
      busy = true;
    }
    for (;;) {
      const bool local_free = kids.size() < static_cast<std::size_t>(std::max(rank0_jobs, 0));
      if (free_slots.empty() && !local_free) break;
      const auto t = sched.next();
      if (!t) break;
      busy = true;
      if (!free_slots.empty()) {
        const int rank = free_slots.front();
        free_slots.pop_front();
        send_json({{"task", *t}, {"spec", to_json(plan.tasks[*t])}}, rank, tag_assign);
        if (events.started) events.started(*t, rank);
      } else {
        try {
          kids.start(exe, plan.tasks[*t], *t);
          if (events.started) events.started(*t, 0);
        } catch (const std::exception& e) {
          sched.finish(*t, {false, e.what(), 0, 0});
        }
      }
    }
    sched.report_progress();
    if (!busy) std::this_thread::sleep_for(poll_interval);
  }
  return sched.results();
}

void mpi_stop_workers(int exit_code) {
  const int size = world_size();
  for (int r = 1; r < size; ++r) send_json({{"stop", exit_code}}, r, tag_assign);
  // Drain each worker up to its last word, so that no message is left in flight at MPI_Finalize.
  for (int r = 1; r < size; ++r)
    while (!receive(r, tag_ready).contains("stopped")) {
    }
}

int mpi_work(const std::filesystem::path& exe, int jobs) {
  int go = 0;
  {
    MPI_Request req;
    MPI_Ibcast(&go, 1, MPI_INT, 0, MPI_COMM_WORLD, &req);
    for (int flag = 0; MPI_Test(&req, &flag, MPI_STATUS_IGNORE), !flag;) std::this_thread::sleep_for(poll_interval);
  }
  if (go != 0) return go < 0 ? 0 : go;
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  InterruptGuard guard;
  ChildSet kids;
  for (int k = 0; k < std::max(jobs, 1); ++k) send_json({{"task", -1}}, 0, tag_ready);
  bool terminated = false;
  for (;;) {
    bool busy = false;
    if (interrupted() && !terminated) {
      kids.terminate();  // their results (killed) still go to rank 0, which decides what follows
      terminated = true;
    }
    while (auto m = try_receive(0, tag_assign)) {
      const nlohmann::json& j = m->second;
      busy = true;
      if (j.contains("stop")) {
        kids.kill_all();
        send_json({{"stopped", true}}, 0, tag_ready);
        return j["stop"].get<int>();
      }
      const auto task = j["task"].get<std::size_t>();
      try {
        if (terminated) throw std::runtime_error("interrupted");
        kids.start(exe, task_from_json(j["spec"]), task);
      } catch (const std::exception& e) {
        send_json({{"task", task}, {"result", to_json(TaskResult{false, e.what(), 0, rank})}}, 0, tag_ready);
      }
    }
    while (auto r = kids.reap()) {
      r->second.rank = rank;
      send_json({{"task", r->first}, {"result", to_json(r->second)}}, 0, tag_ready);
      busy = true;
    }
    if (!busy) std::this_thread::sleep_for(poll_interval);
  }
}

#endif

}  // namespace centridem::sweep
