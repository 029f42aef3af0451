#pragma once
// The seed population of an experiment: which shapes, in which proportion,
// in which insertion order. Shared by the seed-box drop and (in time) the
// repose test, so that "a mix of 1000 seeds 43:12:10" means one thing.
#include "dem/Random.hpp"
#include "dem/SeedShapes.hpp"

#include <array>
#include <string>
#include <vector>

namespace seeddem::metering::experiment {

/// Weights of horse-tooth : prism : spherical (any positive scale).
using MixWeights = std::array<double, 3>;

/// The shapes in MixWeights order.
inline constexpr std::array<dem::SeedShape, 3> kMixShapes{dem::SeedShape::HorseTooth, dem::SeedShape::Prism,
                                                          dem::SeedShape::Spheroid};

/// Parses "43:12:10" (three weights >= 0 with a positive sum, ':' or ','
/// separated) or a single shape name ("horse-tooth", "prism", "spherical").
/// Throws dem::InputError naming `option` and the offending part, e.g.
/// "--mix '43:x:10': 'x' is not a number (expected H:P:S weights, e.g. 43:12:10, or a shape name)".
MixWeights parseMix(const std::string& text, const std::string& option = "--mix");

/// "43:12:10" for a mix, the shape name for a single shape.
std::string mixText(const MixWeights& w);

/// Insertion order of `count` seeds: exact counts per shape by the largest
/// remainder (metering::apportion), then a Fisher-Yates shuffle with `rng`.
/// The same algorithm, draw for draw, as the repose test's mix.
std::vector<dem::SeedShape> shapeSequence(long count, const MixWeights& w, dem::Rng& rng);

}  // namespace seeddem::metering::experiment
