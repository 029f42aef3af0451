#include "metering/seedbox/Device.hpp"

#include "geometry/MeshImport.hpp"
#include "metering/io/TomlReader.hpp"

#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>

namespace seeddem::metering::seedbox {

using dem::InputError;
using dem::Vec3;
using io::TomlReader;

namespace {

geometry::Aabb box(const TomlReader& r, const toml::table& t, const std::string& path) {
  geometry::Aabb b;
  b.min = r.vec3(t, path, "min", std::nullopt);
  b.max = r.vec3(t, path, "max", std::nullopt);
  if ((b.min.array() >= b.max.array()).any())
    r.fail(t.get("max"), path + ".max", "expected every component above min (a box [min, max] in m)");
  return b;
}

std::string vecText(const Vec3& v) {
  std::ostringstream s;
  s << "[" << v.x() << ", " << v.y() << ", " << v.z() << "]";
  return s.str();
}

}  // namespace

Device loadDevice(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string() + ": cannot open the device file");
  std::ostringstream ss;
  ss << in.rdbuf();
  const std::string name = file.string();
  TomlReader r(name);
  const toml::table root = io::parseToml(ss.str(), name);
  r.checkKeys(root, "", {"device", "materials", "parts", "inlet", "chamber", "plate", "generator"});
  const std::filesystem::path dir = file.parent_path().empty() ? "." : file.parent_path();
  Device d;
  d.source = file;
  if (const toml::node* n = root.get("device")) d.name = r.string(io::tableAt(r, *n, "device"), "device", "name", "device");

  const toml::array* parts = io::arrayOfTables(r, root, "parts");
  if (!parts || parts->empty()) r.fail(&root, "parts", "missing: the device needs [[parts]] (mesh files)");
  // [chamber] first: the parts' sizes are checked against it.
  const toml::node* cn = root.get("chamber");
  if (!cn) r.fail(&root, "chamber", "missing table (the seed box's inner space: min, max [m])");
  const toml::table& ct = io::tableAt(r, *cn, "chamber");
  r.checkKeys(ct, "chamber", {"min", "max", "volume", "floor_angle_deg", "floor_low_z"});
  d.chamber = box(r, ct, "chamber");
  d.floor_angle_deg = r.number(ct, "chamber", "floor_angle_deg", 0.0, [](double v) { return v >= 0.0 && v < 80.0; },
                               "an angle in [0, 80) deg");
  d.floor_low_z = r.number(ct, "chamber", "floor_low_z", d.chamber.min.z(), [](double) { return true; }, "z [m]");
  const double chamber_size = d.chamber.extent().maxCoeff();
  if (chamber_size > 10.0 || chamber_size < 1e-3)
    r.fail(ct.get("max"), "chamber.max",
           "the chamber spans " + std::to_string(chamber_size) + " m; lengths in the device file are in m");
  if (const toml::node* pn = root.get("plate")) {
    const toml::table& pt = io::tableAt(r, *pn, "plate");
    d.plate_face_y = r.number(pt, "plate", "seed_face_y", d.chamber.max.y(), [](double) { return true; }, "y [m]");
  } else {
    d.plate_face_y = d.chamber.max.y();
  }
  if (!(d.plate_face_y > d.chamber.min.y()))
    r.fail(root.get("plate"), "plate.seed_face_y", "expected the plate face on the chamber's +y side (above chamber.min.y)");

