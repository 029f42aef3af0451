#include "metering/io/SimulationOutput.hpp"

#include "metering/Version.hpp"

#include <H5Cpp.h>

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

void appendDatasets(const std::string& path, const std::string& group, const std::vector<ExtraDataset>& sets) {
  try {
    H5::H5File file(path, H5F_ACC_RDWR);
    H5::Group g = file.createGroup(group);
    const H5::StrType text(H5::PredType::C_S1, H5T_VARIABLE);
    for (const auto& s : sets) {
      const auto write = [&](const auto& v, const H5::PredType& type) {
        const hsize_t n = v.size();
        const H5::DataSpace space(1, &n);
        H5::DataSet d = g.createDataSet(s.name, type, space);
        if (n) d.write(v.data(), type);
        d.createAttribute("units", text, H5::DataSpace(H5S_SCALAR)).write(text, s.units);
        d.createAttribute("description", text, H5::DataSpace(H5S_SCALAR)).write(text, s.description);
      };
      if (const auto* d = std::get_if<std::vector<double>>(&s.values)) write(*d, H5::PredType::NATIVE_DOUBLE);
      else write(std::get<std::vector<int>>(s.values), H5::PredType::NATIVE_INT);
    }
  } catch (const H5::Exception& e) {
    throw dem::InputError(path + ": cannot write the group " + group + ": " + e.getDetailMsg());
  }
}

}  // namespace seeddem::metering
