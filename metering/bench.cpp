// seeddem_bench: throughput of the solver on settled piles (not a test).
//   seeddem_bench [--quick] [--csv FILE] [--only CASE] [--steps N] [--threads LIST]
//                 [--state-cache DIR] [--export-liggghts FILE] [--reload]
// Cases (issue #2): (a) 10 000 monodisperse spheres of 5 mm diameter settling
// in a box, (b) 1 000 horse-tooth clumps (sizes sampled) settling, both at the
// paper's seed stiffness (G = 1.37e8 Pa, rho = 1197 kg/m^3, nu = 0.4) against
// plexiglass walls. Each case is filled on a lattice, settled, and then timed
// for 1 and 2 threads on the same settled state.
// --export-liggghts FILE writes each selected case's settled spheres (before
// the timed steps) as a LAMMPS/LIGGGHTS data file for `atom_style granular`
// (docs/benchmarks/liggghts/, issue 22).
#include "geometry/MeshGenerators.hpp"
#include "metering/scenario/Scenario.hpp"

#include <filesystem>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

using namespace seeddem;

namespace {

/// `walls`: "box" = floor + four planes at +-half_width, "tube:FILE" = floor + that mesh.
std::string pileScenario(const std::string& fill, double half_width, const std::string& walls = "box") {
  std::ostringstream s;
  s << R"([simulation]
duration = 1.0
gravity = [0.0, 0.0, -9.81]
[materials.seed]
density = 1197.0
shear_modulus = 1.37e8
poisson_ratio = 0.4
[materials.plexiglass]
density = 2700.0
shear_modulus = 2.5e10
poisson_ratio = 0.4
[[pairs]]
materials = ["seed", "seed"]
restitution = 0.37
static_friction = 0.2
rolling_friction = 0.0042
[[pairs]]
materials = ["seed", "plexiglass"]
restitution = 0.709
static_friction = 0.459
rolling_friction = 0.0931
)" << fill;
  const double h = half_width;
  if (walls.rfind("tube:", 0) == 0) {
    s << "[[walls]]\ntype = \"plane\"\nmaterial = \"plexiglass\"\npoint = [0.0, 0.0, 0.0]\nnormal = [0.0, 0.0, 1.0]\n";
    s << "[[walls]]\ntype = \"mesh\"\nmaterial = \"plexiglass\"\nfile = \"" << walls.substr(5) << "\"\n";
    return s.str();
  }
  auto wall = [&](const char* p, const char* n) {
    s << "[[walls]]\ntype = \"plane\"\nmaterial = \"plexiglass\"\npoint = " << p << "\nnormal = " << n << "\n";
  };
  std::ostringstream px, mx, py, my;
  px << "[" << h << ", 0.0, 0.0]";
  mx << "[" << -h << ", 0.0, 0.0]";
  py << "[0.0, " << h << ", 0.0]";
  my << "[0.0, " << -h << ", 0.0]";
  wall("[0.0, 0.0, 0.0]", "[0.0, 0.0, 1.0]");
  wall(mx.str().c_str(), "[1.0, 0.0, 0.0]");
  wall(px.str().c_str(), "[-1.0, 0.0, 0.0]");
  wall(my.str().c_str(), "[0.0, 1.0, 0.0]");
  wall(py.str().c_str(), "[0.0, -1.0, 0.0]");
  return s.str();
}

struct Timing {
  double steps_per_s, sphere_steps_per_s, contacts_per_s, contacts_per_step;
  double cpu_s;  ///< CPU time of the process over the timed steps [s] (all threads, spin waits included)
};

/// CPU time of this process [s]: unlike the wall time it does not grow when
/// other programs share the cores, so 1-thread rates stay comparable on a
/// busy machine (the benchmark's "cpu" columns).
double processCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