  for (size_t k = 0; k < parts->size(); ++k) {
    const std::string path = "parts[" + std::to_string(k) + "]";
    const toml::table& t = *parts->get(k)->as_table();
    r.checkKeys(t, path, {"name", "file", "scale", "material", "translation", "rotation_deg", "motion"});
    DevicePart p;
    p.where = r.where(t);
    p.name = r.string(t, path, "name", "part" + std::to_string(k));
    p.file = r.string(t, path, "file", std::nullopt);
    if (p.file.is_relative()) p.file = dir / p.file;
    if (!std::filesystem::exists(p.file))
      r.fail(t.get("file"), path + ".file", "mesh file '" + p.file.string() + "' not found");
    p.scale = r.number(t, path, "scale", 1e-3, io::positive, "a scale > 0 [m per file unit; 0.001 for mm]");
    p.translation = r.vec3(t, path, "translation", Vec3::Zero());
    p.rotation_deg = r.vec3(t, path, "rotation_deg", Vec3::Zero());
    p.material = r.string(t, path, "material", std::nullopt);
    if (const toml::node* mn = t.get("motion")) {
      const toml::table& mt = io::tableAt(r, *mn, path + ".motion");
      const std::string mp = path + ".motion";
      r.checkKeys(mt, mp, {"type", "axis_point", "axis", "speed_rpm", "start"});
      const std::string type = r.string(mt, mp, "type", "static");
      if (type == "rotation") {
        p.rotating = true;
        p.axis_point = r.vec3(mt, mp, "axis_point", Vec3::Zero());
        p.axis = r.vec3(mt, mp, "axis", std::nullopt);
        if (p.axis.norm() == 0.0) r.fail(mt.get("axis"), mp + ".axis", "expected a non-zero axis");
        p.speed_rpm = r.number(mt, mp, "speed_rpm", 0.0, [](double v) { return std::abs(v) < 1e4; }, "a speed [rpm]");
        p.start = r.number(mt, mp, "start", 0.0, io::nonnegative, "a time >= 0 [s]");
      } else if (type != "static") {
        r.fail(mt.get("type"), mp + ".type", "unknown motion '" + type + "' (expected static or rotation)");
      }
    }
    // Import once here: a broken file is reported with its key, and the
    // placed size is compared with the chamber (a unit mismatch shows as a
    // part 1000x too big or too small).
    geometry::ImportOptions io_opt;
    io_opt.scale = p.scale;
    io_opt.placement = geometry::MeshPlacement::fromEulerXyzDeg(p.translation, p.rotation_deg);
    io_opt.max_extent = 1e9;
    io_opt.min_extent = 0.0;
    try {
      p.bounds = geometry::importMesh(p.file, io_opt).mesh.bounds();
    } catch (const InputError& e) {
      r.fail(t.get("file"), path + ".file", e.what());
    }
    const double size = p.bounds.extent().maxCoeff();
    if (size > 20.0 * chamber_size || size < 0.05 * chamber_size) {
      std::ostringstream s;
      s << "the mesh spans " << size << " m at scale " << p.scale << ", the chamber " << chamber_size
        << " m: a unit mismatch? (scale = 0.001 for a file in mm, 1 for m)";
      r.fail(t.get("scale") ? t.get("scale") : &t, path + ".scale", s.str());
    }
    d.parts.push_back(std::move(p));
  }

  const toml::node* in_n = root.get("inlet");
  if (!in_n) r.fail(&root, "inlet", "missing table (the region where seeds are generated: min, max [m])");
  const toml::table& it = io::tableAt(r, *in_n, "inlet");
  r.checkKeys(it, "inlet", {"min", "max"});
  d.inlet = box(r, it, "inlet");
  // Seeds generated in the inlet must fall into the chamber: its footprint
  // (x, y) inside the chamber's, its bottom above the floor.
  const bool inside_xy = d.inlet.min.x() >= d.chamber.min.x() - 1e-9 && d.inlet.max.x() <= d.chamber.max.x() + 1e-9 &&
                         d.inlet.min.y() >= d.chamber.min.y() - 1e-9 && d.inlet.max.y() <= d.chamber.max.y() + 1e-9;
  if (!inside_xy || d.inlet.min.z() <= d.floor_low_z)
    r.fail(it.get("min"), "inlet",
           "the inlet " + vecText(d.inlet.min) + " .. " + vecText(d.inlet.max) +
               " does not lie over the chamber " + vecText(d.chamber.min) + " .. " + vecText(d.chamber.max) +
               " (its x-y footprint must be inside the chamber's and its bottom above the floor): seeds would miss "
               "the seed box");
  return d;
}

std::vector<WallSpec> deviceWalls(const Device& d, const dem::MaterialTable& materials, std::optional<double> plate_rpm) {
  std::vector<WallSpec> out;
  for (const auto& p : d.parts) {
    WallSpec w;
    w.type = WallSpec::Type::Mesh;
    w.file = p.file;
    w.scale = p.scale;
    w.translation = p.translation;
    w.rotation_deg = p.rotation_deg;
    w.where = p.where + " (part " + p.name + ")";
    const auto m = materials.find(p.material);
    if (!m)
      throw InputError(p.where + ": part '" + p.name + "': material '" + p.material +
                       "' is not defined in the parameter file (add [materials." + p.material +
                       "] and its pairs with the seed materials)");
    w.material = *m;
    if (p.rotating && plate_rpm && *plate_rpm != 0.0) {
      w.motion.axis_point = p.axis_point;
      w.motion.axis = p.axis.normalized();
      w.motion.angular_speed = *plate_rpm * 2.0 * std::numbers::pi / 60.0;
      w.motion.rotation_start = p.start;
    }
    out.push_back(w);
  }
  return out;
}

}  // namespace seeddem::metering::seedbox
