#include "dem/MaterialTable.hpp"

#include <cmath>
#include <numbers>
#include <sstream>

namespace seeddem::dem {
namespace {

void requireFinitePositive(double v, const std::string& what, const std::string& owner) {
  if (!std::isfinite(v) || v <= 0.0) {
    std::ostringstream s;
    s << owner << ": " << what << " must be a finite positive number, got " << v;
    throw InputError(s.str());
  }
}

}  // namespace

int MaterialTable::addMaterial(const Material& m) {
  const std::string owner = "material '" + m.name + "'";
  if (m.name.empty()) throw InputError("material: empty name");
  if (find(m.name)) throw InputError(owner + " is defined twice");
  requireFinitePositive(m.density, "density [kg/m^3]", owner);
  requireFinitePositive(m.shear_modulus, "shear modulus [Pa]", owner);
  if (!std::isfinite(m.poisson_ratio) || m.poisson_ratio <= -1.0 || m.poisson_ratio >= 0.5) {
    std::ostringstream s;
    s << owner << ": Poisson ratio must lie in (-1, 0.5), got " << m.poisson_ratio;
    throw InputError(s.str());
  }
  const int old_n = size();
  materials_.push_back(m);
  const int n = size();
  std::vector<PairConstants> grown(static_cast<size_t>(n * n));
  for (int a = 0; a < old_n; ++a)
    for (int b = 0; b < old_n; ++b) grown[static_cast<size_t>(a * n + b)] = pairs_[static_cast<size_t>(a * old_n + b)];
  pairs_ = std::move(grown);
  return n - 1;
}

std::optional<int> MaterialTable::find(const std::string& name) const {
  for (int i = 0; i < size(); ++i)
    if (materials_[static_cast<size_t>(i)].name == name) return i;
  return std::nullopt;
}

int MaterialTable::index(const std::string& name) const {
  if (auto i = find(name)) return *i;
  std::string known;
  for (const auto& m : materials_) known += (known.empty() ? "" : ", ") + m.name;
  throw InputError("unknown material '" + name + "' (defined: " + (known.empty() ? "none" : known) + ")");
}

void MaterialTable::setPair(int a, int b, const PairParameters& p) {
  if (a < 0 || b < 0 || a >= size() || b >= size()) throw InputError("pair: material index out of range");
  const std::string owner = "pair (" + material(a).name + ", " + material(b).name + ")";
  if (!std::isfinite(p.restitution) || p.restitution <= 0.0 || p.restitution > 1.0) {
    std::ostringstream s;
    s << owner << ": restitution must lie in (0, 1], got " << p.restitution;
    throw InputError(s.str());
  }
  auto nonneg = [&](double v, const char* what) {
    if (!std::isfinite(v) || v < 0.0) {
      std::ostringstream s;
      s << owner << ": " << what << " must be a finite number >= 0, got " << v;
      throw InputError(s.str());
    }
  };
  nonneg(p.static_friction, "static_friction");
  nonneg(p.rolling_friction, "rolling_friction");
  nonneg(p.rolling_damping, "rolling_damping");
  nonneg(p.cohesion_energy_density, "cohesion_energy_density");
  for (auto [i, j] : {std::pair{a, b}, std::pair{b, a}}) {
    auto& pc = pairs_[static_cast<size_t>(i * size() + j)];
    pc.params = p;
    pc.defined = true;
  }
  recompute(a, b);
}

void MaterialTable::setPair(const std::string& a, const std::string& b, const PairParameters& p) {
  setPair(index(a), index(b), p);
}

void MaterialTable::recompute(int a, int b) {
  const Material& mi = material(a);
  const Material& mj = material(b);
  const double Ei = mi.youngModulus(), Ej = mj.youngModulus();
  const double Gi = mi.shear_modulus, Gj = mj.shear_modulus;
  const double ni = mi.poisson_ratio, nj = mj.poisson_ratio;
  PairConstants& pc = pairs_[static_cast<size_t>(a * size() + b)];
  // Effective moduli of the pair, as EDEM's Hertz–Mindlin documents them
  // (docs/theory.md, "Materials and pairs").
  pc.E_star = 1.0 / ((1.0 - ni * ni) / Ei + (1.0 - nj * nj) / Ej);
  pc.G_star = 1.0 / ((2.0 - ni) / Gi + (2.0 - nj) / Gj);
  const double le = std::log(pc.params.restitution);
  pc.beta = le / std::sqrt(le * le + std::numbers::pi * std::numbers::pi);
  pc.damping_n = -2.0 * std::sqrt(5.0 / 6.0) * pc.beta;
  pc.tangential_over_normal = std::sqrt(4.0 * pc.G_star / pc.E_star);
  pairs_[static_cast<size_t>(b * size() + a)] = pc;
}

bool MaterialTable::hasPair(int a, int b) const {
  if (a < 0 || b < 0 || a >= size() || b >= size()) return false;
  return pairUnchecked(a, b).defined;
}

const PairConstants& MaterialTable::pair(int a, int b) const {
  if (a < 0 || b < 0 || a >= size() || b >= size()) throw InputError("pair: material index out of range");
  const auto& pc = pairUnchecked(a, b);
  if (!pc.defined)
    throw InputError("no [[pairs]] entry for materials (" + material(a).name + ", " + material(b).name +
                     "), which can touch in this scenario");
  return pc;
}

}  // namespace seeddem::dem
