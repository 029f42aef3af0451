// The repose test's run records on the experiment layer: one writer
// (writeReposeRecord: experiment::writeRecord, experiment "repose") and one
// reader (readReposeRecordFile) that summarize, calibrate --from, the
// calibration's runs folder and diagnosis all use. The 58 records in
// docs/validation/ (legacy format: no record_format) must read to the same
// values and the same summary as before the change.
//
// The golden summaries in tests/data/repose/ were written by the binary of
// commit a046aef (before the change; the summary code is the same in df6008b),
// from the repository root:
//   seeddem summarize repose $(ls docs/validation/*.json | LC_ALL=C sort) [--include-unidentified] --json F
// (stdout without its "wrote F" line as the .md). Regenerate them only for a
// change that is meant to change the summary.
#include "metering/calibration/Calibration.hpp"
#include "metering/repose/ReposeRecordFile.hpp"
#include "metering/repose/ReposeSummary.hpp"
#include "metering/repose/ReposeTest.hpp"
#include "metering/experiment/RunRecord.hpp"

#include "dem/Types.hpp"

#include <unistd.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

using namespace seeddem;
namespace fs = std::filesystem;
using metering::ReposeRecordError;
using Kind = metering::ReposeRecordError::Kind;
namespace experiment = seeddem::metering::experiment;

