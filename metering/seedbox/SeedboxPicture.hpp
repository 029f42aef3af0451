#pragma once
// The side-view picture of a seed-box run (like the paper's Fig. 17): the
// device outline (plate face, floor, cover), the seeds' sub-spheres coloured
// by shape (horse-tooth orange, prism blue, spherical green), the fitted
// free surface (red) and L1 / L2 drawn as labelled bars at the plate and
// at the cover.
#include "dem/Types.hpp"
#include "metering/seedbox/Device.hpp"
#include "metering/seedbox/SeedboxFeatures.hpp"

#include <string>
#include <vector>

namespace seeddem::metering::seedbox {

/// `shape` per sphere: 0 horse-tooth, 1 prism, 2 spherical. PNG, 0.25 mm per pixel.
void writeSeedboxPicture(const std::string& path, const Device& dev, const std::vector<dem::Vec3>& x,
                         const std::vector<double>& r, const std::vector<int>& shape, const SeedboxFeatures& f);

}  // namespace seeddem::metering::seedbox
