#pragma once
// Glue between a dem::Simulation and the trajectory writer, shared by the
// scenario runner and the test procedures (repose, ...).
#include "dem/Simulation.hpp"
#include "metering/io/Hdf5Writer.hpp"

#include <memory>
#include <string>
#include <variant>
#include <vector>

namespace seeddem::metering {

/// Opens `path` for the bodies of `sim` (display radius: volume-equivalent
/// radius of each body's template). Throws dem::InputError for an unwritable path.
std::unique_ptr<Hdf5Writer> openTrajectory(const std::string& path, const dem::Simulation& sim, OutputOptions opt = {});

/// Appends the current state of `sim` as one frame; contacts are collected
/// into `scratch` when `with_contacts`.
void writeState(Hdf5Writer& w, const dem::Simulation& sim, bool with_contacts, std::vector<dem::ContactRecord>& scratch);

/// One 1-D dataset of a test's own group (appendDatasets): float64 or int32
/// values, with the "units" and "description" attributes of every dataset.
struct ExtraDataset {
  std::string name;
  std::variant<std::vector<double>, std::vector<int>> values;
  std::string units;        ///< "1" for a count or an index
  std::string description;
};

/// Adds the group `group` (e.g. "/series") holding `sets` to the trajectory
/// file `path`, after its writer was closed. Throws dem::InputError naming
/// the file and the group if it cannot be written (the group exists already,
/// the file is not HDF5).
void appendDatasets(const std::string& path, const std::string& group, const std::vector<ExtraDataset>& sets);

}  // namespace seeddem::metering
