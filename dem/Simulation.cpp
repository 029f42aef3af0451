#include "dem/Simulation.hpp"

#include "dem/BinaryIO.hpp"
#include "dem/ContactKernels.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <sstream>

namespace seeddem::dem {

namespace {

/// Result of one sphere-sphere or sphere-wall contact as the diagnostics read
/// it (collectContacts, overlapEquivalentSpeed, the saved state).
struct ContactSlot {
  Vec3 force = Vec3::Zero();      ///< total contact force on sphere i [N]
  Vec3 normal_force = Vec3::Zero();
  double overlap = 0.0;
  bool active = false;
};

/// What the per-sphere reduction adds for one side of a contact: the force on
/// that sphere [N] and the torque about its centre (lever + rolling) [N m].
struct ForceTorque {
  Vec3 force = Vec3::Zero();
  Vec3 torque = Vec3::Zero();
};

/// What the diagnostics read of a sphere pair's last step
/// (collectContacts, overlapEquivalentSpeed).
struct PairDiag {
  Vec3 normal_force = Vec3::Zero();  ///< normal part of the force on i [N]
  double overlap = 0.0;              ///< [m]
};

/// A touching pair's last result as the saved state holds it (the force on
/// i is -force_j; the torque on i is recomputed by the next step before any use).
struct PairOut {
  Vec3 force_j = Vec3::Zero();       ///< contact force on sphere j [N] (on i: -force_j)
  Vec3 torque_j = Vec3::Zero();      ///< torque on j about its centre (lever + rolling) [N m]
  Vec3 normal_force = Vec3::Zero();  ///< normal part of the force on i [N]
  double overlap = 0.0;              ///< [m]
};

struct WallKey {
  int32_t sphere, wall;
  int64_t patch;
  friend bool operator<(const WallKey& a, const WallKey& b) {
    if (a.sphere != b.sphere) return a.sphere < b.sphere;
    if (a.wall != b.wall) return a.wall < b.wall;
    return a.patch < b.patch;
  }
  friend bool operator==(const WallKey&, const WallKey&) = default;
};

WallKey keyOf(const WallContact& c) { return {c.sphere, c.wall, c.patch}; }

/// Keeps a contact's result for the diagnostics; returns the force on sphere i.
inline const Vec3& storeResult(ContactSlot& slot, double overlap, const kernels::ContactResult& r) {
  slot.active = true;
  slot.overlap = overlap;
  slot.normal_force = r.normal_force;
  slot.force = r.normal_force + r.tangential_force;
  return slot.force;
}

/// Spheres per block for wall queries: fixed, so results do not depend on the thread count.
constexpr int32_t kWallBlock = 1024;

/// omega = R I^-1 R^T L for principal inertia I and rotation R.
inline Vec3 angularVelocity(const Mat3& R, const Vec3& inertia, const Vec3& L) {
  return R * (R.transpose() * L).cwiseQuotient(inertia);
}

/// exp of a rotation vector theta [rad] as a unit quaternion. Small angles
/// (the usual case, |theta| = |w| dt << 1) use the Taylor series of cos(a/2)
/// and sin(a/2)/a to 4th order: the truncation error is below 2e-18 for
/// |theta| < 1e-2, so no sqrt/sin/cos is needed.
inline Quat rotationFromVector(const Vec3& theta) {
  const double a2 = theta.squaredNorm();
  if (a2 < 1e-4) {
    const double c = 1.0 - a2 / 8.0 + a2 * a2 / 384.0;
    const double s = 0.5 - a2 / 48.0 + a2 * a2 / 3840.0;
    return Quat(c, s * theta.x(), s * theta.y(), s * theta.z());
  }
  const double a = std::sqrt(a2);
  const double s = std::sin(0.5 * a) / a;
  return Quat(std::cos(0.5 * a), s * theta.x(), s * theta.y(), s * theta.z());
}

/// Pulls a quaternion that is unit up to round-off back to unit length with
/// one Newton step for 1/sqrt (q *= (3 - |q|^2)/2): exact to O(eps^2), no sqrt
/// or division in the integration loop.
inline void renormalize(Quat& q) { q.coeffs() *= 0.5 * (3.0 - q.coeffs().squaredNorm()); }

inline uint64_t fnv1a(uint64_t h, const void* data, size_t n) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (size_t k = 0; k < n; ++k) {
    h ^= p[k];
    h *= 1099511628211ULL;
  }
  return h;
}

}  // namespace

struct Simulation::Impl {
  // Verlet list and per-pair history (index-aligned with `pairs`).
  std::vector<SpherePair> pairs;
  std::vector<kernels::ContactHistory> pair_history;
  std::vector<uint8_t> pair_active;  ///< 1 where the pair touched at the last step
  /// Per listed pair, set at the list build: R* = ri rj / (ri + rj), its
  /// square root and m* = 1 / (1/mi + 1/mj), the numbers the pair loop and
  /// the kernel computed per contact and step before (bitwise the same).
  struct PairKept {
    double R_star, sqrt_R_star, m_star;
  };
  std::vector<PairKept> pair_kept;
  std::vector<double> omega_norm;  ///< |omega| per body, set wherever omega is
  // The pairs that touched at the last step, compacted (2026-12-25): touch[k]
  // is the list index of the k-th touching pair, in list order. The pair
  // loop first finds them (a test of the positions per listed pair), then
  // evaluates only them and writes the i side of touching pair k to
  // iside_result[k] and the j side to jside_result[touch_jslot[k]]. The list
  // is sorted by (i, j), so sphere s is the i side of the touching pairs
  // [row_start[s], row_start[s+1]) and owns the j-side slots [jside_start[s],
  // jside_start[s+1]), one per touching pair it is the j side of, in list
  // order. The reduction of sphere s reads both in sequence and adds them in
  // list order: its j sides, then its i sides. These are the sums, in the
  // order, of the layout before (one slot per listed pair, zeros where apart):
  // a sum that starts at +0 is never -0, so adding a +0 changed nothing, and
  // leaving the zeros out gives bitwise the same trajectories while the
  // reduction and the pair loop no longer touch the pairs that are apart
  // (about half of the list on a settled bed of spheres, most of it for
  // clumps). Every sum has a fixed order, so the state does not depend on
  // the thread count.
  // Invariant: a pair that did not touch at the last step has a zero history.
  std::vector<int32_t> touch, touch_jslot;
  std::vector<PairDiag> touch_diag;  ///< the last step's normal force and overlap, per touching pair
  std::vector<int32_t> row_start, jside_start, jside_fill;
  std::vector<ForceTorque> iside_result, jside_result;
  std::vector<std::vector<int32_t>> touch_part;  ///< per thread: its range's touching pairs

