#pragma once
// The time step of an experiment that generates its bodies during the run
// (so the simulation has none yet to estimate from): a two-body probe of the
// lightest body against a sphere of the largest sub-sphere radius (which
// bounds R* from above), with the bodies' materials and a plane wall, at the
// impact speed of the experiment's fall. The repose and seed-box tests use
// it; the recommended step is 0.25 x the stability limit (TimeStep.hpp).
#include "dem/Simulation.hpp"
#include "dem/TimeStep.hpp"

#include <vector>

namespace seeddem::metering::experiment {

/// `templates[k]` and `materials[k]` of body k (ids in `sim`), `wall_material`
/// of the probe's wall, `v_impact` [m/s]. The probe uses sim's materials and config.
dem::TimeStepEstimate probeTimeStep(const dem::Simulation& sim, const std::vector<int>& templates,
                                    const std::vector<int>& materials, int wall_material, double v_impact);

}  // namespace seeddem::metering::experiment
