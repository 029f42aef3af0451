#include "dem/Stability.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace seeddem::dem {

namespace {

bool finite(const Vec3& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); }

std::string fmt(const char* f, double a) {
  char b[64];
  std::snprintf(b, sizeof b, f, a);
  return b;
}

std::string partnerText(const Simulation& sim, int partner) {
  if (partner == Instability::kNoPartner) return "no contact";
  if (partner >= 0) return "a contact with body " + std::to_string(partner);
  return "a contact with wall " + std::to_string(-1 - partner) + " (" + sim.wall(-1 - partner).describe() + ")";
}

}  // namespace

const char* causeName(Instability::Cause c) {
  switch (c) {
    case Instability::Cause::TimeStep: return "time step";
    case Instability::Cause::InsertionOverlap: return "insertion overlap";
    case Instability::Cause::WallPierced: return "wall pierced";
    case Instability::Cause::Unknown: break;
  }
  return "unknown";
}

std::optional<Instability> checkStability(const Simulation& sim, const StabilityLimits& limits, long start_step) {
  const BodyArrays& B = sim.bodies();
  const auto n = static_cast<int>(B.size());
  int bad = -1, fast = -1;
  double v_finite = 0.0, v_fast = 0.0;
  for (int b = 0; b < n; ++b) {
    const auto i = static_cast<size_t>(b);
    if (!finite(B.x[i]) || !finite(B.v[i]) || !finite(B.omega[i]) || !finite(B.L[i])) {
      if (bad < 0) bad = b;
      continue;
    }
    const double v = B.v[i].norm();
    v_finite = std::max(v_finite, v);
    if (limits.max_speed > 0.0 && v > limits.max_speed && v > v_fast) {
      fast = b;
      v_fast = v;
    }
  }
  // Contacts of the last step: the deepest one relative to the smaller
  // sphere radius, and per body its deepest one (for the report).
  // Before the run's first step there are no contacts yet: the sphere pairs
  // that overlap are found directly (body-body only).
  std::vector<ContactRecord> contacts;
  if (sim.stepCount() == start_step) {
    const SphereArrays& S = sim.spheres();
    std::vector<SpherePair> pairs;
    findPairsCellGrid({S.x, S.radius, S.body, 0.0}, pairs, 1);
    for (const SpherePair& p : pairs) {
      const auto i = static_cast<size_t>(p.i), j = static_cast<size_t>(p.j);
      const double overlap = S.radius[i] + S.radius[j] - (S.x[i] - S.x[j]).norm();
      if (overlap > 0.0) {
        ContactRecord r;
        r.body_a = S.body[i];
        r.body_b = S.body[j];
        r.overlap = overlap;
        contacts.push_back(r);
      }
    }
  } else {
    sim.collectContacts(contacts);
  }
  const auto rmin = [&](int b) { return sim.clumpTemplate(B.templ[static_cast<size_t>(b)]).minSphereRadius(); };
  std::vector<int> deepest(static_cast<size_t>(n), -1);
  std::vector<double> deepest_overlap(static_cast<size_t>(n), -1.0);
  int worst = -1;
  double worst_fraction = 0.0;
  for (size_t c = 0; c < contacts.size(); ++c) {
    const ContactRecord& r = contacts[c];
    if (!std::isfinite(r.overlap)) continue;
    for (int b : {r.body_a, r.body_b})
      if (b >= 0 && r.overlap > deepest_overlap[static_cast<size_t>(b)]) {
        deepest_overlap[static_cast<size_t>(b)] = r.overlap;
        deepest[static_cast<size_t>(b)] = static_cast<int>(c);
      }
    const double radius = r.body_b >= 0 ? std::min(rmin(r.body_a), rmin(r.body_b)) : rmin(r.body_a);
    const double f = r.overlap / radius;
    if (f > worst_fraction) {
      worst_fraction = f;
      worst = static_cast<int>(c);
    }
  }
  const bool too_deep = worst >= 0 && worst_fraction > limits.max_overlap_fraction;
  if (bad < 0 && fast < 0 && !too_deep) return std::nullopt;

  Instability in;
  in.step = sim.stepCount();
  in.time = sim.time();
  in.time_step = sim.timeStep();
  const auto fillContact = [&](int c, int self) {
    if (c < 0) return;
    const ContactRecord& r = contacts[static_cast<size_t>(c)];
    in.partner = r.body_a == self ? r.body_b : r.body_a;
    in.overlap = r.overlap;
    in.radius = r.body_b >= 0 ? std::min(rmin(r.body_a), rmin(r.body_b)) : rmin(r.body_a);
  };
  if (bad >= 0) {
    in.kind = Instability::Kind::NonFinite;
    in.body = bad;
    in.speed = v_finite;
    fillContact(deepest[static_cast<size_t>(bad)], bad);
  } else if (fast >= 0) {
    in.kind = Instability::Kind::Speed;
    in.body = fast;
    in.speed = v_fast;
    fillContact(deepest[static_cast<size_t>(fast)], fast);
  } else {
    in.kind = Instability::Kind::Overlap;
    const ContactRecord& r = contacts[static_cast<size_t>(worst)];
    in.body = r.body_a;
    in.speed = B.v[static_cast<size_t>(r.body_a)].norm();
    fillContact(worst, r.body_a);
  }
  if (in.radius == 0.0) in.radius = rmin(in.body);

  // The cause. The stability limit at the speeds now: a head-on approach at
  // twice the fastest finite body speed (at least 1 mm/s).
  const double approach = std::max(2.0 * std::max(v_finite, in.speed), 1e-3);
  const TimeStepEstimate est = sim.estimateTimeStep(approach);
  in.critical = est.critical;
  const bool deep = in.partner != Instability::kNoPartner && in.overlap > limits.max_overlap_fraction * in.radius;
  if (sim.stepCount() == start_step && deep) {
    in.cause = Instability::Cause::InsertionOverlap;
  } else if (in.time_step > est.critical) {
    in.cause = Instability::Cause::TimeStep;
  } else if (deep && in.partner < 0) {
    in.cause = Instability::Cause::WallPierced;
  } else {
    in.cause = Instability::Cause::Unknown;
  }

  const char* what = in.kind == Instability::Kind::NonFinite ? "has a non-finite position or velocity"
                     : in.kind == Instability::Kind::Speed  ? "moves faster than the limit"
                                                            : "overlaps beyond the limit";
  std::string m = "unstable at t = " + fmt("%.6g", in.time) + " s (step " + std::to_string(in.step) + "): body " +
                  std::to_string(in.body) + " " + what;
  if (in.kind == Instability::Kind::Speed)
    m += " (" + fmt("%.4g", in.speed) + " m/s > " + fmt("%.4g", limits.max_speed) + " m/s)";
  m += "; its deepest contact is " + partnerText(sim, in.partner);
  if (in.partner != Instability::kNoPartner)
    m += ", overlap " + fmt("%.4g", in.overlap * 1e3) + " mm = " + fmt("%.3g", 100.0 * in.overlap / in.radius) +
         " % of the sphere radius " + fmt("%.4g", in.radius * 1e3) + " mm (limit " +
         fmt("%.3g", 100.0 * limits.max_overlap_fraction) + " %)";
  m += ". Likely cause: " + std::string(causeName(in.cause)) + ": ";
  switch (in.cause) {
    case Instability::Cause::TimeStep:
      m += "the step " + fmt("%.4g", in.time_step) + " s is above the stability limit " + fmt("%.4g", est.critical) +
           " s at an approach speed of " + fmt("%.4g", approach) + " m/s (Rayleigh " + fmt("%.4g", est.rayleigh) +
           " s, 0.2 x Hertz " + fmt("%.4g", 0.2 * est.hertz) +
           " s); set a smaller simulation.time_step or a larger simulation.max_impact_speed";
      break;
    case Instability::Cause::InsertionOverlap:
      m += "the bodies start overlapping (before the first step), and the overlap's energy would be released at "
           "once; place them apart";
      break;
    case Instability::Cause::WallPierced:
      m += "the sphere is pressed into the wall far deeper than a resolved contact gets, at a speed the step "
           "resolves: a mesh with a hole or a gap there, a wall that moves through the bodies, or a body placed "
           "through it";
      break;
    case Instability::Cause::Unknown:
      m += "the step is below the stability limit at these speeds and the contact is not with a wall; the numbers "
           "above are what is known";
      break;
  }
  in.message = m;
  return in;
}

}  // namespace seeddem::dem
