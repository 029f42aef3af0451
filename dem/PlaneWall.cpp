#include "dem/PlaneWall.hpp"

#include <cmath>
#include <limits>
#include <sstream>

namespace seeddem::dem {

PlaneWall::PlaneWall(const Vec3& point, const Vec3& normal, int material, Motion motion)
    : material_(material), motion_(std::move(motion)) {
  const double len = normal.norm();
  if (!point.allFinite() || !normal.allFinite() || !(len > 0.0))
    throw InputError("plane wall: point and normal must be finite and the normal non-zero");
  point0_ = point_ = point;
  normal0_ = normal_ = normal / len;
}

void PlaneWall::setTime(double t) {
  time_ = t;
  const RigidPose pose = motion_.poseAt(t);
  point_ = pose.apply(point0_);
  normal_ = pose.R * normal0_;
}

void PlaneWall::contacts(const SphereView& s, int32_t begin, int32_t end, std::vector<WallContact>& out) const {
  for (int32_t i = begin; i < end; ++i) {
    const Vec3& x = s.position[static_cast<size_t>(i)];
    const double r = s.radius[static_cast<size_t>(i)];
    const double d = (x - point_).dot(normal_);
    if (d >= r || d <= -r) continue;
    WallContact c;
    c.sphere = i;
    c.patch = 0;
    c.normal = normal_;
    c.overlap = r - d;
    c.point = x - d * normal_;
    if (!motion_.isStatic()) {
      c.wall_velocity = motion_.velocityAt(c.point, time_);
      if (Motion::isActive(time_, motion_.rotation_start, motion_.rotation_stop))
        c.wall_angular_velocity = motion_.angular_speed * motion_.axis.normalized();
    }
    out.push_back(c);
  }
}

double PlaneWall::displacementBound(double t0, double t1) const {
  if (motion_.angular_speed != 0.0) return std::numeric_limits<double>::infinity();
  return (motion_.displacement(t1) - motion_.displacement(t0)).norm();
}

std::string PlaneWall::describe() const {
  std::ostringstream s;
  s << "plane through (" << point0_.transpose() << ") m, normal (" << normal0_.transpose() << ")";
  return s.str();
}

}  // namespace seeddem::dem
