#pragma once
// How the engine evaluates the contact law over its neighbour list, fast. The list is taken
// a batch of entries at a time: (1) the separations of all entries are computed, (2) the
// entries in contact picked out, (3) the contact law (contact::pair_force, its only
// definition) run over those in a loop without branches. Passes (1) and (3) are plain loops
// over arrays that the compiler turns into vector code. add_forces then adds the forces to
// the particles in list order, so the sums are those of a plain loop over the list.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "centridem/contact/laws.hpp"
#include "centridem/core/box.hpp"
#include "centridem/core/particles.hpp"

namespace centridem::kernel {

// A batch of list entries and the contacts among them (structure of arrays).
struct ContactBatch {
  static constexpr std::size_t capacity = 256;
  // Per entry of the batch: the pair, x_j - x_i (minimum image, m), and whether it touches.
  alignas(64) std::uint32_t i[capacity], j[capacity];
  alignas(64) double dx[capacity], dy[capacity], dz[capacity], dist2[capacity];
  alignas(64) double damping_scale[capacity];  // the pair's contact::damping_scale (kg/s)
  alignas(64) std::uint8_t touching[capacity];
  // Per contact: its entry and pair, the force on i (on j the opposite, N), torques on i and
  // j (N m).
  std::size_t count = 0;
  alignas(64) std::uint32_t entry[capacity], contact_i[capacity], contact_j[capacity];
  alignas(64) double fx[capacity], fy[capacity], fz[capacity];
  alignas(64) double tix[capacity], tiy[capacity], tiz[capacity];
  alignas(64) double tjx[capacity], tjy[capacity], tjz[capacity];
  // Per contact, for a law with history (evaluate_general_batch): its state, taken from its
  // entry's and put back after (spring x, y, z, rolling x, y, z).
  alignas(64) double state[6][capacity];
};

// A particle's centre (m) and radius (m) side by side, as the separations pass reads them:
// one aligned load per particle instead of one from each of four arrays.
struct alignas(32) Sphere {
  double x, y, z, radius;
};
// spheres[i] for the particles [begin, end), from their current positions.
void place_spheres(const Particles&, std::size_t begin, std::size_t end, Sphere* spheres);

// The neighbour list as the kernel reads it: entry k is the pair (owners[k], partners[k])
// with contact::damping_scale damping_scale[k]; spheres holds every particle's place_spheres
// record at the current positions.
struct PairList {
  const std::uint32_t* owners;
  const std::uint32_t* partners;
  const double* damping_scale;
  const Sphere* spheres;
};

// The instruction sets the kernel is compiled for; avx512_gather is avx512 with the hardware's
// gathers. Every one gives the same bits (a test compares them), so the choice changes only
// the speed.
enum class Isa { baseline, avx2, avx512, avx512_gather };
const char* isa_name(Isa);
std::vector<Isa> supported_isas();  // by this build and CPU, best last
// The last supported one, or the one the environment names: CENTRIDEM_KERNEL_ISA=baseline,
// avx2, avx512 or avx512-gather.
Isa best_isa();
// The variants the engine times against each other on its first steps, keeping the fastest:
// where the CPU has AVX-512, both AVX-512 ones and the AVX2 one (whether the hardware's
// gathers pay, and whether the AVX2 variant's sphere records beat the wider vectors, depends
// on the host: docs/results/performance/log-2026-12-14-to-24.md, 2026-12-16 and 2026-12-18 on the Zen 5 host), else
// best_isa() alone. At most max_tuning_candidates of them.
inline constexpr std::size_t max_tuning_candidates = 3;
std::vector<Isa> tuning_candidates();
// Whether the variant reads PairList::spheres (the others read the particles' arrays).
bool reads_spheres(Isa);

// Fills the batch with the list entries [first, first + size) (size <= capacity), finds the
// contacts among them and evaluates their forces.
void evaluate_batch(const Particles&, const Box&, const contact::Material&, const PairList&, std::size_t first,
                    std::size_t size, ContactBatch&, Isa = best_isa());

// The contacts' states of a list as columns, one per component (vector loops read them
// without gathers across a struct): the tangential spring (m) and the elastic rolling torque
// (N m), each oriented for its entry's pair (owner i, partner j): the spring of i's contact
// point relative to j's, the torque on i. A law without rolling springs has no rolling
// columns (null).
struct StateColumns {
  double* spring[3] = {nullptr, nullptr, nullptr};
  double* rolling[3] = {nullptr, nullptr, nullptr};
  StateColumns from(std::size_t k) const {
    StateColumns c = *this;
    for (int a = 0; a < 3; ++a) {
      if (c.spring[a]) c.spring[a] += k;
      if (c.rolling[a]) c.rolling[a] += k;
    }
    return c;
  }
  contact::ContactState get(std::size_t k) const {
    contact::ContactState s;
    if (spring[0]) s.spring = {spring[0][k], spring[1][k], spring[2][k]};
    if (rolling[0]) s.rolling = {rolling[0][k], rolling[1][k], rolling[2][k]};
    return s;
  }
  void set(std::size_t k, const contact::ContactState& s) const {
    if (spring[0]) spring[0][k] = s.spring.x, spring[1][k] = s.spring.y, spring[2][k] = s.spring.z;
    if (rolling[0]) rolling[0][k] = s.rolling.x, rolling[1][k] = s.rolling.y, rolling[2][k] = s.rolling.z;
  }
};

// evaluate_batch for a law other than plain `linear` (contact/laws.hpp), with the contacts'
// states: entry first + s of the list has its state at row s of `states` (no columns for a
// law without history). With `update` the states advance over the step dt (s), and those of
// entries no longer in contact are cleared. With spheres_placed (list.spheres holds the
// current records) and AVX2, the separations from the records; either way the same bits.
void evaluate_general_batch(const Particles&, const Box&, const contact::Material&, const contact::Law&, double dt,
                            bool update, const PairList&, const StateColumns& states, bool spheres_placed,
                            std::size_t first, std::size_t size, ContactBatch&);

// The entries [first, last) of the list closer than r_i + r_j + margin (m), kept in order:
// their pairs and damping scales written to owners, partners and damping_scale from index 0
// on, each of which must have room for last - first + 3 values (the vector variant stores 4
// at a time). Returns how many were kept. With spheres_placed (list.spheres holds the current
// records) and AVX2, 4 entries at a time from the records; else from the particles' arrays.
// Either way the same entries.
std::size_t shortlist(const Particles&, const Box&, const PairList&, std::size_t first, std::size_t last,
                      double margin, bool spheres_placed, std::uint32_t* owners, std::uint32_t* partners,
                      double* damping_scale);

// Adds the batch's contact forces and torques to sums (fx, fy, fz, tx, ty, tz per particle),
// contact after contact, first to i and then to j: the additions of a plain loop over the
// list, in its order.
void add_forces(const ContactBatch&, double* sums, Isa = best_isa());

// The sums add_forces made for the particles [begin, end) taken into the six arrays out (fx,
// fy, fz, tx, ty, tz): out = 0.0 + sum, or with `add` out += sum; and the sums zeroed for the
// next step, while their cache lines are at hand. One pass, reading each particle's six
// together.
void take_sums(double* sums, std::size_t begin, std::size_t end, double* const* out, bool add);

}  // namespace centridem::kernel
