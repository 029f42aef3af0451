// The seed-box drop test at small scale (the 1000-seed runs are validation
// commands in docs/seedbox.md): the feature extractor on arrangements whose
// L1 / L2 are known by construction, a stray seed that must not move them,
// a deterministic drop across thread counts with every seed kept in the box,
// bad device files and mix strings refused naming the file and key, run
// records that are complete or refused, a drop stopped twice with checkpoints
// and resumed (other thread counts) that ends bitwise as the uninterrupted
// one, with its HDF5 output, and resumes that are refused.
#include "metering/repose/ReposeTest.hpp"  // CheckpointError
#include "metering/experiment/RunRecord.hpp"
#include "metering/experiment/SeedMix.hpp"
#include "metering/seedbox/Compare.hpp"
#include "metering/seedbox/Device.hpp"
#include "metering/seedbox/SeedboxFeatures.hpp"
#include "metering/seedbox/SeedboxTest.hpp"
#include "dem/Types.hpp"

#include <H5Cpp.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

using namespace seeddem;
using namespace seeddem::metering;
namespace fs = std::filesystem;

namespace {

fs::path tempDir(const std::string& name) {
  auto d = fs::temp_directory_path() / ("seeddem_box_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

const fs::path kDevice = fs::path(SEEDDEM_SOURCE_DIR) / "meshes/seed_meter/device.toml";

std::string readText(const fs::path& f) {
  std::ifstream in(f);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// The shipped device file with `from` replaced by `to` and the mesh paths
/// made absolute, written to dir/device.toml.
fs::path editedDevice(const fs::path& dir, const std::string& from, const std::string& to) {
  std::string t = readText(kDevice);
  const std::string mesh_dir = (fs::path(SEEDDEM_SOURCE_DIR) / "meshes/seed_meter/").string();
  for (const char* m : {"plate.stl", "seed_box.stl", "cover.stl"})
    t = std::regex_replace(t, std::regex(std::string("file = \"") + m + "\""), "file = \"" + mesh_dir + m + "\"");
  if (!from.empty()) {
    const auto at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) t.replace(at, from.size(), to);
  }
  const fs::path f = dir / "device.toml";
  std::ofstream(f) << t;
  return f;
}

/// A bed of spheres of radius r whose top follows T(d) = top0 + slope d:
/// columns of spheres every `step` in d and across x, from the floor up.
void bed(std::vector<dem::Vec3>& x, std::vector<double>& r, const seedbox::BoxFrame& f, double top0, double slope,
         double rad = 2e-3, double step = 1e-3) {
  for (double d = 0.5 * step; d < f.depth; d += step) {
    const double top = top0 + slope * d;
    for (double z = top - rad; z > f.floor_low_z; z -= 2 * rad)
      for (double xx = -0.04; xx <= 0.04; xx += 0.02) {
        x.emplace_back(xx, f.plate_face_y - d, z);
        r.push_back(rad);
      }
  }
}

seedbox::SeedboxConfig smallDrop(int threads) {
  seedbox::SeedboxConfig c;
  c.seeds = 60;
  c.stiffness_scale = 0.05;  // reduced stiffness: a test of the machinery, not a validation
  c.threads = threads;
  c.quiet = true;
  c.seed = 3;
  return c;
}

/// smallDrop(1) run once, uninterrupted, for every test that compares with it.
const seedbox::SeedboxResult& smallDropReference() {
  static const seedbox::SeedboxResult r = seedbox::runSeedbox(smallDrop(1));
  return r;
}

std::string stringAttribute(const H5::H5File& f, const char* name) {
  const H5::Attribute a = f.openAttribute(name);
  std::string v;
  a.read(a.getStrType(), v);
  return v;
}

std::vector<hsize_t> datasetShape(const H5::H5File& f, const char* path) {
  const H5::DataSpace sp = f.openDataSet(path).getSpace();
  std::vector<hsize_t> dims(static_cast<size_t>(sp.getSimpleExtentNdims()));
  sp.getSimpleExtentDims(dims.data());
  return dims;
}

}  // namespace

TEST(SeedboxFeatures, KnownSurfaceGivesL1AndL2WithinHalfAMillimetre) {
  const seedbox::BoxFrame f{0.0, 0.2, -0.085};
  // Surface 70 mm above the floor's low edge at the plate, rising 0.1 towards the cover:
  // L1 = 70 mm, L2 = 70 + 0.1 * 200 = 90 mm, angle -atan(0.1).
  std::vector<dem::Vec3> x;
  std::vector<double> r;
  bed(x, r, f, f.floor_low_z + 0.070, 0.1);
  const auto m = seedbox::measureSeedbox(x, r, f);
  ASSERT_TRUE(m.ok) << m.error;
  EXPECT_NEAR(m.L1_mm, 70.0, 0.5);
  EXPECT_NEAR(m.L2_mm, 90.0, 0.5);
  EXPECT_NEAR(m.surface_angle_deg, -std::atan(0.1) * 180.0 / M_PI, 0.2);
  // A level bed 40 mm deep: L1 = L2 = 40.
  x.clear(), r.clear();
  bed(x, r, f, f.floor_low_z + 0.040, 0.0);
  const auto level = seedbox::measureSeedbox(x, r, f);
  ASSERT_TRUE(level.ok);
  EXPECT_NEAR(level.L1_mm, 40.0, 0.5);
  EXPECT_NEAR(level.L2_mm, 40.0, 0.5);
  // Spheres beyond the plate face (d < 0) are not in the box: ignored.
  x.emplace_back(0.0, 0.01, 0.5);
  r.push_back(5e-3);
  EXPECT_DOUBLE_EQ(seedbox::measureSeedbox(x, r, f).L1_mm, level.L1_mm);
  // No bed: no result, and the reason.
  const auto none = seedbox::measureSeedbox({}, {}, f);
  EXPECT_FALSE(none.ok);
  EXPECT_NE(none.error.find("no bed"), std::string::npos);
}

TEST(SeedboxFeatures, AStraySeedOnTopDoesNotMoveThem) {
  const seedbox::BoxFrame f{0.0, 0.2, -0.085};
  std::vector<dem::Vec3> x;
  std::vector<double> r;
  bed(x, r, f, f.floor_low_z + 0.060, 0.05);
  const auto before = seedbox::measureSeedbox(x, r, f);
  // A horse-tooth-sized stray seed (three 4 mm spheres in a row) lying on the
  // surface near the plate, where it would tilt the line most.
  for (double dd : {12e-3, 18e-3, 24e-3}) {
    x.emplace_back(0.0, -dd, f.floor_low_z + 0.060 + 0.05 * dd + 4e-3);
    r.push_back(4e-3);
  }
  const auto after = seedbox::measureSeedbox(x, r, f);
  ASSERT_TRUE(before.ok && after.ok);
  EXPECT_NEAR(after.L1_mm, before.L1_mm, 0.5);
  EXPECT_NEAR(after.L2_mm, before.L2_mm, 0.5);
  // Without the trimming the same seed moves the fit (the test can fail).
  seedbox::FeatureSettings plain;
  plain.trim_iterations = 0;
  const auto untrimmed = seedbox::measureSeedbox(x, r, f, plain);
  EXPECT_GT(std::abs(untrimmed.L1_mm - before.L1_mm), 0.5);
}

TEST(Seedbox, SmallDropIsDeterministicAcrossThreadsAndKeepsEverySeedInTheBox) {
  const auto& a = smallDropReference();
  const auto b = seedbox::runSeedbox(smallDrop(2));
  EXPECT_TRUE(a.settled);
  EXPECT_EQ(a.seeds, 60);
  EXPECT_EQ(a.seeds_by_shape[0] + a.seeds_by_shape[1] + a.seeds_by_shape[2], 60);
  // 43:12:10 of 60 by the largest remainder: 39.7 -> 40, 11.08 -> 11, 9.23 -> 9.
  EXPECT_EQ(a.seeds_by_shape[0], 40);
  EXPECT_EQ(a.seeds_by_shape[1], 11);
  EXPECT_EQ(a.seeds_by_shape[2], 9);
  EXPECT_EQ(a.seeds_outside, 0) << "seeds left the seed box through a mesh";
  EXPECT_EQ(a.seeds_below_floor, 0) << "seeds below the floor plane";
  ASSERT_TRUE(a.features.ok) << a.features.error;
  EXPECT_GT(a.features.L1_mm, 5.0);
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_EQ(a.features.L1_mm, b.features.L1_mm);  // bitwise: 1 and 2 threads
  EXPECT_EQ(a.features.L2_mm, b.features.L2_mm);
  ASSERT_EQ(a.final_bodies.size(), b.final_bodies.size());
  for (size_t k = 0; k < a.final_bodies.size(); ++k) EXPECT_EQ(a.final_bodies[k], b.final_bodies[k]) << k;
  // Every seed's centre above the floor plane and inside the chamber's x range.
  const auto dev = seedbox::loadDevice(kDevice);
  const double tan_floor = std::tan(dev.floor_angle_deg * M_PI / 180.0);
  for (const auto& p : a.final_bodies) {
    EXPECT_GT(p[2], dev.floor_low_z + (dev.plate_face_y - p[1]) * tan_floor);
    EXPECT_GT(p[0], dev.chamber.min.x());
    EXPECT_LT(p[0], dev.chamber.max.x());
  }
  // The record names the features and is complete.
  const auto j = seedbox::seedboxRecord(smallDrop(1), a);
  for (const char* k : {"L1_mm", "L2_mm", "settled", "settle_time_s", "seeds", "seeds_by_shape", "steps",
                        "wall_time_s", "features_version", "run_key", "test_key", "rest_criterion"})
    EXPECT_TRUE(j.contains(k)) << k;
  // Where the wall time went: the two phases add up to the run, and the fill
  // cannot end before the last seed is due ((N - 1) / rate after the first).
  const auto& ph = j.at("phases");
  EXPECT_EQ(ph.at("fill").at("steps").get<long>() + ph.at("fall_and_settle").at("steps").get<long>(), a.steps);
  EXPECT_NEAR(ph.at("fill").at("wall_s").get<double>() + ph.at("fall_and_settle").at("wall_s").get<double>(),
              a.wall_time, 1e-9 * a.wall_time);
  EXPECT_EQ(ph.at("fill").at("simulated_s").get<double>(), a.fill_end);
  EXPECT_GE(a.fill_end, (a.seeds - 1) / smallDrop(1).rate);
  EXPECT_GT(ph.at("fall_and_settle").at("steps").get<long>(), 0);
  EXPECT_GT(a.fill_wall_time, 0.0);
  EXPECT_LT(a.fill_wall_time, a.wall_time);
  // Another random seed is another run of the same test.
  auto other = smallDrop(1);
  other.seed = 4;
  EXPECT_EQ(seedbox::seedboxTestKey(other), seedbox::seedboxTestKey(smallDrop(1)));
  EXPECT_NE(seedbox::seedboxRunKey(other), seedbox::seedboxRunKey(smallDrop(1)));
}

TEST(Seedbox, BadDeviceFilesAreRefusedNamingTheFileAndKey) {
  const auto d = tempDir("device");
  auto refused = [&](const std::string& from, const std::string& to, const std::string& key) {
    const fs::path f = editedDevice(d, from, to);
    try {
      seedbox::loadDevice(f);
      ADD_FAILURE() << "accepted: " << from << " -> " << to;
    } catch (const dem::InputError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(f.string()), std::string::npos) << msg;
      EXPECT_NE(msg.find(key), std::string::npos) << msg;
    }
  };
  EXPECT_NO_THROW(seedbox::loadDevice(editedDevice(d, "", "")));
  refused("seed_box.stl\"", "no_such_box.stl\"", "parts[1].file");
  // Wrong unit: the box read as metres (1000x too big) or as micrometres (1000x too small).
  refused("scale = 0.001             # m per file unit (mm)\nmaterial = \"plexiglass\"\ntranslation = [0.0, 0.0, 0.0]   # m, placement after scaling\nrotation_deg = [0.0, 0.0, 0.0]  # about fixed x, then y, then z\n[parts.motion]\ntype = \"static\"",
          "scale = 1.0\nmaterial = \"plexiglass\"\n[parts.motion]\ntype = \"static\"", "parts[1].scale");
  refused("scale = 0.001             # m per file unit (mm)\nmaterial = \"plexiglass\"\ntranslation = [0.0, 0.0, 0.0]   # m, placement after scaling\nrotation_deg = [0.0, 0.0, 0.0]  # about fixed x, then y, then z\n[parts.motion]\ntype = \"static\"",
          "scale = 1e-6\nmaterial = \"plexiglass\"\n[parts.motion]\ntype = \"static\"", "parts[1].scale");
  // The inlet beside the chamber: seeds would miss the box.
  refused("min = [-0.04, -0.195, 0.08]", "min = [0.10, -0.195, 0.08]", "inlet");
  refused("max = [0.04, -0.006, 0.14]", "max = [0.30, -0.006, 0.14]", "inlet");
  refused("floor_angle_deg = 30.0", "floor_angle_deg = \"thirty\"", "chamber.floor_angle_deg");
  refused("[chamber]", "[chamberz]", "chamberz");
  fs::remove_all(d);
}

TEST(Seedbox, MixStringsAreParsedOrRefusedNamingThePart) {
  const auto w = experiment::parseMix("43:12:10");
  EXPECT_EQ(w, (experiment::MixWeights{43, 12, 10}));
  EXPECT_EQ(experiment::parseMix("prism"), (experiment::MixWeights{0, 1, 0}));
  EXPECT_EQ(experiment::mixText(w), "43:12:10");
  EXPECT_EQ(experiment::mixText({0, 0, 2}), "spherical");
  for (const auto& [text, part] : std::vector<std::pair<std::string, std::string>>{
           {"43:x:10", "'x' is not a number"}, {"43:12", "three weights"}, {"1:-1:1", "negative"},
           {"0:0:0", "sum to zero"}, {"pyramid", "three weights"}}) {
    try {
      experiment::parseMix(text);
      ADD_FAILURE() << text;
    } catch (const dem::InputError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find("--mix '" + text + "'"), std::string::npos) << msg;
      EXPECT_NE(msg.find(part), std::string::npos) << msg;
    }
  }
}

