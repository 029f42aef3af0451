#include "metering/repose/ReposeRecordFile.hpp"

#include "dem/SeedShapes.hpp"
#include "metering/experiment/ParameterName.hpp"
#include "metering/experiment/RunRecord.hpp"

#include <cerrno>
#include <cstring>
#include <fstream>

namespace seeddem::metering {

using Kind = ReposeRecordError::Kind;

nlohmann::json writeReposeRecord(const std::filesystem::path& file, const ReposeConfig& cfg, const ReposeResult& r,
                                 const nlohmann::json& extra) {
  nlohmann::json j = reposeRecord(cfg, r);
  for (const auto& [k, v] : extra.items()) j[k] = v;
  experiment::writeRecord(file, j, kReposeExperiment);
  return j;
}

namespace {

/// The keys every repose record has (both formats).
constexpr const char* kReposeKeys[] = {"shape", "seed", "seeds", "lift_speed_m_s", "settled", "angle_deg"};

/// Type and range of every key a reader of repose records uses.
void checkKeys(const nlohmann::json& j, const std::string& where) {
  auto need = [&](const char* key, bool ok, const char* what) {
    if (!ok) throw ReposeRecordError(Kind::Invalid, where + "key '" + key + "': expected " + what + ", got " + j[key].dump());
  };
  auto optionalNumber = [&](const char* key) {
    if (j.contains(key)) need(key, j[key].is_number(), "a number");
  };
  need("shape", j["shape"].is_string(), "a shape name");
  need("seed", j["seed"].is_number_unsigned(), "a non-negative integer");
  need("seeds", j["seeds"].is_number_integer() && j["seeds"].get<long>() > 0, "a positive integer");
  need("lift_speed_m_s", j["lift_speed_m_s"].is_number() && j["lift_speed_m_s"].get<double>() > 0.0,
       "a positive number [m/s]");
  need("settled", j["settled"].is_boolean(), "true or false");
  need("angle_deg", j["angle_deg"].is_number() || j["angle_deg"].is_null(), "a number or null");
  const std::string shape = j["shape"].get<std::string>();
  if (shape == "mix") {
    if (!j.contains("mix_ratio"))
      throw ReposeRecordError(Kind::Invalid, where + "key 'mix_ratio' missing (a mix record needs its ratio)");
    need("mix_ratio", j["mix_ratio"].is_array() && j["mix_ratio"].size() == 3, "three weights");
    double sum = 0.0;
    for (const auto& w : j["mix_ratio"]) {
      need("mix_ratio", w.is_number() && w.get<double>() >= 0.0, "three non-negative weights");
      sum += w.get<double>();
    }
    need("mix_ratio", sum > 0.0, "weights with a positive sum");
  } else if (shape == kSphereShape) {
    if (!j.contains("sphere_diameter_m"))
      throw ReposeRecordError(Kind::Invalid,
                              where + "key 'sphere_diameter_m' missing (a sphere record needs its diameter)");
    need("sphere_diameter_m", j["sphere_diameter_m"].is_number() && j["sphere_diameter_m"].get<double>() > 0.0,
         "a positive number [m]");
  } else {
    need("shape", dem::parseSeedShape(shape).has_value(), "horse-tooth, prism, spherical, mix or sphere");
  }
  for (const char* key : {"stiffness_scale", "mu_r", "angle_sd_deg", "pile_height_mm", "pile_radius_mm",
                          "wall_time_s", "steps", "lift_start_s", "settle_time_s"})
    optionalNumber(key);
  if (j.contains("angle_error")) need("angle_error", j["angle_error"].is_string(), "a text");
  if (j.contains("run_key")) need("run_key", j["run_key"].is_string() || j["run_key"].is_object(), "a run key");
  if (j.contains("seeds_carried_by_tube")) {
    const auto& c = j["seeds_carried_by_tube"];
    need("seeds_carried_by_tube",
         c.is_number_integer() && c.get<long>() >= 0 && c.get<long>() <= j["seeds"].get<long>(),
         "a whole number of seeds between 0 and 'seeds'");
  }
  if (j.contains("lift_time_step")) {
    const auto& l = j["lift_time_step"];
    need("lift_time_step", l.is_object() && (!l.contains("steps") || l["steps"].is_number_integer()),
         "an object with an integer \"steps\"");
  }
  if (j.contains("clump")) {
    const auto& c = j["clump"];
    need("clump",
         c.is_object() && c.contains("row_spacing") && c["row_spacing"].is_number() && c.contains("extra_rows") &&
             c["extra_rows"].is_number_integer(),
         "{\"row_spacing\": number, \"extra_rows\": integer}");
  }
  if (j.contains("scenario_digest")) need("scenario_digest", j["scenario_digest"].is_string(), "a digest string");
  if (j.contains("parameters_set")) {  // `repose --set`: {"NAME": value}, every name one of the registry's
    try {
      (void)experiment::settingsFromJson(j["parameters_set"], where);
    } catch (const dem::InputError& e) {
      throw ReposeRecordError(Kind::Invalid, e.what());
    }
  }
  if (j.contains("rolling_friction")) {
    need("rolling_friction", j["rolling_friction"].is_array(), "a list");
    for (const auto& e : j["rolling_friction"])
      if (!e.is_object() || !e.contains("pair") || !e["pair"].is_array() || e["pair"].size() != 2 ||
          !e["pair"][0].is_string() || !e["pair"][1].is_string() || !e.contains("mu_r") || !e["mu_r"].is_number())
        throw ReposeRecordError(Kind::Invalid,
                                where + "key 'rolling_friction': expected entries {\"pair\": [A, B], \"mu_r\": X}, got " +
                                    e.dump());
  }
}

}  // namespace

ReposeRecordFile readReposeRecordFile(const std::filesystem::path& file) {
  const std::string where = file.string() + ": ";
  ReposeRecordFile out;
  nlohmann::json& j = out.json;
  {
    std::ifstream in(file);
    if (!in) throw ReposeRecordError(Kind::Unreadable, where + "cannot read: " + std::strerror(errno));
    try {
      j = nlohmann::json::parse(in);
    } catch (const std::exception& e) {
      throw ReposeRecordError(Kind::NotJson, where + "not a JSON run record: " + e.what());
    }
  }
  if (!j.is_object()) throw ReposeRecordError(Kind::NotJson, where + "not a JSON run record (expected an object)");
  if (j.contains("sweep")) throw ReposeRecordError(Kind::CalibrationSummary, where + "a calibration summary, not a run record");
  out.legacy = !j.contains("record_format") && !j.contains("experiment") && !j.contains("complete");
  if (out.legacy) {
    for (const char* key : kReposeKeys)
      if (!j.contains(key))
        throw ReposeRecordError(Kind::NotRepose,
                                where + "key '" + key + "' missing (expected a `seeddem repose --json` record)");
  } else {
    try {
      experiment::checkRecord(j, file, kReposeExperiment);
    } catch (const dem::InputError& e) {
      const bool other = j.contains("experiment") && j["experiment"].is_string() && j["experiment"] != kReposeExperiment;
      const bool ours = j.contains("experiment") && j["experiment"] == kReposeExperiment &&
                        j.contains("record_format") && j["record_format"] == experiment::kRecordFormat;
      // Ours in a known format: only `complete` can have failed.
      throw ReposeRecordError(other ? Kind::OtherExperiment : ours ? Kind::Incomplete : Kind::Invalid, e.what());
    }
    for (const char* key : kReposeKeys)
      if (!j.contains(key))
        throw ReposeRecordError(Kind::Invalid,
                                where + "key '" + key + "' missing (expected a `seeddem repose --json` record)");
  }
  checkKeys(j, where);
  return out;
}

}  // namespace seeddem::metering
