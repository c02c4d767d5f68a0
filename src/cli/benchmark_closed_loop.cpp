// `safelane benchmark closed-loop`: Monte-Carlo over a scenario's randomised family. Episode i
// runs the scenario sampled with seed + i under every variant; episodes are spread over worker
// processes (Ipopt is not thread-safe, so parallel work is in processes), each streaming one
// JSON line per finished episode to the parent, which orders them by episode index: the result
// does not depend on --jobs. With --json FILE the parent journals every finished episode in
// FILE.partial.jsonl (--resume reruns only the missing ones) and writes FILE atomically once
// the sweep is complete (with every episode's record, also as FILE.episodes.csv for a FILE.json);
// --shard I/N runs one shard and writes a partial result for
// `safelane merge`; under mpirun (a build with SAFELANE_WITH_MPI) the ranks share the episodes
// and rank 0 writes the result (docs/scaling.md).
#include <poll.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <thread>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <functional>
#include <filesystem>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>

#ifdef SAFELANE_WITH_MPI
#include <mpi.h>
#endif

#include "cli/commands.hpp"
#include "cli/common_options.hpp"
#include "cli/worker_processes.hpp"
#include "safelane/core/error.hpp"
#include "safelane/core/io.hpp"
#include "safelane/core/version.hpp"
#include "safelane/experiment/comparison.hpp"
#include "experiment/sweep.hpp"