Timing timeSteps(dem::Simulation& sim, long steps) {
  long contacts = 0;
  const double c0 = processCpuSeconds();
  const auto t0 = std::chrono::steady_clock::now();
  for (long k = 0; k < steps; ++k) {
    sim.step();
    contacts += static_cast<long>(sim.activeContactCount());
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double cpu = processCpuSeconds() - c0;
  return {static_cast<double>(steps) / wall, static_cast<double>(steps * static_cast<long>(sim.spheres().size())) / wall,
          static_cast<double>(contacts) / wall, static_cast<double>(contacts) / static_cast<double>(steps), cpu};
}

/// Writes the spheres of `sim` as a LAMMPS data file that LIGGGHTS reads
/// with `atom_style granular` (SI units): atom type 1 for every sphere (type 2
/// is left for the walls' material), "Atoms" rows `id type diameter density x
/// y z`, and "Velocities" rows `id vx vy vz wx wy wz`. The box is the spheres'
/// bounding box grown by `margin` [m] on each side, the floor at z = 0 kept
/// inside. Only single-sphere bodies (a clump has no granular-atom form);
/// contact history is not exported (LIGGGHTS starts its springs from zero).
/// Returns false (and says why on stderr) if the case has clumps.
bool exportLiggghts(const dem::Simulation& sim, const std::string& case_name, const std::string& file,
                    double margin) {
  const dem::BodyArrays& b = sim.bodies();
  const dem::SphereArrays& sp = sim.spheres();
  for (size_t i = 0; i < b.size(); ++i)
    if (b.sphere_count[i] != 1) {
      std::fprintf(stderr, "--export-liggghts: %s has clumps (body %zu has %d spheres); not exported\n",
                   case_name.c_str(), i, b.sphere_count[i]);
      return false;
    }
  dem::Vec3 lo = dem::Vec3::Constant(1e300), hi = dem::Vec3::Constant(-1e300);
  for (size_t k = 0; k < sp.size(); ++k) {
    lo = lo.cwiseMin(sp.x[k] - dem::Vec3::Constant(sp.radius[k]));
    hi = hi.cwiseMax(sp.x[k] + dem::Vec3::Constant(sp.radius[k]));
  }
  lo -= dem::Vec3::Constant(margin);
  hi += dem::Vec3::Constant(margin);
  lo.z() = std::min(lo.z(), -margin);
  std::ofstream o(file);
  if (!o) {
    std::fprintf(stderr, "--export-liggghts: cannot write %s\n", file.c_str());
    return false;
  }
  o.precision(17);
  o << "LIGGGHTS data file: seeddem_bench case " << case_name << ", t = " << sim.time() << " s, step "
    << sim.stepCount() << ", dt " << sim.timeStep() << " s, KE " << sim.kineticEnergy() << " J (SI units)\n\n"
    << sp.size() << " atoms\n2 atom types\n\n"
    << lo.x() << " " << hi.x() << " xlo xhi\n"
    << lo.y() << " " << hi.y() << " ylo yhi\n"
    << lo.z() << " " << hi.z() << " zlo zhi\n\nAtoms\n\n";
  for (size_t k = 0; k < sp.size(); ++k) {
    const auto bi = static_cast<size_t>(sp.body[k]);
    const double r = sp.radius[k];
    const double density = b.mass[bi] / (4.0 / 3.0 * M_PI * r * r * r);
    o << k + 1 << " 1 " << 2.0 * r << " " << density << " " << sp.x[k].x() << " " << sp.x[k].y() << " "
      << sp.x[k].z() << "\n";
  }
  o << "\nVelocities\n\n";
  for (size_t k = 0; k < sp.size(); ++k) {
    const auto bi = static_cast<size_t>(sp.body[k]);
    o << k + 1 << " " << b.v[bi].x() << " " << b.v[bi].y() << " " << b.v[bi].z() << " " << b.omega[bi].x() << " "
      << b.omega[bi].y() << " " << b.omega[bi].z() << "\n";
  }
  return static_cast<bool>(o);
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false;
  std::string csv, only, cache_dir, export_liggghts;
  long steps = 0;  // 0: 2 000 (200 with --quick)
  std::vector<int> thread_counts{1, 2};
  bool reload = false;  // --reload: a fresh Simulation (saveState / loadState) before each timed run
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--quick")) quick = true;
    else if (!std::strcmp(argv[i], "--reload")) reload = true;
    else if (!std::strcmp(argv[i], "--csv") && i + 1 < argc) csv = argv[++i];
    else if (!std::strcmp(argv[i], "--only") && i + 1 < argc) only = argv[++i];
    else if (!std::strcmp(argv[i], "--state-cache") && i + 1 < argc) cache_dir = argv[++i];
    else if (!std::strcmp(argv[i], "--steps") && i + 1 < argc) steps = std::atol(argv[++i]);
    else if (!std::strcmp(argv[i], "--export-liggghts") && i + 1 < argc) export_liggghts = argv[++i];
    else if (!std::strcmp(argv[i], "--threads") && i + 1 < argc) {
      thread_counts.clear();
      std::stringstream list(argv[++i]);
      for (std::string t; std::getline(list, t, ',');) thread_counts.push_back(std::atoi(t.c_str()));
    } else {
      std::fprintf(stderr,
                   "usage: seeddem_bench [--quick] [--csv FILE] [--only CASE] [--steps N] [--threads 1,2]\n"
                   "                     [--state-cache DIR] [--export-liggghts FILE] [--reload]\n"
                   "  --state-cache DIR  keep each settled state in DIR/CASE.state and start from it next\n"
                   "                     time (a restart file of this build; settled anew if it does not load)\n"
                   "  --export-liggghts FILE  write the settled spheres of the case (single-sphere bodies\n"
                   "                     only; use with --only) as a LIGGGHTS data file, atom_style granular\n"
                   "  --reload           before each timed run, move the state into a freshly built simulation\n"
                   "                     (saveState / loadState: the same trajectory; tells a slowdown of the\n"
                   "                     process memory from one of the state)\n");
      return 2;
    }
  }
  if (steps <= 0) steps = quick ? 200 : 2000;
  struct Case {
    const char* name;
    std::string toml;
    double settle;  // [s] simulated before timing
  };
  const double hw_sph = 0.05, hw_ht = 0.06;
  // Mesh-contact cost (issue #3): 10 000 spheres of 4 mm in a 50 mm tube mesh
  // (800 mm tall, 96 facets around) against the same spheres in a square box of
  // analytic planes with the same cross-section (side sqrt(pi) 25 mm).
  const auto tube_dir = std::filesystem::temp_directory_path() / "seeddem_bench_tube";
  geometry::ReposeMeshParams tube;
  tube.height = 0.8;
  geometry::writeReposeMeshes(tube_dir, tube);
  const std::string tube_fill = R"([[fill]]
shape = "sphere"
radius = 0.002
count = 10000
material = "seed"
box_min = [-0.017, -0.017, 0.002]
box_max = [0.017, 0.017, 0.75]
spacing = 0.00408
velocity_spread = 0.2
)";
  const Case cases[] = {
      {"spheres_10k_d5mm",
       pileScenario(R"([[fill]]
shape = "sphere"
radius = 0.0025
count = 10000
material = "seed"
box_min = [-0.05, -0.05, 0.0]
box_max = [0.05, 0.05, 0.16]
spacing = 0.0052
velocity_spread = 0.3
)",
                    hw_sph),
       quick ? 0.02 : 0.15},
      {"horse_tooth_1k",
       pileScenario(R"([[fill]]
shape = "horse-tooth"
sizes = "sampled"
count = 1000
material = "seed"
box_min = [-0.06, -0.06, 0.0]
box_max = [0.06, 0.06, 0.37]
)",
                    hw_ht),
       quick ? 0.05 : 0.4},
      {"tube_mesh_10k_d4mm", pileScenario(tube_fill, 0.0, "tube:" + (tube_dir / "cylinder.stl").string()),
       quick ? 0.02 : 0.35},
      {"square_planes_10k_d4mm", pileScenario(tube_fill, 0.5 * std::sqrt(M_PI) * 0.025), quick ? 0.02 : 0.35},
  };
  std::ofstream out;
  if (!csv.empty()) {
    out.open(csv);
    out << "case,bodies,spheres,threads,time_step_s,contacts_per_step,steps_per_s,sphere_steps_per_s,contacts_per_s\n";
  }
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // progress visible when redirected
  std::printf("hardware threads: %u\n", std::thread::hardware_concurrency());
  for (const Case& c : cases) {
    if (!only.empty() && only != c.name) continue;
    const metering::Scenario s = metering::parseScenario(c.toml, c.name);
    dem::Simulation sim = metering::buildSimulation(s);
    sim.setThreads(2);
    const long settle_steps = static_cast<long>(c.settle / sim.timeStep());
    const auto cache = cache_dir.empty() ? std::filesystem::path()
                                         : std::filesystem::path(cache_dir) / (std::string(c.name) + (quick ? "-quick" : "") + ".state");
    bool loaded = false;
    if (!cache.empty() && std::filesystem::exists(cache)) {
      try {
        std::ifstream in(cache, std::ios::binary);
        sim.loadState(in);
        loaded = sim.stepCount() == settle_steps;
      } catch (const std::exception& e) {
        std::printf("%s: %s does not load (%s); settling anew\n", c.name, cache.c_str(), e.what());
      }
      if (!loaded) sim = metering::buildSimulation(s), sim.setThreads(2);
    }
    const auto t0 = std::chrono::steady_clock::now();
    if (!loaded) sim.run(settle_steps);
    const double settle_wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!cache.empty() && !loaded) {
      std::filesystem::create_directories(cache.parent_path());
      std::ofstream o(cache, std::ios::binary);
      sim.saveState(o);
    }
    std::printf("%s: %zu bodies, %zu spheres, dt %.3g s; settled %.3g s (%ld steps) %s %.1f s wall, KE %.3e J\n",
                c.name, sim.bodies().size(), sim.spheres().size(), sim.timeStep(), c.settle, settle_steps,
                loaded ? "(from the state cache) in" : "in", settle_wall, sim.kineticEnergy());
    if (!export_liggghts.empty()) {
      if (!exportLiggghts(sim, c.name, export_liggghts, 0.001)) return 1;
      std::printf("  exported %zu spheres to %s (LIGGGHTS data file, atom_style granular)\n", sim.spheres().size(),
                  export_liggghts.c_str());
    }
    for (int threads : thread_counts) {
      if (reload) {
        // The same state in a freshly built Simulation (bitwise the same run,
        // Determinism.ARunSavedAndRestoredContinuesBitwise): separates a
        // slowdown of the process's memory from one of the state itself.
        std::stringstream st;
        sim.saveState(st);
        sim = metering::buildSimulation(s);
        sim.loadState(st);
      }
      sim.setThreads(threads);
      const long rebuilds0 = sim.neighborRebuilds();
      const Timing t = timeSteps(sim, steps);
      std::printf("  (%ld neighbour-list rebuilds in the timed steps)\n", sim.neighborRebuilds() - rebuilds0);
      std::printf("  %d thread(s): %8.0f steps/s  %.3e sphere-steps/s  %.3e contacts/s  (%.0f contacts/step)\n", threads,
                  t.steps_per_s, t.sphere_steps_per_s, t.contacts_per_s, t.contacts_per_step);
      // CPU time: with 1 thread the rate a busy machine does not distort.
      std::printf("  %d thread(s): cpu %.3f s, %8.0f steps per cpu-second, %.1f ns cpu per active contact; "
                  "state after: KE %.17g J\n",
                  threads, t.cpu_s, static_cast<double>(steps) / t.cpu_s,
                  1e9 * t.cpu_s / (t.contacts_per_step * static_cast<double>(steps)), sim.kineticEnergy());
      if (out)
        out << c.name << "," << sim.bodies().size() << "," << sim.spheres().size() << "," << threads << ","
            << sim.timeStep() << "," << t.contacts_per_step << "," << t.steps_per_s << "," << t.sphere_steps_per_s << ","
            << t.contacts_per_s << "\n";
    }
  }
  return 0;
}
