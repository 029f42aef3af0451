#pragma once
// The rest criterion every experiment uses: the kinetic-energy speed
// v_E = sqrt(2 E_kin / M) [m/s], E_kin the total kinetic energy of the
// bodies, translational *and rotational*, M their total mass. It equals the
// rms translational speed only when nothing spins; seeds rocking in place
// keep it above that. "At rest" means v_E below a rest speed (2 mm/s by
// default in the repose and seed-box tests).
#include "dem/Simulation.hpp"

#include <cmath>

namespace seeddem::metering::experiment {

inline double energySpeed(const dem::Simulation& sim) {
  double m = 0.0;
  for (size_t b = 0; b < sim.bodies().size(); ++b) m += sim.bodies().mass[b];
  return m > 0.0 ? std::sqrt(2.0 * sim.kineticEnergy() / m) : 0.0;
}

}  // namespace seeddem::metering::experiment