  /// Rows and j-side slots of the touching pairs `touch`; sizes the result
  /// arrays (their values are the caller's to write).
  void indexTouching(int32_t ns) {
    const size_t nt = touch.size();
    row_start.assign(static_cast<size_t>(ns) + 1, 0);
    jside_start.assign(static_cast<size_t>(ns) + 1, 0);
    for (const int32_t p : touch) {
      const SpherePair& sp = pairs[static_cast<size_t>(p)];
      ++row_start[static_cast<size_t>(sp.i) + 1];
      ++jside_start[static_cast<size_t>(sp.j) + 1];
    }
    for (int32_t s = 0; s < ns; ++s) {
      row_start[static_cast<size_t>(s) + 1] += row_start[static_cast<size_t>(s)];
      jside_start[static_cast<size_t>(s) + 1] += jside_start[static_cast<size_t>(s)];
    }
    jside_fill.assign(jside_start.begin(), jside_start.end() - 1);
    touch_jslot.resize(nt);
    for (size_t k = 0; k < nt; ++k)
      touch_jslot[k] = jside_fill[static_cast<size_t>(pairs[static_cast<size_t>(touch[k])].j)]++;
    iside_result.resize(nt);
    jside_result.resize(nt);
    touch_diag.resize(nt);
  }
  std::vector<Vec3> x_at_build;
  bool list_dirty = true;
  double skin = 0.0;

  // Wall contacts of the current step per block of kWallBlock spheres, each
  // block sorted by (sphere, wall, patch): the blocks in order are the step's
  // wall contacts in key order. The previous step's blocks carry the history.
  struct WallBlock {
    std::vector<WallContact> contacts;
    std::vector<kernels::ContactHistory> history;  // index-aligned with contacts
    std::vector<ContactSlot> slots;                // index-aligned with contacts
    std::vector<Vec3> torque;                      // on the sphere about its centre [N m], index-aligned
    /// Sphere s0 + k owns contacts [sphere_start[k], sphere_start[k+1]) (CSR
    /// over the block's spheres, for the reduction).
    std::vector<int32_t> sphere_start;
  };
  std::vector<WallBlock> wall_blocks, wall_blocks_prev;

  // Verlet-style candidates per block of spheres and per wall: spheres within
  // r + skin of the wall at the last build (only walls with a finite displacement bound).
  std::vector<std::vector<std::vector<int32_t>>> wall_candidates;  // [block][wall]
  std::vector<uint8_t> wall_cached;                                // per wall
  double build_time = 0.0;

  std::vector<Mat3> R;  // body rotation matrices
  double max_disp2 = std::numeric_limits<double>::infinity();  // max |x - x_at_build|^2 after the last step [m^2]
  size_t active_contacts = 0;
  int threads = 1;
};

Simulation::Simulation(MaterialTable materials, SimulationConfig config)
    : materials_(std::move(materials)), config_(config), impl_(std::make_unique<Impl>()) {
  if (!config_.gravity.allFinite()) throw InputError("simulation: gravity must be finite");
  if (!std::isfinite(config_.skin)) throw InputError("simulation: skin must be finite");
  impl_->threads = config_.threads > 0 ? config_.threads : omp_get_max_threads();
}

Simulation::~Simulation() = default;
Simulation::Simulation(Simulation&&) noexcept = default;
Simulation& Simulation::operator=(Simulation&&) noexcept = default;

int Simulation::addTemplate(ClumpTemplate t) {
  if (t.spheres.empty()) throw InputError("clump template '" + t.name + "' has no spheres");
  if (!(t.volume > 0.0) || !t.unit_inertia.allFinite() || t.unit_inertia.minCoeff() <= 0.0)
    throw InputError("clump template '" + t.name + "' has no valid mass properties");
  templates_.push_back(std::move(t));
  return static_cast<int>(templates_.size()) - 1;
}

int Simulation::addBody(const BodyInit& b) {
  if (b.template_id < 0 || b.template_id >= templateCount())
    throw InputError("body: unknown clump template index " + std::to_string(b.template_id));
  if (b.material < 0 || b.material >= materials_.size())
    throw InputError("body: unknown material index " + std::to_string(b.material));
  if (!b.position.allFinite() || !b.velocity.allFinite() || !b.angular_velocity.allFinite() ||
      !b.orientation.coeffs().allFinite() || b.orientation.norm() < 1e-12)
    throw InputError("body: position, velocity, angular velocity and orientation must be finite");
  const ClumpTemplate& t = templates_[static_cast<size_t>(b.template_id)];
  const double rho = materials_.material(b.material).density;
  const Quat q = b.orientation.normalized();
  const Mat3 R = q.toRotationMatrix();
  const int id = static_cast<int>(bodies_.size());

  bodies_.x.push_back(b.position);
  bodies_.v.push_back(b.fixed ? Vec3::Zero() : b.velocity);
  bodies_.q.push_back(q);
  bodies_.mass.push_back(rho * t.volume);
  bodies_.inv_mass.push_back(b.fixed ? 0.0 : 1.0 / (rho * t.volume));
  bodies_.inertia.push_back(rho * t.unit_inertia);
  const Vec3 omega = b.fixed ? Vec3::Zero() : b.angular_velocity;
  bodies_.omega.push_back(omega);
  impl_->omega_norm.push_back(omega.norm());
  bodies_.L.push_back(R * (rho * t.unit_inertia).cwiseProduct(R.transpose() * omega));
  bodies_.force.push_back(Vec3::Zero());
  bodies_.torque.push_back(Vec3::Zero());
  bodies_.templ.push_back(b.template_id);
  bodies_.material.push_back(b.material);
  bodies_.first_sphere.push_back(static_cast<int32_t>(spheres_.size()));
  bodies_.sphere_count.push_back(static_cast<int32_t>(t.spheres.size()));
  bodies_.fixed.push_back(b.fixed ? 1 : 0);
  impl_->R.push_back(R);

  for (const SphereSpec& s : t.spheres) {
    spheres_.offset.push_back(s.center);
    spheres_.x.push_back(b.position + R * s.center);
    spheres_.radius.push_back(s.radius);
    spheres_.body.push_back(id);
    spheres_.material.push_back(b.material);
  }
  impl_->list_dirty = true;
  validated_ = false;
  return id;
}

int Simulation::addWall(std::unique_ptr<Wall> w) {
  if (!w) throw InputError("addWall: null wall");
  if (w->material() < 0 || w->material() >= materials_.size())
    throw InputError("wall '" + w->describe() + "': unknown material index");
  w->setTime(time_);
  walls_.push_back(std::move(w));
  impl_->list_dirty = true;
  validated_ = false;
  return static_cast<int>(walls_.size()) - 1;
}

void Simulation::setWallMotion(int i, const Motion& m) {
  Wall& w = *walls_.at(static_cast<size_t>(i));
  w.setMotion(m);
  w.setTime(time_);
  impl_->list_dirty = true;  // the wall's candidate list may no longer apply
}

