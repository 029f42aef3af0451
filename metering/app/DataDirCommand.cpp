// seeddem data-dir [-v]: prints the data directory (params, scenarios, device
// meshes) this seeddem uses, e.g. for
//   seeddem run "$(seeddem data-dir)/metering/scenarios/seed_settle.toml"
// With -v, how it was chosen (metering/io/DataPath.hpp; docs/usage.md, "Data files").
#include "dem/Types.hpp"
#include "metering/app/Commands.hpp"
#include "metering/io/DataPath.hpp"

#include <cstdio>
#include <memory>

namespace seeddem::metering::app {

Subcommand addDataDirCommand(CLI::App& parent) {
  auto verbose = std::make_shared<bool>(false);
  Subcommand c;
  c.app = parent.add_subcommand("data-dir", "print the folder of the shipped params, scenarios and device meshes");
  c.app->add_flag("-v,--verbose", *verbose, "also say where it looked and why this one");
  c.run = [verbose]() -> int {
    const auto dir = findDataDir();
    if (!dir) throw dem::InputError("no seeddem data directory found; looked in:\n" + describeDataDirSearch());
    std::printf("%s\n", dir->string().c_str());
    if (*verbose) std::printf("%s", describeDataDirSearch().c_str());
    return 0;
  };
  return c;
}

}  // namespace seeddem::metering::app
