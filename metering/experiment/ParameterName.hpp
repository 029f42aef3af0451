#pragma once
// Parameters addressed by name, and settings "NAME=VALUE" of them: the
// names of the one parameter registry (the values they read and set in a
// model are in experiment/Parameters.hpp). This header is light (no TOML),
// so that the experiments' configurations can hold settings.
//
//   pair(A,B).static_friction | rolling_friction | restitution |
//             cohesion_energy_density | rolling_damping  [-] ([J/m^3] cohesion)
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
// 0.5 sets every seed-wall pair to 0.5.
//
// Users: `diagnose` and `synthesize` (the candidates and effects), `seeddem
// repose --set` and `seeddem seedbox --set` (and the repose test's --mu-r and
// --mu-r-pair, which are settings of pair(S,S).rolling_friction).
#include <nlohmann/json.hpp>

#include <span>
#include <string>
#include <utility>
#include <vector>

namespace seeddem::metering::experiment {

enum class Target { PairValue, PairModel, MaterialValue, SizeScale, ThicknessScale, LiftSpeed, AngleBand };

struct Parameter {
  std::string text;  ///< canonical form, e.g. "pair(seed,seed).static_friction"
  Target target = Target::PairValue;
  std::string a, b;  ///< pair materials; material name (a); shape (a, thickness)
  std::string key;   ///< TOML key of a pair or material value
  bool discrete() const { return target == Target::PairModel || target == Target::AngleBand; }
  /// A value of the parameter file (a pair's or a material's), not of the
  /// seeds, the procedure or the comparison.
  bool inParameterFile() const {
    return target == Target::PairValue || target == Target::PairModel || target == Target::MaterialValue;
  }
};

/// Parses a parameter name; InputError naming it and listing the forms.
Parameter parseParameter(const std::string& text);

/// True for the seed materials (horse-tooth, prism, spherical).
bool isSeedMaterial(const std::string& name);

/// What procedure.lift_speed and comparison.angle_band read in a model that
/// sets neither: the repose test's defaults (ReposeConfig::lift_speed is
/// this constant; ReposeAngleOptions' band is checked equal by a test).
inline constexpr double kDefaultLiftSpeed = 0.005;  ///< [m/s]
inline constexpr double kDefaultAngleBandLow = 0.2, kDefaultAngleBandHigh = 0.8;  ///< fractions of the pile height

/// "20:80" -> (0.2, 0.8): an angle fit band in % of the pile height.
/// InputError naming --angle-band otherwise.
std::pair<double, double> parsePercentBand(const std::string& text);

/// The range check of a continuous parameter's value (what the parameter
/// file's reader, the seed scale or the repose test would refuse):
/// InputError "NAME: expected ..., got V".
void checkParameterValue(const Parameter& p, double v);

/// One parameter set to one value: `seeddem repose --set NAME=VALUE`, or a
/// shorthand (--mu-r) expressed as one.
struct Setting {
  Parameter parameter;
  double number = 0.0;  ///< continuous parameters
  std::string choice;   ///< discrete ones (rolling_model)
  /// What gave it, for messages: "--set 'pair(prism,prism).rolling_friction=0.01'", "--mu-r 0.01".
  std::string origin;
  /// The value as JSON: the number, or the choice as a string.
  nlohmann::json valueJson() const;
};

/// The forms of `targets` (for messages), e.g. "pair(A,B).static_friction |
/// ... | seeds.size_scale".
std::string parameterForms(std::span<const Target> targets);

/// Parses "NAME=VALUE" given to `option` of `command` ("seeddem repose"),
/// which takes the parameters of `accepted`. The name is canonical (a
/// pair's materials in sorted order). InputError naming the option and
/// what it accepts for: no '=', an unknown name, a parameter that does not
/// apply to the command, a value that is not a number (or not one of the
/// choices), a value out of range.
Setting parseSetting(const std::string& text, std::span<const Target> accepted, const std::string& command,
                     const std::string& option = "--set");

/// {"NAME": value, ...} of `settings` (a record's `parameters_set`); only
/// the parameter file's (pairs and materials) when `file_only`, which is
/// what a run key takes (the seeds' and the procedure's are their own keys).
nlohmann::json settingsJson(const std::vector<Setting>& settings, bool file_only = false);

/// The settings of a `parameters_set` object as written by settingsJson
/// (InputError naming `where` and the entry otherwise).
std::vector<Setting> settingsFromJson(const nlohmann::json& j, const std::string& where);

}  // namespace seeddem::metering::experiment
