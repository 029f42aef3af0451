#pragma once
// Analytic plane wall: the half-space boundary {x : (x - point).n = 0}, with
// particles on the side the normal points to.
#include "dem/Motion.hpp"
#include "dem/Wall.hpp"

namespace seeddem::dem {

class PlaneWall final : public Wall {
 public:
  /// `normal` need not be unit length; throws InputError if it is zero or non-finite.
  PlaneWall(const Vec3& point, const Vec3& normal, int material, Motion motion = {});

  int material() const override { return material_; }
  void setTime(double t) override;
  /// A sphere touches the plane when its signed centre distance d satisfies
  /// -r < d < r (overlap r - d up to 2r); a sphere further behind the plane is
  /// considered escaped and ignored. One contact per sphere, patch 0.
  void contacts(const SphereView& spheres, int32_t begin, int32_t end,
                std::vector<WallContact>& out) const override;
  std::string describe() const override;
  void setMotion(const Motion& motion) override {
    motion_ = motion;
    setTime(time_);
  }
  /// 0 when static, |v| x active time for a translating plane; infinite when it rotates.
  double displacementBound(double t0, double t1) const override;

  const Vec3& point() const { return point_; }
  const Vec3& normal() const { return normal_; }

 private:
  Vec3 point0_, normal0_;  // at t = 0
  Vec3 point_, normal_;    // at the current time
  int material_;
  Motion motion_;
  double time_ = 0.0;
};

}  // namespace seeddem::dem
