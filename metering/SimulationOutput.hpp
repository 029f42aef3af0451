#pragma once
// Glue between a dem::Simulation and the trajectory writer, shared by the
// scenario runner and the test procedures (repose, ...).
#include "dem/Simulation.hpp"
#include "metering/Hdf5Writer.hpp"

#include <memory>
#include <string>
#include <vector>

namespace seeddem::metering {

/// Opens `path` for the bodies of `sim` (display radius: volume-equivalent
/// radius of each body's template). Throws dem::InputError for an unwritable path.
std::unique_ptr<Hdf5Writer> openTrajectory(const std::string& path, const dem::Simulation& sim, OutputOptions opt = {});

/// Appends the current state of `sim` as one frame; contacts are collected
/// into `scratch` when `with_contacts`.
void writeState(Hdf5Writer& w, const dem::Simulation& sim, bool with_contacts, std::vector<dem::ContactRecord>& scratch);

}  // namespace seeddem::metering
