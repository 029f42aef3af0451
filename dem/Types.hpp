#pragma once
// Basic vector types shared by every seeddem library. All quantities are SI
// (m, kg, s, N, rad) unless a name says otherwise.
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <stdexcept>
#include <string>

namespace seeddem::dem {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;

/// Thrown for invalid user input (bad parameters, undefined pairs, ...).
/// The message is meant to be shown to the user as is.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace seeddem::dem
