// seeddem diagnose MEASURED.toml [...]  and  seeddem synthesize --measured TEMPLATE.toml --effect NAME=VALUE ...
#include "dem/Types.hpp"
#include "metering/app/Commands.hpp"
#include "metering/diagnosis/Diagnose.hpp"
#include "metering/io/DataPath.hpp"

#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

namespace seeddem::metering::app {

namespace {

std::vector<std::string> splitList(const std::vector<std::string>& items) {
  std::vector<std::string> out;
  for (const auto& it : items) {
    std::stringstream ss(it);
    for (std::string s; std::getline(ss, s, ',');)
      if (!s.empty()) out.push_back(s);
  }
  return out;
}

void writeText(const std::string& file, const std::string& text) {
  const std::string tmp = file + ".tmp";
  {
    std::ofstream o(tmp, std::ios::trunc);
    o << text;
    if (!o.flush()) throw dem::InputError(file + ": cannot write this file");
  }
  std::filesystem::rename(tmp, file);
}

}  // namespace

Subcommand addDiagnoseCommand(CLI::App& parent) {
  struct Options {
    std::string measured, json, svg, params_out = "params-extended.toml", runs_dir;
    std::vector<std::string> candidates;
    int replicates = 3, jobs = 0;
    std::uint64_t seed = 1;
    bool list = false, quiet = false, no_combinations = false, regressed_slope = false, independent = false;
    double alpha = 0.05, level = 0.95;
  };
  auto o = std::make_shared<Options>();
  Subcommand c;
  c.app = parent.add_subcommand("diagnose",
                                "what the model misses in measured data, its cause, the extended model and its gain "
                                "(docs/diagnosis.md)");
  c.app->add_option("measured", o->measured, "measured-data file (TOML; e.g. metering/params/paper_measured.toml)");
  c.app->add_flag("--list-candidates", o->list, "print the candidate causes (name, parameter, range, effect) and exit");
  c.app->add_option("--candidates", o->candidates, "candidates to try, comma separated (default: all that apply)");
  c.app->add_option("--replicates", o->replicates, "runs per model point (common random seeds)")->capture_default_str();
  c.app->add_option("--seed", o->seed, "first random seed of the runs")->capture_default_str();
  c.app->add_option("--alpha", o->alpha, "family-wise level of 'missed' (Bonferroni over the observables)")
      ->capture_default_str();
  c.app->add_option("--level", o->level, "two-sided confidence of the candidates' intervals")->capture_default_str();
  c.app->add_flag("--regressed-slope", o->regressed_slope,
                  "verification slopes regressed over all nearby run points (one intercept per seed), not one secant; "
                  "an explaining candidate's interval from two more points at +- a screening step");
  c.app->add_flag("--independent-observables", o->independent,
                  "treat the observables of one experiment as independent (the method before 2026-12-25; default: "
                  "their correlation, estimated from the base runs and the lab's tests, enters every chi-square)");
  c.app->add_flag("--no-combinations", o->no_combinations, "do not try two-parameter combinations");
  c.app->add_option("--runs-dir", o->runs_dir,
                    "run records, reused and resumed (killed and restarted: no run is repeated)");
  c.app->add_option("-j,--jobs", o->jobs, "runs at once, one thread each (0 = all cores)")->capture_default_str();
  c.app->add_option("--json", o->json, "write the report as JSON");
  c.app->add_option("--svg", o->svg, "figure: z per observable before/after, and <stem>_scores.svg: candidate scores");
  c.app->add_option("--params-out", o->params_out, "the extended model's parameter file")->capture_default_str();
  c.app->add_flag("-q,--quiet", o->quiet, "no progress output");
  c.run = [o]() -> int {
    if (o->list) {
      const auto base = diagnosis::loadModel(o->measured.empty()
                                                 ? metering::dataFile("metering/params/paper.toml")
                                                 : diagnosis::loadMeasuredData(o->measured).params);
      std::cout << diagnosis::catalogueText(diagnosis::catalogue(base));
      return 0;
    }
    if (o->measured.empty()) throw dem::InputError("diagnose: name the measured-data file (or --list-candidates)");
    const auto data = diagnosis::loadMeasuredData(o->measured);
    diagnosis::DiagnoseOptions opt;
    opt.candidates = splitList(o->candidates);
    opt.replicates = o->replicates;
    opt.first_seed = o->seed;
    opt.alpha = o->alpha;
    opt.level = o->level;
    opt.regressed_slope = o->regressed_slope;
    opt.independent_observables = o->independent;
    opt.combinations = !o->no_combinations;
    opt.runs.runs_dir = o->runs_dir;
    opt.runs.jobs = o->jobs;
    opt.runs.quiet = o->quiet;
    const auto d = diagnosis::diagnose(data, opt);
    std::cout << diagnosis::diagnosisText(d);
    if (d.cause) {
      const auto& cf = d.candidates[*d.cause];
      std::string note = "seeddem diagnose " + o->measured + ": the model extended by " + cf.label();
      // What no parameter file holds, as the options that apply it.
      std::string extra;
      const auto& m = d.extended;
      if (!m.seed_scale.isDefault())
        extra += "# seeds scaled: run repose / seedbox with --size-scale " + std::to_string(m.seed_scale.size) +
                 " --thickness-scale " + std::to_string(m.seed_scale.thickness[0]) + " " +
                 std::to_string(m.seed_scale.thickness[1]) + " " + std::to_string(m.seed_scale.thickness[2]) + "\n";
      if (cf.names.size() == 1 && cf.parameters[0] == "procedure.lift_speed")
        extra += "# the procedure: run repose with --lift-speed " + std::to_string(*m.lift_speed) + "\n";
      if (cf.parameters[0] == "comparison.angle_band")
        extra += "# the comparison: measure with --angle-band " + cf.choice + " (repose, summarize)\n";
      writeText(o->params_out, diagnosis::paramsText(d.extended, note) + extra);
      std::printf("wrote %s\n", o->params_out.c_str());
    }
    if (!o->svg.empty())
      for (const auto& f : diagnosis::writeDiagnosisSvg(o->svg, d)) std::printf("wrote %s\n", f.c_str());
    if (!o->json.empty()) {
      writeText(o->json, diagnosis::diagnosisJson(data, opt, d).dump(2) + "\n");
      std::printf("wrote %s\n", o->json.c_str());
    }
    return 0;
  };
  return c;
}

Subcommand addSynthesizeCommand(CLI::App& parent) {
  struct Options {
    std::string measured, out, runs_dir;
    std::vector<std::string> effects;
    int replicates = 5, jobs = 0;
    std::uint64_t seed = 1;
    bool quiet = false;
  };
  auto o = std::make_shared<Options>();
  Subcommand c;
  c.app = parent.add_subcommand("synthesize",
                                "measured data made by the model with hidden effects, in the format a lab writes "
                                "(docs/diagnosis.md)");
  c.app->add_option("--measured", o->measured, "template measured-data file (experiments and observables)")->required();
  c.app->add_option("--effect", o->effects, "NAME=VALUE: a candidate or parameter name and its value (repeatable)");
  c.app->add_option("--replicates", o->replicates, "measurements per observable")->capture_default_str();
  c.app->add_option("--seed", o->seed, "the synthetic lab's random seed")->capture_default_str();
  c.app->add_option("--out", o->out, "the measured-data file to write")->required();
  c.app->add_option("--runs-dir", o->runs_dir, "run records (reused)");
  c.app->add_option("-j,--jobs", o->jobs, "runs at once (0 = all cores)")->capture_default_str();
  c.app->add_flag("-q,--quiet", o->quiet, "no progress output");
  c.run = [o]() -> int {
    const auto tmpl = diagnosis::loadMeasuredData(o->measured);
    diagnosis::SynthesizeOptions opt;
    for (const auto& e : o->effects) {
      const auto eq = e.find('=');
      if (eq == std::string::npos || eq == 0 || eq + 1 == e.size())
        throw dem::InputError("--effect '" + e + "': expected NAME=VALUE (e.g. seed_seed_friction=0.35)");
      opt.effects.emplace_back(e.substr(0, eq), e.substr(eq + 1));
    }
    opt.replicates = o->replicates;
    opt.seed = o->seed;
    opt.runs.runs_dir = o->runs_dir;
    opt.runs.jobs = o->jobs;
    opt.runs.quiet = o->quiet;
    writeText(o->out, diagnosis::synthesize(tmpl, opt));
    std::printf("wrote %s\n", o->out.c_str());
    return 0;
  };
  return c;
}

}  // namespace seeddem::metering::app
