// seeddem seedbox [--device F] [--params F] [--set NAME=VALUE ...] [--seeds N] [--mix H:P:S] [--seed K] ... [-o F.h5]
//                 [--checkpoint F [--checkpoint-every S]] [--resume F] [--stop-at T] [--wall-limit S]
#include "metering/app/Commands.hpp"
#include "metering/experiment/RunRecord.hpp"
#include "metering/seedbox/SeedboxTest.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <vector>
#include <memory>

namespace seeddem::metering::app {

Subcommand addSeedboxCommand(CLI::App& parent) {
  struct Options {
    seedbox::SeedboxConfig cfg;
    std::string device, params, mix = "43:12:10", json, png;
    double plate_rpm = 0.0;
    std::vector<double> thickness;  // --thickness-scale H P S
    std::vector<std::string> set;   // --set NAME=VALUE
  };
  auto o = std::make_shared<Options>();
  Subcommand c;
  c.app = parent.add_subcommand("seedbox", "seed-box drop test: seeds fall into the device's seed box; L1, L2 (docs/seedbox.md)");
  auto* s = c.app;
  s->add_option("--device", o->device, "device description (default meshes/seed_meter/device.toml)");
  s->add_option("--params", o->params, "materials and pairs file (default metering/params/paper.toml)");
  s->add_option("--seeds", o->cfg.seeds, "seeds dropped")->capture_default_str();
  s->add_option("--mix", o->mix, "horse-tooth:prism:spherical weights (paper 43:12:10) or one shape name")
      ->capture_default_str();
  s->add_option("--seed", o->cfg.seed, "random seed (sizes, orientations, positions)")->capture_default_str();
  s->add_option("--rate", o->cfg.rate, "seeds generated per second in the inlet")->capture_default_str();
  s->add_option("--insert-speed", o->cfg.insert_speed, "initial downward speed of generated seeds [m/s]")
      ->capture_default_str();
  auto* rpm = s->add_option("--plate-rpm", o->plate_rpm, "turn the seed plate at this speed (default: still)");
  s->add_option("--set", o->set,
                "set a parameter by name, NAME=VALUE (repeatable): pair(A,B).static_friction | rolling_friction | "
                "restitution | cohesion_energy_density | rolling_damping | rolling_model, material(X).shear_modulus | "
                "density, seeds.size_scale, seeds.thickness_scale(SHAPE); A, B, X: a material, seed or wall "
                "(docs/usage.md)")
      ->take_all()
      ->expected(1);
  s->add_option("--stiffness-scale", o->cfg.stiffness_scale, "multiply the seed shear moduli")->capture_default_str();
  auto* size = s->add_option("--size-scale", o->cfg.seed_scale.size,
                             "multiply every sampled seed size (a diagnosis's size_scale)")
                   ->capture_default_str();
  auto* thick = s->add_option("--thickness-scale", o->thickness,
                              "multiply the thickness of horse-tooth, prism, spherical (H P S; a diagnosis's thickness_scale)")
                    ->expected(3);
  s->add_option("--time-limit", o->cfg.time_limit, "simulated time limit [s]")->capture_default_str();
  s->add_option("-t,--threads", o->cfg.threads, "OpenMP threads (0 = automatic: all cores alone, shared with other live seeddem runs)");
  s->add_option("--json", o->json, "write the run record (JSON)");
  s->add_option("--png", o->png, "write the side view with L1 and L2 (PNG)");
  s->add_option("-o,--output", o->cfg.output, "write the final state and the rest-check series (HDF5, docs/output.md)");
  s->add_option("--checkpoint", o->cfg.checkpoint, "restart file, rewritten every --checkpoint-every simulated seconds");
  s->add_option("--checkpoint-every", o->cfg.checkpoint_every, "[s] simulated time between checkpoints")
      ->capture_default_str();
  s->add_option("--resume", o->cfg.resume, "continue from this checkpoint (same build and settings; -t may differ)");
  s->add_option("--stop-at", o->cfg.stop_at, "[s] stop with a checkpoint at this simulated time (exit status 4)");
  s->add_option("--wall-limit", o->cfg.wall_limit,
                "[s] stop with a checkpoint after this much wall time (exit status 4)");
  s->add_flag("-q,--quiet", o->cfg.quiet, "no progress output");
  c.run = [o, rpm, size, thick]() -> int {
    auto& cfg = o->cfg;
    cfg.device = o->device;
    cfg.params = o->params;
    cfg.mix = experiment::parseMix(o->mix);
    if (!o->thickness.empty()) std::copy(o->thickness.begin(), o->thickness.end(), cfg.seed_scale.thickness.begin());
    for (const auto& text : o->set) {
      seedbox::addSeedboxSetting(cfg, text);
      const auto t = cfg.parameters.back().parameter.target;
      if ((t == experiment::Target::SizeScale && size->count() > 0) ||
          (t == experiment::Target::ThicknessScale && thick->count() > 0))
        throw dem::InputError(cfg.parameters.back().origin + ": " + (t == experiment::Target::SizeScale ? "--size-scale" : "--thickness-scale") +
                              " sets it too; give one of them");
    }
    if (rpm->count() > 0) cfg.plate_rpm = o->plate_rpm;
    cfg.png = o->png;
    // Check the settings and the outputs before the run; runSeedbox checks
    // the device and parameter files before it simulates anything.
    seedbox::validateSeedboxConfig(cfg);
    for (const std::string& f : {o->json, o->png, cfg.output, cfg.checkpoint})
      if (!f.empty()) {
        const bool existed = std::filesystem::exists(f);
        if (!std::ofstream(f, std::ios::app)) throw dem::InputError(f + ": cannot write this file");
        if (!existed) std::filesystem::remove(f);
      }
    const auto r = seedbox::runSeedbox(cfg);
    if (r.stopped) {  // no record, picture or output file: the run is not finished
      std::printf("seedbox: %s after %ld steps; to continue, run the same command with --resume %s (without "
                  "--stop-at, or with a later one)\n",
                  r.stop_message.c_str(), r.steps, cfg.checkpoint.c_str());
      return 4;
    }
    std::printf("seedbox: %ld seeds (%ld horse-tooth, %ld prism, %ld spherical), %s at t = %.3f s, %ld steps, %.1f s wall\n",
                r.seeds, r.seeds_by_shape[0], r.seeds_by_shape[1], r.seeds_by_shape[2],
                r.settled ? "at rest" : "NOT at rest", r.settled ? r.settle_time : 0.0, r.steps, r.wall_time);
    if (r.seeds_outside > 0 || r.seeds_below_floor > 0)
      std::printf("warning: %ld seeds outside the box, %ld below the floor\n", r.seeds_outside, r.seeds_below_floor);
    if (r.features.ok)
      std::printf("L1 = %.2f mm (bed height at the plate), L2 = %.2f mm (at the cover), surface %.1f deg, rms %.2f mm\n",
                  r.features.L1_mm, r.features.L2_mm, r.features.surface_angle_deg, r.features.surface_rms_mm);
    else
      std::printf("no features: %s\n", r.features.error.c_str());
    if (!o->json.empty()) {
      experiment::writeRecord(o->json, seedbox::seedboxRecord(cfg, r), "seedbox");
      std::printf("wrote %s\n", o->json.c_str());
    }
    if (!r.png.empty()) std::printf("wrote %s\n", r.png.c_str());
    if (!cfg.output.empty()) std::printf("wrote %s\n", cfg.output.c_str());
    return r.settled && r.features.ok ? 0 : 3;
  };
  return c;
}

}  // namespace seeddem::metering::app
