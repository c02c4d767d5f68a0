// `safelane simulate` as a library call (safelane/experiment/simulation.hpp).
#include "safelane/experiment/simulation.hpp"

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/provenance_json.hpp"
#include "experiment/config_json.hpp"
#include "experiment/metrics_json.hpp"
#include "experiment/variant_json.hpp"
#include "safelane/core/error.hpp"
#include "safelane/core/io.hpp"
#include "safelane/prediction/nn.hpp"
#include "traffic/scenario_json.hpp"

namespace safelane {

namespace {

// The output folder as one folder name, whatever its spelling ("results/", "./results").
std::filesystem::path OutputFolder(const std::string& path) {
  std::filesystem::path out = std::filesystem::path(path).lexically_normal();
  if (out.filename().empty()) out = out.parent_path();  // a trailing slash
  return out;
}

}  // namespace

void SimulationOptions::Validate() const {
  if (seed < -1) throw InvalidParameter("seed", "must be >= 0 (or -1: the scenarios as given)");
  if (!out_dir.empty()) {
    if (const std::string why = SimulationOutputProblem(out_dir); !why.empty()) throw InvalidParameter("out_dir", why);
  }
  comparison.Validate();
}

std::string SimulationOutputProblem(const std::string& path) {
  namespace fs = std::filesystem;
  const fs::path out = OutputFolder(path);
  std::error_code ec;
  if (!fs::exists(out, ec) || (fs::is_directory(out, ec) && fs::is_empty(out, ec))) return {};
  if (fs::is_regular_file(out / "summary.json", ec)) {
    std::ifstream in(out / "summary.json");
    const nlohmann::json j = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
    if (j.is_object() && j.contains("scenarios") && j.contains("provenance")) return {};
  }
  return "'" + path + "' exists and is not a simulate result folder (the run replaces --out whole): choose a new folder or remove it";
}

SimulationResult RunSimulation(const std::vector<Scenario>& scenarios, const SimulationOptions& o,
                               const std::function<void(const Scenario&, const VariantSpec&)>& on_start,
                               const std::function<void(const Scenario&, const VariantRun&)>& on_run) {
  o.Validate();
  const ComparisonOptions& copt = o.comparison;
  SimulationResult r;
  // Every spec parsed and every model file read, every scenario checked and sampled, before
  // anything runs or is written.
  r.specs = ParseVariantSpecs(o.variants, copt);
  std::vector<std::string> variants;
  for (const VariantSpec& v : r.specs) variants.push_back(v.name);
  for (const Scenario& given : scenarios) {
    given.Validate();
    r.scenarios.push_back(o.seed >= 0 ? SampleScenario(given, static_cast<std::uint64_t>(o.seed)) : given);
  }
  // Atomic output: everything is written into <out>.partial and renamed to <out> when the run
  // is complete, so a stopped or failed run leaves no folder that looks complete. An existing
  // <out> is replaced whole only when it is an earlier simulate result (SimulationOutputProblem):
  // rerunning one variant into it no longer leaves the old variants' folders beside the new
  // one, and a folder of the user's is never removed.
  const bool write = !o.out_dir.empty();
  const std::filesystem::path out = write ? OutputFolder(o.out_dir) : std::filesystem::path();
  const std::filesystem::path staging = out.string() + ".partial";
  if (write) std::filesystem::remove_all(staging);
  const std::string dir = staging.string();
  nlohmann::json summary = {{"scenarios", nlohmann::json::object()}};
  for (const Scenario& s : r.scenarios) {
    r.runs.emplace_back();
    for (const VariantSpec& spec : r.specs) {
      if (on_start) on_start(s, spec);
      VariantRun run = RunVariant(s, spec, copt);
      if (write) WriteVariantOutputs(dir + "/" + s.name + "/" + spec.name, s, run, copt);
      nlohmann::json m = MetricsJson(run.metrics);
      m["predictor"] = run.predictor;
      m["variant_spec"] = VariantSpecJson(spec);
      m["status"] = run.episode.status;
      summary["scenarios"][s.name][spec.name] = m;
      if (on_run) on_run(s, run);
      r.runs.back().push_back(std::move(run));
    }
  }
  // The base scenario: member and seed null; a family member: its index and seed (the same).
  const nlohmann::json member = o.seed >= 0 ? nlohmann::json(o.seed) : nlohmann::json(nullptr);
  nlohmann::json variant_specs = nlohmann::json::object();  // kind, model file and its SHA-256 of each
  const nlohmann::json lc_planner_model = LcPlannerModelJson(copt);  // the same for every variant
  for (const VariantSpec& v : r.specs) {
    variant_specs[v.name] = VariantSpecJson(v);
    variant_specs[v.name]["lc_planner_model"] = lc_planner_model;
  }
  summary["settings"] = {{"models", copt.models}, {"member", member}, {"seed", member}, {"variants", variants},
                         {"variant_specs", variant_specs}};
  // The effective configuration: `safelane simulate --config <out>/summary.json` with the same
  // --scenario and --seed reruns this.
  summary["config"] = {{"closed_loop", ConfigToJson(copt)}};
  summary["scenario_definitions"] = nlohmann::json::object();
  for (const Scenario& s : r.scenarios) summary["scenario_definitions"][s.name] = ScenarioToJson(s);
  summary["provenance"] = ToJson(CurrentProvenance(nn::simd::InferenceKernelDescription()));
  r.summary_text = summary.dump(2) + '\n';
  if (write) {
    std::filesystem::create_directories(dir);
    WriteFileAtomically(dir + "/summary.json", [&](std::ostream& os) { os << r.summary_text; });
    std::filesystem::remove_all(out);  // an earlier result (SimulationOutputProblem), or nothing
    std::filesystem::rename(staging, out);
  }
  return r;
}

}  // namespace safelane
