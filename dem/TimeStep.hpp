#pragma once
// Time-step estimates from the physics (MercuryDPM getCollisionTime,
// LIGGGHTS fix check/timestep/gran). See docs/theory.md, "Time step".
#include <string>

namespace seeddem::dem {

/// Rayleigh wave time step dt_R = pi r sqrt(rho/G) / (0.1631 nu + 0.8766) [s]
/// (r [m], rho [kg/m^3], G [Pa]).
double rayleighTimeStep(double radius, double density, double shear_modulus, double poisson);
/// Hertz contact duration t_H = 2.87 (m*^2 / (R* E*^2 v))^(1/5) [s] for an
/// impact at normal speed v [m/s].
double hertzContactTime(double m_star, double R_star, double E_star, double v);

struct TimeStepEstimate {
  /// Default step = kRecommendedFraction x critical.
  static constexpr double kRecommendedFraction = 0.25;
  /// The step must resolve a Hertz contact with at least 1/kHertzFraction steps.
  static constexpr double kHertzFraction = 0.2;

  double rayleigh = 0.0;          ///< smallest dt_R over bodies (volume-equivalent radius) [s]
  double hertz = 0.0;             ///< shortest t_H over material pairs at max_impact_speed [s]
  double max_impact_speed = 0.0;  ///< [m/s] used for `hertz`
  double critical = 0.0;          ///< min(rayleigh, kHertzFraction * hertz): refused above [s]
  double recommended = 0.0;       ///< kRecommendedFraction * critical: warned above [s]
  std::string describe() const;
};

}  // namespace seeddem::dem