void Simulation::validate() const {
  std::map<int, int> body_mats;  // material -> number of bodies
  for (int32_t m : bodies_.material) ++body_mats[m];
  for (const auto& [a, na] : body_mats) {
    for (const auto& [b, nb] : body_mats)
      if (a < b || (a == b && na > 1)) materials_.requirePair(a, b);
    for (const auto& w : walls_) materials_.requirePair(a, w->material());
  }
}

TimeStepEstimate Simulation::estimateTimeStep(double max_impact_speed) const {
  TimeStepEstimate e;
  e.rayleigh = std::numeric_limits<double>::infinity();
  e.hertz = std::numeric_limits<double>::infinity();
  // Per material: lightest body and largest sphere (the worst case for t_H).
  const int nm = materials_.size();
  std::vector<double> m_min(static_cast<size_t>(nm), std::numeric_limits<double>::infinity());
  std::vector<double> r_max(static_cast<size_t>(nm), 0.0);
  double vmax = 0.0, zlo = std::numeric_limits<double>::infinity(), zhi = -zlo;
  const double g = config_.gravity.norm();
  const Vec3 gdir = g > 0.0 ? Vec3(config_.gravity / g) : Vec3(-Vec3::UnitZ());
  for (size_t b = 0; b < bodies_.size(); ++b) {
    const ClumpTemplate& t = templates_[static_cast<size_t>(bodies_.templ[b])];
    const Material& mat = materials_.material(bodies_.material[b]);
    // Rayleigh step with the volume-equivalent radius: the clump's whole mass
    // moves with each sub-sphere, so its wave time is that of a sphere of equal volume.
    e.rayleigh = std::min(e.rayleigh, rayleighTimeStep(t.equivalentRadius(), mat.density, mat.shear_modulus,
                                                       mat.poisson_ratio));
    const auto m = static_cast<size_t>(bodies_.material[b]);
    m_min[m] = std::min(m_min[m], bodies_.mass[b]);
    r_max[m] = std::max(r_max[m], t.maxSphereRadius());
    vmax = std::max(vmax, bodies_.v[b].norm());
    const double h = -gdir.dot(bodies_.x[b]);
    zlo = std::min(zlo, h);
    zhi = std::max(zhi, h);
  }
  if (max_impact_speed > 0.0) {
    e.max_impact_speed = max_impact_speed;
  } else {
    // Fastest body plus a fall across the height spanned by the bodies; at
    // least 1 m/s so that a pile at rest still gets a meaningful estimate.
    const double fall = bodies_.size() > 0 ? std::sqrt(2.0 * g * std::max(0.0, zhi - zlo)) : 0.0;
    e.max_impact_speed = std::max(1.0, vmax + fall);
  }
  for (int a = 0; a < nm; ++a) {
    if (r_max[static_cast<size_t>(a)] == 0.0) continue;
    for (int b = a; b < nm; ++b) {
      if (r_max[static_cast<size_t>(b)] == 0.0 || !materials_.hasPair(a, b)) continue;
      const double ma = m_min[static_cast<size_t>(a)], mb = m_min[static_cast<size_t>(b)];
      const double ra = r_max[static_cast<size_t>(a)], rb = r_max[static_cast<size_t>(b)];
      e.hertz = std::min(e.hertz, hertzContactTime(ma * mb / (ma + mb), ra * rb / (ra + rb),
                                                   materials_.pairUnchecked(a, b).E_star, e.max_impact_speed));
    }
    for (const auto& w : walls_) {
      if (!materials_.hasPair(a, w->material())) continue;
      e.hertz = std::min(e.hertz, hertzContactTime(m_min[static_cast<size_t>(a)], r_max[static_cast<size_t>(a)],
                                                   materials_.pairUnchecked(a, w->material()).E_star,
                                                   e.max_impact_speed));
    }
  }
  // With a single body and no walls no contact can form: nothing limits the step.
  if (bodies_.size() < 2 && walls_.empty()) e.rayleigh = e.hertz = std::numeric_limits<double>::infinity();
  e.critical = std::min(e.rayleigh, TimeStepEstimate::kHertzFraction * e.hertz);
  e.recommended = TimeStepEstimate::kRecommendedFraction * e.critical;
  return e;
}

std::string Simulation::setTimeStep(double dt, double max_impact_speed) {
  if (!std::isfinite(dt) || dt <= 0.0) {
    std::ostringstream s;
    s << "time_step must be a finite positive number of seconds, got " << dt;
    throw InputError(s.str());
  }
  const TimeStepEstimate e = estimateTimeStep(max_impact_speed);
  std::ostringstream s;
  s.precision(4);
  if (std::isfinite(e.critical) && dt > e.critical) {
    s << "time_step " << dt << " s exceeds the stability limit " << e.critical << " s (" << e.describe() << ")";
    throw InputError(s.str());
  }
  dt_ = dt;
  if (std::isfinite(e.recommended) && dt > e.recommended) {
    s << "time_step " << dt << " s is above the recommended " << e.recommended << " s ("
      << TimeStepEstimate::kRecommendedFraction << " x the stability limit " << e.critical
      << " s); contacts may be poorly resolved";
    return s.str();
  }
  return {};
}

void Simulation::setThreads(int threads) {
  config_.threads = threads;
  impl_->threads = threads > 0 ? threads : omp_get_max_threads();
}

int Simulation::threads() const { return impl_->threads; }

void Simulation::setBodyVelocity(int b, const Vec3& v, const Vec3& omega) {
  const auto i = static_cast<size_t>(b);
  if (bodies_.fixed.at(i)) return;
  bodies_.v[i] = v;
  bodies_.omega[i] = omega;
  impl_->omega_norm[i] = omega.norm();
  const Mat3& R = impl_->R[i];
  bodies_.L[i] = R * bodies_.inertia[i].cwiseProduct(R.transpose() * omega);
}

void Simulation::step() {
  if (!validated_) {
    validate();
    validated_ = true;
  }
  if (dt_ <= 0.0) {
    const TimeStepEstimate e = estimateTimeStep();
    dt_ = std::isfinite(e.recommended) ? e.recommended : 1e-6;
  }
  for (auto& w : walls_) w->setTime(time_);
  computeForces();
  advanceBodies();
  time_ += dt_;
  ++steps_;
}

