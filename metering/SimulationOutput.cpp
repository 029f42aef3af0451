#include "metering/SimulationOutput.hpp"

#include "metering/Version.hpp"

namespace seeddem::metering {

std::unique_ptr<Hdf5Writer> openTrajectory(const std::string& path, const dem::Simulation& sim, OutputOptions opt) {
  std::vector<double> radius;
  std::vector<int> templ;
  for (size_t b = 0; b < sim.bodies().size(); ++b) {
    radius.push_back(sim.clumpTemplate(sim.bodies().templ[b]).equivalentRadius());
    templ.push_back(sim.bodies().templ[b]);
  }
  auto w = std::make_unique<Hdf5Writer>(path, radius, templ, opt);
  w->setAttribute("code_version", codeVersion());
  return w;
}

void writeState(Hdf5Writer& w, const dem::Simulation& sim, bool with_contacts, std::vector<dem::ContactRecord>& scratch) {
  scratch.clear();
  if (with_contacts) sim.collectContacts(scratch);
  OutputFrame f;
  f.time = sim.time();
  f.position = sim.bodies().x;
  f.velocity = sim.bodies().v;
  f.angular_velocity = sim.bodies().omega;
  f.orientation = sim.bodies().q;
  f.contacts = scratch;
  f.kinetic_energy = sim.kineticEnergy();
  f.potential_energy = sim.potentialEnergy();
  w.writeFrame(f);
}

}  // namespace seeddem::metering
