#include "metering/experiment/TimeStepProbe.hpp"

#include "dem/PlaneWall.hpp"

#include <algorithm>
#include <memory>

namespace seeddem::metering::experiment {

dem::TimeStepEstimate probeTimeStep(const dem::Simulation& sim, const std::vector<int>& templates,
                                    const std::vector<int>& materials, int wall_material, double v_impact) {
  const dem::MaterialTable& mt = sim.materials();
  dem::Simulation probe(mt, sim.config());
  size_t lightest = 0;
  auto mass = [&](size_t k) { return sim.clumpTemplate(templates[k]).volume * mt.material(materials[k]).density; };
  for (size_t k = 0; k < templates.size(); ++k)
    if (mass(k) < mass(lightest)) lightest = k;
  // The largest sphere of any body bounds R* from above.
  double rmax = 0.0;
  for (int t : templates) rmax = std::max(rmax, sim.clumpTemplate(t).maxSphereRadius());
  const int pt = probe.addTemplate(sim.clumpTemplate(templates[lightest]));
  const int big = probe.addTemplate(dem::ClumpTemplate::fromSpheres("probe", {{dem::Vec3::Zero(), rmax}}));
  for (int k = 0; k < 2; ++k) {
    dem::BodyInit b;
    b.template_id = k == 0 ? pt : big;
    b.material = materials[lightest];
    b.position = dem::Vec3(0.1 * k, 0, 0.05);
    probe.addBody(b);
  }
  probe.addWall(std::make_unique<dem::PlaneWall>(dem::Vec3::Zero(), dem::Vec3::UnitZ(), wall_material));
  return probe.estimateTimeStep(v_impact);
}

}  // namespace seeddem::metering::experiment