TEST(Seedbox, RecordsAreCompleteOrRefusedAndBadInputLeavesNoRecord) {
  const auto d = tempDir("records");
  nlohmann::json j{{"seed", 1}, {"settled", true}, {"L1_mm", 30.0}, {"L2_mm", 50.0}, {"test_key", "k"}};
  experiment::writeRecord(d / "a.json", j, "seedbox");
  EXPECT_FALSE(fs::exists(d / "a.json.tmp"));
  const auto back = experiment::readRecord(d / "a.json", "seedbox");
  EXPECT_EQ(back["complete"], true);
  EXPECT_EQ(back["L1_mm"], 30.0);
  EXPECT_THROW(experiment::readRecord(d / "a.json", "repose"), dem::InputError);  // another experiment's
  auto half = back;
  half["complete"] = false;
  std::ofstream(d / "half.json") << half.dump();
  try {
    experiment::readRecord(d / "half.json", "seedbox");
    ADD_FAILURE();
  } catch (const dem::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'complete'"), std::string::npos) << e.what();
  }
  std::ofstream(d / "cut.json") << back.dump().substr(0, 40);  // truncated
  EXPECT_THROW(experiment::readRecord(d / "cut.json", "seedbox"), dem::InputError);

  // The command line with a bad mix or device: exit status 2, nothing written.
  const std::string exe = SEEDDEM_SEEDDEM_EXE;
  const fs::path out = d / "run.json";
  const std::string bad_mix = exe + " seedbox --mix 43:x:10 -q --json " + out.string() + " 2>/dev/null";
  EXPECT_EQ(WEXITSTATUS(std::system(bad_mix.c_str())), 2);
  EXPECT_FALSE(fs::exists(out));
  const fs::path dev = editedDevice(d, "seed_box.stl\"", "missing.stl\"");
  const std::string bad_dev = exe + " seedbox --device " + dev.string() + " -q --json " + out.string() + " 2>/dev/null";
  EXPECT_EQ(WEXITSTATUS(std::system(bad_dev.c_str())), 2);
  EXPECT_FALSE(fs::exists(out));
  fs::remove_all(d);
}

