#pragma once
// The angle-of-repose test by cylinder lifting (the paper's Fig. 7-8):
// seeds are generated inside a 50 mm plexiglass tube standing on a
// plexiglass floor, settle, the tube is lifted at a constant speed, the pile
// comes to rest and its angle is measured from side-view silhouettes
// (metering/repose/ReposeAngle.hpp). One run is a function of (config, seed).
#include "dem/MaterialTable.hpp"
#include "dem/SeedShapes.hpp"
#include "dem/Simulation.hpp"
#include "metering/repose/ReposeAngle.hpp"
#include "metering/experiment/ParameterName.hpp"
#include "metering/experiment/SeedScale.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <tuple>
#include <vector>

namespace seeddem::metering {

/// The repose test's monodisperse shape ("--shape sphere"): one sphere per
/// seed of ReposeConfig::sphere_diameter, made of the spherical seeds'
/// material ("spherical" in the parameter file), for comparison with other
/// DEM codes.
inline constexpr const char* kSphereShape = "sphere";
/// [m] Default diameter of the "sphere" shape: D1 of the spherical seed in
/// the paper's Table 1 (8.8 mm).
inline constexpr double kDefaultSphereDiameter = 8.8e-3;

struct ReposeConfig {
  /// horse-tooth | prism | spherical | mix (mix uses `mix_ratio` over the
  /// three) | sphere (kSphereShape: one sphere per seed, no size sampling).
  std::string shape = "horse-tooth";
  /// [m] Sphere diameter of the "sphere" shape ("--diameter"); empty =
  /// kDefaultSphereDiameter. Refused with any other shape.
  std::optional<double> sphere_diameter;
  std::vector<double> mix_ratio{43.0, 12.0, 10.0};
  int seeds = 1000;
  std::filesystem::path params;    ///< materials + pairs; empty = metering/params/paper.toml
  std::filesystem::path cylinder;  ///< tube mesh (mm); empty = meshes/repose/cylinder.stl
  double tube_inner_radius = 0.025;  ///< [m] for the insertion region and "inside" counts
  /// Seed-seed rolling friction of the chosen shape (all intra-shape pairs
  /// for mix): "--mu-r X", a shorthand of pair(S,S).rolling_friction = X per
  /// shape S, applied through the parameter registry as `parameters` are.
  std::optional<double> mu_r;
  /// Inter-shape overrides: ("horse-tooth", "prism", 0.0092) etc.
  /// ("--mu-r-pair A:B=X", a shorthand of pair(A,B).rolling_friction = X).
  std::vector<std::tuple<std::string, std::string, double>> pair_mu_r;
  /// Parameters set by name ("--set NAME=VALUE", experiment/ParameterName.hpp;
  /// add them with addReposeSetting). Those of the parameter file (pairs,
  /// materials) are applied to it by reposeMaterials, in the run key
  /// (`parameters_set`) and the scenario digest only when there are any;
  /// seeds.* and procedure.lift_speed are kept here for the record and
  /// have set `seed_scale` and `lift_speed`, which are their keys.
  std::vector<experiment::Setting> parameters;
  std::uint64_t seed = 1;
  /// Lift speed [m/s]. Default 0.005 m/s, a practical choice, not a speed
  /// shown to be quasi-static (docs/validation.md, "lift speed"): for
  /// horse-tooth clumps halving 0.01 m/s changes the mean angle by +1.42 deg,
  /// 95 % interval [-0.90, +3.73]; halving 0.005 m/s by -0.04 deg,
  /// [-2.55, +2.48]. Neither is decided against the +-1 deg criterion.
  /// Records made at the earlier default (0.01 m/s) say so in their
  /// `lift_speed_m_s` and are grouped apart.
  double lift_speed = experiment::kDefaultLiftSpeed;
  double fill_bottom = 0.30;       ///< [m] insertion slab inside the tube (paper: 300 mm above the floor)
  double fill_top = 0.39;          ///< [m]
  double rate = 500.0;             ///< [seeds/s] (paper: 500 seeds/s)
  double insert_speed = 1.0;       ///< [m/s] initial downward speed of generated seeds
  /// "At rest" [m/s]: the kinetic-energy speed v_E = sqrt(2 E_kin / M) below
  /// this, E_kin translational plus rotational (so not the rms translational
  /// speed, which the `mean_speed` series reports); written to the record as
  /// `rest_criterion`.
  double rest_speed = 0.002;
  /// [s] longest wait for the fill to come to rest before lifting anyway; also
  /// how long generation may stall (no seed placed, the tube at rest) before
  /// the run ends as not settled (`fill_error`)
  double settle_limit = 3.0;
  double clearance = 0.01;         ///< [m] tube stops once no seed is inside and its bottom is this far above the pile
  /// Seeds still in the rising tube that rise with it (stuck on it, carried
  /// up) for kCarriedWindow and so never come out: up to this many do not hold
  /// up the end of the lift. Seeds still in the tube at the end are left out
  /// of the pile and its angle, and reported (`seeds_carried_by_tube`). More
  /// of them (a plug) keep the tube lifting until the time limit: not
  /// settled. Records made before the key behave as with 0.
  int carried_limit = 5;
  double time_limit = 40.0;        ///< [s] simulated; a run that hits it is reported as not settled
  /// Surface resolution of the horse-tooth and prism clumps (docs/seeds.md,
  /// "Clump resolution"); the default is the documented layout.
  dem::ClumpResolution clump;
  /// Scales the sampled seed sizes (and the "sphere" diameter) and per shape
  /// the thickness (experiment/SeedScale.hpp); in the run key and the record
  /// only when not all 1, so that earlier keys stay valid.
  experiment::SeedScale seed_scale;
  /// Multiplies the seeds' shear modulus (reduced-stiffness option; 1 = paper).
  double stiffness_scale = 1.0;
  std::optional<double> time_step; ///< [s]; default: the recommended step
  /// Step during the lift and the rest that follows. false (default): the
  /// fill's step throughout. true ("--lift-step adaptive"): from the lift on,
  /// every `lift_step_check` steps the recommended step is recomputed from the
  /// state (Simulation::approachSpeedBound over the next check interval plus
  /// overlapEquivalentSpeed as the impact speed), so
  /// that slow lifts take fewer steps; the fill is the same as without it.
  /// Not with a fixed time_step.
  bool adaptive_lift_step = false;
  int lift_step_check = 100;       ///< [steps] between re-estimates of the adaptive lift step
  /// Fixed step from the lift on = this x the fill's step ("--lift-step-factor";
  /// 1 = the fill's step). A factor near 1 (0.99) perturbs the lift alone, to
  /// measure how far a pile moves for the same fill under a change too small
  /// to matter for the contacts; larger factors test a larger fixed lift step.
  /// Not with the adaptive lift step; F x the fill's step must stay below the
  /// stability limit of the fill's probe (about 4 x, checked before the fill).
  /// Sampling, the end of the lift and the rest check then go by simulated
  /// time from the lift on, so they fall at slightly other instants than with
  /// the fill's step (part of the perturbation).
  double lift_step_factor = 1.0;
  int threads = 0;
  /// Neighbour-list skin [m]; 0 = the solver's default (0.4 x smallest sphere radius).
  double skin = 0.0;
  double sample_interval = 0.01;   ///< [s] time series sampling
  ReposeAngleOptions angle;        ///< axis and floor are set by the test
  std::string output;              ///< HDF5 file: final state + time series; empty = none
  /// Restart file ("--checkpoint"), rewritten every `checkpoint_every` of
  /// simulated time (at a sample; atomically: a new file replaces the old
  /// only once written); empty = none. Not part of the run: results do not
  /// depend on it.
  std::string checkpoint;
  double checkpoint_every = 0.5;   ///< [s] simulated
  /// Continue from this restart file ("--resume"): it must have been written
  /// by the same build with the same run settings (reposeRunKey; the thread
  /// count may differ). The run then ends as the uninterrupted one would,
  /// bitwise; its wall time adds the time spent before the stop.
  std::string resume;
  /// Stop with a checkpoint (needs `checkpoint`) at the first sample at or
  /// after this simulated time [s], or once this much wall time [s] has
  /// passed in this process (a batch job's limit; 0 = none). The result is
  /// then `stopped`: no angle, no output files; continue with `resume`.
  std::optional<double> stop_at;
  double wall_limit = 0.0;
  bool quiet = false;
};

/// The clump resolution that shapes this run's seeds: cfg.clump when a
/// horse-tooth or prism seed can occur (by shape or a positive mix weight),
/// else the default (spheroids have no rows), so that two runs that differ
/// only in an ignored setting compare equal.
dem::ClumpResolution effectiveClump(const ReposeConfig& cfg);

/// The sphere diameter [m] of a "sphere" run (cfg.sphere_diameter or
/// kDefaultSphereDiameter); empty for every other shape.
std::optional<double> sphereDiameter(const ReposeConfig& cfg);

struct ReposeSeries {
  std::vector<double> time, kinetic, potential, mean_speed;  ///< s, J, J, m/s
  std::vector<int> inside, inserted;                         ///< seeds inside the tube, generated so far
};

struct ReposeResult {
  ReposeAngleResult angle;
  bool settled = false;
  /// Stopped by ReposeConfig::stop_at or wall_limit with a checkpoint written:
  /// the run is not finished (no angle); continue it with ReposeConfig::resume.
  bool stopped = false;
  /// Seeds still in the tube at the end (carried up by it, ReposeConfig::carried_limit);
  /// they are not part of the pile.
  int carried = 0;
  /// Non-empty when the fill could not finish (generation stalled): no pile, not settled.
  std::string fill_error;
  double settle_time = 0.0;   ///< [s] simulated time when the pile came to rest
  double lift_start = 0.0;    ///< [s]
  double fill_end = 0.0;      ///< [s] last seed generated
  long steps = 0;
  long rebuilds = 0;          ///< neighbour-list rebuilds
  double time_step = 0.0;     ///< [s] of the fill (and of the whole run without the adaptive lift step)
  /// Adaptive lift step: smallest and largest step taken from the lift on [s],
  /// the steps taken from the lift on, and the impact speed behind the smallest step [m/s].
  double lift_step_min = 0.0, lift_step_max = 0.0, lift_step_speed = 0.0;
  long lift_steps = 0;
  double wall_time = 0.0;     ///< [s]
  int seeds = 0;
  int spheres = 0;
  /// Smallest and largest sphere radius [m] of the final state (a "sphere"
  /// run: both half its diameter).
  double sphere_radius_min = 0.0, sphere_radius_max = 0.0;
  std::vector<std::string> shapes;  ///< per seed
  /// [m] per seed, from the axis at the end; NaN for a seed left in the lifted
  /// tube (carried up, not part of the pile: left out of the radial
  /// statistics). A run that never lifted gives the column's distances.
  std::vector<double> radial_distance;
  /// Seed-seed rolling friction actually used, per shape pair (after --mu-r and
  /// pair overrides), so that a run record says which sweep point it is.
  std::vector<std::tuple<std::string, std::string, double>> rolling_friction;
  ReposeSeries series;
  std::string angle_error;    ///< non-empty if the angle could not be measured (e.g. collapsed pile)
};

/// Seeds in the tube at one instant: `inside` have their centre inside the
/// bore (radius < inner radius) and above the tube's bottom edge; `carried`
/// of those rise with it (v_z > 0.1 x the tube's upward speed; a free seed in
/// the bore falls); `top` [m] is the highest sphere point of the seeds outside it.
struct TubeCount {
  int inside = 0;
  int carried = 0;
  double top = 0.0;
};
TubeCount countTubeSeeds(const dem::BodyArrays& bodies, const dem::SphereArrays& spheres, double tube_inner_radius,
                         double tube_bottom, const dem::Vec3& tube_velocity);

/// How long [s] the seeds left in the tube must rise with it before the lift ends without them.
inline constexpr double kCarriedWindow = 0.5;

/// The end of the lift, checked at each sample at time t [s]: the tube clear of
/// the pile and no seed left in it, or at most `carried_limit` left and all of
/// them carried (TubeCount::carried) at every sample for kCarriedWindow.
/// `held_since` carries the start of that stretch between calls (-1: none).
bool liftCanEnd(const TubeCount& c, bool tube_clear, int carried_limit, double t, double& held_since);

/// The material table a repose run uses: the parameter file (default
/// metering/params/paper.toml) with --mu-r (mix: every shape's own pair),
/// the pair overrides and the parameter file's `parameters` applied through
/// the registry (experiment/Parameters.hpp; two of them that set one entry
/// are refused, so the order does not matter), then the stiffness scale
/// (every material but plexiglass). Without any of them: the file as
/// loaded. InputError for a bad file, missing materials or pairs, a setting
/// that addresses nothing this run uses, or a bad override.
dem::MaterialTable reposeMaterials(const ReposeConfig& cfg);

/// The registry parameters `seeddem repose --set` takes: the pairs' and
/// materials' values, the seed scales, procedure.lift_speed.
std::span<const experiment::Target> reposeSettingTargets();

/// Adds "NAME=VALUE" (a --set) to cfg.parameters: parsed and range-checked
/// (InputError naming --set and what it takes); seeds.size_scale,
/// seeds.thickness_scale(S) and procedure.lift_speed also set cfg.seed_scale
/// and cfg.lift_speed. The parameter file's settings are checked against the
/// file by reposeMaterials (an unknown material, a pair the run does not
/// use, two settings of one entry).
void addReposeSetting(ReposeConfig& cfg, const std::string& text);

/// Seed-seed rolling friction per shape pair present in `mt`, as
/// (shape, shape, mu_r) in a fixed order (the record's `rolling_friction`).
std::vector<std::tuple<std::string, std::string, double>> rollingFrictionTable(const dem::MaterialTable& mt);

/// The `resume` file cannot be continued from: unreadable, not a checkpoint,
/// damaged, or written by another build or a run with other settings.
/// Thrown by runRepose before any step; every other error is a plain
/// InputError, so a caller may set the file aside and start the run again
/// on this one only.
class CheckpointError : public dem::InputError {
 public:
  using dem::InputError::InputError;
};

/// Runs one repose test. Throws dem::InputError for bad configuration.
ReposeResult runRepose(const ReposeConfig& cfg);

/// Radial distribution of the seeds in the final pile: counts per shape in
/// rings of width `bin` [m] around the tube axis.
struct RadialProfile {
  std::vector<double> edges;                      ///< ring edges [m], size rings + 1
  std::vector<std::string> shapes;                ///< shapes present
  std::vector<std::vector<int>> counts;           ///< [shape][ring]
  /// Fraction of seeds of shape s in ring k (0 for an empty ring).
  double fraction(size_t s, size_t k) const;
};
RadialProfile radialProfile(const ReposeResult& r, double bin = 0.005);

/// Flow-behaviour figures (paper Figs. 13-14) as SVG in `dir`: energies,
/// seeds inside the tube and mean speed versus time, and for more than one
/// shape the shape fractions versus distance from the axis. Returns the files.
std::vector<std::string> writeReposeFigures(const std::filesystem::path& dir, const ReposeConfig& cfg,
                                            const ReposeResult& r);

/// FNV-1a 64 of a file's bytes as 16 hex digits ("unreadable" when it
/// cannot be read): input files named by content, not by path.
std::string fileDigest(const std::filesystem::path& file);

/// Everything that decides a run's result, as canonical JSON text (keys
/// sorted; the parameter file and tube mesh by content): a calibration reuses
/// a run, and a checkpoint resumes one, only if this matches exactly. Not the
/// thread count (results do not depend on it) nor output options. The
/// sphere diameter ("sphere_diameter") is in it only for the "sphere" shape,
/// so that the keys of the other shapes are those of runs made before it;
/// likewise the parameter file's --set values ("parameters_set", by
/// canonical name) only when there are any.
std::string reposeRunKey(const ReposeConfig& cfg);

/// The settings that shape a pile but that a run record's other keys do not
/// carry, as canonical JSON text: the materials and pairs as loaded from the
/// parameter file with the --set values of pairs and materials applied
/// (digest of the values, without the seed-seed rolling friction, which the
/// record carries), the tube mesh by content, tube
/// radius, fill slab, rate and insertion speed, rest and settle criteria,
/// tube clearance, the sampling interval (rest and the lift start are
/// checked on it), a fixed time step, and the angle measurement. Left out:
/// what the record carries on its own (shape, mix, seeds, random seed, lift
/// speed, stiffness, clump, rolling friction) and what does not change a
/// settled pile (time limit, skin, threads, output). Two runs with the same
/// scenario and the same recorded keys ran the same test. InputError for a
/// parameter file that does not load.
std::string reposeScenario(const ReposeConfig& cfg);
/// FNV-1a 64 of reposeScenario(cfg), 16 hex digits (the record's scenario_digest).
std::string reposeScenarioDigest(const ReposeConfig& cfg);

/// Machine-readable summary (issue 4 keys: angle_deg, angle_sd_deg, angles_deg,
/// pile_height_mm, pile_radius_mm, settled, settle_time_s, seeds, steps, wall_time_s, ...;
/// the fill in `scenario`: fill_m, rate_per_s, insert_speed_m_s; a "sphere"
/// run adds sphere_diameter_m; a run with --set adds `parameters_set`,
/// {"NAME": value} of every setting).
/// The record's content as text (reposeRecord(cfg, r).dump(2)); a file is
/// written with writeReposeRecord (ReposeRecordFile.hpp), which adds the
/// experiment layer's keys.
std::string reposeJson(const ReposeConfig& cfg, const ReposeResult& r);
/// The record's content as JSON.
nlohmann::json reposeRecord(const ReposeConfig& cfg, const ReposeResult& r);

/// The record's `silhouettes`: pixel, largest radius and per view the top
/// rows of the main silhouette (ReposeAngleResult::profiles).
nlohmann::json silhouettesJson(const ReposeAngleResult& a);

/// "20:80" -> (0.2, 0.8): the angle's fit band in % of the pile height.
/// InputError naming --angle-band otherwise.
std::pair<double, double> parseAngleBand(const std::string& text);

/// The record's pile measured again with the band [band_low, band_high]
/// (fractions of the pile height) from its stored `silhouettes`, with the
/// record's other angle settings: exactly what measuring the original state
/// with that band gives. Empty, with the reason in `why`, for a record
/// without silhouettes (made before 2026-12-19 or without an angle) or a
/// band the pile cannot be fitted in.
std::optional<ReposeAngleResult> remeasureRecord(const nlohmann::json& record, double band_low, double band_high,
                                                 std::string& why);

}  // namespace seeddem::metering
