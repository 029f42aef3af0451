#pragma once
// Scenario files (TOML): materials, pairs, bodies, walls, simulation
// settings. Parsing validates everything up front and reports errors as
// "file:line: key: what was expected" (docs/usage.md lists every key).
#include "dem/ClumpTemplate.hpp"
#include "dem/MaterialTable.hpp"
#include "dem/Motion.hpp"
#include "dem/Simulation.hpp"

#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace seeddem::metering {

struct BodySpec {
  int template_id = -1;   ///< into Scenario::templates
  int material = -1;
  dem::Vec3 position = dem::Vec3::Zero();
  dem::Quat orientation = dem::Quat::Identity();
  dem::Vec3 velocity = dem::Vec3::Zero();
  dem::Vec3 angular_velocity = dem::Vec3::Zero();
  bool fixed = false;
};

struct WallSpec {
  enum class Type { Plane, Mesh } type = Type::Plane;
  int material = -1;
  dem::Vec3 point = dem::Vec3::Zero();   ///< plane
  dem::Vec3 normal = dem::Vec3::UnitZ(); ///< plane
  std::filesystem::path file;            ///< mesh
  double scale = 1e-3;                   ///< mesh: file units -> m (default: file in mm)
  dem::Vec3 translation = dem::Vec3::Zero();  ///< mesh placement [m]
  dem::Vec3 rotation_deg = dem::Vec3::Zero(); ///< mesh placement: rotations about x, y, z [deg]
  dem::Motion motion;
  std::string where;                     ///< "file:line" for messages
};

struct Scenario {
  std::filesystem::path source;
  dem::MaterialTable materials;
  dem::SimulationConfig config;
  double duration = 0.0;                 ///< [s]
  std::optional<double> time_step;       ///< [s]
  double max_impact_speed = 0.0;         ///< [m/s], 0 = estimate
  std::uint64_t seed = 1;                ///< random seed (sampled sizes, orientations)
  std::vector<dem::ClumpTemplate> templates;
  std::vector<BodySpec> bodies;
  std::vector<WallSpec> walls;
  std::string output;                    ///< HDF5 path, empty = none
  double output_interval = 0.0;          ///< [s], 0 = only first and last frame
  bool output_contacts = true;
  double progress_interval = 5.0;        ///< [s of wall time] between progress lines, 0 = off
  /// Largest body-body overlap accepted at the start, as a fraction of the
  /// smaller sphere's radius [-] (0 = none, the default; at most 0.1): lets a
  /// packing settled by another code or an earlier run be loaded as [[bodies]].
  double max_initial_overlap = 0.0;
};

/// Parses and validates a scenario file. Throws dem::InputError with
/// "file:line: ..." messages. Relative paths (mesh files) are resolved
/// against the scenario's directory; `output` against the working directory.
Scenario loadScenario(const std::filesystem::path& file);
/// Same, from a string (for tests); `name` is used in messages.
Scenario parseScenario(const std::string& text, const std::string& name,
                       const std::filesystem::path& base_dir = ".");

/// Splits `count` into whole numbers proportional to `weights` (largest
/// remainder: the parts sum to count and each is within 1 of its exact share).
std::vector<long> apportion(long count, std::span<const double> weights);

/// Reads only [materials.NAME] and [[pairs]] (a parameter file, e.g.
/// metering/params/paper.toml); same keys and messages as in scenarios.
dem::MaterialTable parseMaterials(const std::string& text, const std::string& name);
dem::MaterialTable loadMaterials(const std::filesystem::path& file);

/// Builds the solver for a scenario (walls created, time step set). Returns
/// the time-step warning, if any, through `warning`.
dem::Simulation buildSimulation(const Scenario& s, std::string* warning = nullptr);

}  // namespace seeddem::metering
