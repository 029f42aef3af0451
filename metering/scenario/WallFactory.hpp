#pragma once
// Creates mesh walls for scenarios and device files (geometry:: lives behind
// this seam so that Scenario parsing needs no mesh code).
#include "dem/Wall.hpp"
#include "metering/scenario/Scenario.hpp"

#include <memory>

namespace seeddem::metering {

/// Loads the mesh file of `w` (scale, placement, motion, material) as a wall.
/// Throws dem::InputError naming the file and the scenario location.
std::unique_ptr<dem::Wall> makeMeshWall(const WallSpec& w);

}  // namespace seeddem::metering
