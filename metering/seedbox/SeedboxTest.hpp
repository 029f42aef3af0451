#pragma once
// The seed-box drop test (the paper's verification test: "1000 seeds ...
// dropped from above the seed box of the pneumatic corn seed feeder", mix
// 43:12:10, three runs, Fig. 17, Table 4): seeds generated in the device's
// [inlet] at a rate, falling into the seed box, settling; then the feature
// sizes L1 and L2 of the settled bed (SeedboxFeatures.hpp). A run is a pure
// function of (settings, parameter file, device files, random seed); its
// record's run_key says which, its test_key which runs are replicates.
#include "metering/experiment/ParameterName.hpp"
#include "metering/experiment/RunRecord.hpp"
#include "metering/experiment/SeedMix.hpp"
#include "metering/experiment/SeedScale.hpp"
#include "metering/seedbox/Device.hpp"
#include "metering/seedbox/SeedboxFeatures.hpp"

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace seeddem::metering::seedbox {

struct SeedboxConfig {
  std::filesystem::path device;   ///< empty: meshes/seed_meter/device.toml of the source tree
  std::filesystem::path params;   ///< empty: metering/params/paper.toml
  long seeds = 1000;
  experiment::MixWeights mix{43.0, 12.0, 10.0};  ///< horse-tooth : prism : spherical (paper)
  std::uint64_t seed = 1;
  double rate = 2000.0;           ///< [seeds/s] generated in the inlet (not given by the paper)
  double insert_speed = 0.5;      ///< [m/s] initial downward speed
  std::optional<double> plate_rpm;///< turn the plate (default: still, as in the paper's test)
  double stiffness_scale = 1.0;   ///< multiply the seed shear moduli (tests; 1 = the file's)
  /// Sampled seed sizes scaled (experiment/SeedScale.hpp); in the keys only when set.
  experiment::SeedScale seed_scale;
  /// Parameters set by name ("--set NAME=VALUE", experiment/ParameterName.hpp;
  /// add them with addSeedboxSetting). Those of the parameter file (pairs,
  /// materials) are applied to it through the registry, and are in the keys
  /// (`parameters_set`) only when there are any; seeds.* have set
  /// `seed_scale`, their key, and are kept here for the record.
  std::vector<experiment::Setting> parameters;
  /// "At rest" [m/s]: the kinetic-energy speed sqrt(2 E_kin / M) (rotation
  /// included) below this after the last seed was generated; the repose
  /// test's criterion and value.
  double rest_speed = 0.002;
  double sample_interval = 0.01;  ///< [s] simulated, between rest checks
  double time_limit = 20.0;       ///< [s] simulated; not at rest by then: settled = false
  /// [s] longest the inlet may stay full (no seed placed) before the run ends with an error.
  double stall_limit = 3.0;
  int threads = 0;
  FeatureSettings features;
  std::string png;                ///< side-view picture with L1 / L2 (empty: none)
  /// HDF5 file ("-o"): the final state (metering/io/SimulationOutput.hpp) and
  /// the rest-check series in /series (docs/output.md); empty: none.
  std::string output;
  /// Restart file ("--checkpoint"), rewritten every `checkpoint_every` of
  /// simulated time at a rest-check sample, atomically (experiment/Checkpoint.hpp);
  /// empty: none. Not part of the run: results do not depend on it.
  std::string checkpoint;
  double checkpoint_every = 0.5;  ///< [s] simulated
  /// Continue from this restart file ("--resume"): written by the same build
  /// for the same run (seedboxRunKey; the thread count may differ). The run
  /// then ends bitwise as the uninterrupted one; its wall time adds the
  /// time spent before the stop.
  std::string resume;
  /// Stop with a checkpoint (needs `checkpoint`) at the first sample at or
  /// after this simulated time [s], or once this much wall time [s] has
  /// passed in this process (0: none). The result is then `stopped`: no
  /// features, no picture, no output file; continue with `resume`.
  std::optional<double> stop_at;
  double wall_limit = 0.0;
  bool quiet = false;
};

struct SeedboxResult {
  bool settled = false;
  /// Stopped by SeedboxConfig::stop_at or wall_limit with a checkpoint
  /// written: not finished (no features); continue with SeedboxConfig::resume.
  bool stopped = false;
  std::string stop_message;       ///< "stopped at t = ... s with a checkpoint in ..."
  double settle_time = 0.0;       ///< [s] when the rest criterion was met
  double fill_end = 0.0;          ///< [s] when the last seed was generated
  // Where the wall time went (issue 20): the fill (seeds generated at the
  // rate) and what follows it (the last seeds' fall and the settling).
  long fill_steps = 0;            ///< steps until the last seed was generated
  double fill_wall_time = 0.0;    ///< [s] wall time until then (over resumes)
  long steps = 0;
  double time_step = 0.0;
  double wall_time = 0.0;         ///< [s], summed over the parts of a resumed run
  long seeds = 0;
  long seeds_by_shape[3] = {0, 0, 0};
  long seeds_outside = 0;         ///< centre outside the chamber (escaped the box) at the end
  long seeds_below_floor = 0;     ///< centre below the floor plane at the end (through the mesh)
  SeedboxFeatures features;
  std::vector<double> series_time, series_energy_speed;
  std::string png;                ///< written picture
  std::vector<std::vector<double>> final_bodies;  ///< per body: x, y, z [m], shape index
};

/// Checks the settings and the input files (InputError naming the option or the file and key).
void validateSeedboxConfig(const SeedboxConfig& cfg);

/// The registry parameters `seeddem seedbox --set` takes: the pairs' and
/// materials' values and the seed scales (no procedure.lift_speed: that is
/// the repose test's).
std::span<const experiment::Target> seedboxSettingTargets();

/// Adds "NAME=VALUE" (a --set) to cfg.parameters: parsed and range-checked
/// (InputError naming --set and what it takes); seeds.size_scale and
/// seeds.thickness_scale(S) also set cfg.seed_scale. The parameter file's
/// settings are checked against the files by seedboxMaterials.
void addSeedboxSetting(SeedboxConfig& cfg, const std::string& text);

/// The material table of a drop: the parameter file with the parameter
/// file's `parameters` applied through the registry (each must address a
/// pair or material the drop uses: seeds of a positive mix weight, the
/// device parts' materials; two that set one entry are refused), then the
/// seed shear moduli multiplied by the stiffness scale. InputError for a bad
/// file, a missing seed material or a bad setting.
dem::MaterialTable seedboxMaterials(const SeedboxConfig& cfg);

/// Runs one drop. Throws dem::InputError for bad settings or files, and
/// metering::CheckpointError (metering/repose/ReposeTest.hpp, an InputError) for a
/// `resume` file that cannot be continued from (unreadable, not a seed-box
/// checkpoint, damaged, another build or another run's key), before any step.
SeedboxResult runSeedbox(const SeedboxConfig& cfg);

/// The run's identity: every setting that changes the result and the input
/// files by content (not the thread count, not the outputs).
nlohmann::json seedboxRunKey(const SeedboxConfig& cfg);
/// The run key without the random seed: records with equal test keys are replicates.
nlohmann::json seedboxTestKey(const SeedboxConfig& cfg);

nlohmann::json seedboxRecord(const SeedboxConfig& cfg, const SeedboxResult& r);

}  // namespace seeddem::metering::seedbox