void Simulation::computeForces() {
  Impl& im = *impl_;
  const auto ns = static_cast<int32_t>(spheres_.size());
  const int nt = im.threads;

  // --- 1. neighbour list (Verlet, rebuilt when a sphere moved > skin/2) -----
  if (im.skin <= 0.0) {
    double rmin = std::numeric_limits<double>::infinity();
    for (double r : spheres_.radius) rmin = std::min(rmin, r);
    im.skin = config_.skin > 0.0 ? config_.skin : (std::isfinite(rmin) ? 0.4 * rmin : 0.0);
  }
  // Walls with a finite displacement bound (decided at the last build) use
  // candidate lists built with the pair list; their motion since the build
  // eats into the same skin/2 budget as the spheres' own displacement.
  if (im.wall_cached.size() != walls_.size()) im.list_dirty = true;
  double wall_moved = 0.0;
  for (size_t w = 0; w < im.wall_cached.size() && !im.list_dirty; ++w)
    if (im.wall_cached[w]) wall_moved = std::max(wall_moved, walls_[w]->displacementBound(im.build_time, time_));
  if (!im.list_dirty && !im.x_at_build.empty()) {
    const double budget = 0.5 * im.skin - wall_moved;
    const double lim2 = budget > 0.0 ? budget * budget : -1.0;
    im.list_dirty = lim2 < 0.0 || im.max_disp2 > lim2 || im.x_at_build.size() != spheres_.size();
  }
  if (im.list_dirty) {
    std::vector<SpherePair> fresh;
    findPairsCellGrid({spheres_.x, spheres_.radius, spheres_.body, im.skin}, fresh, nt);
    // Carry the contact history over from the old list (both sorted).
    std::vector<kernels::ContactHistory> hist(fresh.size());
    std::vector<uint8_t> was_active(fresh.size(), 0);
    size_t k = 0;
    for (size_t p = 0; p < fresh.size(); ++p) {
      while (k < im.pairs.size() && im.pairs[k] < fresh[p]) ++k;
      if (k < im.pairs.size() && im.pairs[k] == fresh[p]) {
        hist[p] = im.pair_history[k];
        was_active[p] = im.pair_active[k];
      }
    }
    im.pairs = std::move(fresh);
    im.pair_history = std::move(hist);
    im.pair_active = std::move(was_active);
    im.pair_kept.resize(im.pairs.size());
    for (size_t p = 0; p < im.pairs.size(); ++p) {
      const auto i = static_cast<size_t>(im.pairs[p].i), j = static_cast<size_t>(im.pairs[p].j);
      const double ri = spheres_.radius[i], rj = spheres_.radius[j];
      const double inv_m = bodies_.inv_mass[static_cast<size_t>(spheres_.body[i])] +
                           bodies_.inv_mass[static_cast<size_t>(spheres_.body[j])];
      const double R_star = ri * rj / (ri + rj);
      // Two fixed bodies (inv_m = 0) never touch in the pair loop: m* unused.
      im.pair_kept[p] = {R_star, std::sqrt(R_star), inv_m != 0.0 ? 1.0 / inv_m : 0.0};
    }
    im.touch.clear();  // list indices of the old list; the pair loop below finds the new ones
    im.x_at_build = spheres_.x;
    im.build_time = time_;
    im.wall_cached.assign(walls_.size(), 0);
    for (size_t w = 0; w < walls_.size(); ++w)
      im.wall_cached[w] = std::isfinite(walls_[w]->displacementBound(time_, time_ + dt_)) ? 1 : 0;
    // Wall candidates: spheres whose radius inflated by the skin touches the wall.
    const int32_t nblocks = (ns + kWallBlock - 1) / kWallBlock;
    im.wall_candidates.assign(static_cast<size_t>(nblocks), std::vector<std::vector<int32_t>>(walls_.size()));
    std::vector<double> inflated(spheres_.radius);
    for (double& r : inflated) r += im.skin;
    const SphereView iview{spheres_.x, inflated};
#pragma omp parallel for schedule(dynamic, 1) num_threads(nt)
    for (int32_t b = 0; b < nblocks; ++b) {
      std::vector<WallContact> found;
      const int32_t s0 = b * kWallBlock, s1 = std::min(ns, s0 + kWallBlock);
      for (size_t w = 0; w < walls_.size(); ++w) {
        if (!im.wall_cached[w]) continue;
        found.clear();
        walls_[w]->contacts(iview, s0, s1, found);
        auto& cand = im.wall_candidates[static_cast<size_t>(b)][w];
        for (const auto& c : found) cand.push_back(c.sphere);
        std::sort(cand.begin(), cand.end());
        cand.erase(std::unique(cand.begin(), cand.end()), cand.end());
      }
    }
    // Let the walls keep their broadphase results for the candidates: relative
    // motion stays below skin/2 until the next rebuild (margin: the full skin).
    std::vector<int32_t> all;
    for (size_t w = 0; w < walls_.size(); ++w) {
      if (!im.wall_cached[w]) continue;
      all.clear();
      for (const auto& blk : im.wall_candidates) all.insert(all.end(), blk[w].begin(), blk[w].end());
      walls_[w]->prepareCandidates(SphereView{spheres_.x, spheres_.radius}, all, im.skin);
    }
    im.list_dirty = false;
    ++rebuilds_;
  }

  const double dt = dt_;
  // --- 2./3. sphere-sphere and sphere-wall contacts in one parallel region ---
  // Every contact is evaluated on its own (pairs by index, walls per block of
  // spheres) and written to its own slots, so the results do not depend on
  // the thread count. The pairs go in two passes: each thread finds the
  // touching pairs of its contiguous range of the list (in list order, so
  // the ranges in thread order are the list order), then the touching pairs
  // are indexed (serial) and evaluated.
  const auto np = static_cast<int64_t>(im.pairs.size());
  const int32_t nblocks = (ns + kWallBlock - 1) / kWallBlock;
  std::swap(im.wall_blocks, im.wall_blocks_prev);
  im.wall_blocks.resize(walls_.empty() ? 0 : static_cast<size_t>(nblocks));
  const SphereView view{spheres_.x, spheres_.radius};
  if (im.touch_part.size() < static_cast<size_t>(nt)) im.touch_part.resize(static_cast<size_t>(nt));
  size_t active = 0;
#pragma omp parallel num_threads(nt) reduction(+ : active)
  {
    const auto team = static_cast<int64_t>(omp_get_num_threads());
    const auto me = static_cast<int64_t>(omp_get_thread_num());
    std::vector<int32_t>& part = im.touch_part[static_cast<size_t>(me)];
    part.clear();
    for (int64_t p = np * me / team; p < np * (me + 1) / team; ++p) {
      const SpherePair sp = im.pairs[static_cast<size_t>(p)];
      const auto i = static_cast<size_t>(sp.i), j = static_cast<size_t>(sp.j);
      const double ri = spheres_.radius[i], rj = spheres_.radius[j];
      const double dist2 = (spheres_.x[i] - spheres_.x[j]).squaredNorm();
      // Most listed pairs are apart: decide that from the positions alone.
      bool touching = dist2 < (ri + rj) * (ri + rj) && dist2 != 0.0;
      if (touching)  // two fixed bodies exchange no force
        touching = bodies_.inv_mass[static_cast<size_t>(spheres_.body[i])] +
                       bodies_.inv_mass[static_cast<size_t>(spheres_.body[j])] != 0.0;
      uint8_t& was = im.pair_active[static_cast<size_t>(p)];
      if (!touching) {
        if (was) {  // keep the invariant: apart means zero history
          was = 0;
          im.pair_history[static_cast<size_t>(p)] = {};
        }
        continue;
      }
      was = 1;
      part.push_back(static_cast<int32_t>(p));
    }
#pragma omp for schedule(dynamic, 1) nowait
    for (int32_t b = 0; b < static_cast<int32_t>(im.wall_blocks.size()); ++b) {
      active += wallBlockContacts(b, view);
    }
#pragma omp barrier
#pragma omp single
    {
      im.touch.clear();
      for (int64_t t = 0; t < team; ++t)
        im.touch.insert(im.touch.end(), im.touch_part[static_cast<size_t>(t)].begin(),
                        im.touch_part[static_cast<size_t>(t)].end());
      im.indexTouching(ns);
    }
    const auto nk = static_cast<int64_t>(im.touch.size());
#pragma omp for schedule(static) nowait
    for (int64_t k = 0; k < nk; ++k) {
      const auto p = static_cast<size_t>(im.touch[static_cast<size_t>(k)]);
      const SpherePair sp = im.pairs[p];
      const auto i = static_cast<size_t>(sp.i), j = static_cast<size_t>(sp.j);
      const Vec3 d = spheres_.x[i] - spheres_.x[j];
      const double ri = spheres_.radius[i], rj = spheres_.radius[j];
      const double dist2 = d.squaredNorm();
      const auto bi = static_cast<size_t>(spheres_.body[i]), bj = static_cast<size_t>(spheres_.body[j]);
      kernels::ContactHistory& hist = im.pair_history[p];
      const double dist = std::sqrt(dist2);
      const Impl::PairKept& kept = im.pair_kept[p];
      kernels::ContactInputKept c;
      c.n = d / dist;
      c.overlap = ri + rj - dist;
      const Vec3 cp = spheres_.x[i] - (ri - 0.5 * c.overlap) * c.n;  // contact point
      const Vec3 ai = cp - bodies_.x[bi], aj = cp - bodies_.x[bj];
      c.v_rel = (bodies_.v[bi] + bodies_.omega[bi].cross(ai)) - (bodies_.v[bj] + bodies_.omega[bj].cross(aj));
      c.R_star = kept.R_star;
      c.sqrt_R_star = kept.sqrt_R_star;
      c.m_star = kept.m_star;
      c.omega_i = bodies_.omega[bi];
      c.omega_j = bodies_.omega[bj];
      c.omega_i_norm = im.omega_norm[bi];
      c.omega_j_norm = im.omega_norm[bj];
      c.R_roll = c.R_star;
      c.j_is_wall = false;
      c.dt = dt;
      const PairConstants& pc = materials_.pairUnchecked(spheres_.material[i], spheres_.material[j]);
      // Levers and rolling inertia only where the rolling slot reads them
      // (two square roots and three divisions per contact otherwise wasted).
      c.lever_i = c.lever_j = c.I_roll = 0.0;
      if (kernels::rollingReadsLevers(pc.params)) {
        c.lever_i = ai.norm();
        c.lever_j = aj.norm();
      }
      if (kernels::rollingReadsInertia(pc.params)) {
        // Effective rolling inertia about the contact (Ai et al. 2011, eq. 15 form
        // with the clump's mean principal moment); a fixed body adds nothing.
        double inv_I = 0.0;
        if (bodies_.inv_mass[bi] > 0.0) inv_I += 1.0 / (bodies_.inertia[bi].mean() + bodies_.mass[bi] * c.lever_i * c.lever_i);
        if (bodies_.inv_mass[bj] > 0.0) inv_I += 1.0 / (bodies_.inertia[bj].mean() + bodies_.mass[bj] * c.lever_j * c.lever_j);
        c.I_roll = 1.0 / inv_I;
      }
      const kernels::ContactResult r = kernels::evaluate(pc, c, hist);
      const Vec3 f = r.normal_force + r.tangential_force;  // on i
      // Torques about the sphere centres (lever + rolling).
      im.iside_result[static_cast<size_t>(k)] = {f, (cp - spheres_.x[i]).cross(f) + r.roll_torque_i};
      im.jside_result[static_cast<size_t>(im.touch_jslot[static_cast<size_t>(k)])] = {-f, (cp - spheres_.x[j]).cross(-f) + r.roll_torque_j};
      im.touch_diag[static_cast<size_t>(k)] = {r.normal_force, c.overlap};
    }
  }
  im.active_contacts = active + im.touch.size();
}

