#pragma once
// Per-material properties versus pairwise interaction parameters
// (DEM-Engine's SetMaterialPropertyPair idea): calibration edits one
// explicit pair table, never a material.
#include "dem/ContactModel.hpp"
#include "dem/Types.hpp"

#include <optional>
#include <string>
#include <vector>

namespace seeddem::dem {

struct Material {
  std::string name;
  double density = 0.0;        ///< [kg/m^3]
  double shear_modulus = 0.0;  ///< G [Pa]
  double poisson_ratio = 0.0;  ///< nu [-], in (-1, 0.5)
  double youngModulus() const { return 2.0 * shear_modulus * (1.0 + poisson_ratio); }  ///< E = 2G(1+nu)
};

/// Interaction parameters of one (unordered) material pair.
struct PairParameters {
  double restitution = 0.5;       ///< e [-], in (0, 1]
  double static_friction = 0.5;   ///< mu_s [-], >= 0 (Coulomb limit of the tangential force)
  double rolling_friction = 0.0;  ///< mu_r [-], >= 0 (meaning depends on rolling_model)
  RollingModel rolling_model = RollingModel::Standard;
  double rolling_damping = 0.3;   ///< eta_r [-], EPSD only (Ai et al. 2011 model C)
  /// k [J/m^3 = N/m^2], >= 0: linear cohesion (EDEM's "Linear Cohesion"
  /// model), an attractive normal force k pi R* d while the surfaces
  /// overlap (docs/theory.md, "Linear cohesion"). 0 = no cohesion (default).
  double cohesion_energy_density = 0.0;
};

/// Mixed contact constants of a pair, precomputed once (docs/theory.md,
/// "Materials and pairs").
struct PairConstants {
  double E_star = 0.0;  ///< 1/E* = (1-nu_i^2)/E_i + (1-nu_j^2)/E_j [Pa]
  double G_star = 0.0;  ///< 1/G* = (2-nu_i)/G_i + (2-nu_j)/G_j [Pa]
  double beta = 0.0;    ///< ln e / sqrt(ln^2 e + pi^2) [-] (<= 0)
  /// -2 sqrt(5/6) beta (>= 0): the normal damping coefficient is
  /// damping_n sqrt(Sn m*) [-] (kernels::evaluateFast).
  double damping_n = 0.0;
  /// sqrt(St / Sn) = sqrt(4 G* / E*) [-]: the tangential damping coefficient
  /// is this times the normal one (both stiffnesses grow with the same contact radius).
  double tangential_over_normal = 0.0;
  PairParameters params;
  bool defined = false;
};

class MaterialTable {
 public:
  /// Adds a material and returns its index. Throws InputError on a duplicate
  /// name or an invalid value (non-finite, non-positive density or modulus,
  /// Poisson ratio outside (-1, 0.5)).
  int addMaterial(const Material& m);
  /// Sets the parameters of the unordered pair (a, b). Throws InputError for
  /// invalid values (e outside (0,1], negative friction or cohesion, NaN).
  void setPair(int a, int b, const PairParameters& p);
  void setPair(const std::string& a, const std::string& b, const PairParameters& p);

  int size() const { return static_cast<int>(materials_.size()); }
  const Material& material(int i) const { return materials_.at(static_cast<size_t>(i)); }
  std::optional<int> find(const std::string& name) const;
  /// Index of a material; throws InputError naming the missing material.
  int index(const std::string& name) const;
  bool hasPair(int a, int b) const;
  /// Pair constants; throws InputError naming both materials if the pair was never defined.
  const PairConstants& pair(int a, int b) const;
  /// Unchecked access for the contact kernels (Simulation::validate() checks the pairs first).
  const PairConstants& pairUnchecked(int a, int b) const { return pairs_[static_cast<size_t>(a * size() + b)]; }
  /// Throws InputError naming both materials if the pair (a, b) is undefined.
  void requirePair(int a, int b) const { (void)pair(a, b); }

 private:
  std::vector<Material> materials_;
  std::vector<PairConstants> pairs_;  // size() x size(), symmetric
  void recompute(int a, int b);
};

}  // namespace seeddem::dem