TEST(Seedbox, CompareGivesTableFourRowsWithWelchTests) {
  const auto d = tempDir("compare");
  fs::create_directories(d / "runs");
  const double l1[3] = {30.0, 31.0, 32.0}, l2[3] = {49.0, 50.0, 51.0};
  for (int k = 0; k < 3; ++k) {
    nlohmann::json j{{"seed", k + 1}, {"settled", true}, {"L1_mm", l1[k]}, {"L2_mm", l2[k]}, {"test_key", "t"}};
    experiment::writeRecord(d / "runs" / ("r" + std::to_string(k) + ".json"), j, "seedbox");
  }
  const auto measured = seedbox::loadMeasuredFeatures(fs::path(SEEDDEM_SOURCE_DIR) / "metering/params/table4.toml");
  ASSERT_EQ(measured.size(), 2u);
  EXPECT_EQ(measured[0].name, "L1_mm");
  EXPECT_DOUBLE_EQ(measured[0].values.at(0), 31.12);
  EXPECT_DOUBLE_EQ(measured[1].values.at(0), 50.02);
  const auto rows = seedbox::compareFeatures(measured, d / "runs");
  ASSERT_EQ(rows.size(), 2u);
  // L1: simulated 31 +- 1 (3), measured 31.12 (one value, no scatter given):
  // difference -0.386 %, t = -0.12 / (1 / sqrt 3) on 2 dof.
  EXPECT_NEAR(rows[0].sim_mean, 31.0, 1e-12);
  EXPECT_NEAR(*rows[0].sim_sd, 1.0, 1e-12);
  EXPECT_NEAR(rows[0].difference_pct, 100.0 * (31.0 - 31.12) / 31.12, 1e-9);
  const double t = -0.12 / (1.0 / std::sqrt(3.0));
  EXPECT_NEAR(*rows[0].p, 1.0 - t / std::sqrt(2.0 + t * t) * (t < 0 ? -1 : 1), 1e-9);  // closed form, 2 dof
  EXPECT_FALSE(*rows[0].resolved);
  EXPECT_FALSE(rows[0].measured_scatter_known);
  // The Fig. 17d/e-style picture names both series.
  seedbox::writeCompareSvg(d / "cmp.svg", {rows});
  const std::string svg = readText(d / "cmp.svg");
  EXPECT_NE(svg.find("measured"), std::string::npos);
  EXPECT_NE(svg.find("simulated"), std::string::npos);
  // A record of another test in the folder is refused.
  nlohmann::json other{{"seed", 9}, {"settled", true}, {"L1_mm", 1.0}, {"L2_mm", 1.0}, {"test_key", "u"}};
  experiment::writeRecord(d / "runs" / "z.json", other, "seedbox");
  EXPECT_THROW(seedbox::compareFeatures(measured, d / "runs"), dem::InputError);
  fs::remove_all(d);
}

