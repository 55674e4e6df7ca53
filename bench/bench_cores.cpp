// What two cores of this host can give at most, at this moment. A fixed amount of work is
// timed on one thread alone, then on two threads at once, each doing all of it, with no
// synchronisation between them. Two kinds of work:
// - arithmetic: 16 independent multiply-add chains in registers, no memory traffic;
// - stream: passes of y = m y + x over two arrays of 1.5 MB per thread, larger than a core's
//   L2, so read from the shared L3 like the engine's streaming passes.
// On a dedicated machine both threads of the pair take the lone thread's time. On a shared
// host a tenant on the same physical core, a busy hypervisor or a neighbour on the L3 slows
// them, and any code that splits its work in two equal halves and waits for both at the end
// can then speed up by at most
//   static ceiling   = 2 t_alone / max(t_a, t_b),
// and a code that balanced its work between the two at run time by at most
//   balanced ceiling = t_alone / t_a + t_alone / t_b.
// Two more kinds, stepped and stepped-stream, do the arithmetic or the stream as the engine
// does its steps: 3000 steps, each split in two equal halves with a barrier after it, against
// the whole of each step on one thread (for the stream: one thread's passes over both
// threads' arrays, 6 MB, as one engine thread streams the whole system). Every stall of either
// thread then stalls both, so their speed-up t_alone / t_pair (printed as both ceilings) is
// the most a step-synchronised code of that kind gets on this host; the engine's step is
// mostly streaming passes and gathers from L3.
// A last measurement, the handoff, is the price of the data two threads share: two threads
// take turns to bump one counter, each spinning until it sees the other's bump, so that its
// cache line crosses from one core to the other and back each turn. Half a round trip is
// the latency of each line one core writes and the other reads next (a boundary particle's
// position read by the other block's pair forces, a force its sums read): about 40 ns
// between cores that share an L3, 100 ns or more across a package's dies or sockets.
// bench/thread-scaling runs it beside the engine's two-thread measurements.
//
//   bench_cores [ROUNDS [SECONDS]]   (1 round, about 1 s of each work per run)
// Each round prints one line per kind of work:
//   cores WORK alone A pair B C static S balanced D
// and one for the handoff (one way: half the round trip, in ns):
//   handoff one-way H ns round-trips COUNT
#include <omp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <vector>

