#pragma once
// `safelane simulate` as a library call (docs/closed-loop.md, docs/python.md): closed-loop
// episodes of one or more scenarios with every variant, and, given an output folder, the files
// the command writes: per scenario and variant timeseries.csv, agents.csv, forecasts.csv,
// plan.csv and summary.json (WriteVariantOutputs), and the combined summary.json. The command
// and the Python package call this; it runs the same code for both.
#include <functional>
#include <string>
#include <vector>

#include "safelane/experiment/comparison.hpp"
#include "safelane/traffic/scenario.hpp"

namespace safelane {

/// What to run. Validate() names the bad field (these names).
struct SimulationOptions {
  /// Variant specs (ParseVariantSpec: "lstm", a registered name, "mine=out/my-lstm.json", or
  /// "all"); empty: the built-ins. Parsed, and model files read, before any episode runs.
  std::vector<std::string> variants;
  /// Output folder ("" = nothing written). Everything is written into OUT.partial and renamed
  /// to OUT when the run is complete; an existing OUT is replaced only when it is an earlier
  /// simulate result or an empty folder (SimulationOutputProblem), else InvalidParameter("out_dir").
  std::string out_dir;
  /// >= 0: run the member of each scenario's randomised family drawn with this seed
  /// (SampleScenario); -1: the scenarios as given.
  long long seed = -1;
  ComparisonOptions comparison;  ///< the closed loop of every variant
  void Validate() const;
};

/// The runs of a simulation and the combined summary.json's text.
struct SimulationResult {
  std::vector<Scenario> scenarios;             ///< as run (sampled when SimulationOptions::seed >= 0)
  std::vector<VariantSpec> specs;              ///< the variants, in order
  std::vector<std::vector<VariantRun>> runs;   ///< runs[scenario][variant]
  /// The combined summary.json: per scenario and variant the metrics, the settings, the
  /// effective configuration, the scenario definitions and the provenance (docs/data-formats.md).
  std::string summary_text;
};

/// Why `out_dir` may not be replaced by a run ("" when it may: it does not exist, is an empty
/// folder or holds an earlier simulate result, i.e. a summary.json with "scenarios" and
/// "provenance"). The run replaces the folder whole.
std::string SimulationOutputProblem(const std::string& out_dir);

/// Runs every scenario with every variant of `options` (scenarios in order, variants in order
/// within each). Bad options throw InvalidParameter naming the field, bad files InputError,
/// before any episode runs or any file is written. `on_start` and `on_run` (if given) are
/// called before and after each run (progress, verbose output).
SimulationResult RunSimulation(const std::vector<Scenario>& scenarios, const SimulationOptions& options,
                               const std::function<void(const Scenario&, const VariantSpec&)>& on_start = {},
                               const std::function<void(const Scenario&, const VariantRun&)>& on_run = {});

}  // namespace safelane
