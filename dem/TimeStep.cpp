#include "dem/TimeStep.hpp"

#include <cmath>
#include <numbers>
#include <sstream>

namespace seeddem::dem {

double rayleighTimeStep(double radius, double density, double shear_modulus, double poisson) {
  return std::numbers::pi * radius * std::sqrt(density / shear_modulus) / (0.1631 * poisson + 0.8766);
}

double hertzContactTime(double m_star, double R_star, double E_star, double v) {
  return 2.87 * std::pow(m_star * m_star / (R_star * E_star * E_star * v), 0.2);
}

std::string TimeStepEstimate::describe() const {
  std::ostringstream s;
  s.precision(4);
  s << "Rayleigh step " << rayleigh << " s, Hertz contact time " << hertz << " s at " << max_impact_speed
    << " m/s, stability limit " << critical << " s (min of Rayleigh and " << kHertzFraction
    << " x Hertz), recommended step " << recommended << " s (" << kRecommendedFraction << " x limit)";
  return s.str();
}

}  // namespace seeddem::dem