TEST(Seedbox, ADropStoppedAndResumedEndsBitwiseAsTheUninterruptedOne) {
  const auto d = tempDir("resume");
  const auto& ref = smallDropReference();
  ASSERT_TRUE(ref.settled);
  // Part 1: stopped in the fill (60 seeds at 2000 / s are generated until t = 0.03 s).
  auto c1 = smallDrop(1);
  c1.checkpoint = (d / "fill.ckpt").string();
  c1.stop_at = 0.015;
  const auto p1 = seedbox::runSeedbox(c1);
  ASSERT_TRUE(p1.stopped);
  EXPECT_FALSE(p1.settled);
  EXPECT_FALSE(p1.features.ok);
  EXPECT_GT(p1.seeds, 0);
  EXPECT_LT(p1.seeds, 60);
  EXPECT_NE(p1.stop_message.find(c1.checkpoint), std::string::npos) << p1.stop_message;
  EXPECT_TRUE(fs::exists(c1.checkpoint));
  EXPECT_FALSE(fs::exists(c1.checkpoint + ".tmp"));
  // Part 2: continued on 2 threads, checkpoints every 0.05 s into another
  // file, stopped again halfway between the fill and rest.
  auto c2 = smallDrop(2);
  c2.resume = c1.checkpoint;
  c2.checkpoint = (d / "settle.ckpt").string();
  c2.checkpoint_every = 0.05;
  c2.stop_at = ref.fill_end + 0.5 * (ref.settle_time - ref.fill_end);
  const auto p2 = seedbox::runSeedbox(c2);
  ASSERT_TRUE(p2.stopped);
  EXPECT_EQ(p2.seeds, 60);
  EXPECT_GT(p2.steps, p1.steps);
  // Part 3: to the end on 1 thread, with the HDF5 output.
  auto c3 = smallDrop(1);
  c3.resume = c2.checkpoint;
  c3.output = (d / "final.h5").string();
  const auto r = seedbox::runSeedbox(c3);
  ASSERT_FALSE(r.stopped);
  ASSERT_TRUE(r.settled);
  EXPECT_EQ(r.steps, ref.steps);
  EXPECT_EQ(r.settle_time, ref.settle_time);
  EXPECT_EQ(r.fill_end, ref.fill_end);
  EXPECT_EQ(r.seeds, ref.seeds);
  for (int s = 0; s < 3; ++s) EXPECT_EQ(r.seeds_by_shape[s], ref.seeds_by_shape[s]);
  ASSERT_TRUE(r.features.ok) << r.features.error;
  EXPECT_EQ(r.features.L1_mm, ref.features.L1_mm);  // bitwise
  EXPECT_EQ(r.features.L2_mm, ref.features.L2_mm);
  EXPECT_EQ(r.series_time, ref.series_time);
  EXPECT_EQ(r.series_energy_speed, ref.series_energy_speed);
  ASSERT_EQ(r.final_bodies.size(), ref.final_bodies.size());
  for (size_t k = 0; k < r.final_bodies.size(); ++k) EXPECT_EQ(r.final_bodies[k], ref.final_bodies[k]) << k;
  EXPECT_GE(r.wall_time, p2.wall_time);  // summed over the parts

  // -o: one frame of the final state, the rest-check series and the shapes.
  H5::H5File f(c3.output, H5F_ACC_RDONLY);
  EXPECT_EQ(stringAttribute(f, "format"), "seeddem-trajectory");
  EXPECT_EQ(stringAttribute(f, "test"), "seedbox");
  EXPECT_EQ(datasetShape(f, "/time"), (std::vector<hsize_t>{1}));
  EXPECT_EQ(datasetShape(f, "/bodies/position"), (std::vector<hsize_t>{1, 60, 3}));
  EXPECT_EQ(datasetShape(f, "/series/time"), (std::vector<hsize_t>{ref.series_time.size()}));
  EXPECT_EQ(datasetShape(f, "/series/energy_speed"), (std::vector<hsize_t>{ref.series_time.size()}));
  EXPECT_EQ(datasetShape(f, "/seedbox/shape"), (std::vector<hsize_t>{60}));
  std::vector<double> pos(60 * 3), speed(ref.series_time.size());
  f.openDataSet("/bodies/position").read(pos.data(), H5::PredType::NATIVE_DOUBLE);
  for (size_t b = 0; b < 60; ++b)
    for (size_t i = 0; i < 3; ++i) EXPECT_EQ(pos[3 * b + i], ref.final_bodies[b][i]) << b;
  f.openDataSet("/series/energy_speed").read(speed.data(), H5::PredType::NATIVE_DOUBLE);
  EXPECT_EQ(speed, ref.series_energy_speed);
  std::vector<int> shape(60);
  f.openDataSet("/seedbox/shape").read(shape.data(), H5::PredType::NATIVE_INT);
  for (size_t b = 0; b < 60; ++b) EXPECT_EQ(shape[b], static_cast<int>(ref.final_bodies[b][3])) << b;
  double l1 = 0.0;
  f.openAttribute("L1_mm").read(H5::PredType::NATIVE_DOUBLE, &l1);
  EXPECT_EQ(l1, ref.features.L1_mm);
  f.close();
  fs::remove_all(d);
}

