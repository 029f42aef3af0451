#pragma once
// The parameter registry on a model: a parameter file (materials and pairs)
// held as a TOML document, plus the seed scale and the procedure and
// comparison values no parameter file holds. Parameters are addressed by
// name (experiment/ParameterName.hpp): `value` and `choice` read them,
// `apply` sets them. Reading a group is refused where the entries it names
// hold different values (name one pair instead).
//
// One registry for every user: the diagnosis (its candidates and effects,
// metering/diagnosis/ uses these names through diagnosis/Model.hpp), and
// the experiments' `--set NAME=VALUE` (repose, seedbox), which apply
// Settings with applySettings and run on materialTable(model).
#include "dem/MaterialTable.hpp"
#include "metering/experiment/ParameterName.hpp"
#include "metering/experiment/SeedScale.hpp"

#include <toml++/toml.h>

#include <filesystem>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

namespace seeddem::metering::experiment {

/// The parameter file's materials and pairs (as a TOML document, so that a
/// changed model is written back as a parameter file and a run names it by
/// content) plus what no parameter file holds.
struct Model {
  toml::table params;
  std::filesystem::path source;  ///< the file it was read from (messages, reports)
  SeedScale seed_scale;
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

/// The material table of `m`'s materials and pairs, as a run loads it (the
/// same values as the TOML document holds, bit for bit; InputError for a
/// value the reader refuses).
dem::MaterialTable materialTable(const Model& m);

/// The (A, B) material pairs a pair parameter addresses in `m`, each once;
/// InputError if none is defined.
std::vector<std::pair<std::string, std::string>> addressedPairs(const Model& m, const Parameter& p);
/// The materials a material parameter addresses in `m`; InputError if none.
std::vector<std::string> addressedMaterials(const Model& m, const Parameter& p);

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

/// Refuses a setting of the parameter file that changes nothing a run uses:
/// InputError (naming its origin) unless it addresses a pair of two
/// materials of `used`, or a material of `used`.
void checkSettingUsed(const Model& m, const Setting& s, const std::set<std::string>& used);

/// Applies `settings` in order. InputError, naming the origins, for two
/// settings that change one entry (one pair's or material's value, one
/// seed scale factor, the lift speed), so that the result does not depend
/// on the order; for a setting whose name addresses nothing in `m`
/// (an unknown material, no such pair), naming its origin.
void applySettings(Model& m, const std::vector<Setting>& settings);

}  // namespace seeddem::metering::experiment
