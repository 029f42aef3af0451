#include "dem/Inserter.hpp"

#include <cmath>
#include <limits>
#include <numbers>

namespace seeddem::dem {

Quat randomRotation(Rng& rng) {
  const double u1 = rng.uniform(), u2 = 2.0 * std::numbers::pi * rng.uniform(),
               u3 = 2.0 * std::numbers::pi * rng.uniform();
  const double a = std::sqrt(1.0 - u1), b = std::sqrt(u1);
  return Quat(a * std::sin(u2), a * std::cos(u2), b * std::sin(u3), b * std::cos(u3)).normalized();
}

Inserter::Inserter(InsertionPlan plan)
    : plan_(std::move(plan)), rng_(plan_.seed), finish_time_(std::numeric_limits<double>::quiet_NaN()) {
  if (!(plan_.rate > 0.0) || !std::isfinite(plan_.rate)) throw InputError("insertion: rate must be > 0 bodies/s");
  const auto& r = plan_.region;
  if (r.shape == InsertionRegion::Shape::Cylinder && !(r.radius > 0.0 && r.height > 0.0))
    throw InputError("insertion: cylinder region needs radius > 0 and height > 0");
  if (r.shape == InsertionRegion::Shape::Box && !((r.hi - r.lo).minCoeff() > 0.0))
    throw InputError("insertion: box region needs hi > lo");
}

bool Inserter::tryPlace(Simulation& sim, int template_id) {
  const ClumpTemplate& t = sim.clumpTemplate(template_id);
  const double rb = t.bounding_radius;
  const auto& reg = plan_.region;
  const BodyArrays& bodies = sim.bodies();
  const SphereArrays& spheres = sim.spheres();
  for (int a = 0; a < plan_.attempts_per_body; ++a) {
    // Candidate centre such that the bounding sphere lies inside the region.
    Vec3 p;
    if (reg.shape == InsertionRegion::Shape::Cylinder) {
      const double rmax = reg.radius - rb, hmin = rb, hmax = reg.height - rb;
      if (rmax < 0.0 || hmax < hmin) throw InputError("insertion: region too small for a body of bounding radius " +
                                                      std::to_string(rb * 1e3) + " mm");
      const double rr = rmax * std::sqrt(rng_.uniform()), phi = 2.0 * std::numbers::pi * rng_.uniform();
      p = reg.center + Vec3(rr * std::cos(phi), rr * std::sin(phi), hmin + (hmax - hmin) * rng_.uniform());
    } else {
      const Vec3 lo = reg.lo + Vec3::Constant(rb), hi = reg.hi - Vec3::Constant(rb);
      if ((hi - lo).minCoeff() < 0.0) throw InputError("insertion: box region too small for the bodies");
      p = lo + (hi - lo).cwiseProduct(Vec3(rng_.uniform(), rng_.uniform(), rng_.uniform()));
    }
    const Quat q = randomRotation(rng_);
    const Mat3 R = q.toRotationMatrix();
    // Exact test against the spheres of bodies whose bounding spheres overlap.
    bool free = true;
    for (size_t b = 0; b < bodies.size() && free; ++b) {
      const double rb2 = sim.clumpTemplate(bodies.templ[b]).bounding_radius;
      if ((bodies.x[b] - p).squaredNorm() >= (rb + rb2) * (rb + rb2)) continue;
      const int32_t s0 = bodies.first_sphere[b], s1 = s0 + bodies.sphere_count[b];
      for (const SphereSpec& s : t.spheres) {
        const Vec3 xs = p + R * s.center;
        for (int32_t k = s0; k < s1 && free; ++k) {
          const double d = s.radius + spheres.radius[static_cast<size_t>(k)];
          if ((spheres.x[static_cast<size_t>(k)] - xs).squaredNorm() < d * d) free = false;
        }
        if (!free) break;
      }
    }
    if (!free) {
      ++failed_;
      continue;
    }
    BodyInit bi;
    bi.template_id = template_id;
    bi.material = plan_.material;
    bi.position = p;
    bi.orientation = q;
    bi.velocity = plan_.velocity;
    sim.addBody(bi);
    return true;
  }
  return false;
}

int Inserter::apply(Simulation& sim) {
  if (done() || sim.time() < plan_.start) return 0;
  // +1e-9: a time that is a whole number of insertion periods up to round-off counts as reached.
  const auto due = static_cast<size_t>(std::floor((sim.time() - plan_.start) * plan_.rate + 1e-9)) + 1;
  int n = 0;
  while (next_ < plan_.templates.size() && next_ < due) {
    if (!tryPlace(sim, plan_.templates[next_])) break;
    ++next_;
    ++n;
  }
  if (done() && std::isnan(finish_time_)) finish_time_ = sim.time();
  return n;
}

}  // namespace seeddem::dem