namespace safelane::cli {

namespace {

struct ClosedLoopBenchOptions {
  std::string scenario = "lane-change";
  int episodes = 20;
  long long seed = 1;
  int jobs = 1;
  std::string json_path;
  std::string models = "sim";
  std::string variant = "all";
  bool quiet = false;
  double duration_s = 0.0;      ///< > 0: episode duration instead of the scenario's [s]
  std::string shard = "0/1";    ///< run shard I of N (episodes i with i mod N == I)
  bool resume = false;          ///< continue from the journal FILE.partial.jsonl
  int max_new_episodes = 0;     ///< > 0: stop after this many new episodes (the journal keeps them)
  ComparisonOptions comparison; ///< --config's closed_loop section (models: --models)
  std::shared_ptr<ConfigState> config;
};

/// Launched by mpirun/mpiexec (OpenMPI, MPICH or a PMIx launcher) with more than one process?
int LauncherWorldSize() {
  for (const char* var : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE"})
    if (const char* v = std::getenv(var)) return std::max(1, std::atoi(v));
  return std::getenv("PMIX_RANK") ? 2 : 1;
}

#ifdef SAFELANE_WITH_MPI
// The profiling names (PMPI_*, part of the MPI standard) on purpose: Ipopt's sequential MUMPS
// (libdmumps_seq, linked before libmpi) exports dummy C symbols MPI_Init etc., which would
// otherwise be called instead of OpenMPI's. Only libmpi defines the PMPI_* names.
#define SAFELANE_MPI(fn) PMPI_##fn
#endif

/// MPI for the duration of one sweep: initialised only when the process was started by an MPI
/// launcher, so that the ordinary single-process CLI never touches MPI.
class MpiSession {
 public:
  MpiSession() {
#ifdef SAFELANE_WITH_MPI
    if (LauncherWorldSize() > 1) {
      SAFELANE_MPI(Init)(nullptr, nullptr);
      active_ = true;
      SAFELANE_MPI(Comm_rank)(MPI_COMM_WORLD, &rank_);
      SAFELANE_MPI(Comm_size)(MPI_COMM_WORLD, &size_);
    }
#else
    if (LauncherWorldSize() > 1)
      throw std::runtime_error(
          "started by an MPI launcher with several processes, but this safelane was built without MPI "
          "(configure with -DSAFELANE_WITH_MPI=ON and Debian's libopenmpi-dev): every process would run the whole sweep");
#endif
  }
  ~MpiSession() {
#ifdef SAFELANE_WITH_MPI
    if (!active_) return;
    // A failure in the middle of the sweep: peers may wait for this rank, so stop them all.
    if (std::uncaught_exceptions() > 0 && !failure_shared_) SAFELANE_MPI(Abort)(MPI_COMM_WORLD, 1);
    SAFELANE_MPI(Finalize)();
#endif
  }
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
  int rank() const { return rank_; }
  int size() const { return size_; }

#ifdef SAFELANE_WITH_MPI
  static constexpr int kTagRecord = 1, kTagDone = 2;
  /// Rank 0's list (or -1 for "failed before the start") to every rank.
  void Broadcast(std::vector<int>& todo, bool& failed) {
    int n = failed ? -1 : static_cast<int>(todo.size());
    SAFELANE_MPI(Bcast)(&n, 1, MPI_INT, 0, MPI_COMM_WORLD);
    failed = n < 0;
    failure_shared_ = failed;  // every rank knows: all can finalise normally
    if (failed) return;
    todo.resize(static_cast<std::size_t>(n));
    if (n > 0) SAFELANE_MPI(Bcast)(todo.data(), n, MPI_INT, 0, MPI_COMM_WORLD);
  }
  void Send(const std::string& text, int tag) const {
    SAFELANE_MPI(Send)(text.data(), static_cast<int>(text.size()), MPI_CHAR, 0, tag, MPI_COMM_WORLD);
  }
  /// Rank 0: receives records until every other rank said it is done (block) or none is waiting.
  void Receive(bool block, int& ranks_done, const std::function<void(const std::string&)>& on_record) const {
    while (ranks_done < size_ - 1) {
      MPI_Status st;
      int flag = 0;
      SAFELANE_MPI(Iprobe)(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
      if (!flag && !block) return;
      if (!flag) {
        // Waiting for the other ranks: MPI_Probe would poll in a loop on a core (Open MPI's
        // progress engine spins), taking it from a rank that still runs episodes on a
        // machine with no core to spare. A millisecond's sleep between polls costs nothing
        // against episodes of seconds.
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
        continue;
      }
      int n = 0;
      SAFELANE_MPI(Get_count)(&st, MPI_CHAR, &n);
      std::string buf(static_cast<std::size_t>(n), '\0');
      SAFELANE_MPI(Recv)(buf.data(), n, MPI_CHAR, st.MPI_SOURCE, st.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      if (st.MPI_TAG == kTagDone)
        ++ranks_done;
      else
        on_record(buf);
    }
  }
#endif

 private:
  bool active_ = false;
  bool failure_shared_ = false;
  int rank_ = 0, size_ = 1;
};

/// One episode under every variant, as one JSON line.
std::string RunEpisodeLine(const Scenario& base, int index, const ClosedLoopBenchOptions& o,
                           const std::vector<std::string>& variants, const ComparisonOptions& copt) {
  nlohmann::json line = {{"episode", index}, {"seed", o.seed + index}, {"variants", nlohmann::json::object()}};
  try {
    const Scenario s = SampleScenario(base, static_cast<std::uint64_t>(o.seed + index));
    line["sampled"] = SampledParametersJson(s);
    for (const std::string& v : variants) {
      const VariantRun run = RunVariant(s, v, copt);
      nlohmann::json m = MetricsJson(run.metrics);
      m["status"] = run.episode.status;
      line["variants"][v] = m;
    }
  } catch (const std::exception& e) {
    line["error"] = e.what();
  }
  return line.dump() + "\n";
}

// A statistic of a variant's metric in an aggregated sweep (NaN where the file has null).
double MetricStat(const nlohmann::json& variant, const char* metric, const char* statistic) {
  const auto& x = variant["metrics"][metric][statistic];
  return x.is_null() ? NAN : x.get<double>();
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
  std::printf("%-8s %16s %16s %14s %16s %16s\n", "variant", "solve p99 [ms]", "p99.9 [ms]", "max [ms]",
              "steps > 50 %", "steps > 100 %");
  std::printf("%-8s %16s %16s %14s %16s %16s\n", "", "median", "max", "max", "of period", "of period");
  for (const std::string& v : variants) {
    const auto& V = out["variants"][v];
    const int episodes = V["episodes"].get<int>();
    std::printf("%-8s %16.1f %16.1f %14.1f %16.0f %16.0f\n", v.c_str(), MetricStat(V, "solve_ms_p99", "median"),
                MetricStat(V, "solve_ms_p999", "max"), MetricStat(V, "solve_ms_max", "max"),
                MetricStat(V, "steps_over_half_period", "mean") * episodes,
                MetricStat(V, "steps_over_period", "mean") * episodes);
  }
}

// What defines a sweep, checked before any episode runs or any file is written: the family, the
// variants, the effective configuration, and the identity a journal must match to be resumed.
struct PreparedSweep {
  Scenario base;
  std::vector<std::string> variants;
  ComparisonOptions comparison;
  ShardSpec shard;
  nlohmann::json scenario_definition;
  nlohmann::json config;  ///< {"closed_loop": ...}: recorded, and part of the identity
  SweepIdentity id;
};

// The flags' values, and the shard they name.
ShardSpec ValidateSweepFlags(const ClosedLoopBenchOptions& o) {
  if (o.episodes < 1 || o.episodes > 1000000) throw InvalidParameter("--episodes", "must be in [1, 1000000]");
  if (o.jobs < 1 || o.jobs > 256) throw InvalidParameter("--jobs", "must be in [1, 256]");
  if (o.seed < 0) throw InvalidParameter("--seed", "must be >= 0");
  if (o.max_new_episodes < 0) throw InvalidParameter("--max-new-episodes", "must be >= 0");
  if (o.duration_s != 0.0 && !(o.duration_s > 0.0 && o.duration_s <= 3600.0))
    throw InvalidParameter("--duration", "must be in (0, 3600] s");
  const ShardSpec shard = ShardSpec::Parse(o.shard);
  if (o.json_path.empty() && !shard.whole()) throw InvalidParameter("--shard", "needs --json FILE for the shard's partial result");
  if (o.json_path.empty() && o.resume) throw InvalidParameter("--resume", "needs --json FILE (the journal is FILE.partial.jsonl)");
  if (o.json_path.empty() && o.max_new_episodes > 0)
    throw InvalidParameter("--max-new-episodes", "needs --json FILE (the journal keeps the episodes run)");
  return shard;
}

// The family, shortened to --duration when given. Its members must fit in the shorter episode
// (its lane request and events): the first member is drawn now, so that a duration too short is
// refused with the reason before any episode runs or any file is written.
Scenario ResolveFamily(const ClosedLoopBenchOptions& o) {
  Scenario base = ResolveScenario(o.scenario);
  if (!base.family) throw InvalidParameter("--scenario", "scenario \"" + base.name + "\" has no randomised family");
  if (o.duration_s > 0.0) {
    if (o.duration_s < base.time_step_s) throw InvalidParameter("--duration", "must be at least one time step");
    base.duration_s = o.duration_s;
    try {
      SampleScenario(base, static_cast<std::uint64_t>(o.seed));
    } catch (const InputError& e) {
      throw InvalidParameter("--duration", "the scenario's family does not fit in " + CLI::detail::to_string(o.duration_s) +
                                               " s: " + e.what());
    }
  }
  return base;
}

PreparedSweep PrepareSweep(const ClosedLoopBenchOptions& o) {
  PreparedSweep p;
  p.shard = ValidateSweepFlags(o);
  p.base = ResolveFamily(o);
  p.variants = o.variant == "all" ? VariantNames() : std::vector<std::string>{o.variant};
  if (o.config) o.config->Check();
  p.comparison = o.comparison;
  p.comparison.models = o.models;
  p.comparison.Validate();
  for (const std::string& v : p.variants)
    if (v != "oracle") MakePredictor(VariantPredictorName(v, o.models));  // fail now on a missing model

  p.scenario_definition = ScenarioToJson(p.base);
  p.id.scenario = p.base.name;
  p.id.seed = o.seed;
  p.id.episodes = o.episodes;
  p.id.variants = p.variants;
  p.id.models = o.models;
  p.id.commit = GetBuildInfo().commit;
  // The effective configuration (docs/configuration.md): recorded in the result, and part of
  // the sweep's identity, so a journal of another configuration is not resumed.
  p.config = {{"closed_loop", ConfigToJson(p.comparison)}};
  p.id.SetConfig({{"scenario_definition", p.scenario_definition}, {"models", o.models}, {"variants", p.variants},
                  {"config", p.config}});
  return p;
}

// Rank 0 opens (or resumes) the journal and lists the shard's episodes still to run; under MPI
// the list reaches every rank. False when rank 0 failed (it reports why).
bool PlanEpisodes(const ClosedLoopBenchOptions& o, const PreparedSweep& p, MpiSession& mpi,
                  std::optional<SweepJournal>& journal, std::map<int, nlohmann::json>& done, std::vector<int>& todo) {
  bool failed = false;
  if (mpi.rank() == 0) {
    try {
      if (!o.json_path.empty()) {
        journal.emplace(o.json_path + ".partial.jsonl", p.id, p.shard, o.resume);
        done = journal->recorded();
      }
      for (int i : p.shard.Episodes(o.episodes))
        if (!done.count(i)) todo.push_back(i);
      if (o.max_new_episodes > 0 && static_cast<int>(todo.size()) > o.max_new_episodes) todo.resize(o.max_new_episodes);
    } catch (...) {
      failed = true;
#ifdef SAFELANE_WITH_MPI
      if (mpi.size() > 1) mpi.Broadcast(todo, failed);  // tell the other ranks before failing
#endif
      throw;
    }
  }
#ifdef SAFELANE_WITH_MPI
  if (mpi.size() > 1) mpi.Broadcast(todo, failed);
#else
  (void)mpi;
#endif
  return !failed;
}

// Runs the episodes of `todo`: under MPI rank r runs todo[r], todo[r + K], ... in its own
// process and rank 0 also receives the others' records; else in `o.jobs` worker processes.
// Returns the number of worker processes (1 under MPI).
int RunEpisodes(const ClosedLoopBenchOptions& o, const std::vector<int>& todo, MpiSession& mpi,
                const std::function<std::string(int)>& run_episode,
                const std::function<void(nlohmann::json)>& on_record) {
  if (mpi.size() > 1) {
#ifdef SAFELANE_WITH_MPI
    int ranks_done = 0;
    const auto on_text = [&](const std::string& text) { on_record(nlohmann::json::parse(text)); };
    for (std::size_t k = static_cast<std::size_t>(mpi.rank()); k < todo.size(); k += static_cast<std::size_t>(mpi.size())) {
      std::string line = run_episode(todo[k]);
      if (mpi.rank() == 0) {
        on_text(line);
        mpi.Receive(false, ranks_done, on_text);
      } else {
        mpi.Send(line, MpiSession::kTagRecord);
      }
    }
    if (mpi.rank() != 0) {
      mpi.Send("", MpiSession::kTagDone);
      return 1;
    }
    mpi.Receive(true, ranks_done, on_text);
#endif
    return 1;
  }
  if (todo.empty()) return 1;
  const int jobs = std::min<int>(o.jobs, static_cast<int>(todo.size()));
  RunInWorkers(todo, jobs, run_episode, on_record);
  return jobs;
}

// How the sweep ran: processes, shard, resumed and new episodes, wall time, and the peak resident
// memory [KiB, Linux ru_maxrss] of this process and of the largest finished worker.
nlohmann::json ExecutionJson(int jobs, const MpiSession& mpi, const ShardSpec& shard, std::size_t resumed,
                             std::size_t new_done, double wall_s) {
  rusage self{}, children{};
  getrusage(RUSAGE_SELF, &self);
  getrusage(RUSAGE_CHILDREN, &children);
  return {{"jobs", jobs},
          {"mpi_ranks", mpi.size()},
          {"shard", shard.ToString()},
          {"resumed_episodes", resumed},
          {"new_episodes", new_done},
          {"wall_s", wall_s},
          {"peak_rss_kib", self.ru_maxrss},
          {"peak_rss_kib_workers", children.ru_maxrss}};
}

// The records as a result file (a shard's partial result, or the aggregated sweep) and as CSV;
// the journal goes once both are written.
void WriteSweepFiles(const std::string& json_path, const std::string& text, const std::vector<std::string>& variants,
                     const std::map<int, nlohmann::json>& done, std::optional<SweepJournal>& journal) {
  WriteFileAtomically(EpisodeRecordsCsvPath(json_path), [&](std::ostream& os) { os << EpisodeRecordsCsv(variants, done); });
  WriteFileAtomically(json_path, [&](std::ostream& os) { os << text; });
  if (journal) journal->Remove();
}

// Phases: the sweep prepared and checked, the episodes planned (journal, resume, shard), run
// (workers or MPI ranks) and journalled as they arrive, then the shard's partial result or the
// aggregated sweep written and its tables printed.
int RunBenchmark(const ClosedLoopBenchOptions& o) {
  PreparedSweep p = PrepareSweep(o);
  MpiSession mpi;
  if (mpi.size() > 1 && o.jobs > 1)
    throw InvalidParameter("--jobs", "under mpirun every rank is one process: use mpirun -np K instead of --jobs");
  const auto start = std::chrono::steady_clock::now();
  std::optional<SweepJournal> journal;
  std::map<int, nlohmann::json> done;
  std::vector<int> todo;
  if (!PlanEpisodes(o, p, mpi, journal, done, todo)) return kExitFailure;  // rank 0 reports why
  const std::size_t resumed = done.size(), expected = p.shard.Episodes(o.episodes).size();
  const bool tty = !o.quiet && isatty(STDERR_FILENO) && mpi.rank() == 0;
  std::size_t new_done = 0;
  const auto on_record = [&](nlohmann::json j) {
    const int episode = j.at("episode").get<int>();
    if (journal) journal->Append(j);
    done[episode] = std::move(j);
    ++new_done;
    if (tty) {
      const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const double left = el / new_done * (todo.size() - new_done);
      std::fprintf(stderr, "\r%s: %zu/%zu episodes, %.0f s elapsed, ~%.0f s left   ", p.base.name.c_str(), done.size(),
                   expected, el, left);
    }
  };
  const int jobs = RunEpisodes(o, todo, mpi,
                               [&](int i) { return RunEpisodeLine(p.base, i, o, p.variants, p.comparison); }, on_record);
  if (mpi.rank() != 0) return kExitOk;  // rank 0 writes the result
  if (tty) std::fprintf(stderr, "\n");
  if (new_done != todo.size())
    throw std::runtime_error("only " + std::to_string(new_done) + " of " + std::to_string(todo.size()) +
                             " episodes reported");
  if (done.size() != expected) {
    std::fprintf(stderr,
                 "%s: stopped after %zu new episode(s) (--max-new-episodes): %zu of %zu recorded in %s; run again with "
                 "--resume to continue. No result file is written until the sweep is complete.\n",
                 p.base.name.c_str(), new_done, done.size(), expected, journal->path().c_str());
    return kExitFailure;
  }

  const nlohmann::json provenance = ProvenanceJson();
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const nlohmann::json execution = ExecutionJson(jobs, mpi, p.shard, resumed, new_done, wall_s);
  std::vector<std::string> errors;
  for (const auto& [i, j] : done)
    if (j.contains("error")) errors.push_back("episode " + std::to_string(i) + ": " + j["error"].get<std::string>());
  // A wall-clock limit on the MPC (closed_loop.controller.mpc.ipopt.max_wall_time_s) makes the
  // episodes depend on the machine's speed; time-limited steps are in each variant's mpc_faults.
  const bool depends_on_wall_clock = o.comparison.controller.mpc.ipopt.DependsOnWallClock();
  if (!p.shard.whole()) {
    nlohmann::json part = ShardResultJson(p.id, p.shard, p.scenario_definition, done, provenance, execution);
    part["config"] = p.config;
    part["depends_on_wall_clock"] = depends_on_wall_clock;
    WriteSweepFiles(o.json_path, part.dump(1) + '\n', p.variants, done, journal);
    if (!o.quiet) {
      std::printf("%s, shard %s: %zu of %d episodes (seed %lld), %.1f s -> %s (combine with safelane merge)\n",
                  p.base.name.c_str(), p.shard.ToString().c_str(), done.size(), o.episodes, o.seed, wall_s,
                  o.json_path.c_str());
      for (const std::string& e : errors) std::printf("error: %s\n", e.c_str());
    }
    return errors.empty() ? kExitOk : kExitFailure;
  }
  nlohmann::json out = AggregateSweep(p.id, p.scenario_definition, done);
  out["provenance"] = provenance;
  out["config"] = p.config;  // rerun: --config <this file> with the same flags
  out["depends_on_wall_clock"] = depends_on_wall_clock;
  out["execution"] = execution;
  out["wall_s"] = wall_s;
  if (!o.json_path.empty()) WriteSweepFiles(o.json_path, SweepResultText(out), p.variants, done, journal);
  if (!o.quiet) {
    std::printf("%s, %d episodes (seed %lld), %d process(es)%s, %.1f s\n", p.base.name.c_str(), o.episodes, o.seed,
                mpi.size() > 1 ? mpi.size() : jobs, mpi.size() > 1 ? " (MPI ranks)" : "", wall_s);
    if (resumed > 0) std::printf("resumed: %zu episode(s) from the journal, %zu run now\n", resumed, new_done);
    PrintSweepTables(out, p.variants);
    for (const std::string& e : errors) std::printf("error: %s\n", e.c_str());
  }
  return errors.empty() ? kExitOk : kExitFailure;
}
}  // namespace

static const SubcommandRegistrar kBenchClosedLoop("benchmark closed-loop", [](CLI::App& app, Runner& run) {
  CLI::App* bench = GetOrAddSubcommand(app, "benchmark", "Benchmarks: MPC solve speed, closed-loop Monte-Carlo, ...");
  auto opts = std::make_shared<ClosedLoopBenchOptions>();
  CLI::App* sub = bench->add_subcommand("closed-loop", "Monte-Carlo over a scenario's randomised family, every variant");
  opts->config = AddConfigOption(
      sub,
      [opts](const ConfigFile& f) {
        if (LoadConfigSection(f, "closed_loop", opts->comparison)) opts->models = opts->comparison.models;
      },
      "closed_loop");
  sub->add_option("--scenario", opts->scenario, "Scenario with a family: name or .json file")->capture_default_str();
  sub->add_option("--episodes", opts->episodes, "Number of sampled episodes")->capture_default_str();
  sub->add_option("--seed", opts->seed, "Episode i uses seed + i")->capture_default_str();
  sub->add_option("--jobs", opts->jobs, "Worker processes")->capture_default_str();
  sub->add_option("--json", opts->json_path,
                  "Write the aggregated result with every episode's record here, the records also as CSV in "
                  "FILE.episodes.csv (journal: FILE.partial.jsonl)")->check(kWritableFile);
  sub->add_option("--models", opts->models, "Networks for lstm/nio: sim or ngsim")
      ->check(CLI::IsMember({"sim", "ngsim"}))
      ->capture_default_str();
  sub->add_option("--variant", opts->variant, "lstm, nio, cv, oracle, or all")
      ->check(CLI::IsMember(VariantChoices(true)))
      ->capture_default_str();
  AddVerbosityFlags(sub, opts->quiet);
  sub->add_option("--duration", opts->duration_s, "Episode duration [s] instead of the scenario's (0 = the scenario's)")
      ->capture_default_str();
  sub->add_option("--shard", opts->shard, "Run shard I of N (episodes i with i mod N == I); --json gets a partial result")
      ->capture_default_str();
  sub->add_flag("--resume", opts->resume, "Continue from the journal FILE.partial.jsonl of --json FILE");
  sub->add_option("--max-new-episodes", opts->max_new_episodes,
                  "Stop after this many new episodes, keeping them in the journal (0 = run all)")
      ->capture_default_str();
  sub->footer("Examples:\n"
              "  safelane benchmark closed-loop --scenario emergency-braking --episodes 200 --seed 1 --jobs 2 --json mc.json\n"
              "  safelane benchmark closed-loop ... --json mc.json --resume          # after an interruption\n"
              "  safelane benchmark closed-loop ... --shard 3/8 --json mc-3.json     # then: safelane merge mc.json mc-*.json\n"
              "  mpirun -np 4 safelane benchmark closed-loop ... --json mc.json      # built with SAFELANE_WITH_MPI\n"
              "With --json FILE, finished episodes are journalled in FILE.partial.jsonl; FILE appears only when the\n"
              "sweep is complete (docs/scaling.md).\n"
              "  safelane benchmark closed-loop --config my.json ...                 # closed_loop section (docs/configuration.md)\n"
              "Exit codes: 0 ok, 1 run failed (or stopped by --max-new-episodes), 2 bad command line, 3 bad input file or value.");
  sub->callback([opts, &run] { run = [opts] { return RunBenchmark(*opts); }; });
});

}  // namespace safelane::cli
