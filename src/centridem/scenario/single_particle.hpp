#pragma once
// The single-particle check of the rotating frame (PHYSICS.md section 7, the study's
// Fig. 4): one sphere in a square box of flat frictional walls around the rotation axis.
#include <vector>

namespace centridem::scenario {

struct SingleParticleSetup {
  double omega = 10.0;         // rad/s
  int sense = +1;
  double r0 = 0.05;            // m, start on the x axis
  double box_side = 0.2;       // m, centred on the axis
  double wall_friction = 0.5;
  bool counter_rotating = false;  // start with u0 = omega r0 against the rotation
  double duration = 1.0;       // s
  double sample_interval = 1e-3;  // s
};

struct TrajectorySample {
  double t, x, y, r;       // s; m, relative to the axis
  double a_cf_r, a_co_r;   // radial components of a_cf and a_co, over omega^2 r0
};

std::vector<TrajectorySample> run_single_particle(const SingleParticleSetup&);

}  // namespace centridem::scenario
