#pragma once
// The model a diagnosis varies, and its parameters addressed by name (one
// registry for the diagnosis and, in time, the calibration):
//
//   pair(A,B).static_friction | rolling_friction | restitution |
//             cohesion_energy_density          [-], [-], [-], [J/m^3]
//   pair(A,B).rolling_model                    discrete: none|standard|rvd|epsd
//   material(X).shear_modulus | density        [Pa], [kg/m^3]
//   seeds.size_scale                           [-] every sampled seed size
//   seeds.thickness_scale(SHAPE)               [-] the shape's thickness/aspect
//   procedure.lift_speed                       [m/s] repose tube lift speed
//   comparison.angle_band                      discrete "L:H" [% of pile height]
//
// A and B (and X) are material names of the parameter file, or `seed` (every
// seed material: horse-tooth, prism, spherical) or `wall` (every other
// material). A value is absolute: setting pair(seed,wall).static_friction to
// 0.5 sets every seed-wall pair to 0.5. Reading one is refused where the
// pairs it names hold different values (name one pair instead).
#include "metering/experiment/SeedScale.hpp"

#include <toml++/toml.h>

#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace seeddem::metering::diagnosis {

/// The parameter file's materials and pairs (as a TOML document, so that a
/// changed model is written back as a parameter file and a run names it by
/// content) plus what no parameter file holds.
struct Model {
  toml::table params;
  std::filesystem::path source;  ///< the file it was read from (messages, reports)
  experiment::SeedScale seed_scale;
  std::optional<double> lift_speed;                     ///< [m/s] overrides every repose experiment's
  std::optional<std::pair<double, double>> angle_band;  ///< fractions; overrides every repose experiment's
};

/// Reads a materials + pairs TOML file (checked by loading it as the runs
/// will: InputError with file, line and key).
Model loadModel(const std::filesystem::path& file);

/// The parameter file text of `m` (materials and pairs; a header comment
/// `note` on top). Same values, same meaning, not the same bytes as the
/// file read.
std::string paramsText(const Model& m, const std::string& note = {});

enum class Target { PairValue, PairModel, MaterialValue, SizeScale, ThicknessScale, LiftSpeed, AngleBand };

struct Parameter {
  std::string text;  ///< canonical form, e.g. "pair(seed,seed).static_friction"
  Target target = Target::PairValue;
  std::string a, b;  ///< pair materials; material name (a); shape (a, thickness)
  std::string key;   ///< TOML key of a pair or material value
  bool discrete() const { return target == Target::PairModel || target == Target::AngleBand; }
};

/// Parses a parameter name; InputError naming it and listing the forms.
Parameter parseParameter(const std::string& text);

/// The (A, B) material pairs a pair parameter addresses in `m`, each once;
/// InputError if none is defined.
std::vector<std::pair<std::string, std::string>> addressedPairs(const Model& m, const Parameter& p);

/// Current value of a continuous parameter; InputError for a discrete one or
/// where the addressed entries differ.
double value(const Model& m, const Parameter& p);
/// Current choice of a discrete parameter ("standard", "20:80").
std::string choice(const Model& m, const Parameter& p);

/// Sets a continuous parameter (InputError for a value the solver refuses:
/// negative friction, restitution outside (0, 1], ...; checked when the
/// model is next loaded as materials).
void apply(Model& m, const Parameter& p, double v);
/// Sets a discrete parameter.
void apply(Model& m, const Parameter& p, const std::string& choice);

/// True for the seed materials (horse-tooth, prism, spherical).
bool isSeedMaterial(const std::string& name);

}  // namespace seeddem::metering::diagnosis
