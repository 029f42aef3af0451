#pragma once
// Stateless contact-law kernels. Each function is one slot of the composed
// Hertz–Mindlin (no slip) model as EDEM documents it (docs/theory.md,
// "Hertz–Mindlin (no slip), as documented by EDEM" and "Rolling
// resistance"); unit tests call them directly. Units: m, kg, s, N, Pa.
#include "dem/ContactModel.hpp"
#include "dem/MaterialTable.hpp"
#include "dem/Types.hpp"

#include <cmath>
#include <numbers>

namespace seeddem::dem::kernels {

inline constexpr double kSqrt5over6 = 0.9128709291752768;  // sqrt(5/6)

/// Hertz normal elastic force magnitude Fn = 4/3 E* sqrt(R*) d^(3/2) [N],
/// from sqrt(R*).
inline double hertzForceFromRoot(double E_star, double sqrt_R_star, double overlap) {
  return (4.0 / 3.0) * E_star * sqrt_R_star * overlap * std::sqrt(overlap);
}
/// The same from R* (the product in the same order: bitwise equal).
inline double hertzForce(double E_star, double R_star, double overlap) {
  return hertzForceFromRoot(E_star, std::sqrt(R_star), overlap);
}
/// Hertz tangent normal stiffness Sn = dFn/dd = 2 E* sqrt(R* d) [N/m].
inline double hertzStiffness(double E_star, double R_star, double overlap) {
  return 2.0 * E_star * std::sqrt(R_star * overlap);
}
/// Mindlin no-slip tangential stiffness St = 8 G* sqrt(R* d) [N/m].
inline double mindlinStiffness(double G_star, double R_star, double overlap) {
  return 8.0 * G_star * std::sqrt(R_star * overlap);
}
/// Linear cohesion force magnitude F_coh = k A [N] (EDEM's "Linear Cohesion"
/// model): k = cohesion energy density [J/m^3 = N/m^2], A = pi a^2
/// the Hertz contact area with a^2 = R* d, so F_coh = k pi R* d. Attractive,
/// along the normal, only while the surfaces overlap (d > 0).
inline double linearCohesionForce(double k, double R_star, double overlap) {
  return k * std::numbers::pi * R_star * overlap;
}
/// Damping coefficient gamma = -2 sqrt(5/6) beta sqrt(S m*) >= 0 [kg/s]
/// (Tsuji et al. 1992 form as in EDEM; beta <= 0 from e).
inline double dampingCoefficient(double beta, double stiffness, double m_star) {
  return -2.0 * kSqrt5over6 * beta * std::sqrt(stiffness * m_star);
}
/// beta = ln e / sqrt(ln^2 e + pi^2).
inline double betaFromRestitution(double e) {
  const double l = std::log(e);
  return l / std::sqrt(l * l + 9.869604401089358);
}

/// Everything one contact evaluation needs. Index i is the sphere/body the
/// returned force acts on; j is the partner (or a wall: inv masses 0).
struct ContactInput {
  Vec3 n;              ///< unit normal from j to i
  double overlap;      ///< [m] > 0
  Vec3 v_rel;          ///< velocity of i's material minus j's at the contact point [m/s]
  double R_star;       ///< effective radius of the two spheres [m]
  double m_star;       ///< effective mass of the two bodies [kg]
  // Simulation fills lever_i/lever_j and I_roll only where rollingReadsLevers /
  // rollingReadsInertia (below) say the pair's rolling law reads them, else 0.
  double lever_i;      ///< |contact point - centre of mass of body i| [m]
  double lever_j;      ///< same for body j (unused for walls)
  Vec3 omega_i, omega_j;  ///< body angular velocities (world) [rad/s]; wall: its own
  double R_roll;       ///< rolling radius R_r = ri rj/(ri+rj) (wall: ri) [m]
  double I_roll;       ///< effective rotational inertia for EPSD damping [kg m^2]
  bool j_is_wall;
  double dt;           ///< [s]
};

/// A ContactInput with values the caller keeps at hand (the simulation:
/// per listed pair and per body), so that the kernels do not recompute them
/// for every contact and step. They must be the numbers the kernels' own
/// expressions give (sqrt_R_star = std::sqrt(R_star), omega_i_norm =
/// omega_i.norm(), ...): results are then bitwise those of a plain
/// ContactInput (2026-12-25; the settled bed and the pinned pile of
/// tests/dem/test_touching_pairs.cpp check it).
struct ContactInputKept : ContactInput {
  double sqrt_R_star;   ///< std::sqrt(R_star) [m^1/2]
  double omega_i_norm;  ///< omega_i.norm() [rad/s]
  double omega_j_norm;  ///< omega_j.norm() [rad/s]
};
inline double sqrtRStar(const ContactInput& c) { return std::sqrt(c.R_star); }
inline double sqrtRStar(const ContactInputKept& c) { return c.sqrt_R_star; }
inline double omegaINorm(const ContactInput& c) { return c.omega_i.norm(); }
inline double omegaINorm(const ContactInputKept& c) { return c.omega_i_norm; }
inline double omegaJNorm(const ContactInput& c) { return c.omega_j.norm(); }
inline double omegaJNorm(const ContactInputKept& c) { return c.omega_j_norm; }

/// Per-contact history carried between steps.
struct ContactHistory {
  Vec3 shear = Vec3::Zero();  ///< tangential spring displacement [m]
  Vec3 roll = Vec3::Zero();   ///< EPSD spring torque [N m]
};

struct ContactResult {
  /// Repulsive normal force max(0, Hertz + damping) (>= 0) [N]: the force the
  /// Coulomb limit and the rolling torque use (also with cohesion).
  double fn = 0.0;
  double fn_cohesion = 0.0;           ///< attractive linear-cohesion force magnitude (>= 0) [N]
  Vec3 normal_force = Vec3::Zero();   ///< net normal force on i, (fn - fn_cohesion) n [N]
  Vec3 tangential_force = Vec3::Zero();  ///< on i [N]
  Vec3 roll_torque_i = Vec3::Zero();  ///< rolling torque on body i [N m]
  Vec3 roll_torque_j = Vec3::Zero();  ///< rolling torque on body j [N m]
};

/// Normal slot: Hertz elastic + Tsuji damping, clamped at 0 (Fn >= 0); the
/// cohesion slot (evaluate) subtracts its attraction after the clamp.
template <class In>
[[gnu::always_inline]] inline double normalForce(const PairConstants& pc, const In& c, double vn, double* Sn_out) {
  const double Sn = hertzStiffness(pc.E_star, c.R_star, c.overlap);
  const double fe = hertzForceFromRoot(pc.E_star, sqrtRStar(c), c.overlap);
  const double fd = -dampingCoefficient(pc.beta, Sn, c.m_star) * vn;
  *Sn_out = Sn;
  const double f = fe + fd;
  return f > 0.0 ? f : 0.0;
}

/// Tangential slot: Mindlin no-slip spring with history, Tsuji damping and
/// Coulomb limit mu_s Fn. The spring is first rotated into the current
/// tangent plane (magnitude kept), then incremented by vt dt. When sliding,
/// the spring is scaled back to the Coulomb limit and damping dropped.
[[gnu::always_inline]] inline Vec3 tangentialForce(const PairConstants& pc, const ContactInput& c, const Vec3& vt, double fn,
                            Vec3& shear) {
  const double mag0 = shear.norm();
  if (mag0 > 0.0) {
    shear -= shear.dot(c.n) * c.n;
    const double mag1 = shear.norm();
    if (mag1 > 0.0) shear *= mag0 / mag1;
  }
  shear += vt * c.dt;
  const double St = mindlinStiffness(pc.G_star, c.R_star, c.overlap);
  const Vec3 f_spring = -St * shear;
  const double f_max = pc.params.static_friction * fn;
  const double fs = f_spring.norm();
  if (fs > f_max) {
    if (fs > 0.0) {
      shear *= f_max / fs;
      return f_spring * (f_max / fs);
    }
    return Vec3::Zero();
  }
  const Vec3 f = f_spring - dampingCoefficient(pc.beta, St, c.m_star) * vt;
  // Damping must not push the total beyond the Coulomb limit.
  const double fm = f.norm();
  if (fm > f_max && fm > 0.0) return f * (f_max / fm);
  return f;
}

/// Whether the rolling slot reads ContactInput::lever_i/lever_j (the EDEM
/// standard torque arm, and EPSD's inertia below); callers may skip them otherwise.
inline bool rollingReadsLevers(const PairParameters& p) {
  return p.rolling_friction != 0.0 &&
         (p.rolling_model == RollingModel::Standard || p.rolling_model == RollingModel::Epsd);
}
/// Whether the rolling slot reads ContactInput::I_roll (EPSD damping only).
inline bool rollingReadsInertia(const PairParameters& p) {
  return p.rolling_friction != 0.0 && p.rolling_model == RollingModel::Epsd;
}

/// Rolling slot. Returns torques on i and j. Reads lever_i/lever_j and I_roll
/// only where rollingReadsLevers / rollingReadsInertia say so.
template <class In>
[[gnu::always_inline]] inline void rollingTorque(const PairConstants& pc, const In& c, double fn,
                                                double Sn, Vec3& roll, Vec3& ti, Vec3& tj) {
  const double mu_r = pc.params.rolling_friction;
  ti.setZero();
  tj.setZero();
  if (mu_r == 0.0 || fn == 0.0) return;
  constexpr double kTiny = 1e-12;  // [rad/s] below this a direction is undefined
  switch (pc.params.rolling_model) {
    case RollingModel::None:
      return;
    case RollingModel::Standard: {
      // EDEM standard: each body feels -mu_r Fn R_i w_i/|w_i| with its own w.
      const double wi = omegaINorm(c);
      if (wi > kTiny) ti = -mu_r * fn * c.lever_i * c.omega_i / wi;
      if (!c.j_is_wall) {
        const double wj = omegaJNorm(c);
        if (wj > kTiny) tj = -mu_r * fn * c.lever_j * c.omega_j / wj;
      }
      return;
    }
    case RollingModel::Rvd: {
      Vec3 w = c.omega_i - c.omega_j;
      w -= w.dot(c.n) * c.n;  // rolling part only (twist excluded)
      const double wm = w.norm();
      if (wm > kTiny) ti = -mu_r * fn * c.R_roll * w / wm;
      tj = -ti;
      return;
    }
    case RollingModel::Epsd: {
      // Ai et al. (2011) model C: k_r = 2.25 k_n mu_r^2 R_r^2, |M_k| <= mu_r R_r Fn,
      // damping C_r = eta_r 2 sqrt(I_r k_r), switched off at full mobilisation.
      Vec3 w = c.omega_i - c.omega_j;
      w -= w.dot(c.n) * c.n;
      roll -= roll.dot(c.n) * c.n;
      const double kr = 2.25 * Sn * mu_r * mu_r * c.R_roll * c.R_roll;
      roll -= kr * w * c.dt;
      const double m_max = mu_r * c.R_roll * fn;
      const double rm = roll.norm();
      if (rm > m_max) {
        roll *= m_max / rm;
        ti = roll;
      } else {
        const double cr = pc.params.rolling_damping * 2.0 * std::sqrt(c.I_roll * kr);
        ti = roll - cr * w;
      }
      tj = -ti;
      return;
    }
  }
}

/// The composed law: normal -> damping -> cohesion -> tangential -> rolling.
/// Cohesion only adds the attraction to the net normal force; the tangential
/// and rolling slots take the repulsive fn (docs/theory.md, "Linear
/// cohesion"). With cohesion_energy_density = 0 no cohesion arithmetic runs,
/// so results are bitwise those of the law without it. Inlined into the
/// simulation's pair and wall loops (the same arithmetic: no contraction or
/// reassociation in this build, so trajectories are bitwise those of the
/// call; the call passed a 200-byte input and a 150-byte result through memory).
template <class In>
[[gnu::always_inline]] inline ContactResult evaluate(const PairConstants& pc, const In& c, ContactHistory& h) {
  ContactResult r;
  const double vn = c.v_rel.dot(c.n);
  const Vec3 vt = c.v_rel - vn * c.n;
  double Sn = 0.0;
  r.fn = normalForce(pc, c, vn, &Sn);
  r.normal_force = r.fn * c.n;
  if (const double k = pc.params.cohesion_energy_density; k != 0.0) {
    r.fn_cohesion = linearCohesionForce(k, c.R_star, c.overlap);
    r.normal_force = (r.fn - r.fn_cohesion) * c.n;
  }
  r.tangential_force = tangentialForce(pc, c, vt, r.fn, h.shear);
  rollingTorque(pc, c, r.fn, Sn, h.roll, r.roll_torque_i, r.roll_torque_j);
  return r;
}

/// The same law as evaluate(), arranged for speed: one square root for the
/// contact radius a = sqrt(R* d) instead of three (Sn = 2 E* a, Fn,el =
/// 2/3 Sn d, St = 8 G* a), one for both damping coefficients (gamma_t =
/// gamma_n sqrt(St/Sn), the ratio a pair constant), squared norms for the
/// Coulomb tests, and one root for the spring's rotation into the tangent
/// plane. Equal to evaluate() up to round-off (tests/dem/test_contact_kernels.cpp
/// checks 1e-12 over random contacts of every slot). Not yet called by the
/// simulation: it moves trajectories by round-off, and the slow statistical
/// tests hold for one realization only (docs/diagnosis.md, "Robustness over
/// realizations"); switching is one line in Simulation::computeForces and
/// wallBlockContacts, measured 1.05-1.39x on bench (a) (docs/benchmarks.md).
template <class In>
[[gnu::always_inline]] inline ContactResult evaluateFast(const PairConstants& pc, const In& c, ContactHistory& h) {
  ContactResult r;
  const Vec3& n = c.n;
  const double vn = c.v_rel.dot(n);
  const Vec3 vt = c.v_rel - vn * n;
  const double a = std::sqrt(c.R_star * c.overlap);  // Hertz contact radius [m]
  const double Sn = 2.0 * pc.E_star * a;
  const double gamma_n = pc.damping_n * std::sqrt(Sn * c.m_star);  // [kg/s]
  const double f = (2.0 / 3.0) * Sn * c.overlap - gamma_n * vn;
  r.fn = f > 0.0 ? f : 0.0;
  r.normal_force = r.fn * n;
  if (const double k = pc.params.cohesion_energy_density; k != 0.0) {
    r.fn_cohesion = linearCohesionForce(k, c.R_star, c.overlap);
    r.normal_force = (r.fn - r.fn_cohesion) * n;
  }
  // Tangential spring: rotated into the tangent plane with its length kept,
  // incremented, Coulomb-limited (tangentialForce, same steps).
  Vec3& s = h.shear;
  if (const double m0 = s.squaredNorm(); m0 > 0.0) {
    s -= s.dot(n) * n;
    if (const double m1 = s.squaredNorm(); m1 > 0.0) s *= std::sqrt(m0 / m1);
  }
  s += vt * c.dt;
  const double St = 8.0 * pc.G_star * a;
  const Vec3 f_spring = -St * s;
  const double f_max = pc.params.static_friction * r.fn;
  const double fs2 = f_spring.squaredNorm();
  if (fs2 > f_max * f_max) {  // sliding: spring scaled back to the limit, no damping
    const double q = f_max / std::sqrt(fs2);
    s *= q;
    r.tangential_force = f_spring * q;
  } else {
    Vec3 ft = f_spring - (pc.tangential_over_normal * gamma_n) * vt;
    if (const double fm2 = ft.squaredNorm(); fm2 > f_max * f_max) ft *= f_max / std::sqrt(fm2);
    r.tangential_force = ft;
  }
  rollingTorque(pc, c, r.fn, Sn, h.roll, r.roll_torque_i, r.roll_torque_j);
  return r;
}

}  // namespace seeddem::dem::kernels
