// The blow-up guard: an unphysical state stops the run with a message naming the step, the
// particle and the likely cause, instead of producing plausible-looking numbers.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "centridem/engine/engine.hpp"
#include "centridem/io/case.hpp"
#include "centridem/study/chute_run.hpp"
#include "helpers.hpp"

using namespace centridem;
using centridem::testing::density;
using centridem::testing::diameter;

namespace {

std::string blow_up_message(System s, double max_overlap = 0.1) {
  Engine engine(s, 0.1 * diameter);
  try {
    study::check_health(s, engine.contacts(), diameter, max_overlap);
  } catch (const study::BlowUp& e) {
    return e.what();
  }
  return "";
}

System two_particles(double gap_d) {
  System s = centridem::testing::open_system();
  s.particles.add({0, 0, 0}, diameter / 2, density, false);
  s.particles.add({(1 + gap_d) * diameter, 0, 0}, diameter / 2, density, false);
  s.dt = 1e-7;
  return s;
}

}  // namespace

TEST(BlowUp, HealthyStatePasses) { EXPECT_EQ(blow_up_message(two_particles(-0.05)), ""); }

TEST(BlowUp, DeepOverlapNamesTheParticlesAndTheCause) {
  const std::string m = blow_up_message(two_particles(-0.2));
  EXPECT_NE(m.find("particle 0 overlaps particle 1 by 0.2 d"), std::string::npos) << m;
  EXPECT_NE(m.find("run.max_overlap"), std::string::npos) << m;
  EXPECT_NE(m.find("time step"), std::string::npos) << m;
  EXPECT_EQ(blow_up_message(two_particles(-0.2), 0.25), "");
}

TEST(BlowUp, NonFiniteVelocityIsCaught) {
  System s = two_particles(0.5);
  s.particles.vx[1] = std::numeric_limits<double>::quiet_NaN();
  const std::string m = blow_up_message(s);
  EXPECT_NE(m.find("particle 1 has a non-finite"), std::string::npos) << m;
}

TEST(BlowUp, ParticleOutOfTheBoxIsCaught) {
  System s = two_particles(0.5);
  s.particles.y[0] = 3.0;  // the box ends at y = 1 m
  const std::string m = blow_up_message(s);
  EXPECT_NE(m.find("particle 0 left the box"), std::string::npos) << m;
}

TEST(BlowUp, TooSoftForTheAccelerationStopsTheRun) {
  // k = 1 N/m under 1000 g: the weight of a few layers pushes overlaps far past 0.1 d.
  const io::Case c = io::parse_case(
      "", "soft.toml",
      {"domain.flowing_particles=150", "domain.length_x_d=5", "domain.length_z_d=3", "domain.top_wall_d=60",
       "material.stiffness=1", "field.scenario=Ng", "field.N=1000", "run.steady=fixed", "run.steady_time=0.01",
       "run.measure_time=0.002", "run.settle_tolerance=1e-2"});
  try {
    study::run_chute(c, {});
    ADD_FAILURE() << "the run did not stop";
  } catch (const study::BlowUp& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("step "), std::string::npos) << m;
    EXPECT_NE(m.find("stiffness"), std::string::npos) << m;
  }
}

TEST(BlowUp, RunawayKineticEnergyNamesTheFastestParticle) {
  System s = two_particles(0.5);
  s.particles.set_velocity(1, {30.0, 0, 0});
  const double scale = 1e-12;  // J
  // A flow that speeds up (even by a factor 50 in a sample) is physics; a jump by more than
  // kinetic_growth_limit above the scale is a runaway.
  EXPECT_NO_THROW(study::check_kinetic_energy(s, 1e-10, 50 * 1e-10, scale));
  EXPECT_NO_THROW(study::check_kinetic_energy(s, 1e-16, 1e-13, scale));  // start from rest, below the scale
  EXPECT_NO_THROW(study::check_kinetic_energy(s, 0.0, 1e-9, scale));     // first sample
  std::string message;
  try {
    study::check_kinetic_energy(s, 1e-10, 1e-7, scale);
  } catch (const study::BlowUp& e) {
    message = e.what();
  }
  EXPECT_NE(message.find("grew from 1e-10 J to 1e-07 J"), std::string::npos) << message;
  EXPECT_NE(message.find("particle 1 now moves at 30 m/s"), std::string::npos) << message;
  EXPECT_NE(message.find("lower run.dt_fraction"), std::string::npos) << message;
}
