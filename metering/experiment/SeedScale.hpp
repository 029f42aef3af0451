#pragma once
// Scaling of the sampled seed sizes, shared by the repose and seed-box tests:
// the diagnosis candidates "size_scale" (every size, e.g. a coating the
// size measurement missed) and "thickness_scale" per shape (the clump's
// thickness or aspect; docs/diagnosis.md). The default (all 1) changes
// nothing: no draw, no size and no record key differs from runs made before
// the option.
#include "dem/SeedShapes.hpp"

#include <nlohmann/json.hpp>

#include <array>
#include <string>

namespace seeddem::metering::experiment {

struct SeedScale {
  double size = 1.0;  ///< [-] multiplies every sampled size (and the "sphere" diameter)
  /// [-] per shape in kMixShapes order (horse-tooth, prism, spherical):
  /// horse-tooth T (= T1 = T2), prism T1 and T2, spheroid D1 (the axis: its aspect).
  std::array<double, 3> thickness{1.0, 1.0, 1.0};

  bool isDefault() const { return size == 1.0 && thickness == std::array<double, 3>{1.0, 1.0, 1.0}; }
  /// `s` scaled (size first, then the shape's thickness).
  dem::SeedSizes apply(const dem::SeedSizes& s) const;
  /// Throws dem::InputError unless every factor is finite and in [0.5, 2]
  /// (a larger change is another seed, not a correction).
  void validate() const;
  /// {"size": ..., "thickness": [...]} for run keys and records.
  nlohmann::json toJson() const;
};

/// Index of `shape` in kMixShapes.
int mixIndex(dem::SeedShape shape);

}  // namespace seeddem::metering::experiment
