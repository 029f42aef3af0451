#include "metering/scenario/Scenario.hpp"

#include "dem/Inserter.hpp"
#include "dem/NeighborList.hpp"
#include "dem/PlaneWall.hpp"
#include "dem/Random.hpp"
#include "dem/SeedShapes.hpp"
#include "metering/scenario/WallFactory.hpp"
#include "metering/io/TomlReader.hpp"

#include <toml++/toml.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <numbers>
#include <set>
#include <sstream>

namespace seeddem::metering {
namespace {

using dem::InputError;
using dem::Vec3;

using io::TomlReader;
using Reader = io::TomlReader;
using io::arrayOfTables;
using io::nonnegative;
using io::parseToml;
using io::positive;
using io::tableAt;

dem::Motion parseMotion(const Reader& r, const toml::table& t, const std::string& path) {
  r.checkKeys(t, path,
              {"velocity", "start", "stop", "axis_point", "axis", "angular_speed", "rpm", "rotation_start",
               "rotation_stop"});
  dem::Motion m;
  m.velocity = r.vec3(t, path, "velocity", Vec3::Zero());
  m.translation_start = r.number(t, path, "start", 0.0, nonnegative, "a time >= 0 [s]");
  m.translation_stop = r.number(t, path, "stop", std::numeric_limits<double>::max(),
                                [&](double v) { return v >= m.translation_start; }, "a time >= start [s]");
  m.axis_point = r.vec3(t, path, "axis_point", Vec3::Zero());
  m.axis = r.vec3(t, path, "axis", Vec3::UnitZ());
  if (m.axis.norm() == 0.0) r.fail(t.get("axis"), path + ".axis", "expected a non-zero axis");
  if (t.get("rpm") && t.get("angular_speed"))
    r.fail(t.get("rpm"), path + ".rpm", "give either rpm or angular_speed, not both");
  m.angular_speed = r.number(t, path, "angular_speed", 0.0, [](double) { return true; }, "a speed [rad/s]");
  if (t.get("rpm"))
    m.angular_speed = r.number(t, path, "rpm", 0.0, [](double) { return true; }, "a speed [rpm]") * 2.0 *
                      std::numbers::pi / 60.0;
  m.rotation_start = r.number(t, path, "rotation_start", 0.0, nonnegative, "a time >= 0 [s]");
  m.rotation_stop = r.number(t, path, "rotation_stop", std::numeric_limits<double>::max(),
                             [&](double v) { return v >= m.rotation_start; }, "a time >= rotation_start [s]");
  return m;
}

/// Builds (or reuses) the template for a named seed shape / sphere / sphere list.
struct TemplateCache {
  std::map<std::string, int> by_key;
};

int addTemplate(Scenario& s, TemplateCache& cache, const std::string& key, const std::function<dem::ClumpTemplate()>& make) {
  if (!key.empty()) {
    auto it = cache.by_key.find(key);
    if (it != cache.by_key.end()) return it->second;
  }
  s.templates.push_back(make());
  const int id = static_cast<int>(s.templates.size()) - 1;
  if (!key.empty()) cache.by_key[key] = id;
  return id;
}

/// Reads `shape` of a body / fill entry and returns a template id.
/// sizes = "table1" (default) uses Table 1 means; "sampled" draws per body.
int shapeTemplate(const Reader& r, const toml::table& t, const std::string& path, Scenario& s, TemplateCache& cache,
                  dem::Rng& rng, const std::string& shape_name) {
  if (shape_name == "sphere") {
    const double radius = r.number(t, path, "radius", std::nullopt, positive, "a radius > 0 [m]");
    std::ostringstream key;
    key.precision(17);
    key << "sphere:" << radius;
    return addTemplate(s, cache, key.str(), [&] {
      return dem::ClumpTemplate::fromSpheres("sphere", {dem::SphereSpec{Vec3::Zero(), radius}});
    });
  }
  const auto shape = dem::parseSeedShape(shape_name);
  if (!shape)
    r.fail(t.get("shape"), path + ".shape",
           "unknown shape '" + shape_name + "' (expected sphere, horse-tooth, prism, spherical, or a list of [x, y, z, r] spheres)");
  const std::string sizes = r.string(t, path, "sizes", std::string("table1"));
  // Clump resolution (docs/seeds.md); the spheroid has no rows and ignores it.
  dem::ClumpResolution clump;
  clump.row_spacing =
      r.number(t, path, "clump_spacing", clump.row_spacing,
               [](double v) { return v >= dem::kMinRowSpacing && v <= dem::kMaxRowSpacing; },
               "a centre spacing / sphere diameter in [0.1, 1]");
  clump.extra_rows = static_cast<int>(r.number(
      t, path, "clump_extra_rows", clump.extra_rows,
      [](double v) { return v >= 0 && v <= dem::kMaxExtraRows && v == std::floor(v); }, "a whole number in [0, 8]"));
  if (sizes == "table1") {
    std::ostringstream key;
    key.precision(17);
    key << "seed:" << shape_name << ":" << clump.row_spacing << ":" << clump.extra_rows;
    return addTemplate(s, cache, key.str(), [&] {
      return dem::buildSeed(*shape, dem::tableOneSizes(*shape), std::string(dem::toString(*shape)), clump);
    });
  }
  if (sizes == "sampled") {
    const auto sz = dem::sampleSizes(*shape, rng);
    return addTemplate(s, cache, "",
                       [&] { return dem::buildSeed(*shape, sz, std::string(dem::toString(*shape)), clump); });
  }
  r.fail(t.get("sizes"), path + ".sizes", "expected \"table1\" or \"sampled\", got \"" + sizes + "\"");
}

int bodyTemplate(const Reader& r, const toml::table& t, const std::string& path, Scenario& s, TemplateCache& cache,
                 dem::Rng& rng) {
  const toml::node* sh = t.get("shape");
  if (!sh) r.fail(&t, path + ".shape", "missing key; expected \"sphere\", a seed shape name or a list of spheres");
  if (const toml::array* a = sh->as_array()) {
    std::vector<dem::SphereSpec> spheres;
    for (size_t k = 0; k < a->size(); ++k) {
      auto v = r.numbers(*a->get(k), path + ".shape[" + std::to_string(k) + "]", 4);
      if (!(v[3] > 0.0)) r.fail(sh, path + ".shape[" + std::to_string(k) + "]", "sphere radius must be > 0");
      spheres.push_back({Vec3(v[0], v[1], v[2]), v[3]});
    }
    if (spheres.empty()) r.fail(sh, path + ".shape", "expected at least one [x, y, z, r] sphere");
    return addTemplate(s, cache, "", [&] { return dem::ClumpTemplate::fromSpheres("custom", spheres); });
  }
  return shapeTemplate(r, t, path, s, cache, rng, r.string(t, path, "shape", std::nullopt));
}

dem::Quat readOrientation(const Reader& r, const toml::table& t, const std::string& path) {
  const toml::node* n = t.get("orientation");
  if (!n) return dem::Quat::Identity();
  auto v = r.numbers(*n, path + ".orientation", 4);
  dem::Quat q(v[0], v[1], v[2], v[3]);
  if (q.norm() < 1e-12) r.fail(n, path + ".orientation", "expected a non-zero quaternion [w, x, y, z]");
  return q.normalized();
}

void parseFill(const Reader& r, const toml::table& t, const std::string& path, Scenario& s, TemplateCache& cache,
               dem::Rng& rng) {
  r.checkKeys(t, path, {"shape", "ratio", "count", "material", "box_min", "box_max", "sizes", "radius", "velocity",
                        "velocity_spread", "random_orientation", "spacing", "clump_spacing", "clump_extra_rows"});
  const int material = r.material(t, path, s.materials);
  const auto count = static_cast<long>(r.number(t, path, "count", std::nullopt,
                                                [](double v) { return v >= 1 && v == std::floor(v) && v < 1e8; },
                                                "a whole number of bodies >= 1"));
  const Vec3 lo = r.vec3(t, path, "box_min", std::nullopt);
  const Vec3 hi = r.vec3(t, path, "box_max", std::nullopt);
  if ((hi - lo).minCoeff() <= 0.0) r.fail(t.get("box_max"), path + ".box_max", "expected box_max > box_min in x, y and z");
  const Vec3 vel = r.vec3(t, path, "velocity", Vec3::Zero());
  // Random horizontal velocity, uniform in [-spread, spread] per component:
  // breaks the lattice symmetry (equal spheres would otherwise stack in columns).
  const double spread = r.number(t, path, "velocity_spread", 0.0, nonnegative, "a speed >= 0 [m/s]");
  const bool random_q = r.boolean(t, path, "random_orientation", true);
  // Shapes: a name, or a list of names with a ratio (e.g. the paper's 43:12:10 mix).
  std::vector<std::string> shapes;
  std::vector<double> ratio;
  const toml::node* sh = t.get("shape");
  if (!sh) r.fail(&t, path + ".shape", "missing key; expected a shape name or a list of names");
  if (const toml::array* a = sh->as_array()) {
    for (const auto& e : *a) {
      if (!e.as_string()) r.fail(sh, path + ".shape", "expected a list of shape names");
      shapes.push_back(e.as_string()->get());
    }
    if (shapes.empty()) r.fail(sh, path + ".shape", "expected at least one shape name");
    if (const toml::node* rn = t.get("ratio")) ratio = r.numbers(*rn, path + ".ratio", shapes.size());
    else ratio.assign(shapes.size(), 1.0);
    for (double v : ratio)
      if (!(v >= 0.0)) r.fail(t.get("ratio"), path + ".ratio", "expected non-negative weights");
  } else {
    shapes.push_back(r.string(t, path, "shape", std::nullopt));
    ratio = {1.0};
  }
  double total = 0.0;
  for (double v : ratio) total += v;
  if (!(total > 0.0)) r.fail(t.get("ratio"), path + ".ratio", "expected at least one positive weight");
  // Exact counts per shape by largest remainder, then a deterministic shuffle.
  const std::vector<long> per = apportion(count, ratio);
  std::vector<size_t> order;
  for (size_t k = 0; k < shapes.size(); ++k) order.insert(order.end(), static_cast<size_t>(per[k]), k);
  for (size_t k = order.size(); k > 1; --k) std::swap(order[k - 1], order[static_cast<size_t>(rng.next() % k)]);

  std::vector<int> tids;
  double rb = 0.0;
  for (size_t k : order) {
    tids.push_back(shapeTemplate(r, t, path, s, cache, rng, shapes[k]));
    rb = std::max(rb, s.templates[static_cast<size_t>(tids.back())].bounding_radius);
  }
  // Non-overlapping placement on a cubic lattice of spacing 2 x the largest bounding radius (+2 %).
  const double a = r.number(t, path, "spacing", 2.02 * rb, [&](double v) { return v >= 2.0 * rb; },
                            "a lattice spacing >= 2 x the largest bounding radius [m]");
  // Lattice cells per axis, capped so the conversion to long stays defined.
  auto cells = [&](double extent) { return static_cast<long>(std::min(1e9, std::floor(extent / a))); };
  const long nx = cells(hi.x() - lo.x()), ny = cells(hi.y() - lo.y()), nz = cells(hi.z() - lo.z());
  // In double: a huge box with a small spacing must not overflow the product.
  const double capacity = static_cast<double>(std::max(0L, nx)) * static_cast<double>(std::max(0L, ny)) *
                          static_cast<double>(std::max(0L, nz));
  if (capacity < static_cast<double>(count)) {
    std::ostringstream m;
    m << "box holds only " << capacity << " bodies on a lattice of spacing " << a * 1e3 << " mm (" << nx << " x " << ny
      << " x " << nz << "), " << count << " requested; enlarge the box";
    r.fail(&t, path + ".box_max", m.str());
  }
  const Vec3 origin = lo + Vec3::Constant(0.5 * a);
  for (long k = 0; k < count; ++k) {
    const long ix = k % nx, iy = (k / nx) % ny, iz = k / (nx * ny);
    BodySpec b;
    b.template_id = tids[static_cast<size_t>(k)];
    b.material = material;
    b.position = origin + a * Vec3(static_cast<double>(ix), static_cast<double>(iy), static_cast<double>(iz));
    b.orientation = random_q ? dem::randomRotation(rng) : dem::Quat::Identity();
    b.velocity = vel;
    if (spread > 0.0) b.velocity += Vec3(spread * (2.0 * rng.uniform() - 1.0), spread * (2.0 * rng.uniform() - 1.0), 0.0);
    s.bodies.push_back(b);
  }
}

void parseMaterialsAndPairs(const Reader& r, const toml::table& root, dem::MaterialTable& materials) {
  // [materials.NAME]
  const toml::node* matn = root.get("materials");
  if (!matn) r.fail(&root, "materials", "missing table [materials.NAME]");
  for (const auto& [k, v] : tableAt(r, *matn, "materials")) {
    const std::string path = "materials." + std::string(k.str());
    const toml::table& m = tableAt(r, v, path);
    r.checkKeys(m, path, {"density", "shear_modulus", "young_modulus", "poisson_ratio"});
    dem::Material mat;
    mat.name = std::string(k.str());
    mat.density = r.number(m, path, "density", std::nullopt, positive, "a density > 0 [kg/m^3]");
    mat.poisson_ratio = r.number(m, path, "poisson_ratio", std::nullopt,
                                 [](double p) { return p > -1.0 && p < 0.5; }, "a Poisson ratio in (-1, 0.5)");
    const bool hasG = m.get("shear_modulus") != nullptr, hasE = m.get("young_modulus") != nullptr;
    if (hasG == hasE) r.fail(&m, path, "give exactly one of shear_modulus or young_modulus [Pa]");
    if (hasG) {
      mat.shear_modulus = r.number(m, path, "shear_modulus", std::nullopt, positive, "a modulus > 0 [Pa]");
    } else {
      const double E = r.number(m, path, "young_modulus", std::nullopt, positive, "a modulus > 0 [Pa]");
      mat.shear_modulus = E / (2.0 * (1.0 + mat.poisson_ratio));  // G = E / (2 (1 + nu))
    }
    materials.addMaterial(mat);
  }
  if (materials.size() == 0) r.fail(matn, "materials", "define at least one material");

  // [[pairs]]
  if (const toml::array* pairs = arrayOfTables(r, root, "pairs")) {
    std::set<std::pair<int, int>> seen;
    for (size_t k = 0; k < pairs->size(); ++k) {
      const std::string path = "pairs[" + std::to_string(k) + "]";
      const toml::table& p = *pairs->get(k)->as_table();
      r.checkKeys(p, path, {"materials", "restitution", "static_friction", "rolling_friction", "rolling_model",
                            "rolling_damping", "cohesion_energy_density"});
      const toml::node* mn = p.get("materials");
      const toml::array* ma = mn ? mn->as_array() : nullptr;
      if (!ma || ma->size() != 2 || !ma->get(0)->as_string() || !ma->get(1)->as_string())
        r.fail(mn ? mn : &p, path + ".materials", "expected [\"material_a\", \"material_b\"]");
      int ids[2];
      for (int q = 0; q < 2; ++q) {
        const std::string nm = ma->get(static_cast<size_t>(q))->as_string()->get();
        auto id = materials.find(nm);
        if (!id) r.fail(mn, path + ".materials", "unknown material '" + nm + "' (not in [materials])");
        ids[q] = *id;
      }
      if (!seen.insert({std::min(ids[0], ids[1]), std::max(ids[0], ids[1])}).second)
        r.fail(mn, path + ".materials", "this pair is defined twice");
      dem::PairParameters pp;
      pp.restitution = r.number(p, path, "restitution", std::nullopt, [](double e) { return e > 0.0 && e <= 1.0; },
                                "a restitution coefficient in (0, 1]");
      pp.static_friction = r.number(p, path, "static_friction", std::nullopt, nonnegative, "a friction coefficient >= 0");
      pp.rolling_friction = r.number(p, path, "rolling_friction", 0.0, nonnegative, "a rolling friction coefficient >= 0");
      pp.rolling_damping = r.number(p, path, "rolling_damping", 0.3, nonnegative, "a damping ratio >= 0 (epsd only)");
      pp.cohesion_energy_density = r.number(p, path, "cohesion_energy_density", 0.0, nonnegative,
                                            "a cohesion energy density >= 0 [J/m^3]");
      const std::string model = r.string(p, path, "rolling_model", std::string("standard"));
      auto rm = dem::parseRollingModel(model);
      if (!rm) r.fail(p.get("rolling_model"), path + ".rolling_model",
                      "unknown rolling model '" + model + "' (expected " + dem::rollingModelNames() + ")");
      pp.rolling_model = *rm;
      materials.setPair(ids[0], ids[1], pp);
    }
  }

}

/// Parses TOML text, turning syntax errors into "file:line:column: ..." InputErrors.
}  // namespace

std::vector<long> apportion(long count, std::span<const double> weights) {
  double total = 0.0;
  for (double w : weights) total += w;
  std::vector<long> per(weights.size(), 0);
  if (weights.empty() || !(total > 0.0)) return per;
  long assigned = 0;
  std::vector<std::pair<double, size_t>> rem;
  for (size_t k = 0; k < weights.size(); ++k) {
    const double exact = static_cast<double>(count) * weights[k] / total;
    per[k] = static_cast<long>(std::floor(exact));
    assigned += per[k];
    rem.push_back({exact - static_cast<double>(per[k]), k});
  }
  std::stable_sort(rem.begin(), rem.end(), [](auto a, auto b) { return a.first > b.first; });
  for (size_t k = 0; assigned < count; ++k, ++assigned) ++per[rem[k % rem.size()].second];
  return per;
}

Scenario parseScenario(const std::string& text, const std::string& name, const std::filesystem::path& base_dir) {
  Reader r(name);
  const toml::table root = parseToml(text, name);
  r.checkKeys(root, "", {"simulation", "materials", "pairs", "bodies", "fill", "walls"});
  Scenario s;
  s.source = name;

  // [simulation]
  const toml::node* simn = root.get("simulation");
  if (!simn) r.fail(&root, "simulation", "missing table [simulation] (needs at least duration)");
  const toml::table& sim = tableAt(r, *simn, "simulation");
  r.checkKeys(sim, "simulation",
              {"duration", "time_step", "gravity", "output", "output_interval", "output_contacts", "threads", "skin",
               "seed", "max_impact_speed", "progress_interval", "max_initial_overlap"});
  s.duration = r.number(sim, "simulation", "duration", std::nullopt, positive, "a duration > 0 [s]");
  s.max_initial_overlap =
      r.number(sim, "simulation", "max_initial_overlap", 0.0, [](double v) { return v >= 0.0 && v <= 0.1; },
               "a fraction of the smaller sphere radius in [0, 0.1]");
  if (sim.get("time_step"))
    s.time_step = r.number(sim, "simulation", "time_step", std::nullopt, positive, "a time step > 0 [s]");
  s.config.gravity = r.vec3(sim, "simulation", "gravity", Vec3(0.0, 0.0, -9.81));
  s.output = r.string(sim, "simulation", "output", std::string());
  s.output_interval = r.number(sim, "simulation", "output_interval", 0.0, nonnegative, "an interval >= 0 [s]");
  s.output_contacts = r.boolean(sim, "simulation", "output_contacts", true);
  s.config.threads = static_cast<int>(r.number(sim, "simulation", "threads", 0.0,
                                               [](double v) { return v >= 0 && v == std::floor(v) && v <= 1024; },
                                               "a whole number of threads >= 0 (0 = all cores)"));
  s.config.skin = r.number(sim, "simulation", "skin", 0.0, nonnegative, "a Verlet skin >= 0 [m] (0 = automatic)");
  s.seed = static_cast<std::uint64_t>(r.number(sim, "simulation", "seed", 1.0,
                                               [](double v) { return v >= 0 && v == std::floor(v) && v < 9.0e15; },
                                               "a whole number >= 0"));
  s.max_impact_speed = r.number(sim, "simulation", "max_impact_speed", 0.0, nonnegative,
                                "a speed >= 0 [m/s] (0 = estimate)");
  s.progress_interval = r.number(sim, "simulation", "progress_interval", 5.0, nonnegative, "seconds of wall time >= 0");

  parseMaterialsAndPairs(r, root, s.materials);

  dem::Rng rng(s.seed);
  TemplateCache cache;
  // [[bodies]]
  if (const toml::array* bodies = arrayOfTables(r, root, "bodies")) {
    for (size_t k = 0; k < bodies->size(); ++k) {
      const std::string path = "bodies[" + std::to_string(k) + "]";
      const toml::table& t = *bodies->get(k)->as_table();
      r.checkKeys(t, path, {"shape", "radius", "sizes", "material", "position", "velocity", "angular_velocity",
                            "orientation", "fixed", "clump_spacing", "clump_extra_rows"});
      BodySpec b;
      b.material = r.material(t, path, s.materials);
      b.template_id = bodyTemplate(r, t, path, s, cache, rng);
      b.position = r.vec3(t, path, "position", std::nullopt);
      b.velocity = r.vec3(t, path, "velocity", Vec3::Zero());
      b.angular_velocity = r.vec3(t, path, "angular_velocity", Vec3::Zero());
      b.orientation = readOrientation(r, t, path);
      b.fixed = r.boolean(t, path, "fixed", false);
      s.bodies.push_back(b);
    }
  }
  // [[fill]]
  if (const toml::array* fills = arrayOfTables(r, root, "fill"))
    for (size_t k = 0; k < fills->size(); ++k)
      parseFill(r, *fills->get(k)->as_table(), "fill[" + std::to_string(k) + "]", s, cache, rng);

  // [[walls]]
  if (const toml::array* walls = arrayOfTables(r, root, "walls")) {
    for (size_t k = 0; k < walls->size(); ++k) {
      const std::string path = "walls[" + std::to_string(k) + "]";
      const toml::table& t = *walls->get(k)->as_table();
      WallSpec w;
      w.where = r.where(t);
      const std::string type = r.string(t, path, "type", std::nullopt);
      if (type == "plane") {
        r.checkKeys(t, path, {"type", "point", "normal", "material", "motion"});
        w.type = WallSpec::Type::Plane;
        w.point = r.vec3(t, path, "point", std::nullopt);
        w.normal = r.vec3(t, path, "normal", std::nullopt);
        if (w.normal.norm() == 0.0) r.fail(t.get("normal"), path + ".normal", "expected a non-zero normal");
      } else if (type == "mesh") {
        r.checkKeys(t, path, {"type", "file", "scale", "material", "translation", "rotation_deg", "motion"});
        w.type = WallSpec::Type::Mesh;
        w.file = r.string(t, path, "file", std::nullopt);
        if (w.file.is_relative()) w.file = base_dir / w.file;
        w.scale = r.number(t, path, "scale", 1e-3, positive, "a scale > 0 (file units -> m; 1e-3 for mm)");
        w.translation = r.vec3(t, path, "translation", Vec3::Zero());
        w.rotation_deg = r.vec3(t, path, "rotation_deg", Vec3::Zero());
      } else {
        r.fail(t.get("type"), path + ".type", "unknown wall type '" + type + "' (expected plane or mesh)");
      }
      w.material = r.material(t, path, s.materials);
      if (const toml::node* mn = t.get("motion")) w.motion = parseMotion(r, tableAt(r, *mn, path + ".motion"), path + ".motion");
      s.walls.push_back(w);
    }
  }
  if (s.bodies.empty()) r.fail(&root, "bodies", "the scenario has no bodies (add [[bodies]] or [[fill]])");

  // Every pair that can meet must be defined: report the first missing one with its location.
  std::map<int, int> used;  // material -> number of bodies
  for (const auto& b : s.bodies) ++used[b.material];
  for (const auto& [a, na] : used) {
    for (const auto& [b, nb] : used)
      if (a <= b && (a != b || na > 1) && !s.materials.hasPair(a, b))
        r.fail(&root, "pairs", "no [[pairs]] entry for materials [\"" + s.materials.material(a).name + "\", \"" +
                                   s.materials.material(b).name + "\"], which touch in this scenario");
    for (const auto& w : s.walls)
      if (!s.materials.hasPair(a, w.material))
        r.fail(&root, "pairs", "no [[pairs]] entry for materials [\"" + s.materials.material(a).name + "\", \"" +
                                   s.materials.material(w.material).name + "\"] (bodies against the wall at " +
                                   w.where + ")");
  }
  return s;
}

dem::MaterialTable parseMaterials(const std::string& text, const std::string& name) {
  Reader r(name);
  const toml::table root = parseToml(text, name);
  r.checkKeys(root, "", {"materials", "pairs"});
  dem::MaterialTable m;
  parseMaterialsAndPairs(r, root, m);
  return m;
}

dem::MaterialTable loadMaterials(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string() + ": cannot open parameter file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return parseMaterials(ss.str(), file.string());
}

Scenario loadScenario(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string() + ": cannot open scenario file");
  std::ostringstream ss;
  ss << in.rdbuf();
  Scenario s = parseScenario(ss.str(), file.string(), file.parent_path().empty() ? "." : file.parent_path());
  s.source = file;
  return s;
}