size_t Simulation::wallBlockContacts(int32_t b, const SphereView& view) {
  Impl& im = *impl_;
  const auto ns = static_cast<int32_t>(spheres_.size());
  Impl::WallBlock& blk = im.wall_blocks[static_cast<size_t>(b)];
  auto& out = blk.contacts;
  out.clear();
  const int32_t s0 = b * kWallBlock, s1 = std::min(ns, s0 + kWallBlock);
  for (size_t w = 0; w < walls_.size(); ++w) {
    const size_t first = out.size();
    if (im.wall_cached[w]) {
      const auto& cand = im.wall_candidates[static_cast<size_t>(b)][w];
      if (!cand.empty()) walls_[w]->contactsFor(view, cand, out);
    } else {
      walls_[w]->contacts(view, s0, s1, out);
    }
    for (size_t k = first; k < out.size(); ++k) out[k].wall = static_cast<int32_t>(w);
  }
  std::sort(out.begin(), out.end(), [](const WallContact& a, const WallContact& c) { return keyOf(a) < keyOf(c); });

  // History carried over from the same block of the last step (same spheres).
  const size_t nw = out.size();
  blk.history.assign(nw, kernels::ContactHistory{});
  if (static_cast<size_t>(b) < im.wall_blocks_prev.size()) {
    const Impl::WallBlock& prev = im.wall_blocks_prev[static_cast<size_t>(b)];
    size_t k = 0;
    for (size_t c = 0; c < nw; ++c) {
      const WallKey key = keyOf(out[c]);
      while (k < prev.contacts.size() && keyOf(prev.contacts[k]) < key) ++k;
      if (k < prev.contacts.size() && keyOf(prev.contacts[k]) == key) blk.history[c] = prev.history[k];
    }
  }
  blk.slots.assign(nw, ContactSlot{});
  blk.torque.assign(nw, Vec3::Zero());
  blk.sphere_start.assign(static_cast<size_t>(s1 - s0) + 1, 0);
  for (const WallContact& c : out) ++blk.sphere_start[static_cast<size_t>(c.sphere - s0) + 1];
  for (size_t k = 1; k < blk.sphere_start.size(); ++k) blk.sphere_start[k] += blk.sphere_start[k - 1];

  const double dt = dt_;
  size_t active = 0;
  for (size_t k = 0; k < nw; ++k) {
    const WallContact& wc = out[k];
    const auto i = static_cast<size_t>(wc.sphere);
    const auto bi = static_cast<size_t>(spheres_.body[i]);
    ContactSlot& slot = blk.slots[k];
    if (bodies_.inv_mass[bi] == 0.0) continue;
    const double ri = spheres_.radius[i];
    kernels::ContactInputKept c;
    c.n = wc.normal;
    c.overlap = wc.overlap;
    const Vec3 cp = spheres_.x[i] - (ri - 0.5 * c.overlap) * c.n;
    const Vec3 ai = cp - bodies_.x[bi];
    c.v_rel = bodies_.v[bi] + bodies_.omega[bi].cross(ai) - wc.wall_velocity;
    c.R_star = ri;
    c.sqrt_R_star = std::sqrt(ri);
    c.m_star = bodies_.mass[bi];
    c.omega_i = bodies_.omega[bi];
    c.omega_j = wc.wall_angular_velocity;
    c.omega_i_norm = im.omega_norm[bi];
    c.omega_j_norm = c.omega_j.norm();
    c.R_roll = ri;
    c.j_is_wall = true;
    c.dt = dt;
    const PairConstants& pc =
        materials_.pairUnchecked(spheres_.material[i], walls_[static_cast<size_t>(wc.wall)]->material());
    c.lever_i = c.lever_j = c.I_roll = 0.0;
    if (kernels::rollingReadsLevers(pc.params)) c.lever_i = ai.norm();
    if (kernels::rollingReadsInertia(pc.params))
      c.I_roll = bodies_.inertia[bi].mean() + bodies_.mass[bi] * c.lever_i * c.lever_i;
    const kernels::ContactResult r = kernels::evaluate(pc, c, blk.history[k]);
    ++active;
    blk.torque[k] = (cp - spheres_.x[i]).cross(storeResult(slot, c.overlap, r)) + r.roll_torque_i;
  }
  return active;
}

