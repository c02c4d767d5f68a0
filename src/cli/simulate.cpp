// `safelane simulate`: closed-loop episodes of a scenario with the MPC variants (LSTM-MPC,
// NIO-MPC, CV-MPC, oracle-MPC), writing per variant timeseries.csv, agents.csv and
// summary.json, and for several runs a combined summary.json and a comparison table.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include "cli/commands.hpp"
#include "cli/common_options.hpp"
#include "safelane/core/error.hpp"
#include "safelane/core/version.hpp"
#include "safelane/experiment/comparison.hpp"
#include "safelane/experiment/simulation.hpp"

namespace safelane::cli {

namespace {

struct SimulateOptions {
  std::string scenario = "all";
  std::string variant = "all";
  std::string out_dir = "results";
  long long seed = -1;  ///< >= 0: sample this member of the scenario's randomised family
  bool quiet = false, verbose = false;
  ComparisonOptions comparison;  ///< --config's closed_loop section, then --models
  std::shared_ptr<ConfigState> config;
};

std::string Fmt(double v, const char* f = "%.3f") {
  if (!std::isfinite(v)) return v > 0 ? "inf" : "-";
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

int RunSimulate(const SimulateOptions& o) {
  if (o.config) o.config->Check();
  SimulationOptions sopt;
  sopt.variants = SplitVariantList(o.variant);
  sopt.out_dir = o.out_dir;
  sopt.seed = o.seed;
  sopt.comparison = o.comparison;
  sopt.comparison.Validate();
  // Resolve every scenario before running anything: a bad file stops the run before any output.
  std::vector<Scenario> scenarios;
  for (const std::string& name : o.scenario == "all" ? BuiltinScenarioNames() : std::vector<std::string>{o.scenario})
    scenarios.push_back(ResolveScenario(name));
  const bool tty = ShowProgress(o.quiet);
  const auto on_start = [&](const Scenario& s, const VariantSpec& spec) {
    if (tty) std::cerr << "\rsimulating " << s.name << " / " << spec.name << "-mpc ...            " << std::flush;
  };
  const auto on_run = [&](const Scenario& s, const VariantRun& run) {
    if (!o.verbose) return;
    if (tty) std::cerr << "\r" << std::string(60, ' ') << "\r";
    std::fprintf(stderr, "%s / %s-mpc: %s, %.1f s simulated in %.1f s wall, %d fallbacks, %d unsolved, %d aborts\n",
                 s.name.c_str(), run.variant.c_str(), run.episode.status.c_str(), run.episode.simulated_s,
                 run.episode.wall_s, run.metrics.fallbacks, run.metrics.unsolved, run.metrics.lane_change_aborts);
    for (const EventLogEntry& e : run.episode.events)
      std::fprintf(stderr, "  t = %6.2f s  event %zu: %s\n", e.time_s, e.event_index, e.what.c_str());
  };
  const SimulationResult result = RunSimulation(scenarios, sopt, on_start, on_run);
  if (tty) std::cerr << "\r" << std::string(60, ' ') << "\r";
  const nlohmann::json summary = nlohmann::json::parse(result.summary_text);
  const std::vector<Scenario>& resolved = result.scenarios;
  std::vector<std::string> variants;
  for (const VariantSpec& v : result.specs) variants.push_back(v.name);
  if (o.quiet) return kExitOk;
  std::printf("%-18s %-7s %-9s %8s %8s %9s %9s %9s %9s %9s %9s %5s\n", "scenario", "variant", "collision",
              "maxRAI", "meanRAI", "min gap", "min TTC", "max dec", "rms jerk", "solve med", "solve p99", "fallb");
  std::printf("%-18s %-7s %-9s %8s %8s %9s %9s %9s %9s %9s %9s %5s\n", "", "", "", "[-]", "[-]", "[m]", "[s]",
              "[m/s2]", "[m/s3]", "[ms]", "[ms]", "");
  for (const Scenario& s : resolved)
    for (const std::string& v : variants) {
      const auto& m = summary["scenarios"][s.name][v];
      auto d = [&](const char* k) { return m[k].is_null() ? std::numeric_limits<double>::infinity() : m[k].get<double>(); };
      std::printf("%-18s %-7s %-9s %8s %8s %9s %9s %9s %9s %9s %9s %5d\n", s.name.c_str(), v.c_str(),
                  m["collision"].get<bool>() ? "YES" : "no", Fmt(d("max_rai_gap")).c_str(),
                  Fmt(d("mean_rai_gap")).c_str(), Fmt(d("min_gap_m"), "%.2f").c_str(),
                  Fmt(d("min_ttc_s"), "%.2f").c_str(), Fmt(d("max_decel_mps2"), "%.2f").c_str(),
                  Fmt(d("rms_jerk_mps3"), "%.2f").c_str(), Fmt(d("solve_ms_median"), "%.1f").c_str(),
                  Fmt(d("solve_ms_p99"), "%.1f").c_str(), m["fallbacks"].get<int>());
    }
  // Efficiency and comfort beside the risk (docs/closed-loop.md).
  std::printf("\n%-18s %-7s %-11s %10s %10s %9s %9s %9s %9s\n", "scenario", "variant", "lane change", "completion",
              "time lost", "min THW", "max DRAC", "brake at", "jerk chg");
  std::printf("%-18s %-7s %-11s %10s %10s %9s %9s %9s %9s\n", "", "", "", "[s]", "[s]", "[s]", "[m/s2]", "[s]", "[1/s]");
  for (const Scenario& s : resolved)
    for (const std::string& v : variants) {
      const auto& m = summary["scenarios"][s.name][v];
      auto d = [&](const char* k) { return m[k].is_null() ? std::numeric_limits<double>::quiet_NaN() : m[k].get<double>(); };
      std::printf("%-18s %-7s %-11s %10s %10s %9s %9s %9s %9s\n", s.name.c_str(), v.c_str(),
                  m["lane_change_outcome"].get<std::string>().c_str(), Fmt(d("lane_change_completion_s"), "%.1f").c_str(),
                  Fmt(d("time_lost_s"), "%.2f").c_str(), Fmt(d("min_thw_s"), "%.2f").c_str(),
                  Fmt(d("max_drac_mps2"), "%.2f").c_str(), Fmt(d("braking_onset_delay_s"), "%+.1f").c_str(),
                  Fmt(d("jerk_sign_changes_per_s"), "%.2f").c_str());
    }
  std::printf("wrote %s/summary.json and per run timeseries.csv, agents.csv, summary.json\n", o.out_dir.c_str());
  return kExitOk;
}

}  // namespace

static const SubcommandRegistrar kSimulate("simulate", [](CLI::App& app, Runner& run) {
  auto opts = std::make_shared<SimulateOptions>();
  CLI::App* sub = app.add_subcommand("simulate", "Closed-loop episodes: the MPC with each predictor in a scenario");
  opts->config = AddConfigOption(
      sub, [opts](const ConfigFile& f) { LoadConfigSection(f, "closed_loop", opts->comparison); }, "closed_loop");
  sub->add_option("--scenario", opts->scenario,
                  "Built-in scenario (lane-change, emergency-braking), a scenario .json file, or all")
      ->capture_default_str();
  sub->add_option("--variant", opts->variant, VariantOptionHelp())->check(kVariantList)->capture_default_str();
  sub->add_option("--out", opts->out_dir, "Output folder: <out>/<scenario>/<variant>/ and <out>/summary.json")
      ->check(kWritableDir)
      ->check(CLI::Validator(SimulationOutputProblem, "FOLDER (new, or an earlier simulate result)", "ReplaceableOutput"))
      ->capture_default_str();
  sub->add_option("--models", opts->comparison.models, "Networks for lstm/nio: sim (lstm-sim, nio-sim) or ngsim")
      ->check(CLI::IsMember({"sim", "ngsim"}))
      ->capture_default_str();
  sub->add_option("--seed", opts->seed, "Sample this member of the scenario's randomised family (default: the base scenario)");
  AddVerbosityFlags(sub, opts->quiet, &opts->verbose);
  sub->footer(HelpFooter(
      "  safelane simulate                                  # both paper scenarios, all variants -> results/\n"
      "  safelane simulate --scenario emergency-braking --variant lstm --out out/\n"
      "  safelane simulate --scenario my-scenario.json --variant all --seed 7\n"
      "  safelane simulate --variant cv,lstm,mine=out/my-lstm.json     # a model file of one's own beside the built-ins\n"
      "  safelane simulate --config my.json --variant cv     # closed_loop section of a configuration file\n"
      "  safelane simulate --config out/summary.json --scenario emergency-braking --variant lstm --out rerun/"));
  sub->callback([opts, &run] { run = [opts] { return RunSimulate(*opts); }; });
});

}  // namespace safelane::cli
