#pragma once
// A Monte-Carlo sweep over a scenario's randomised family (docs/closed-loop.md, docs/scaling.md):
// episode i is the family's member drawn with seed + i, run under every variant. The episodes
// run in forked worker processes (Ipopt is not thread-safe) or, started by an MPI launcher in a
// build with SAFELANE_WITH_MPI, on the MPI ranks; the result does not depend on how many. With a
// result file, every finished episode is journalled (FILE.partial.jsonl) so that an interrupted
// sweep resumes, and the file is written atomically once the sweep (or its shard) is complete,
// with every episode's record also as FILE.episodes.csv.
//
// This is the library behind `safelane benchmark closed-loop`; a program or a test runs a sweep
// with RunMonteCarlo and reads the result file it wrote.
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "safelane/experiment/comparison.hpp"

namespace safelane {

/// What to sweep and how. Validate() names the bad field (these names).
struct MonteCarloOptions {
  std::string scenario = "lane-change";  ///< a built-in scenario's name or a scenario file with a family
  int episodes = 20;                     ///< [1, 1000000]
  long long seed = 1;                    ///< episode i draws the family's member with seed + i (>= 0)
  /// Variant specs (ParseVariantSpec: "lstm", a registered name, "mine=out/my-lstm.json", or
  /// "all": the built-ins); empty: the built-ins. Parsed, and model files loaded, before any
  /// episode runs: InvalidParameter("variants") or InputError naming the file.
  std::vector<std::string> variants;
  int jobs = 1;                          ///< worker processes [1, 256] (1 under MPI: one process per rank)
  std::string result_path;               ///< result file ("" = none: nothing journalled or written)
  std::string shard = "0/1";             ///< "I/N": run only episodes i with i mod N == I (needs result_path)
  bool resume = false;                   ///< continue from the journal of result_path
  int max_new_episodes = 0;              ///< > 0: stop after this many new episodes (journalled; needs result_path)
  double duration_s = 0.0;               ///< > 0: episode duration instead of the scenario's [s], (0, 3600]
  ComparisonOptions comparison;          ///< the closed loop of every variant (models: comparison.models)
  void Validate() const;
};

/// Progress of a running sweep (on the process that collects the records).
struct MonteCarloProgress {
  std::string scenario;
  std::size_t recorded = 0;  ///< episodes recorded, resumed ones included
  std::size_t expected = 0;  ///< episodes of this shard
  std::size_t new_done = 0;  ///< run by this invocation
  std::size_t to_run = 0;    ///< to be run by this invocation
  double elapsed_s = 0.0;
};

/// How a sweep ended.
struct MonteCarloOutcome {
  enum class State {
    kComplete,     ///< every episode recorded; the aggregated result written to result_path (if any)
    kShardWritten, ///< a shard complete; its partial result written for `safelane merge`
    kStopped,      ///< max_new_episodes reached: the journal keeps the episodes, no result file
    kPeerRank,     ///< an MPI rank other than 0: it ran its episodes, rank 0 writes the result
  };
  State state = State::kComplete;
  std::string scenario;               ///< the family's name
  std::vector<std::string> variants;
  int processes = 1;                  ///< worker processes, or MPI ranks when mpi_ranks > 1
  int mpi_ranks = 1;
  std::size_t expected = 0;           ///< episodes of this shard
  std::size_t recorded = 0;
  std::size_t resumed = 0;            ///< taken from the journal
  std::size_t new_episodes = 0;
  double wall_s = 0.0;
  std::string journal_path;
  std::vector<std::string> errors;    ///< "episode i: why" for each episode that failed
  std::string result_text;            ///< the result file's JSON text (kComplete, kShardWritten)
  /// The per-episode records as FILE.episodes.csv holds them (kComplete, kShardWritten): one row
  /// per episode and variant, the sampled parameters and the metrics.
  std::string episodes_csv;
  bool ok() const { return errors.empty() && (state == State::kComplete || state == State::kShardWritten || state == State::kPeerRank); }
};

/// Runs the sweep. Bad options throw InvalidParameter naming the field, bad input files
/// InputError, before any episode runs or any file is written; a failed episode is recorded
/// with its error (outcome.errors), not thrown.
MonteCarloOutcome RunMonteCarlo(const MonteCarloOptions& options,
                                const std::function<void(const MonteCarloProgress&)>& on_progress = {});

}  // namespace safelane