void Simulation::advanceBodies() {
  // One pass per body: contact forces reduced per sphere (pairs in CSR order,
  // then its wall contacts in key order) and per body (+ gravity in the
  // update), the body advanced, its spheres placed. Each body only reads the
  // contact results of the step and writes its own state, so the order of the
  // sums, and with it the state, does not depend on the thread count.
  //
  // Translation: symplectic Euler (v then x). Rotation: angular momentum L
  // (world) is advanced exactly by the torque; the orientation is advanced
  // with the angular velocity at the half-step orientation (explicit midpoint
  // on SO(3)), which keeps torque-free motion of asymmetric bodies accurate.
  Impl& im = *impl_;
  const double dt = dt_;
  const Vec3 g = config_.gravity;
  const bool track = im.x_at_build.size() == spheres_.size();
  const auto nb = static_cast<int64_t>(bodies_.size());
  double m2 = 0.0;  // largest squared sphere displacement since the last list build [m^2]
#pragma omp parallel for schedule(static) num_threads(im.threads) reduction(max : m2)
  for (int64_t b = 0; b < nb; ++b) {
    const auto i = static_cast<size_t>(b);
    const int32_t s0 = bodies_.first_sphere[i], s1 = s0 + bodies_.sphere_count[i];

    // Forces and torques: per sphere, then about the body's centre of mass.
    Vec3 fb = Vec3::Zero(), tb = Vec3::Zero();
    for (int32_t s = s0; s < s1; ++s) {
      const auto ss = static_cast<size_t>(s);
      const auto j0 = static_cast<size_t>(im.jside_start[ss]), j1 = static_cast<size_t>(im.jside_start[ss + 1]);
      const auto i0 = static_cast<size_t>(im.row_start[ss]), i1 = static_cast<size_t>(im.row_start[ss + 1]);
      const Impl::WallBlock* wb = im.wall_blocks.empty() ? nullptr : &im.wall_blocks[static_cast<size_t>(s / kWallBlock)];
      const auto local = static_cast<size_t>(s % kWallBlock);
      const size_t w0 = wb ? static_cast<size_t>(wb->sphere_start[local]) : 0;
      const size_t w1 = wb ? static_cast<size_t>(wb->sphere_start[local + 1]) : 0;
      // A sphere without contacts adds (x_s - x_b) x 0 + 0 = +0 (finite
      // positions) to sums that start at +0: nothing, so it is skipped (most
      // spheres of a clump touch nothing).
      if (j0 == j1 && i0 == i1 && w0 == w1) continue;
      Vec3 f = Vec3::Zero(), t = Vec3::Zero();
      // List order: the touching pairs (k, s), k < s, then the touching pairs (s, j).
      for (size_t e = j0; e < j1; ++e) {
        f += im.jside_result[e].force;
        t += im.jside_result[e].torque;
      }
      for (size_t p = i0; p < i1; ++p) {
        f += im.iside_result[p].force;
        t += im.iside_result[p].torque;
      }
      for (size_t k = w0; k < w1; ++k) {
        f += wb->slots[k].force;
        t += wb->torque[k];
      }
      fb += f;
      tb += (spheres_.x[ss] - bodies_.x[i]).cross(f) + t;
    }
    bodies_.force[i] = fb;
    bodies_.torque[i] = tb;

    // Integration.
    Mat3& R = im.R[i];
    if (!bodies_.fixed[i]) {
      bodies_.v[i] += (fb * bodies_.inv_mass[i] + g) * dt;
      bodies_.x[i] += bodies_.v[i] * dt;
      bodies_.L[i] += tb * dt;
      const Vec3& I = bodies_.inertia[i];
      const Vec3& L = bodies_.L[i];
      Quat& q = bodies_.q[i];
      const bool isotropic = (I.maxCoeff() - I.minCoeff()) <= 1e-12 * I.maxCoeff();
      if (isotropic) {
        const Vec3 w = L / I[0];
        q = rotationFromVector(w * dt) * q;
        renormalize(q);
        R = q.toRotationMatrix();
        bodies_.omega[i] = w;
        im.omega_norm[i] = w.norm();
      } else {
        const Vec3 w0 = angularVelocity(R, I, L);
        Quat q_half = rotationFromVector(w0 * (0.5 * dt)) * q;
        renormalize(q_half);
        const Vec3 w_half = angularVelocity(q_half.toRotationMatrix(), I, L);
        q = rotationFromVector(w_half * dt) * q;
        renormalize(q);
        R = q.toRotationMatrix();
        bodies_.omega[i] = angularVelocity(R, I, L);
        im.omega_norm[i] = bodies_.omega[i].norm();
      }
    }

    // Sphere world positions, and how far they moved since the last list build.
    const Vec3& xb = bodies_.x[i];
    for (int32_t s = s0; s < s1; ++s) {
      const auto ss = static_cast<size_t>(s);
      spheres_.x[ss] = xb + R * spheres_.offset[ss];
      if (track) m2 = std::max(m2, (spheres_.x[ss] - im.x_at_build[ss]).squaredNorm());
    }
  }
  im.max_disp2 = track ? m2 : std::numeric_limits<double>::infinity();
}

