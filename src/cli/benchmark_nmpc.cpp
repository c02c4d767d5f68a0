// `safelane benchmark nmpc`: the NMPC reference problem (NMPC-BENCHMARK.md) and the toolkit's
// default dynamic-bicycle problem, each as repeated cold t0 = 0 solves and as a closed loop with
// warm and with cold starts. Prints a table and writes JSON (iterations, objective, status,
// solve time median / p90 / p99 / max, evaluation vs solver time, machine, commit).
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "cli/common_options.hpp"
#include "control/nmpc_problems.hpp"
#include "safelane/core/error.hpp"
#include "safelane/core/io.hpp"
#include "safelane/core/version.hpp"

namespace safelane::cli {

namespace {

struct NmpcBenchOptions {
  std::string json_path;
  int steps = 100;
  int cold_repeats = 50;
  std::string only = "all";
  std::string warm_start = "default";  ///< default (each problem's own) | primal | primal-dual
  bool quiet = false;
  std::vector<std::string> ipopt_options;  ///< name=value, applied to both problems
  bool ipopt_defaults = false;             ///< Ipopt's own values for the options the toolkit tunes
  double time_limit_s = kNoWallClockLimit_s;  ///< --time-limit-s: a controller's wall-clock limit on every solve
  std::shared_ptr<ConfigState> config;
  nlohmann::json ipopt_overrides = nlohmann::json::object();  ///< --config's ipopt section, as given
};

// "name=value": an integer if it parses as one, else a number, else a string.
void ApplyIpoptOption(const std::string& spec, IpoptSettings& ip) {
  const auto eq = spec.find('=');
  if (eq == std::string::npos || eq == 0) throw InvalidParameter("--ipopt", "expected name=value, got '" + spec + "'");
  const std::string name = spec.substr(0, eq), value = spec.substr(eq + 1);
  char* end = nullptr;
  const long i = std::strtol(value.c_str(), &end, 10);
  if (!value.empty() && *end == '\0') {
    ip.integer_options.emplace_back(name, static_cast<int>(i));
    return;
  }
  const double d = std::strtod(value.c_str(), &end);
  if (!value.empty() && *end == '\0') {
    ip.numeric_options.emplace_back(name, d);
    return;
  }
  ip.string_options.emplace_back(name, value);
}

nlohmann::json ToJson(const MpcRunSummary& r) {
  nlohmann::json statuses = nlohmann::json::object();
  for (const auto& [name, count] : r.statuses) statuses[name] = count;
  return {{"solves", r.solves},
          {"solved", r.solved},
          {"fallbacks", r.fallbacks},
          {"status", r.status},
          {"statuses", statuses},
          {"iterations_median", r.iterations_median},
          {"iterations_max", r.iterations_max},
          {"iterations_total", r.iterations_total},
          {"iterations_first", r.iterations_first},
          {"objective", r.objective},
          {"solve_ms", {{"median", r.solve_ms_median}, {"p90", r.solve_ms_p90}, {"p99", r.solve_ms_p99},
                        {"max", r.solve_ms_max}, {"min", r.solve_ms_min}}},
          {"eval_ms_median", r.eval_ms_median},
          {"cpu_ms_mean", r.cpu_ms_mean},
          {"eval_fraction", r.eval_fraction},
          {"max_safety_violation", r.max_safety_violation},
          {"max_constraint_violation", r.max_constraint_violation},
          {"over_controller_limit", r.over_controller_limit},
          {"over_period", r.over_period}};
}

// What in the file is a function of the problem and what of the machine's speed (docs/mpc.md,
// "What is reproducible").
nlohmann::json ReproducibilityJson(bool depends_on_wall_clock) {
  return {{"depends_on_wall_clock", depends_on_wall_clock},
          {"machine_independent",
           depends_on_wall_clock
               ? nlohmann::json::array()
               : nlohmann::json{"solves", "solved", "fallbacks", "status", "statuses", "iterations_median",
                                "iterations_max", "iterations_total", "iterations_first", "objective",
                                "max_safety_violation", "max_constraint_violation", "final_state_closed_loop_warm"}},
          {"timing", {"solve_ms", "eval_ms_median", "cpu_ms_mean", "eval_fraction", "over_controller_limit",
                      "over_period"}}};
}

void Print(const std::string& name, const MpcBenchmarkCases& c) {
  std::cout << name << "\n";
  const std::pair<const char*, const MpcRunSummary*> runs[] = {
      {"cold", &c.cold}, {"closed_loop_warm", &c.closed_loop_warm}, {"closed_loop_cold", &c.closed_loop_cold}};
  for (const auto& [key, r] : runs) {
    std::cout << "  " << std::left << std::setw(17) << key << std::right << " solved " << r->solved << "/" << r->solves
              << "  iter med " << std::setw(4) << r->iterations_median << " max " << std::setw(4) << r->iterations_max
              << " total " << std::setw(5) << r->iterations_total
              << "  J " << std::setprecision(8) << r->objective << std::fixed << std::setprecision(3) << "  ms med "
              << r->solve_ms_median << " p90 " << r->solve_ms_p90 << " p99 " << r->solve_ms_p99 << " max "
              << r->solve_ms_max << "  eval " << 100.0 * r->eval_fraction << " %  over limit / period "
              << r->over_controller_limit << " / " << r->over_period << "  " << r->status << "\n"
              << std::defaultfloat;
  }
}

int RunNmpcBenchmark(const NmpcBenchOptions& o) {
  if (o.config) o.config->Check();
  if (o.steps < 1) throw InvalidParameter("--steps", "must be >= 1");
  if (o.cold_repeats < 1) throw InvalidParameter("--cold-repeats", "must be >= 1");
  if (!(o.time_limit_s > 0.0)) throw InvalidParameter("--time-limit-s", "must be > 0");
  // A limit from --config's ipopt section counts like --time-limit-s (the flag wins).
  double time_limit_s = o.time_limit_s;
  if (time_limit_s >= kNoWallClockLimit_s && o.ipopt_overrides.contains("max_wall_time_s"))
    time_limit_s = o.ipopt_overrides["max_wall_time_s"].get<double>();
  nlohmann::json out;
  std::vector<MpcScenario> scenarios;
  if (o.only == "all" || o.only == "reference") scenarios.push_back(NmpcReferenceScenario());
  if (o.only == "all" || o.only == "default") scenarios.push_back(NmpcDefaultScenario());
  if (!o.quiet) std::cout << MumpsBlasLine() << "\n";
  bool depends_on_wall_clock = false;
  for (MpcScenario& sc : scenarios) {
    for (MpcSettings* settings : {&sc.settings, &sc.closed_loop_settings}) {
      IpoptSettings& ip = settings->ipopt;
      if (!o.ipopt_overrides.empty()) {
        nlohmann::json root = nlohmann::json::object();
        root["ipopt"] = o.ipopt_overrides;
        const ConfigFile overrides = ConfigFileOf(o.config->path, root);
        LoadConfigSection(overrides, "ipopt", ip);  // only the keys the file gives
      }
      if (o.warm_start != "default") ip.warm_start_multipliers = o.warm_start == "primal-dual";
      if (o.ipopt_defaults) ip.UseIpoptDefaults();
      for (const std::string& spec : o.ipopt_options) ApplyIpoptOption(spec, ip);
    }
    const MpcBenchmarkCases c = RunMpcBenchmark(sc, o.steps, o.cold_repeats, time_limit_s);
    depends_on_wall_clock = depends_on_wall_clock || c.depends_on_wall_clock;
    if (!o.quiet) Print(sc.name, c);
    auto as_run = [&c](MpcSettings s) {  // the settings the solves ran with: the benchmark's limit
      s.ipopt.max_wall_time_s = c.wall_clock_limit_s;
      return ConfigToJson(s);
    };
    out[sc.name] = {{"cold", ToJson(c.cold)},
                    {"closed_loop_warm", ToJson(c.closed_loop_warm)},
                    {"closed_loop_cold", ToJson(c.closed_loop_cold)},
                    {"model", sc.dynamic_model ? "dynamic_bicycle" : "kinematic_bicycle"},
                    {"obstacles", sc.obstacles.size()},
                    {"horizon_steps", sc.settings.horizon_steps},
                    {"step_s", sc.settings.step_s},
                    {"wall_clock_limit_s", c.wall_clock_limit_s < kNoWallClockLimit_s ? nlohmann::json(c.wall_clock_limit_s)
                                                                                      : nlohmann::json(nullptr)},
                    {"deadlines", {{"controller_limit_s", c.deadlines.controller_limit_s},
                                   {"period_s", c.deadlines.period_s}}},
                    {"mpc_settings", as_run(sc.settings)},
                    {"closed_loop_mpc_settings", as_run(sc.closed_loop_settings)},
                    {"final_state_closed_loop_warm",
                     std::vector<double>(c.final_state_warm.data(), c.final_state_warm.data() + c.final_state_warm.size())}};
  }
  out["settings"] = {{"closed_loop_steps", o.steps}, {"cold_repeats", o.cold_repeats},
                     {"warm_start", o.warm_start}, {"ipopt_options", o.ipopt_options},
                     {"ipopt_defaults", o.ipopt_defaults},
                     {"time_limit_s", time_limit_s < kNoWallClockLimit_s ? nlohmann::json(time_limit_s) : nlohmann::json(nullptr)}};
  out["reproducibility"] = ReproducibilityJson(depends_on_wall_clock);
  // What --config set (each problem keeps its own Ipopt settings otherwise; the effective ones
  // are in <problem>.mpc_settings): rerun with --config <this file> and the same flags.
  out["config"] = {{"ipopt", o.ipopt_overrides}};
  out["provenance"] = ProvenanceJson();
  if (!o.json_path.empty()) {
    WriteFileAtomically(o.json_path, [&](std::ostream& os) { os << out.dump(2) << '\n'; });
    if (!o.quiet) std::cout << "wrote " << o.json_path << "\n";
  }
  bool all_ok = true;
  for (const MpcScenario& sc : scenarios)
    for (const char* key : {"cold", "closed_loop_warm", "closed_loop_cold"}) {
      const nlohmann::json& r = out[sc.name][key];
      // every solve either solved or fell back with a status: a failure only if neither
      all_ok = all_ok && r["solved"].get<int>() + r["fallbacks"].get<int>() >= r["solves"].get<int>();
    }
  return all_ok ? kExitOk : kExitFailure;
}

}  // namespace

static const SubcommandRegistrar kBenchmarkNmpc("benchmark nmpc", [](CLI::App& app, Runner& run) {
  CLI::App* bench = GetOrAddSubcommand(app, "benchmark", "Benchmarks that print figures and write JSON");
  auto opts = std::make_shared<NmpcBenchOptions>();
  CLI::App* sub = bench->add_subcommand("nmpc", "NMPC on Ipopt: reference problem and default dynamic-bicycle problem");
  opts->config = AddConfigOption(
      sub,
      [opts](const ConfigFile& f) {
        if (f.Has("ipopt")) opts->ipopt_overrides = ConfigRoot(f)["ipopt"];  // checked by LoadConfigFile
      },
      "ipopt: overrides applied to both problems");
  sub->add_option("--json", opts->json_path, "Write the results to this JSON file")->check(kWritableFile);
  sub->add_option("--steps", opts->steps, "Closed-loop steps per run")->capture_default_str();
  sub->add_option("--cold-repeats", opts->cold_repeats, "Repetitions of the cold t0 = 0 solve")->capture_default_str();
  sub->add_option("--only", opts->only, "Which problem")->check(CLI::IsMember({"all", "reference", "default"}))->capture_default_str();
  sub->add_option("--warm-start", opts->warm_start,
                  "Warm start: each problem's default (reference: primal, default problem: primal-dual), or force one")
      ->check(CLI::IsMember({"default", "primal", "primal-dual"}))
      ->capture_default_str();
  sub->add_option("--ipopt", opts->ipopt_options, "Extra Ipopt option name=value (repeatable), e.g. mumps_pivot_order=2");
  sub->add_option("--time-limit-s", opts->time_limit_s,
                  "Stop every solve at this wall time, as a controller would (default: no limit, so that "
                  "iterations, objectives and solved counts do not depend on the machine's speed; the result "
                  "file says when they do)");
  sub->add_flag("--ipopt-defaults", opts->ipopt_defaults,
                "Ipopt's own values for mumps_pivot_order, min_refinement_steps, constr_mult_init_max (for comparison)");
  AddVerbosityFlags(sub, opts->quiet);
  sub->footer(HelpFooter(
      "  safelane benchmark nmpc --json results/nmpc.json\n"
      "  safelane benchmark nmpc --only default --steps 50 --cold-repeats 10 --ipopt mumps_pivot_order=0\n"
      "  safelane benchmark nmpc --config ipopt.json --json tuned.json   # {\"ipopt\": {\"mu_strategy\": \"adaptive\"}}\n"
      "  safelane benchmark nmpc --only default --time-limit-s 0.08   # the controller's limit: machine-dependent\n"
      "Exit code 1 when some solve neither converged nor fell back."));
  sub->callback([opts, &run] { run = [opts] { return RunNmpcBenchmark(*opts); }; });
});

}  // namespace safelane::cli