namespace {

// Read and written through volatile, so that the compiler can neither work a result out
// beforehand nor drop the work.
volatile double factor = 0.999999999, offset = 1e-9, observed = 0.0;

double seconds_of(const std::function<void()>& work) {
  const auto start = std::chrono::steady_clock::now();
  work();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// `iterations` rounds of 16 independent multiplies and adds, all in registers.
void arithmetic(long iterations) {
  const double m = factor, c = offset;
  double a[16];
  for (int k = 0; k < 16; ++k) a[k] = 1.0 + 1e-9 * k;
  for (long i = 0; i < iterations; ++i)
    for (double& v : a) v = v * m + c;
  double sum = 0.0;
  for (double v : a) sum += v;
  observed = sum;
}

// One thread's arrays for the stream work: 2 x 1.5 MB.
struct Arrays {
  std::vector<double> x = std::vector<double>(196608, 1.0), y = std::vector<double>(196608, 1.0);
};

// `iterations` passes of y = m y + x.
void stream(long iterations, Arrays& a) {
  const double m = factor;
  double* __restrict y = a.y.data();
  const double* __restrict x = a.x.data();
  const std::size_t n = a.y.size();
  for (long i = 0; i < iterations; ++i)
    for (std::size_t k = 0; k < n; ++k) y[k] = m * y[k] + x[k];
  observed = y[n / 2];
}

// Times work(iterations, thread) alone and as a pair, `rounds` times, after calibrating the
// iterations to about `target` seconds alone; prints a line per round. Returns 2 on failure.
int measure(const char* name, int rounds, double target, const std::function<void(long, int)>& work) {
  long iterations = 1;
  while (seconds_of([&] { work(iterations, 0); }) < 0.1)
    if ((iterations *= 2) > (1L << 40)) {
      std::fprintf(stderr, "bench_cores: the %s work takes no time: compiled away?\n", name);
      return 2;
    }
  iterations = std::max(1L, static_cast<long>(static_cast<double>(iterations) * target /
                                               seconds_of([&] { work(iterations, 0); })));
  for (int r = 0; r < rounds; ++r) {
    const double alone = seconds_of([&] { work(iterations, 0); });
    double pair[2] = {0.0, 0.0};
    int team = 0;
#pragma omp parallel num_threads(2)
    {
#pragma omp single
      team = omp_get_num_threads();
      // (single's closing barrier starts both at once)
      if (team == 2) {
        const int t = omp_get_thread_num();
        pair[t] = seconds_of([&] { work(iterations, t); });
      }
    }
    if (team != 2) {
      std::fprintf(stderr, "bench_cores: OpenMP gave a team of %d threads, not 2 (OMP_THREAD_LIMIT?)\n", team);
      return 2;
    }
    std::printf("cores %s alone %.3f pair %.3f %.3f static %.3f balanced %.3f\n", name, alone, pair[0], pair[1],
                2.0 * alone / std::max(pair[0], pair[1]), alone / pair[0] + alone / pair[1]);
  }
  return 0;
}

// A stepped work: `steps` steps, each done whole on one thread (both halves in turn), then
// each step's two halves on two threads with a barrier after every step.
int measure_stepped(const char* name, int rounds, double target, const std::function<void(long, int)>& half) {
  constexpr int steps = 3000;
  const auto run_alone = [&](long iterations, int count) {
    for (int s = 0; s < count; ++s) {
      half(iterations, 0);
      half(iterations, 1);
    }
  };
  // Calibrated on 100 steps long enough to time; the work is linear in the iterations.
  long probe = 1;
  double probe_time = 0;
  while ((probe_time = seconds_of([&] { run_alone(probe, 100); })) < 0.01) probe *= 2;
  const long iterations = std::max(1L, static_cast<long>(target * probe * 100 / (steps * probe_time)));
  for (int r = 0; r < rounds; ++r) {
    const double alone = seconds_of([&] { run_alone(iterations, steps); });
    const double pair = seconds_of([&] {
#pragma omp parallel num_threads(2)
      for (int s = 0; s < steps; ++s) {
        half(iterations, omp_get_thread_num());
#pragma omp barrier
      }
    });
    std::printf("cores %s alone %.3f pair %.3f %.3f static %.3f balanced %.3f\n", name, alone, pair, pair,
                alone / pair, alone / pair);
  }
  return 0;
}

// The handoff: `target` seconds of round trips of one cache line between the two threads,
// `rounds` times. (If the two threads share a core, on an oversubscribed machine, each turn
// waits for the scheduler: the clock is read every 64 turns so that a round still ends.)
int measure_handoff(int rounds, double target) {
  struct alignas(64) Line {
    std::atomic<long> turn{0};
  };
  static Line line;
  for (int r = 0; r < rounds; ++r) {
    line.turn.store(0);
    long trips = 0;
    double seconds = 0.0;
    int team = 0;
#pragma omp parallel num_threads(2)
    {
#pragma omp single
      team = omp_get_num_threads();
      if (team == 2) {
        const long mine = omp_get_thread_num();  // thread 0 moves on even turns, thread 1 on odd ones
        const auto start = std::chrono::steady_clock::now();
        for (long k = mine;; k += 2) {
          long seen;
          while ((seen = line.turn.load(std::memory_order_acquire)) != k && seen >= 0) {
          }
          if (seen < 0) break;  // thread 0 has stopped
          if (mine == 0 && k % 128 == 0) {
            const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
            if (elapsed > target) {
              trips = k / 2;
              seconds = elapsed;
              line.turn.store(-1, std::memory_order_release);
              break;
            }
          }
          line.turn.store(k + 1, std::memory_order_release);
        }
      }
    }
    if (team != 2) {
      std::fprintf(stderr, "bench_cores: OpenMP gave a team of %d threads, not 2 (OMP_THREAD_LIMIT?)\n", team);
      return 2;
    }
    std::printf("handoff one-way %.1f ns round-trips %ld\n", 0.5e9 * seconds / static_cast<double>(std::max(1L, trips)), trips);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const int rounds = argc > 1 ? std::atoi(argv[1]) : 1;
  const double target = argc > 2 ? std::atof(argv[2]) : 1.0;
  if (rounds < 1 || !(target > 0.0)) {
    std::fprintf(stderr, "usage: %s [ROUNDS [SECONDS]]  (ROUNDS >= 1, SECONDS > 0)\n", argv[0]);
    return 2;
  }
  Arrays arrays[2];  // one set per thread, made before any timing
  if (const int rc = measure("arithmetic", rounds, target, [](long iterations, int) { arithmetic(iterations); }))
    return rc;
  if (const int rc = measure("stream", rounds, target, [&](long iterations, int t) { stream(iterations, arrays[t]); }))
    return rc;
  if (const int rc = measure_stepped("stepped", rounds, target, [](long iterations, int) { arithmetic(iterations); }))
    return rc;
  if (const int rc = measure_stepped("stepped-stream", rounds, target,
                                     [&](long iterations, int t) { stream(iterations, arrays[t]); }))
    return rc;
  return measure_handoff(rounds, 0.25 * target);
}
