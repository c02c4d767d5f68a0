// The Monte-Carlo sweep (safelane/experiment/monte_carlo.hpp). Phases: the sweep prepared and
// checked (PrepareSweep), the episodes planned (journal, resume, shard), run in worker processes
// or on MPI ranks and journalled as they arrive, then the shard's partial result or the
// aggregated sweep written.
#include "experiment/metrics_json.hpp"
#include "traffic/scenario_json.hpp"
#include "safelane/experiment/monte_carlo.hpp"

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "core/provenance_json.hpp"
#include "experiment/mpi_session.hpp"
#include "experiment/sweep.hpp"
#include "experiment/variant_json.hpp"
#include "experiment/worker_processes.hpp"
#include "safelane/core/error.hpp"
#include "safelane/core/io.hpp"
#include "safelane/core/version.hpp"
#include "experiment/config_json.hpp"
#include "safelane/prediction/nn.hpp"
#include "safelane/prediction/predictors.hpp"

namespace safelane {

void MonteCarloOptions::Validate() const {
  if (episodes < 1 || episodes > 1000000) throw InvalidParameter("episodes", "must be in [1, 1000000]");
  if (jobs < 1 || jobs > 256) throw InvalidParameter("jobs", "must be in [1, 256]");
  if (seed < 0) throw InvalidParameter("seed", "must be >= 0");
  if (max_new_episodes < 0) throw InvalidParameter("max_new_episodes", "must be >= 0");
  if (duration_s != 0.0 && !(duration_s > 0.0 && duration_s <= 3600.0))
    throw InvalidParameter("duration_s", "must be in (0, 3600] s");
  const ShardSpec spec = ShardSpec::Parse(shard, "shard");
  if (result_path.empty() && !spec.whole()) throw InvalidParameter("shard", "needs result_path (the shard's partial result is written there)");
  if (result_path.empty() && resume) throw InvalidParameter("resume", "needs result_path (the journal is kept beside it, its name with .partial.jsonl added)");
  if (result_path.empty() && max_new_episodes > 0)
    throw InvalidParameter("max_new_episodes", "needs result_path (its journal keeps the episodes run)");
  comparison.Validate("comparison");  // the variants' specs are parsed (their files read) by RunMonteCarlo
}

namespace {

// What defines a sweep, checked before any episode runs or any file is written: the family, the
// variants, the effective configuration, and the identity a journal must match to be resumed.
struct PreparedSweep {
  Scenario base;
  std::vector<VariantSpec> specs;
  std::vector<std::string> variants;  ///< the specs' names
  ShardSpec shard;
  nlohmann::json scenario_definition;
  nlohmann::json config;  ///< {"closed_loop": ...}: recorded, and part of the identity
  SweepIdentity id;
};

// The family, shortened to duration_s when given. Its members must fit in the shorter episode
// (its lane request and events): the first member is drawn now, so that a duration too short is
// refused with the reason before any episode runs or any file is written.
Scenario ResolveFamily(const MonteCarloOptions& o) {
  Scenario base = ResolveScenario(o.scenario);
  if (!base.family) throw InvalidParameter("scenario", "scenario \"" + base.name + "\" has no randomised family");
  if (o.duration_s > 0.0) {
    if (o.duration_s < base.time_step_s) throw InvalidParameter("duration_s", "must be at least one time step");
    base.duration_s = o.duration_s;
    try {
      SampleScenario(base, static_cast<std::uint64_t>(o.seed));
    } catch (const InputError& e) {
      std::ostringstream d;
      d << o.duration_s;
      throw InvalidParameter("duration_s", "the scenario's family does not fit in " + d.str() + " s: " + e.what());
    }
  }
  return base;
}

PreparedSweep PrepareSweep(const MonteCarloOptions& o) {
  o.Validate();
  PreparedSweep p;
  p.shard = ShardSpec::Parse(o.shard, "shard");
  p.base = ResolveFamily(o);
  // Every spec parsed and its model file loaded now: a bad spec or file fails before anything is written.
  try {
    p.specs = ParseVariantSpecs(o.variants, o.comparison);
  } catch (const InvalidParameter& e) {
    if (e.field() != "variant") throw;
    throw InvalidParameter("variants", std::string(e.what()).substr(e.field().size() + 2));
  }
  const std::string& models = o.comparison.models;
  const nlohmann::json lc_planner_model = LcPlannerModelJson(o.comparison);  // the same for every variant
  for (const VariantSpec& v : p.specs) {
    p.variants.push_back(v.name);
    nlohmann::json j = VariantSpecJson(v);
    // Where a built-in network's file is differs between machines (a build tree, an install):
    // its name in the model search path (docs/prediction.md, "Lookup by name") and its SHA-256.
    if (v.kind == VariantKind::kNetwork) j["model_file"] = std::filesystem::path(v.model_file).filename().string();
    j["lc_planner_model"] = lc_planner_model;
    p.id.variant_specs.push_back(std::move(j));
  }

  p.scenario_definition = ScenarioToJson(p.base);
  p.id.scenario = p.base.name;
  p.id.seed = o.seed;
  p.id.episodes = o.episodes;
  p.id.variants = p.variants;
  p.id.models = models;
  p.id.commit = GetBuildInfo().commit;
  // The effective configuration (docs/configuration.md): recorded in the result, and part of
  // the sweep's identity, so a journal of another configuration is not resumed.
  p.config = {{"closed_loop", ConfigToJson(o.comparison)}};
  p.id.SetConfig({{"scenario_definition", p.scenario_definition}, {"models", models}, {"variants", p.variants},
                  {"config", p.config}});
  return p;
}

/// One episode under every variant, as one JSON line.
std::string RunEpisodeLine(const Scenario& base, int index, long long seed, const std::vector<VariantSpec>& variants,
                           const ComparisonOptions& copt) {
  nlohmann::json line = {{"episode", index}, {"seed", seed + index}, {"variants", nlohmann::json::object()}};
  try {
    const Scenario s = SampleScenario(base, static_cast<std::uint64_t>(seed + index));
    line["sampled"] = SampledParametersJson(s);
    for (const VariantSpec& v : variants) {
      const VariantRun run = RunVariant(s, v, copt);
      nlohmann::json m = MetricsJson(run.metrics);
      m["status"] = run.episode.status;
      line["variants"][v.name] = m;
    }
  } catch (const std::exception& e) {
    line["error"] = e.what();
  }
  return line.dump() + "\n";
}

// Rank 0 opens (or resumes) the journal and lists the shard's episodes still to run (it deals
// them under MPI); under MPI every rank learns whether it failed. False when rank 0 failed (it
// reports why).
bool PlanEpisodes(const MonteCarloOptions& o, const PreparedSweep& p, MpiSession& mpi,
                  std::optional<SweepJournal>& journal, std::map<int, nlohmann::json>& done, std::vector<int>& todo) {
  bool failed = false;
  if (mpi.rank() == 0) {
    try {
      if (!o.result_path.empty()) {
        journal.emplace(o.result_path + ".partial.jsonl", p.id, p.shard, o.resume);
        done = journal->recorded();
      }
      for (int i : p.shard.Episodes(o.episodes))
        if (!done.count(i)) todo.push_back(i);
      if (o.max_new_episodes > 0 && static_cast<int>(todo.size()) > o.max_new_episodes) todo.resize(o.max_new_episodes);
    } catch (...) {
      failed = true;
      if (mpi.size() > 1) mpi.ShareFailure(failed);  // tell the other ranks before failing
      throw;
    }
  }
  if (mpi.size() > 1) mpi.ShareFailure(failed);
  return !failed;
}

// Under MPI, episodes are dealt on demand: rank 0 gives every other rank kMpiEpisodesAhead
// episodes, and one more for each record it gets back, so that a rank has its next episode
// while rank 0 answers (rank 0 runs episodes too, and answers between them); rank 0 runs the
// rest itself. Episodes of different lengths then keep every rank busy to the end, where a
// fixed round-robin share left ranks idle behind the one with the long episodes (docs/scaling.md).
constexpr int kMpiEpisodesAhead = 2;

void DealEpisodesAsRankZero(const std::vector<int>& todo, const MpiSession& mpi,
                            const std::function<std::string(int)>& run_episode,
                            const std::function<void(nlohmann::json)>& on_record) {
  std::size_t next = 0;
  std::vector<int> outstanding(static_cast<std::size_t>(mpi.size()), 0);
  int active = 0;
  for (int ahead = 0; ahead < kMpiEpisodesAhead; ++ahead)
    for (int r = 1; r < mpi.size(); ++r)
      if (next < todo.size()) {
        mpi.SendWork(r, todo[next++]);
        ++outstanding[static_cast<std::size_t>(r)];
      }
  for (int r = 1; r < mpi.size(); ++r) {
    if (outstanding[static_cast<std::size_t>(r)] == 0)
      mpi.SendWork(r, MpiSession::kNoMoreWork);
    else
      ++active;
  }
  // A record from rank r: kept, and r gets the next episode or, with none left and none of its
  // own outstanding, the end.
  const auto on_text = [&](const std::string& text, int r) {
    on_record(nlohmann::json::parse(text));
    int& left = outstanding[static_cast<std::size_t>(r)];
    --left;
    if (next < todo.size()) {
      mpi.SendWork(r, todo[next++]);
      ++left;
    } else if (left == 0) {
      mpi.SendWork(r, MpiSession::kNoMoreWork);
      --active;
    }
  };
  std::string text;
  int from = 0;
  while (next < todo.size() || active > 0) {
    while (mpi.TryReceiveRecord(text, from)) on_text(text, from);
    if (next < todo.size()) {
      on_record(nlohmann::json::parse(run_episode(todo[next++])));
    } else if (active > 0) {
      mpi.WaitRecord(text, from);
      on_text(text, from);
    }
  }
}

void RunDealtEpisodes(MpiSession& mpi, const std::function<std::string(int)>& run_episode) {
  std::vector<int> queue;
  for (;;) {
    if (queue.empty()) queue.push_back(mpi.WaitWork());
    if (queue.front() == MpiSession::kNoMoreWork) {
      mpi.FinishSends();  // complete already: rank 0 ends a rank only once it has all its records
      return;
    }
    const int episode = queue.front();
    queue.erase(queue.begin());
    mpi.SendRecord(run_episode(episode));
    for (int more; mpi.TryReceiveWork(more);) queue.push_back(more);
  }
}

// Runs the episodes of `todo`, under MPI dealt to the ranks on demand (rank 0 collects the
// records), else in `o.jobs` worker processes. Returns the number of worker processes (1 under
// MPI).
int RunEpisodes(const MonteCarloOptions& o, const std::vector<int>& todo, MpiSession& mpi,
                const std::function<std::string(int)>& run_episode,
                const std::function<void(nlohmann::json)>& on_record) {
  if (mpi.size() > 1) {
    if (mpi.rank() == 0)
      DealEpisodesAsRankZero(todo, mpi, run_episode, on_record);
    else
      RunDealtEpisodes(mpi, run_episode);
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
void WriteSweepFiles(const std::string& json_path, const std::string& text, const std::string& csv,
                     std::optional<SweepJournal>& journal) {
  WriteFileAtomically(EpisodeRecordsCsvPath(json_path), [&](std::ostream& os) { os << csv; });
  WriteFileAtomically(json_path, [&](std::ostream& os) { os << text; });
  if (journal) journal->Remove();
}

// The shard's partial result or the aggregated sweep, with what they were made with.
std::string ResultText(const MonteCarloOptions& o, const PreparedSweep& p, const std::map<int, nlohmann::json>& done,
                       const nlohmann::json& execution) {
  const nlohmann::json provenance = ToJson(CurrentProvenance(nn::simd::InferenceKernelDescription()));
  // A wall-clock limit on the MPC (closed_loop.controller.mpc.ipopt.max_wall_time_s) makes the
  // episodes depend on the machine's speed; time-limited steps are in each variant's mpc_faults.
  const bool depends_on_wall_clock = o.comparison.controller.mpc.ipopt.DependsOnWallClock();
  if (!p.shard.whole()) {
    nlohmann::json part = ShardResultJson(p.id, p.shard, p.scenario_definition, done, provenance, execution);
    part["config"] = p.config;
    part["depends_on_wall_clock"] = depends_on_wall_clock;
    return part.dump(1) + '\n';
  }
  nlohmann::json out = AggregateSweep(p.id, p.scenario_definition, done);
  out["provenance"] = provenance;
  out["config"] = p.config;  // rerun: --config <this file> with the same flags
  out["depends_on_wall_clock"] = depends_on_wall_clock;
  out["execution"] = execution;
  out["wall_s"] = execution.at("wall_s");
  return SweepResultText(out);
}

}  // namespace

MonteCarloOutcome RunMonteCarlo(const MonteCarloOptions& o, const std::function<void(const MonteCarloProgress&)>& on_progress) {
  const PreparedSweep p = PrepareSweep(o);
  MpiSession mpi;
  if (mpi.size() > 1 && o.jobs > 1)
    throw InvalidParameter("jobs", "under mpirun every rank is one process: use mpirun -np K instead of worker processes");
  const auto start = std::chrono::steady_clock::now();
  const auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  std::optional<SweepJournal> journal;
  std::map<int, nlohmann::json> done;
  std::vector<int> todo;
  MonteCarloOutcome out;
  out.scenario = p.base.name;
  out.variants = p.variants;
  out.mpi_ranks = mpi.size();
  if (!PlanEpisodes(o, p, mpi, journal, done, todo))
    throw std::runtime_error("rank 0 failed before the sweep started");  // rank 0 reports why
  out.resumed = done.size();
  out.expected = p.shard.Episodes(o.episodes).size();
  if (journal) out.journal_path = journal->path();
  const auto on_record = [&](nlohmann::json j) {
    const int episode = j.at("episode").get<int>();
    if (journal) journal->Append(j);
    done[episode] = std::move(j);
    ++out.new_episodes;
    if (on_progress) on_progress({p.base.name, done.size(), out.expected, out.new_episodes, todo.size(), elapsed()});
  };
  const int jobs = RunEpisodes(o, todo, mpi,
                               [&](int i) { return RunEpisodeLine(p.base, i, o.seed, p.specs, o.comparison); }, on_record);
  out.processes = mpi.size() > 1 ? mpi.size() : jobs;
  if (mpi.rank() != 0) {
    out.state = MonteCarloOutcome::State::kPeerRank;
    return out;
  }
  out.recorded = done.size();
  if (out.new_episodes != todo.size())
    throw std::runtime_error("only " + std::to_string(out.new_episodes) + " of " + std::to_string(todo.size()) +
                             " episodes reported");
  out.wall_s = elapsed();
  if (done.size() != out.expected) {
    out.state = MonteCarloOutcome::State::kStopped;
    return out;
  }
  for (const auto& [i, j] : done)
    if (j.contains("error")) out.errors.push_back("episode " + std::to_string(i) + ": " + j["error"].get<std::string>());
  const nlohmann::json execution = ExecutionJson(jobs, mpi, p.shard, out.resumed, out.new_episodes, out.wall_s);
  out.result_text = ResultText(o, p, done, execution);
  out.episodes_csv = EpisodeRecordsCsv(p.variants, done);
  out.state = p.shard.whole() ? MonteCarloOutcome::State::kComplete : MonteCarloOutcome::State::kShardWritten;
  if (!o.result_path.empty()) WriteSweepFiles(o.result_path, out.result_text, out.episodes_csv, journal);
  return out;
}

}  // namespace safelane
