// seeddem compare features --measured FILE --runs DIR [--runs DIR2] [--json F] [--svg F] [--png F]
#include "metering/app/Commands.hpp"
#include "dem/Types.hpp"
#include "metering/seedbox/Compare.hpp"

#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>

namespace seeddem::metering::app {

Subcommand addCompareCommand(CLI::App& parent) {
  struct Options {
    std::string measured, json, svg, png;
    std::vector<std::string> runs;
  };
  auto o = std::make_shared<Options>();
  Subcommand c;
  c.app = parent.add_subcommand("compare", "compare simulated with measured results (docs/seedbox.md)");
  c.app->require_subcommand(1);
  auto* f = c.app->add_subcommand("features", "feature sizes of run records against measured values (Table 4 style)");
  f->add_option("--measured", o->measured, "measured features (TOML; e.g. metering/params/table4.toml)")->required();
  f->add_option("--runs", o->runs, "folder of `seeddem seedbox --json` records (twice: before, after)")
      ->required()
      ->expected(1, 2);
  f->add_option("--json", o->json, "write the rows as JSON");
  f->add_option("--svg", o->svg, "simulated against measured per feature, like the paper's Fig. 17d/e (SVG)");
  f->add_option("--png", o->png, "the same plot as PNG");
  c.run = [o]() -> int {
    const auto measured = seedbox::loadMeasuredFeatures(o->measured);
    std::vector<std::vector<seedbox::FeatureRow>> sets;
    for (const auto& r : o->runs) sets.push_back(seedbox::compareFeatures(measured, r));
    std::cout << seedbox::compareMarkdown(sets);
    if (!o->json.empty()) {
      std::ofstream out(o->json);
      out << seedbox::compareJson(sets).dump(2) << "\n";
      if (!out.flush()) throw dem::InputError(o->json + ": cannot write this file");
      std::printf("wrote %s\n", o->json.c_str());
    }
    if (!o->svg.empty()) {
      seedbox::writeCompareSvg(o->svg, sets);
      std::printf("wrote %s\n", o->svg.c_str());
    }
    if (!o->png.empty()) {
      seedbox::writeComparePng(o->png, sets);
      std::printf("wrote %s\n", o->png.c_str());
    }
    return 0;
  };
  return c;
}

}  // namespace seeddem::metering::app