dem::Simulation buildSimulation(const Scenario& s, std::string* warning) {
  dem::Simulation sim(s.materials, s.config);
  for (const auto& t : s.templates) sim.addTemplate(t);
  for (const auto& b : s.bodies) {
    dem::BodyInit bi;
    bi.template_id = b.template_id;
    bi.material = b.material;
    bi.position = b.position;
    bi.orientation = b.orientation;
    bi.velocity = b.velocity;
    bi.angular_velocity = b.angular_velocity;
    bi.fixed = b.fixed;
    sim.addBody(bi);
  }
  for (const auto& w : s.walls) {
    if (w.type == WallSpec::Type::Plane) sim.addWall(std::make_unique<dem::PlaneWall>(w.point, w.normal, w.material, w.motion));
    else sim.addWall(makeMeshWall(w));
  }
  // Bodies must not overlap at the start (huge first-step forces otherwise),
  // unless the scenario accepts small overlaps (a settled packing loaded as
  // [[bodies]]: its contacts start from the overlap, with no tangential or
  // rolling history).
  {
    std::vector<dem::SpherePair> pairs;
    const auto& S = sim.spheres();
    dem::findPairsCellGrid({S.x, S.radius, S.body, 0.0}, pairs);
    for (const auto& p : pairs) {
      const auto i = static_cast<size_t>(p.i), j = static_cast<size_t>(p.j);
      const double overlap = S.radius[i] + S.radius[j] - (S.x[i] - S.x[j]).norm();
      const double rmin = std::min(S.radius[i], S.radius[j]);
      if (overlap > std::max(1e-9 * (S.radius[i] + S.radius[j]), s.max_initial_overlap * rmin)) {
        std::ostringstream m;
        m << s.source.string() << ": bodies " << S.body[i] << " and " << S.body[j]
          << " (in file order, [[bodies]] first, then [[fill]]) overlap by " << overlap * 1e3 << " mm ("
          << 100.0 * overlap / rmin << " % of the smaller radius) at the start; move them apart";
        if (s.max_initial_overlap > 0.0)
          m << " (accepted: up to " << 100.0 * s.max_initial_overlap << " %, [simulation] max_initial_overlap)";
        else
          m << ", or accept small overlaps with [simulation] max_initial_overlap (a fraction of the radius, at most 0.1)";
        throw InputError(m.str());
      }
    }
  }
  if (s.time_step) {
    std::string warn = sim.setTimeStep(*s.time_step, s.max_impact_speed);
    if (warning) *warning = warn;
  } else {
    // No finite estimate (one body, no walls: no contact can form): the
    // solver's own fallback step applies.
    const auto e = sim.estimateTimeStep(s.max_impact_speed);
    if (std::isfinite(e.recommended)) sim.setTimeStep(e.recommended, s.max_impact_speed);
  }
  return sim;
}

}  // namespace seeddem::metering