double Simulation::approachSpeedBound(double horizon) const {
  double vmax = 0.0;
  for (size_t b = 0; b < bodies_.size(); ++b) {
    if (bodies_.fixed[b]) continue;
    const double rb = templates_[static_cast<size_t>(bodies_.templ[b])].bounding_radius;
    const double u = bodies_.v[b].norm() + bodies_.omega[b].norm() * rb;
    if (!std::isfinite(u)) return std::numeric_limits<double>::infinity();  // a body that blew up
    vmax = std::max(vmax, u);
  }
  double vwall = 0.0;
  if (horizon > 0.0)
    for (const auto& w : walls_) vwall = std::max(vwall, w->displacementBound(time_, time_ + horizon) / horizon);
  if (!std::isfinite(vwall)) return std::numeric_limits<double>::infinity();
  return 2.0 * (vmax + config_.gravity.norm() * std::max(0.0, horizon)) + vwall;
}

double Simulation::overlapEquivalentSpeed() const {
  const Impl& im = *impl_;
  double v2max = 0.0;  // [m^2/s^2]
  // m* of two bodies; a fixed body has infinite mass.
  auto reduced = [&](size_t a, size_t b) {
    if (bodies_.fixed[a]) return bodies_.mass[b];
    if (bodies_.fixed[b]) return bodies_.mass[a];
    return bodies_.mass[a] * bodies_.mass[b] / (bodies_.mass[a] + bodies_.mass[b]);
  };
  // Keeps the largest v^2 of a contact; a NaN (a blown-up state) counts as infinite.
  auto keep = [&](double E_star, double R_star, double m_star, double overlap) {
    const double u = 16.0 * E_star * std::sqrt(R_star) * std::pow(overlap, 2.5) / (15.0 * m_star);
    if (!(u <= v2max)) v2max = std::isnan(u) ? std::numeric_limits<double>::infinity() : u;
  };
  for (size_t k = 0; k < im.touch.size(); ++k) {
    const SpherePair& sp = im.pairs[static_cast<size_t>(im.touch[k])];
    const auto i = static_cast<size_t>(sp.i), j = static_cast<size_t>(sp.j);
    const double ri = spheres_.radius[i], rj = spheres_.radius[j];
    const double E = materials_.pairUnchecked(spheres_.material[i], spheres_.material[j]).E_star;
    const auto bi = static_cast<size_t>(spheres_.body[i]), bj = static_cast<size_t>(spheres_.body[j]);
    if (bodies_.fixed[bi] && bodies_.fixed[bj]) continue;
    keep(E, ri * rj / (ri + rj), reduced(bi, bj), im.touch_diag[k].overlap);
  }
  for (const auto& blk : im.wall_blocks)
    for (size_t k = 0; k < blk.contacts.size(); ++k) {
      const ContactSlot& s = blk.slots[k];
      if (!s.active) continue;
      const auto i = static_cast<size_t>(blk.contacts[k].sphere);
      const auto b = static_cast<size_t>(spheres_.body[i]);
      if (bodies_.fixed[b]) continue;
      const int wm = walls_[static_cast<size_t>(blk.contacts[k].wall)]->material();
      const double E = materials_.pairUnchecked(spheres_.material[i], wm).E_star;
      keep(E, spheres_.radius[i], bodies_.mass[b], s.overlap);
    }
  return std::isfinite(v2max) ? std::sqrt(v2max) : std::numeric_limits<double>::infinity();
}

double Simulation::kineticEnergy() const {
  double e = 0.0;
  for (size_t b = 0; b < bodies_.size(); ++b) {
    if (bodies_.fixed[b]) continue;
    e += 0.5 * bodies_.mass[b] * bodies_.v[b].squaredNorm() + 0.5 * bodies_.omega[b].dot(bodies_.L[b]);
  }
  return e;
}

double Simulation::potentialEnergy() const {
  double e = 0.0;
  for (size_t b = 0; b < bodies_.size(); ++b)
    if (!bodies_.fixed[b]) e -= bodies_.mass[b] * config_.gravity.dot(bodies_.x[b]);
  return e;
}

void Simulation::collectContacts(std::vector<ContactRecord>& out) const {
  out.clear();
  const Impl& im = *impl_;
  for (size_t k = 0; k < im.touch.size(); ++k) {
    const SpherePair& sp = im.pairs[static_cast<size_t>(im.touch[k])];
    const PairDiag& d = im.touch_diag[k];
    out.push_back({spheres_.body[static_cast<size_t>(sp.i)], spheres_.body[static_cast<size_t>(sp.j)],
                   d.overlap, d.normal_force, im.iside_result[k].force - d.normal_force});
  }
  for (const auto& blk : im.wall_blocks)
    for (size_t k = 0; k < blk.contacts.size(); ++k) {
      const ContactSlot& s = blk.slots[k];
      if (!s.active) continue;
      out.push_back({spheres_.body[static_cast<size_t>(blk.contacts[k].sphere)], -1 - blk.contacts[k].wall,
                     s.overlap, s.normal_force, s.force - s.normal_force});
    }
}

size_t Simulation::activeContactCount() const { return impl_->active_contacts; }

namespace {

// "SEDStat4" (little-endian). Format 4 (2026-12-20): per-pair results as the
// reduction reads them (force and torque on j, normal force, overlap).
constexpr uint64_t kStateMagic = 0x3474617453444553ULL;
constexpr uint64_t kStateMagicFormat3 = 0x3374617453444553ULL;  // "SEDStat3"
constexpr uint64_t kStateMagicFormat2 = 0x3274617453444553ULL;  // "SEDStat2"

}  // namespace

