#pragma once
// Subcommands of the `seeddem` command line that live in their own files
// (one per subcommand; main.cpp registers them and dispatches). Each
// returns the CLI11 subcommand and the function that runs it after parsing;
// exceptions follow main's convention (dem::InputError: exit status 2).
#include <CLI/CLI.hpp>

#include <functional>

namespace seeddem::metering::app {

struct Subcommand {
  CLI::App* app = nullptr;
  std::function<int()> run;
  bool selected() const { return app != nullptr && app->parsed(); }
};

/// `seeddem seedbox`: the seed-box drop test (docs/seedbox.md).
Subcommand addSeedboxCommand(CLI::App& parent);
/// `seeddem compare features`: simulated against measured feature sizes (docs/seedbox.md).
Subcommand addCompareCommand(CLI::App& parent);
/// `seeddem diagnose`: what the model misses in measured data and why (docs/diagnosis.md).
Subcommand addDiagnoseCommand(CLI::App& parent);
/// `seeddem synthesize`: measured data with hidden effects, for tests (docs/diagnosis.md).
Subcommand addSynthesizeCommand(CLI::App& parent);
/// `seeddem data-dir`: the folder of the shipped data files (metering/io/DataPath.hpp).
Subcommand addDataDirCommand(CLI::App& parent);

}  // namespace seeddem::metering::app
