#pragma once
// Prescribed rigid motion of a wall: a translation at constant velocity and a
// rotation at constant angular speed about a fixed axis, each active in a time
// window. Positions are a closed-form function of time (no accumulated error).
#include "dem/Types.hpp"

#include <cmath>
#include <limits>

namespace seeddem::dem {

/// x_world = R x_ref + p, with R a rotation and p a translation.
struct RigidPose {
  Mat3 R = Mat3::Identity();
  Vec3 p = Vec3::Zero();
  Vec3 apply(const Vec3& x) const { return R * x + p; }
  /// Inverse transform: world -> reference frame.
  Vec3 applyInverse(const Vec3& x) const { return R.transpose() * (x - p); }
};

struct Motion {
  // Translation [m/s], active for start <= t <= stop (s).
  Vec3 velocity = Vec3::Zero();
  double translation_start = 0.0;
  double translation_stop = std::numeric_limits<double>::infinity();
  // Rotation about the axis through `axis_point` along `axis` at `angular_speed`
  // [rad/s] (right-hand rule), active for rotation_start <= t <= rotation_stop.
  // The axis is carried along by the translation.
  Vec3 axis_point = Vec3::Zero();
  Vec3 axis = Vec3::UnitZ();
  double angular_speed = 0.0;
  double rotation_start = 0.0;
  double rotation_stop = std::numeric_limits<double>::infinity();

  bool isStatic() const { return velocity.squaredNorm() == 0.0 && angular_speed == 0.0; }

  static double activeTime(double t, double start, double stop) {
    if (t <= start) return 0.0;
    return (t < stop ? t : stop) - start;
  }
  static bool isActive(double t, double start, double stop) { return t >= start && t < stop; }

  Vec3 displacement(double t) const { return velocity * activeTime(t, translation_start, translation_stop); }
  double angle(double t) const { return angular_speed * activeTime(t, rotation_start, rotation_stop); }

  RigidPose poseAt(double t) const {
    RigidPose pose;
    const double a = angle(t);
    if (a != 0.0) pose.R = Eigen::AngleAxisd(a, axis.normalized()).toRotationMatrix();
    // x' = R (x - c) + c + d
    pose.p = axis_point - pose.R * axis_point + displacement(t);
    return pose;
  }

  /// Velocity [m/s] at time t of the wall material currently at world point x.
  Vec3 velocityAt(const Vec3& x, double t) const {
    Vec3 u = Vec3::Zero();
    if (isActive(t, translation_start, translation_stop)) u += velocity;
    if (angular_speed != 0.0 && isActive(t, rotation_start, rotation_stop)) {
      const Vec3 c = axis_point + displacement(t);
      u += (angular_speed * axis.normalized()).cross(x - c);
    }
    return u;
  }
};

}  // namespace seeddem::dem
