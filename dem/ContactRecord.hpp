#pragma once
#include "dem/Types.hpp"

#include <cstdint>

namespace seeddem::dem {

/// One active contact as reported to observers and writers (body level).
/// Wall k is reported as body index -1-k.
struct ContactRecord {
  int32_t body_a = -1;
  int32_t body_b = -1;
  double overlap = 0.0;                  ///< [m]
  Vec3 normal_force = Vec3::Zero();      ///< [N] on body_a
  Vec3 tangential_force = Vec3::Zero();  ///< [N] on body_a
};

}  // namespace seeddem::dem
