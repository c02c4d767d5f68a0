#pragma once
// Shards of `safelane evaluate` (docs/scaling.md): `evaluate --shard I/N --json F` writes the
// additive sums of its tracks (vehicle_id mod N == I) with the evaluation's identity;
// `safelane merge OUT F...` checks that the shards are one evaluation, each present once (the
// ShardSet of every sharded run), adds their sums and writes the file an unsharded
// `evaluate --json` writes.
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "safelane/prediction/evaluation.hpp"

namespace safelane {

inline constexpr const char* kEvaluationShardFormat = "safelane-evaluation-shard";

nlohmann::json EvaluationSumsToJson(const EvaluationSums& s);
EvaluationSums EvaluationSumsFromJson(const nlohmann::json& j, const std::string& source);

/// The result file of an (unsharded or merged) evaluation: the metrics of `r`, what identifies
/// the evaluation (model, data, split, configuration, ...) and the provenance of this process.
nlohmann::json EvaluationResultJson(const EvaluationResult& r, const nlohmann::json& identity);

bool IsEvaluationShard(const nlohmann::json& j);

/// Checks that `shards` (path, content) are the N shards of one evaluation and returns the
/// merged result file; every problem is an InputError naming the file.
nlohmann::json MergeEvaluationShards(const std::vector<std::pair<std::string, nlohmann::json>>& shards);

}  // namespace safelane
