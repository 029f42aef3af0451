#pragma once
// Sphere-level candidate pairs: |xi - xj| < ri + rj + skin, spheres of the
// same body excluded. The cell grid is the fast path; the brute-force finder
// is the reference it is tested against (Jolt BroadPhaseBruteForce idea).
#include "dem/Types.hpp"

#include <cstdint>
#include <span>
#include <vector>

namespace seeddem::dem {

struct SpherePair {
  int32_t i = 0, j = 0;  ///< i < j
  friend bool operator==(const SpherePair&, const SpherePair&) = default;
  friend bool operator<(const SpherePair& a, const SpherePair& b) {
    return a.i < b.i || (a.i == b.i && a.j < b.j);
  }
};

struct NeighborInput {
  std::span<const Vec3> x;         ///< sphere centres [m]
  std::span<const double> radius;  ///< [m]
  std::span<const int32_t> body;   ///< owner body per sphere; equal ids are never paired
  double skin = 0.0;               ///< [m]
};

/// Cell grid (cell edge = 2 r_max + skin), output sorted by (i, j).
/// Deterministic for any thread count.
void findPairsCellGrid(const NeighborInput& in, std::vector<SpherePair>& out, int threads = 0);
/// O(N^2) reference, output sorted by (i, j).
void findPairsBruteForce(const NeighborInput& in, std::vector<SpherePair>& out);

}  // namespace seeddem::dem
