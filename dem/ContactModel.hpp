#pragma once
// Contact laws composed from fixed slots (LAMMPS GRANULAR style):
// normal -> damping -> cohesion -> tangential -> rolling, evaluated in that order.
// Every sub-model is registered once in the tables below; the scenario
// reader, the CLI and the docs all read the same registry.
#include <array>
#include <optional>
#include <string>
#include <string_view>

namespace seeddem::dem {

enum class NormalModel { Hertz };
enum class DampingModel { Tsuji };          ///< EDEM/Tsuji viscous damping with beta(e), no attraction
/// Cohesion (adhesion) of coated seeds. Not chosen by name: a pair with
/// PairParameters::cohesion_energy_density > 0 uses Linear, one with 0 None.
enum class CohesionModel {
  None,    ///< no attraction (default)
  Linear,  ///< EDEM linear cohesion: attractive F = k A = k pi R* d while overlapping
};
enum class TangentialModel { MindlinNoSlip };
/// Rolling resistance (Ai, Chen, Rotter & Ooi 2011 classification).
enum class RollingModel {
  None,      ///< no rolling resistance
  Standard,  ///< EDEM "standard": tau_i = -mu_r Fn R_i w_i/|w_i|, R_i = |contact - COM_i| (type A on own w)
  Rvd,       ///< relative-rotation constant torque (EDEM RVD-like, Ai type A on w_rel)
  Epsd,      ///< elastic-plastic spring-dashpot (Ai type C)
};

template <class E>
struct SubModelInfo {
  E value;
  std::string_view name;        ///< key used in scenario files and on the command line
  std::string_view description;
  int history_doubles;          ///< per-contact history this sub-model needs
};

inline constexpr std::array<SubModelInfo<RollingModel>, 4> kRollingModels{{
    {RollingModel::None, "none", "no rolling resistance", 0},
    {RollingModel::Standard, "standard",
     "EDEM standard: constant torque -mu_r Fn R_i w_i/|w_i|, R_i from the body's centre of mass", 0},
    {RollingModel::Rvd, "rvd",
     "constant torque opposing the relative rolling velocity (Ai et al. 2011 type A)", 0},
    {RollingModel::Epsd, "epsd",
     "elastic-plastic spring-dashpot, k_r = 2.25 k_n mu_r^2 R_r^2 (Ai et al. 2011 type C)", 3},
}};
inline constexpr std::array<SubModelInfo<NormalModel>, 1> kNormalModels{{
    {NormalModel::Hertz, "hertz", "Hertz: Fn = 4/3 E* sqrt(R*) d^1.5", 0}}};
inline constexpr std::array<SubModelInfo<DampingModel>, 1> kDampingModels{{
    {DampingModel::Tsuji, "tsuji",
     "EDEM/Tsuji: -2 sqrt(5/6) beta sqrt(S m*) v, beta = ln e / sqrt(ln^2 e + pi^2)", 0}}};
inline constexpr std::array<SubModelInfo<CohesionModel>, 2> kCohesionModels{{
    {CohesionModel::None, "none", "no cohesion (cohesion_energy_density = 0, the default)", 0},
    {CohesionModel::Linear, "linear",
     "EDEM linear cohesion: attractive normal force k pi R* d during overlap, k = cohesion_energy_density "
     "[J/m^3]; Coulomb limit and rolling torque keep the repulsive Hertz + damping force",
     0},
}};
inline constexpr std::array<SubModelInfo<TangentialModel>, 1> kTangentialModels{{
    {TangentialModel::MindlinNoSlip, "mindlin_no_slip",
     "Mindlin no-slip: St = 8 G* sqrt(R* d), spring history, Coulomb limit mu_s |Fn|", 3}}};

/// Looks up a rolling model by name; nullopt if unknown.
std::optional<RollingModel> parseRollingModel(std::string_view name);
std::string_view toString(RollingModel m);
/// "none | standard | rvd | epsd", for error messages.
std::string rollingModelNames();

/// The composed model. Rolling is switchable per pair by name and cohesion
/// by its parameter (cohesion_energy_density > 0); the other slots have a
/// single registered option each.
struct ContactModel {
  NormalModel normal = NormalModel::Hertz;
  DampingModel damping = DampingModel::Tsuji;
  CohesionModel cohesion = CohesionModel::None;
  TangentialModel tangential = TangentialModel::MindlinNoSlip;
};

}  // namespace seeddem::dem