TEST(Seedbox, AResumeOfAnotherRunOrADamagedCheckpointIsRefusedNamingTheFile) {
  const auto d = tempDir("refused");
  auto c = smallDrop(1);
  c.checkpoint = (d / "a.ckpt").string();
  c.stop_at = 0.002;
  ASSERT_TRUE(seedbox::runSeedbox(c).stopped);
  auto refused = [&](seedbox::SeedboxConfig r, const std::string& file, const std::string& what) {
    r.resume = file;
    try {
      seedbox::runSeedbox(r);
      ADD_FAILURE() << "accepted: " << what;
    } catch (const CheckpointError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(file), std::string::npos) << msg;
      EXPECT_NE(msg.find(what), std::string::npos) << msg;
    }
  };
  auto other_seed = smallDrop(1);
  other_seed.seed = 4;
  refused(other_seed, c.checkpoint, "other settings (seed)");
  auto other_rate = smallDrop(2);
  other_rate.rate = 1000.0;
  refused(other_rate, c.checkpoint, "(rate)");
  // Truncated, and not a checkpoint at all.
  const std::string bytes = readText(c.checkpoint);
  std::ofstream(d / "cut.ckpt", std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  refused(smallDrop(1), (d / "cut.ckpt").string(), "file ends in");
  std::ofstream(d / "text.ckpt") << "not a checkpoint at all, only text";
  refused(smallDrop(1), (d / "text.ckpt").string(), "not a seeddem seed-box checkpoint");
  refused(smallDrop(1), (d / "missing.ckpt").string(), "cannot read");
  // Stopping needs a checkpoint to continue from.
  auto no_file = smallDrop(1);
  no_file.stop_at = 0.01;
  EXPECT_THROW(seedbox::validateSeedboxConfig(no_file), dem::InputError);

  // The command line: stopped -> exit status 4, a checkpoint and no record;
  // a resume with another seed -> exit status 2 naming the file and the key.
  const std::string exe = SEEDDEM_SEEDDEM_EXE;
  const std::string base = exe + " seedbox --seeds 60 --stiffness-scale 0.05 -t 1 -q --json " + (d / "r.json").string();
  const std::string ckpt = (d / "cli.ckpt").string(), err = (d / "err.txt").string();
  const std::string stop = base + " --seed 3 --checkpoint " + ckpt + " --stop-at 0.002 >/dev/null";
  EXPECT_EQ(WEXITSTATUS(std::system(stop.c_str())), 4);
  EXPECT_TRUE(fs::exists(ckpt));
  EXPECT_FALSE(fs::exists(d / "r.json"));
  EXPECT_EQ(WEXITSTATUS(std::system((base + " --seed 4 --resume " + ckpt + " 2>" + err + " >/dev/null").c_str())), 2);
  const std::string msg = readText(err);
  EXPECT_NE(msg.find(ckpt), std::string::npos) << msg;
  EXPECT_NE(msg.find("(seed)"), std::string::npos) << msg;
  EXPECT_FALSE(fs::exists(d / "r.json"));
  fs::remove_all(d);
}