namespace {

const fs::path kSource = SEEDDEM_SOURCE_DIR;

fs::path tempDir(const std::string& name) {
  auto d = fs::temp_directory_path() / ("seeddem_rec_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

nlohmann::json rawJson(const fs::path& f) {
  std::ifstream in(f);
  return nlohmann::json::parse(in);
}

std::string text(const fs::path& f) {
  std::ifstream in(f);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<fs::path> validationRecords() {
  std::vector<fs::path> v;
  for (const auto& e : fs::directory_iterator(kSource / "docs/validation"))
    if (e.path().extension() == ".json") v.push_back(e.path());
  std::sort(v.begin(), v.end());
  return v;
}

/// The refusal of `file`, or a failure when it is read.
ReposeRecordError refusal(const fs::path& file) {
  try {
    metering::readReposeRecordFile(file);
  } catch (const ReposeRecordError& e) {
    return e;
  }
  ADD_FAILURE() << file << " was read as a valid repose record";
  return ReposeRecordError(Kind::Invalid, "");
}

}  // namespace

TEST(ReposeRecords, EveryValidationRecordReadsToTheValuesInItsJson) {
  const auto files = validationRecords();
  ASSERT_GE(files.size(), 50u);
  int without_code_version = 0, without_digest = 0;
  for (const auto& f : files) {
    SCOPED_TRACE(f.string());
    const auto j = rawJson(f);
    const auto rf = metering::readReposeRecordFile(f);
    EXPECT_TRUE(rf.legacy);  // all written before the experiment layer
    EXPECT_EQ(rf.json, j);
    const auto r = metering::readReposeRecord(f);
    if (j["angle_deg"].is_number()) {
      ASSERT_TRUE(r.angle_deg.has_value());
      EXPECT_EQ(*r.angle_deg, j["angle_deg"].get<double>());  // bitwise: read, not recomputed
    } else {
      EXPECT_FALSE(r.angle_deg.has_value());
    }
    EXPECT_EQ(r.seed, j["seed"].get<std::uint64_t>());
    EXPECT_EQ(r.seeds, j["seeds"].get<long>());
    EXPECT_EQ(r.lift_speed, j["lift_speed_m_s"].get<double>());
    EXPECT_EQ(r.settled, j["settled"].get<bool>());
    EXPECT_EQ(r.side_sd_deg, j.value("angle_sd_deg", 0.0));
    EXPECT_EQ(r.height_mm, j.value("pile_height_mm", 0.0));
    EXPECT_EQ(r.radius_mm, j.value("pile_radius_mm", 0.0));
    EXPECT_EQ(r.steps, j.value("steps", 0L));
    EXPECT_EQ(r.stiffness_scale, j.value("stiffness_scale", 1.0));
    EXPECT_EQ(r.scenario_recorded, j.contains("scenario_digest"));
    EXPECT_EQ(r.code_version, j.value("code_version", std::string("not recorded")));
    without_code_version += !j.contains("code_version");
    without_digest += !j.contains("scenario_digest");
  }
  // The folder holds records of both ages: the legacy rule is exercised on
  // records with and without the later keys.
  EXPECT_GT(without_code_version, 0);
  EXPECT_GT(without_digest, 0);
  EXPECT_LT(without_digest, static_cast<int>(files.size()));
}

TEST(ReposeRecords, SummaryOfTheValidationRecordsIsThatOfTheCommitBefore) {
  // The committed binary's summaries (see the top of this file) against this
  // build's, over the same files: numbers, groups and table identical.
  const auto golden_all = rawJson(kSource / "tests/data/repose/validation_summary_all.json");
  std::vector<std::string> files;
  for (const auto& g : golden_all["groups"])
    for (const auto& r : g["runs"]) files.push_back(r["file"].get<std::string>());
  std::sort(files.begin(), files.end());
  // The golden summaries name their files: records added to docs/validation
  // later do not enter this comparison (the test above reads them all).
  ASSERT_GE(files.size(), 50u);
  for (const auto& f : files) ASSERT_TRUE(fs::exists(kSource / f)) << f;
  const auto d = tempDir("golden");
  for (const bool all : {false, true}) {
    SCOPED_TRACE(all ? "--include-unidentified" : "identified only");
    const std::string name = all ? "validation_summary_all" : "validation_summary";
    std::string cmd = "cd '" + kSource.string() + "' && '" + SEEDDEM_SEEDDEM_EXE + "' summarize repose";
    for (const auto& f : files) cmd += " '" + f + "'";
    if (all) cmd += " --include-unidentified";
    const auto out = d / (name + ".json"), md = d / (name + ".md");
    cmd += " --json '" + out.string() + "' > '" + md.string() + "' 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << text(md);
    // Every value equal (a JSON patch from the old summary to the new one is empty).
    const auto patch = nlohmann::json::diff(rawJson(kSource / "tests/data/repose" / (name + ".json")), rawJson(out));
    EXPECT_TRUE(patch.empty()) << patch.dump();
    std::string got = text(md);
    const auto wrote = got.rfind("wrote ");
    ASSERT_NE(wrote, std::string::npos);
    got.erase(wrote);
    EXPECT_EQ(got, text(kSource / "tests/data/repose" / (name + ".md")));
  }
  fs::remove_all(d);
}

TEST(ReposeRecords, WrittenThroughTheExperimentLayerAndReadBack) {
  const auto d = tempDir("write");
  metering::ReposeConfig cfg;
  cfg.shape = "prism";
  cfg.seed = 7;
  metering::ReposeResult r;
  r.seeds = 1000;
  r.settled = true;
  r.steps = 12345;
  r.angle.angle_deg = 28.8315;
  r.angle.angle_sd_deg = 1.25;
  r.angle.pile_height = 0.0512;
  const auto f = d / "r.json";
  const auto written = metering::writeReposeRecord(f, cfg, r, {{"run_key", "k1"}});
  const auto raw = rawJson(f);
  // The record's keys as before, plus the layer's.
  auto expect = metering::reposeRecord(cfg, r);
  expect["run_key"] = "k1";
  EXPECT_EQ(written, expect);
  for (const auto& [k, v] : expect.items()) EXPECT_EQ(raw[k], v) << k;
  EXPECT_EQ(raw["record_format"], experiment::kRecordFormat);
  EXPECT_EQ(raw["experiment"], "repose");
  EXPECT_EQ(raw["complete"], true);
  EXPECT_EQ(raw.size(), expect.size() + 3);
  const auto back = metering::readReposeRecordFile(f);
  EXPECT_FALSE(back.legacy);
  EXPECT_EQ(back.json, raw);
  const auto rec = metering::readReposeRecord(f);
  EXPECT_EQ(*rec.angle_deg, 28.8315);
  EXPECT_EQ(rec.steps, 12345);
  EXPECT_EQ(rec.shape, "prism");
  EXPECT_EQ(rec.seed, 7u);
  EXPECT_TRUE(rec.identified());
  fs::remove_all(d);
}

TEST(ReposeRecords, RefusesOtherExperimentsTruncatedAndUnfinishedRecordsNamingTheFile) {
  const auto d = tempDir("refuse");
  const auto legacy = rawJson(kSource / "docs/validation/repose_prism_seed1.json");
  auto check = [&](const fs::path& f, Kind kind, const std::string& word) {
    const auto e = refusal(f);
    EXPECT_EQ(static_cast<int>(e.kind), static_cast<int>(kind)) << e.what();
    EXPECT_NE(std::string(e.what()).find(f.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(word), std::string::npos) << e.what();
  };
  // Another experiment's record (a seed-box run).
  experiment::writeRecord(d / "seedbox.json", {{"L1_mm", 70.0}, {"seed", 1}}, "seedbox");
  check(d / "seedbox.json", Kind::OtherExperiment, "seedbox");
  // Even with every repose key in it.
  experiment::writeRecord(d / "seedbox2.json", legacy, "seedbox");
  check(d / "seedbox2.json", Kind::OtherExperiment, "seedbox");
  // A truncated file (a copy cut short).
  experiment::writeRecord(d / "whole.json", legacy, "repose");
  const std::string whole = text(d / "whole.json");
  std::ofstream(d / "cut.json") << whole.substr(0, whole.size() / 2);
  check(d / "cut.json", Kind::NotJson, "not a JSON");
  // New format without complete = true: the record of a run that did not finish.
  auto half = rawJson(d / "whole.json");
  half.erase("complete");
  std::ofstream(d / "unfinished.json") << half.dump();
  check(d / "unfinished.json", Kind::Incomplete, "complete");
  half["complete"] = false;
  std::ofstream(d / "unfinished2.json") << half.dump();
  check(d / "unfinished2.json", Kind::Incomplete, "complete");
  // Not a record at all, an unknown format, a bad key: each with its reason.
  std::ofstream(d / "other.json") << nlohmann::json{{"something", 1}}.dump();
  check(d / "other.json", Kind::NotRepose, "shape");
  auto future = rawJson(d / "whole.json");
  future["record_format"] = 99;
  std::ofstream(d / "future.json") << future.dump();
  check(d / "future.json", Kind::Invalid, "record_format");
  auto bad = legacy;
  bad["seeds"] = "1000";
  std::ofstream(d / "bad.json") << bad.dump();
  check(d / "bad.json", Kind::Invalid, "seeds");
  auto mislabelled = legacy;
  mislabelled["complete"] = true;  // a layer key without the others: not legacy, so checked as a layer record
  std::ofstream(d / "mislabelled.json") << mislabelled.dump();
  check(d / "mislabelled.json", Kind::Invalid, "experiment");
  // The legacy record itself reads, and the layer's copy of it gives the same values.
  std::ofstream(d / "legacy.json") << legacy.dump();
  EXPECT_EQ(*metering::readReposeRecord(d / "legacy.json").angle_deg, legacy["angle_deg"].get<double>());
  EXPECT_EQ(*metering::readReposeRecord(d / "whole.json").angle_deg, legacy["angle_deg"].get<double>());
  fs::remove_all(d);
}

TEST(ReposeRecords, SummarizeAndCalibrateSkipAnUnfinishedRecordInAFolderAndRefuseItNamed) {
  const auto d = tempDir("policy");
  // Three prism records at the paper's mu_r and one unfinished (no complete).
  std::vector<fs::path> good;
  for (const char* n : {"repose_prism_seed1.json", "repose_prism_seed2.json", "repose_prism_seed3.json"}) {
    experiment::writeRecord(d / n, rawJson(kSource / "docs/validation" / n), "repose");
    good.push_back(d / n);
  }
  auto j = rawJson(d / "repose_prism_seed1.json");
  j.erase("complete");
  j["seed"] = 99;
  std::ofstream(d / "unfinished.json") << j.dump();
  experiment::writeRecord(d / "seedbox.json", {{"L1_mm", 70.0}}, "seedbox");

  // summarize: skipped in the folder, an error when named.
  const auto recs = metering::readReposeRecords({d});
  EXPECT_EQ(recs.size(), 3u);
  for (const auto& r : recs) EXPECT_NE(r.seed, 99u);
  try {
    metering::readReposeRecords({d / "unfinished.json"});
    ADD_FAILURE() << "read an unfinished record";
  } catch (const dem::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("unfinished.json"), std::string::npos) << e.what();
  }

  // calibrate --from: the same policy; the prism records are a prism sweep's.
  metering::CalibrationConfig c;
  c.base.shape = "prism";
  c.base.lift_speed = rawJson(good[0])["lift_speed_m_s"].get<double>();
  c.degree = 1;
  c.include_unidentified = true;  // these three were made before code_version and scenario_digest
  metering::CalibrationConfig one = c;
  EXPECT_THROW(metering::loadCalibrationRuns(one, {d / "unfinished.json"}), dem::InputError);
  try {
    metering::loadCalibrationRuns(one, {d / "unfinished.json"});
  } catch (const dem::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("unfinished.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("complete"), std::string::npos) << e.what();
  }
  // In the folder it is skipped: what is left is the three finished runs
  // (one mu_r value: too few for a line, which is the error now, not the record).
  try {
    metering::loadCalibrationRuns(c, {d});
    ADD_FAILURE() << "a line through one value";
  } catch (const dem::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("mu_r value"), std::string::npos) << e.what();
  }
  fs::remove_all(d);
}
