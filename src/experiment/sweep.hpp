#pragma once
// Bookkeeping of a Monte-Carlo sweep (docs/scaling.md): what identifies a sweep, which episodes
// a shard runs, the journal that lets an interrupted sweep resume, the aggregation of episode
// records into the result file, and the merge of shard files into exactly that result.
//
// An episode record is the JSON object `{"episode": i, "seed": s, "variants": {v: metrics}}`
// (or with "error") that `safelane benchmark closed-loop` computes per episode.
#include <cstdint>
#include <cstdio>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "experiment/shards.hpp"
#include "safelane/core/checksum.hpp"

namespace safelane {



/// What makes two runs the same sweep: same scenario definition and settings, same seed and
/// episode count, same variants and models, same build. `config_hash` fingerprints
/// `config` (everything that changes an episode's result: the scenario definition, options).
struct SweepIdentity {
  std::string scenario;
  long long seed = 1;
  int episodes = 0;
  std::vector<std::string> variants;
  std::string models;
  std::string commit;       ///< build that runs the episodes (GetBuildInfo().commit)
  /// Per variant, in `variants` order: {"name", "spec", "kind", "predictor", "model_file",
  /// "model_sha256"} (VariantSpecJson), model_file of a built-in network as its file name in the
  /// model search path (its place differs between machines; its SHA-256 identifies it), so that
  /// a journal or shard of another model file is not resumed or merged. Recorded as the result's
  /// variant_specs, the same in a merged sweep.
  nlohmann::json variant_specs = nlohmann::json::array();
  std::string config_hash;  ///< Fnv1a64Hex(config.dump(), kFnv1a64OffsetBasis)

  /// Sets config_hash from `config`.
  void SetConfig(const nlohmann::json& config) { config_hash = Fnv1a64Hex(config.dump(), kFnv1a64OffsetBasis); }
  nlohmann::json ToJson() const;
  /// Throws InputError(source, 0, ...) naming a missing or mistyped field.
  static SweepIdentity FromJson(const nlohmann::json& j, const std::string& source);
  /// Empty when equal, else the first differing field with both values ("seed: 1 here, 2 there").
  std::string Difference(const SweepIdentity& other) const;
};

/// Journal of finished episodes: a JSON-lines file whose first line is the header
/// `{"format": "safelane-sweep-journal", "sweep": identity, "shard": "I/N"}` and every further
/// line one episode record, appended and flushed as each episode finishes.
class SweepJournal {
 public:
  /// Opens `path`. With `resume`, an existing journal is read: its header must be this sweep's
  /// and shard (else InputError "belongs to another sweep" with the differing field); a torn
  /// last line (interrupted write) is dropped; without a journal the sweep starts afresh. Without
  /// `resume`, an existing journal is refused (InputError: pass --resume or delete it), so that a
  /// long run's progress is never overwritten by mistake.
  SweepJournal(std::string path, const SweepIdentity& identity, const ShardSpec& shard, bool resume);
  ~SweepJournal();
  SweepJournal(const SweepJournal&) = delete;
  SweepJournal& operator=(const SweepJournal&) = delete;

  /// Episode records read on resume, by episode index.
  const std::map<int, nlohmann::json>& recorded() const { return recorded_; }
  /// Appends one record (one line) and flushes it to the operating system.
  void Append(const nlohmann::json& record);
  /// Closes and deletes the journal (after the complete result is written).
  void Remove();
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::FILE* file_ = nullptr;
  std::map<int, nlohmann::json> recorded_;
};

/// The metrics aggregated over episodes, in result-file order (docs/closed-loop.md).
const std::vector<std::string>& SweepAggregatedMetrics();

/// n, mean, median, p95, min, max and `ci95` of the finite values: the 95 % confidence interval
/// of the mean by Student's t with n - 1 degrees of freedom, intersected with the observed
/// [min, max] (a mean cannot lie outside it, and so never outside the metric's physical range);
/// null for n < 2. It assumes independent episodes and a mean that is about normal, which skewed
/// metrics with many zeros (max RAI) need many episodes for: `safelane report` gives bootstrap
/// intervals from the per-episode records instead (docs/closed-loop.md, "Statistics").
nlohmann::json SummaryStatistics(std::vector<double> values);
/// The method of SummaryStatistics' ci95, as recorded in the result files.
extern const char* const kSummaryCi95Method;

/// The result of a whole sweep from its episode records (all of 0 .. episodes-1): identity
/// fields, per variant episode count, collisions, fallbacks and statistics of every aggregated
/// metric, the episodes' errors, `scenario_definition`, and every episode record, ascending, in
/// `episode_records` (for paired comparisons of the variants on the same episodes). Provenance and execution (timings,
/// process counts) are added by the caller. Throws InputError(source) if a record is missing or
/// malformed.
nlohmann::json AggregateSweep(const SweepIdentity& identity, const nlohmann::json& scenario_definition,
                              const std::map<int, nlohmann::json>& records, const std::string& source = "sweep");

/// The text of a result file: `result` indented by 2, except `episode_records`, last, with one
/// record per line (a 200-episode file of four variants is then 1.3 MB instead of 4.5).
std::string SweepResultText(const nlohmann::json& result);

/// The episode records as CSV: one row per episode and variant (in `variants` order), columns
/// `episode`, `seed`, `variant`, `error`, then the sampled parameters (`sampled.` + path, e.g.
/// `sampled.agents.2.dx_m`) and the variant's metrics (`status`, `max_rai_gap`, ...,
/// `mpc_faults.iteration_limit`), each the union over all rows in name order; empty cells for
/// absent or null values (a metric undefined in the episode, an episode that failed).
std::string EpisodeRecordsCsv(const std::vector<std::string>& variants, const std::map<int, nlohmann::json>& records);
/// Where the CSV of a result file goes: FILE.json -> FILE.episodes.csv (else FILE.episodes.csv appended).
std::string EpisodeRecordsCsvPath(const std::string& json_path);

/// A shard's partial result: `{"format": "safelane-sweep-shard", "sweep", "shard": "I/N",
/// "scenario_definition", "episodes": [records ascending], "provenance", "execution"}`.
nlohmann::json ShardResultJson(const SweepIdentity& identity, const ShardSpec& shard,
                               const nlohmann::json& scenario_definition, const std::map<int, nlohmann::json>& records,
                               const nlohmann::json& provenance, const nlohmann::json& execution);

/// Checks that `shards` (file name, parsed content) are all the shards of one sweep, each once,
/// each with exactly its episodes, and returns the episode records of the whole sweep. Throws
/// InputError naming the file and what is wrong: another format, another sweep (the differing
/// field), a different shard count, a shard given twice, a missing shard, a missing or doubled
/// or foreign episode.
struct MergedShards {
  SweepIdentity identity;
  nlohmann::json scenario_definition;
  nlohmann::json provenance;  ///< the first shard's
  std::map<int, nlohmann::json> records;
  nlohmann::json shard_executions = nlohmann::json::array();  ///< each shard's execution object, by shard index
};
MergedShards MergeShards(const std::vector<std::pair<std::string, nlohmann::json>>& shards);

/// Keys whose values are wall-clock measurements or describe how a run was executed (process
/// counts, shards), not what it computed: excluded when two result files are compared.
const std::vector<std::string>& NonDeterministicResultKeys();
/// Copy of `j` without the NonDeterministicResultKeys() at any depth.
nlohmann::json WithoutNonDeterministicKeys(const nlohmann::json& j);

}  // namespace safelane