void Simulation::saveState(std::ostream& out) const {
  const Impl& im = *impl_;
  bin::put(out, kStateMagic);
  bin::put(out, static_cast<uint64_t>(bodies_.size()));
  bin::put(out, static_cast<uint64_t>(spheres_.size()));
  bin::put(out, static_cast<uint64_t>(walls_.size()));
  bin::put(out, time_);
  bin::put(out, steps_);
  bin::put(out, dt_);
  bin::put(out, rebuilds_);
  bin::put(out, im.skin);
  bin::putVec(out, bodies_.x);
  bin::putVec(out, bodies_.v);
  bin::putVec(out, bodies_.omega);
  bin::putVec(out, bodies_.L);
  bin::putVec(out, bodies_.q);
  bin::putVec(out, spheres_.x);
  bin::putVec(out, im.R);
  // Contact history and the last step's results (overlaps, forces: read by
  // overlapEquivalentSpeed and collectContacts before the next step): the
  // pairs that touched at the last step (a pair apart has a zero history and
  // its slot is never read), and the wall contacts of the last step per block.
  std::vector<SpherePair> pairs;
  std::vector<kernels::ContactHistory> hist;
  std::vector<PairOut> results;
  for (size_t k = 0; k < im.touch.size(); ++k) {
    const auto p = static_cast<size_t>(im.touch[k]);
    pairs.push_back(im.pairs[p]);
    hist.push_back(im.pair_history[p]);
    const ForceTorque& jr = im.jside_result[static_cast<size_t>(im.touch_jslot[k])];
    results.push_back({jr.force, jr.torque, im.touch_diag[k].normal_force, im.touch_diag[k].overlap});
  }
  bin::putVec(out, pairs);
  bin::putVec(out, hist);
  bin::putVec(out, results);
  bin::put(out, static_cast<uint64_t>(im.active_contacts));
  bin::put(out, static_cast<uint64_t>(im.wall_blocks.size()));
  for (const auto& blk : im.wall_blocks) {
    bin::putVec(out, blk.contacts);
    bin::putVec(out, blk.history);
    bin::putVec(out, blk.slots);
  }
  if (!out) throw InputError("simulation state: write failed");
}

void Simulation::loadState(std::istream& in) {
  try {
    loadStateUnchecked(in);
  } catch (const InputError& e) {
    throw InputError(std::string("simulation state: ") + e.what());
  }
}

void Simulation::loadStateUnchecked(std::istream& in) {
  Impl& im = *impl_;
  auto get = [&](auto& v, const char* what) { bin::get(in, v, what); };
  auto getVec = [&](auto& v, const char* what, uint64_t max_size) { bin::getVec(in, v, what, max_size); };
  uint64_t magic = 0, nb = 0, ns = 0, nw = 0;
  get(magic, "the header");
  if (magic == kStateMagicFormat2 || magic == kStateMagicFormat3)
    throw InputError(std::string("an older state format (") + (magic == kStateMagicFormat2 ? "2, builds before 2026-12-18" : "3, builds before 2026-12-20") +
                     "); continue it with the build that wrote it");
  if (magic != kStateMagic) throw InputError("not a seeddem simulation state");
  get(nb, "the header");
  get(ns, "the header");
  get(nw, "the header");
  if (nb != bodies_.size() || ns != spheres_.size() || nw != walls_.size()) {
    std::ostringstream m;
    m << "saved with " << nb << " bodies, " << ns << " spheres and " << nw
      << " walls; this simulation has " << bodies_.size() << ", " << spheres_.size() << " and " << walls_.size();
    throw InputError(m.str());
  }
  get(time_, "the clock");
  get(steps_, "the clock");
  get(dt_, "the clock");
  get(rebuilds_, "the clock");
  get(im.skin, "the clock");
  auto exact = [&](auto& v, const char* what, uint64_t n) {
    getVec(v, what, n);
    if (v.size() != n) throw InputError(std::string("wrong number of ") + what);
  };
  exact(bodies_.x, "body positions", nb);
  exact(bodies_.v, "body velocities", nb);
  exact(bodies_.omega, "angular velocities", nb);
  im.omega_norm.resize(bodies_.omega.size());
  for (size_t b = 0; b < bodies_.omega.size(); ++b) im.omega_norm[b] = bodies_.omega[b].norm();
  exact(bodies_.L, "angular momenta", nb);
  exact(bodies_.q, "orientations", nb);
  exact(spheres_.x, "sphere positions", ns);
  exact(im.R, "rotations", nb);
  const uint64_t max_contacts = ns * 64 + 1024;  // a guard against a damaged size
  getVec(im.pairs, "the pair list", max_contacts);
  exact(im.pair_history, "pair histories", im.pairs.size());
  std::vector<PairOut> results;
  exact(results, "pair results", im.pairs.size());
  im.pair_active.assign(im.pairs.size(), 1);  // the touching pairs only were saved
  uint64_t active = 0;
  get(active, "the contact count");
  im.active_contacts = static_cast<size_t>(active);
  for (const auto& p : im.pairs)
    if (p.i < 0 || p.j <= p.i || static_cast<uint64_t>(p.j) >= ns)
      throw InputError("a pair names a sphere that does not exist");
  if (!std::is_sorted(im.pairs.begin(), im.pairs.end()))
    throw InputError("the pair list is not sorted");
  im.touch.resize(im.pairs.size());
  for (size_t p = 0; p < im.pairs.size(); ++p) im.touch[p] = static_cast<int32_t>(p);
  im.indexTouching(static_cast<int32_t>(ns));
  for (size_t p = 0; p < im.pairs.size(); ++p) {
    im.jside_result[static_cast<size_t>(im.touch_jslot[p])] = {results[p].force_j, results[p].torque_j};
    // For collectContacts; the next step recomputes both sides.
    im.iside_result[p] = {-results[p].force_j, Vec3::Zero()};
    im.touch_diag[p] = {results[p].normal_force, results[p].overlap};
  }
  uint64_t nblk = 0;
  get(nblk, "the wall contacts");
  if (nblk > ns / kWallBlock + 1) throw InputError("implausible number of wall-contact blocks");
  im.wall_blocks.assign(static_cast<size_t>(nblk), {});
  for (auto& blk : im.wall_blocks) {
    getVec(blk.contacts, "the wall contacts", max_contacts);
    exact(blk.history, "wall-contact histories", blk.contacts.size());
    exact(blk.slots, "wall-contact results", blk.contacts.size());
    blk.torque.assign(blk.contacts.size(), Vec3::Zero());  // recomputed by the next step
    for (const auto& c : blk.contacts)
      if (c.sphere < 0 || static_cast<uint64_t>(c.sphere) >= ns || c.wall < 0 || static_cast<uint64_t>(c.wall) >= nw)
        throw InputError("a wall contact names a sphere or wall that does not exist");
  }
  im.wall_blocks_prev.clear();
  im.x_at_build.clear();
  im.list_dirty = true;  // rebuilt at the next step, the history carried over
  for (auto& w : walls_) w->setTime(time_);
}

uint64_t Simulation::stateHash() const {
  uint64_t h = 1469598103934665603ULL;
  for (size_t b = 0; b < bodies_.size(); ++b) {
    h = fnv1a(h, bodies_.x[b].data(), 3 * sizeof(double));
    h = fnv1a(h, bodies_.v[b].data(), 3 * sizeof(double));
    h = fnv1a(h, bodies_.q[b].coeffs().data(), 4 * sizeof(double));
    h = fnv1a(h, bodies_.L[b].data(), 3 * sizeof(double));
  }
  return h;
}

}  // namespace seeddem::dem
