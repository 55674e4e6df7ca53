// What two cores of this host can give at most, at this moment: the same fixed amount of
// arithmetic (no memory traffic, no synchronisation) timed on one thread alone, then on two
// threads at once, each doing the whole amount. On a dedicated machine both threads take
// the lone thread's time. On a shared host a tenant on the same physical core or a busy
// hypervisor slows one of them, and any code that splits its work in two equal halves and
// waits for both (as the engine's step does) can then speed up by at most
//   static ceiling   = 2 t_alone / max(t_a, t_b),
// and a code that balanced its work between the two at run time by at most
//   balanced ceiling = t_alone / t_a + t_alone / t_b.
// bench/thread-scaling runs it beside the engine's two-thread measurements.
//
//   bench_cores [ROUNDS [SECONDS]]   (1 round, about 1 s of work per run)
// Each round prints one line:
//   cores alone A pair B C static S balanced D
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace {

// Read and written through volatile, so that the compiler can neither work the result out
// beforehand nor drop the work.
volatile double factor = 0.999999999, offset = 1e-9, observed = 0.0;

// `iterations` rounds of 16 independent multiplies and adds, all in registers; returns the
// seconds taken.
double arithmetic(long iterations) {
  const double m = factor, c = offset;
  double a[16];
  for (int k = 0; k < 16; ++k) a[k] = 1.0 + 1e-9 * k;
  const auto start = std::chrono::steady_clock::now();
  for (long i = 0; i < iterations; ++i)
    for (double& v : a) v = v * m + c;
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  double sum = 0.0;
  for (double v : a) sum += v;
  observed = sum;
  return seconds;
}

}  // namespace

int main(int argc, char** argv) {
  const int rounds = argc > 1 ? std::atoi(argv[1]) : 1;
  const double target = argc > 2 ? std::atof(argv[2]) : 1.0;
  if (rounds < 1 || !(target > 0.0)) {
    std::fprintf(stderr, "usage: %s [ROUNDS [SECONDS]]  (ROUNDS >= 1, SECONDS > 0)\n", argv[0]);
    return 2;
  }
  // Calibrate on one thread: the iterations that take about `target` seconds.
  long iterations = 1 << 20;
  while (arithmetic(iterations) < 0.1)
    if ((iterations *= 2) > (1L << 40)) {
      std::fprintf(stderr, "bench_cores: the arithmetic takes no time: compiled away?\n");
      return 2;
    }
  iterations = std::max(1L, static_cast<long>(static_cast<double>(iterations) * target / arithmetic(iterations)));
  for (int r = 0; r < rounds; ++r) {
    const double alone = arithmetic(iterations);
    double pair[2] = {0.0, 0.0};
    int team = 0;
#pragma omp parallel num_threads(2)
    {
#pragma omp single
      team = omp_get_num_threads();
      // (single's closing barrier starts both at once)
      if (team == 2) pair[omp_get_thread_num()] = arithmetic(iterations);
    }
    if (team != 2) {
      std::fprintf(stderr, "bench_cores: OpenMP gave a team of %d threads, not 2 (OMP_THREAD_LIMIT?)\n", team);
      return 2;
    }
    std::printf("cores alone %.3f pair %.3f %.3f static %.3f balanced %.3f\n", alone, pair[0], pair[1],
                2.0 * alone / std::max(pair[0], pair[1]), alone / pair[0] + alone / pair[1]);
  }
  return 0;
}
