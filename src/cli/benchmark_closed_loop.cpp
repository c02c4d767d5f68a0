// `safelane benchmark closed-loop`: Monte-Carlo over a scenario's randomised family
// (safelane/experiment/monte_carlo.hpp does the sweep: worker processes, journal, resume,
// shards, MPI). This file turns the flags into MonteCarloOptions, shows the progress and prints
// the tables of the result.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "cli/common_options.hpp"
#include "safelane/core/error.hpp"
#include "safelane/experiment/monte_carlo.hpp"

namespace safelane::cli {

namespace {

struct ClosedLoopBenchOptions {
  MonteCarloOptions sweep;
  std::string variant = "all";
  bool quiet = false;
  std::shared_ptr<ConfigState> config;
};

// A statistic of a variant's metric in an aggregated sweep (NaN where the file has null).
double MetricStat(const nlohmann::json& variant, const char* metric, const char* statistic) {
  const auto& x = variant["metrics"][metric][statistic];
  return x.is_null() ? NAN : x.get<double>();
}

// Per variant, the step with the most Ipopt iterations over the run (which member, when; the
// iteration counts do not depend on the machine) and the slowest episode against real time.
void PrintHardestSteps(const nlohmann::json& out, const std::vector<std::string>& variants) {
  if (!out.contains("episode_records")) return;
  for (const std::string& v : variants) {
    int most = -1, most_seed = 0, slow_seed = 0;
    double most_t = NAN, slowest = INFINITY;
    for (const auto& r : out["episode_records"]) {
      if (!r.contains("variants") || !r["variants"].contains(v)) continue;
      const auto& m = r["variants"][v];
      const int seed = r.value("seed", 0);
      if (m.contains("iterations_max") && m["iterations_max"].get<int>() > most) {
        most = m["iterations_max"].get<int>();
        most_seed = seed;
        most_t = m["iterations_max_t_s"].is_null() ? NAN : m["iterations_max_t_s"].get<double>();
      }
      if (m.contains("realtime_factor") && m["realtime_factor"].is_number() && m["realtime_factor"].get<double>() < slowest) {
        slowest = m["realtime_factor"].get<double>();
        slow_seed = seed;
      }
    }
    if (most < 0) continue;
    std::printf("%-8s hardest step: member %d, t = %.1f s, %d iterations; slowest episode: member %d, %.1fx real time\n",
                v.c_str(), most_seed, most_t, most, slow_seed, slowest);
  }
}

// The tables of `benchmark closed-loop`: risk, what it cost (efficiency and comfort,
// docs/closed-loop.md), and the deadline accounting against the 0.1 s control period (timing:
// machine-dependent).
void PrintSweepTables(const nlohmann::json& out, const std::vector<std::string>& variants) {
  std::printf("%-8s %10s %10s %16s %16s %16s %14s\n", "variant", "collisions", "fallbacks", "max RAI_gap mean",
              "mean RAI_gap", "min gap [m] med", "max dec [m/s2]");
  for (const std::string& v : variants) {
    const auto& V = out["variants"][v];
    std::printf("%-8s %10d %10d %16.3f %16.4f %16.2f %14.2f\n", v.c_str(), V["collisions"].get<int>(),
                V["fallbacks"].get<int>(), MetricStat(V, "max_rai_gap", "mean"), MetricStat(V, "mean_rai_gap", "mean"),
                MetricStat(V, "min_gap_m", "median"), MetricStat(V, "max_decel_mps2", "mean"));
  }
  std::printf("%-8s %13s %9s %14s %13s %12s %13s %13s %12s\n", "variant", "not completed", "reversed",
              "completion med", "time lost [s]", "min THW med", "max DRAC", "rms jerk", "jerk sign");
  std::printf("%-8s %13s %9s %14s %13s %12s %13s %13s %12s\n", "", "(of needed)", "", "[s]", "mean", "[s]",
              "mean [m/s2]", "mean [m/s3]", "chg/s mean");
  for (const std::string& v : variants) {
    const auto& V = out["variants"][v];
    const std::string not_completed = std::to_string(V["lane_change_not_completed"].get<int>()) + " / " +
                                      std::to_string(V["lane_change_needed"].get<int>());
    std::printf("%-8s %13s %9d %14.2f %13.2f %12.2f %13.2f %13.2f %12.2f\n", v.c_str(), not_completed.c_str(),
                V["lane_change_reversed"].get<int>(), MetricStat(V, "lane_change_completion_s", "median"),
                MetricStat(V, "time_lost_s", "mean"), MetricStat(V, "min_thw_s", "median"),
                MetricStat(V, "max_drac_mps2", "mean"), MetricStat(V, "rms_jerk_mps3", "mean"),
                MetricStat(V, "jerk_sign_changes_per_s", "mean"));
  }
  std::printf("%-8s %16s %16s %14s %16s %16s %12s %12s\n", "variant", "solve p99 [ms]", "p99.9 [ms]", "max [ms]",
              "steps > 50 %", "steps > 100 %", "real time", "iterations");
  std::printf("%-8s %16s %16s %14s %16s %16s %12s %12s\n", "", "median", "max", "max", "of period", "of period",
              "min [x]", "max");
  for (const std::string& v : variants) {
    const auto& V = out["variants"][v];
    const int episodes = V["episodes"].get<int>();
    std::printf("%-8s %16.1f %16.1f %14.1f %16.0f %16.0f %12.1f %12.0f\n", v.c_str(),
                MetricStat(V, "solve_ms_p99", "median"), MetricStat(V, "solve_ms_p999", "max"),
                MetricStat(V, "solve_ms_max", "max"), MetricStat(V, "steps_over_half_period", "mean") * episodes,
                MetricStat(V, "steps_over_period", "mean") * episodes, MetricStat(V, "realtime_factor", "min"),
                MetricStat(V, "iterations_max", "max"));
  }
  PrintHardestSteps(out, variants);
}

// The flag behind each field of MonteCarloOptions, for the library's messages.
// MonteCarloOptions' field names -> this command's flags, for the library's messages: the field
// at fault, and the fields a message names (snake_case names only: plain words such as "seed"
// may be words of the text).
InvalidParameter AsFlag(const InvalidParameter& e) {
  static const std::map<std::string, std::string> flags = {
      {"scenario", "--scenario"}, {"episodes", "--episodes"}, {"seed", "--seed"},       {"variants", "--variant"}, {"variant", "--variant"},
      {"jobs", "--jobs"},         {"shard", "--shard"},       {"resume", "--resume"},   {"duration_s", "--duration"},
      {"max_new_episodes", "--max-new-episodes"},           {"result_path", "--json"}};
  const auto it = flags.find(e.field());
  if (it == flags.end()) return e;
  std::string why = e.what();
  why.erase(0, e.field().size() + 2);
  for (const auto& [field, flag] : flags) {
    if (field.find('_') == std::string::npos) continue;
    for (std::size_t at = why.find(field); at != std::string::npos; at = why.find(field, at + flag.size()))
      why.replace(at, field.size(), flag);
  }
  return InvalidParameter(it->second, why);
}

int RunBenchmark(ClosedLoopBenchOptions& o) {
  if (o.config) o.config->Check();
  try {
    o.sweep.variants = SplitVariantList(o.variant);  // parsed, and model files read, by RunMonteCarlo
  } catch (const InvalidParameter& e) {
    throw AsFlag(e);
  }
  const bool tty = !o.quiet && isatty(STDERR_FILENO);
  const auto progress = [tty](const MonteCarloProgress& g) {
    if (!tty) return;
    const double left = g.elapsed_s / g.new_done * (g.to_run - g.new_done);
    std::fprintf(stderr, "\r%s: %zu/%zu episodes, %.0f s elapsed, ~%.0f s left   ", g.scenario.c_str(), g.recorded,
                 g.expected, g.elapsed_s, left);
  };
  MonteCarloOutcome r;
  try {
    r = RunMonteCarlo(o.sweep, progress);
  } catch (const InvalidParameter& e) {
    throw AsFlag(e);
  }
  if (r.state == MonteCarloOutcome::State::kPeerRank) return kExitOk;  // rank 0 writes the result
  if (tty && r.new_episodes > 0) std::fprintf(stderr, "\n");
  if (r.state == MonteCarloOutcome::State::kStopped) {
    std::fprintf(stderr,
                 "%s: stopped after %zu new episode(s) (--max-new-episodes): %zu of %zu recorded in %s; run again with "
                 "--resume to continue. No result file is written until the sweep is complete.\n",
                 r.scenario.c_str(), r.new_episodes, r.recorded, r.expected, r.journal_path.c_str());
    return kExitFailure;
  }
  if (!o.quiet) {
    if (r.state == MonteCarloOutcome::State::kShardWritten) {
      std::printf("%s, shard %s: %zu of %d episodes (seed %lld), %.1f s -> %s (combine with safelane merge)\n",
                  r.scenario.c_str(), o.sweep.shard.c_str(), r.recorded, o.sweep.episodes, o.sweep.seed, r.wall_s,
                  o.sweep.result_path.c_str());
    } else {
      std::printf("%s, %d episodes (seed %lld), %d process(es)%s, %.1f s\n", r.scenario.c_str(), o.sweep.episodes,
                  o.sweep.seed, r.processes, r.mpi_ranks > 1 ? " (MPI ranks)" : "", r.wall_s);
      if (r.resumed > 0) std::printf("resumed: %zu episode(s) from the journal, %zu run now\n", r.resumed, r.new_episodes);
      PrintSweepTables(nlohmann::json::parse(r.result_text), r.variants);
    }
    for (const std::string& e : r.errors) std::printf("error: %s\n", e.c_str());
  }
  return r.errors.empty() ? kExitOk : kExitFailure;
}
}  // namespace

static const SubcommandRegistrar kBenchClosedLoop("benchmark closed-loop", [](CLI::App& app, Runner& run) {
  CLI::App* bench = GetOrAddSubcommand(app, "benchmark", "Benchmarks: MPC solve speed, closed-loop Monte-Carlo, ...");
  auto opts = std::make_shared<ClosedLoopBenchOptions>();
  CLI::App* sub = bench->add_subcommand("closed-loop", "Monte-Carlo over a scenario's randomised family, every variant");
  opts->config = AddConfigOption(
      sub,
      [opts](const ConfigFile& f) {
        LoadConfigSection(f, "closed_loop", opts->sweep.comparison);
      },
      "closed_loop");
  sub->add_option("--scenario", opts->sweep.scenario, "Scenario with a family: name or .json file")->capture_default_str();
  sub->add_option("--episodes", opts->sweep.episodes, "Number of sampled episodes")->capture_default_str();
  sub->add_option("--seed", opts->sweep.seed, "Episode i uses seed + i")->capture_default_str();
  sub->add_option("--jobs", opts->sweep.jobs, "Worker processes")->capture_default_str();
  sub->add_option("--json", opts->sweep.result_path,
                  "Write the aggregated result with every episode's record here, the records also as CSV in "
                  "FILE.episodes.csv (journal: FILE.partial.jsonl)")->check(kWritableFile);
  sub->add_option("--models", opts->sweep.comparison.models, "Networks for lstm/nio: sim or ngsim")
      ->check(CLI::IsMember({"sim", "ngsim"}))
      ->capture_default_str();
  sub->add_option("--variant", opts->variant, VariantOptionHelp())->check(kVariantList)->capture_default_str();
  AddVerbosityFlags(sub, opts->quiet);
  sub->add_option("--duration", opts->sweep.duration_s, "Episode duration [s] instead of the scenario's (0 = the scenario's)")
      ->capture_default_str();
  sub->add_option("--shard", opts->sweep.shard, "Run shard I of N (episodes i with i mod N == I); --json gets a partial result")
      ->capture_default_str();
  sub->add_flag("--resume", opts->sweep.resume, "Continue from the journal FILE.partial.jsonl of --json FILE");
  sub->add_option("--max-new-episodes", opts->sweep.max_new_episodes,
                  "Stop after this many new episodes, keeping them in the journal (0 = run all)")
      ->capture_default_str();
  sub->footer("Examples:\n"
              "  safelane benchmark closed-loop --scenario emergency-braking --episodes 200 --seed 1 --jobs 2 --json mc.json\n"
              "  safelane benchmark closed-loop ... --json mc.json --resume          # after an interruption\n"
              "  safelane benchmark closed-loop --variant cv,lstm,mine=out/my-lstm.json --episodes 20 --json mc.json\n"
              "  safelane benchmark closed-loop ... --shard 3/8 --json mc-3.json     # then: safelane merge mc.json mc-*.json\n"
              "  mpirun -np 4 safelane benchmark closed-loop ... --json mc.json      # built with SAFELANE_WITH_MPI\n"
              "With --json FILE, finished episodes are journalled in FILE.partial.jsonl; FILE appears only when the\n"
              "sweep is complete (docs/scaling.md).\n"
              "  safelane benchmark closed-loop --config my.json ...                 # closed_loop section (docs/configuration.md)\n"
              "Exit codes: 0 ok, 1 run failed (or stopped by --max-new-episodes), 2 bad command line, 3 bad input file or value.");
  sub->callback([opts, &run] { run = [opts] { return RunBenchmark(*opts); }; });
});

}  // namespace safelane::cli
