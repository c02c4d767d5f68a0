#include "experiment/evaluation_shards.hpp"

#include "core/provenance_json.hpp"
#include "experiment/shards.hpp"
#include "safelane/core/error.hpp"
#include "safelane/prediction/nn.hpp"

namespace safelane {



nlohmann::json EvaluationSumsToJson(const EvaluationSums& s) {
  nlohmann::json leads = nlohmann::json::array();
  for (const EvaluationSums::Lead& l : s.leads)
    leads.push_back({{"lead_time_s", l.lead_time_s}, {"left_changes", l.left_changes},
                     {"right_changes", l.right_changes}, {"changes_as_left", l.changes_as_left},
                     {"changes_as_right", l.changes_as_right}, {"true_left", l.true_left}, {"true_right", l.true_right}});
  return {{"samples", s.samples},           {"squared_error_m2", s.squared_error_m2},
          {"ade_sum_m", s.ade_sum_m},       {"fde_sum_m", s.fde_sum_m},
          {"has_intention", s.has_intention}, {"keep_samples", s.keep_samples},
          {"keep_as_left", s.keep_as_left}, {"keep_as_right", s.keep_as_right},
          {"leads", leads}};
}

EvaluationSums EvaluationSumsFromJson(const nlohmann::json& j, const std::string& source) {
  try {
    EvaluationSums s;
    s.samples = j.at("samples").get<long>();
    s.squared_error_m2 = j.at("squared_error_m2").get<std::vector<double>>();
    s.ade_sum_m = j.at("ade_sum_m").get<double>();
    s.fde_sum_m = j.at("fde_sum_m").get<double>();
    s.has_intention = j.at("has_intention").get<bool>();
    s.keep_samples = j.at("keep_samples").get<long>();
    s.keep_as_left = j.at("keep_as_left").get<long>();
    s.keep_as_right = j.at("keep_as_right").get<long>();
    for (const nlohmann::json& l : j.at("leads")) {
      EvaluationSums::Lead x;
      x.lead_time_s = l.at("lead_time_s").get<double>();
      x.left_changes = l.at("left_changes").get<long>();
      x.right_changes = l.at("right_changes").get<long>();
      x.changes_as_left = l.at("changes_as_left").get<long>();
      x.changes_as_right = l.at("changes_as_right").get<long>();
      x.true_left = l.at("true_left").get<long>();
      x.true_right = l.at("true_right").get<long>();
      s.leads.push_back(x);
    }
    if (s.samples < 0) throw InputError(source, 0, "sums.samples: must be >= 0");
    return s;
  } catch (const nlohmann::json::exception& e) {
    throw InputError(source, 0, std::string("sums: ") + e.what());
  }
}

nlohmann::json EvaluationResultJson(const EvaluationResult& r, const nlohmann::json& identity) {
  nlohmann::json j = nlohmann::json::parse(EvaluationToJsonText(r));
  for (const char* key : {"data", "model_source", "settings", "config"}) j[key] = identity.at(key);
  j["provenance"] = ToJson(CurrentProvenance(nn::simd::InferenceKernelDescription()));
  return j;
}

bool IsEvaluationShard(const nlohmann::json& j) {
  return j.is_object() && j.contains("format") && j["format"] == kEvaluationShardFormat;
}

nlohmann::json MergeEvaluationShards(const std::vector<std::pair<std::string, nlohmann::json>>& shards) {
  if (shards.empty()) throw InvalidParameter("SHARD", "no shard files given");
  for (const auto& [path, j] : shards)
    if (!IsEvaluationShard(j) || !j.contains("identity") || !j["identity"].is_object() || !j.contains("shard") ||
        !j["shard"].is_string() || !j.contains("sums"))
      throw InputError(path, 0, "not an evaluation shard (evaluate --shard I/N --json FILE): needs format, shard, identity, sums");
  const nlohmann::json& identity = shards.front().second.at("identity");
  for (const char* key : {"horizons_s", "sample_period_s", "model", "settings", "data", "model_source", "config"})
    if (!identity.contains(key)) throw InputError(shards.front().first, 0, std::string("identity.") + key + ": missing");
  ShardSet set;
  EvaluationSums total;
  for (std::size_t i = 0; i < shards.size(); ++i) {
    const auto& [path, j] = shards[i];
    if (j.at("identity") != identity) {
      std::string field = "identity";
      for (auto it = identity.begin(); it != identity.end(); ++it)
        if (!j["identity"].contains(it.key()) || j["identity"][it.key()] != it.value()) field = "identity." + it.key();
      throw InputError(path, 0, "belongs to another evaluation than " + shards.front().first + " (" + field + " differs)");
    }
    set.Add(path, j.at("shard").get<std::string>());
    const EvaluationSums s = EvaluationSumsFromJson(j.at("sums"), path);
    if (i == 0)
      total = s;
    else
      try {
        total += s;
      } catch (const std::invalid_argument& e) {
        throw InputError(path, 0, e.what());
      }
  }
  set.CheckComplete();
  EvaluationResult r;
  try {
    r = FinishEvaluation(total, identity.at("horizons_s").get<std::vector<double>>(),
                         identity.at("sample_period_s").get<double>());
    r.model = identity.at("model").get<std::string>();
    r.split = identity.at("settings").at("split").get<std::string>();
  } catch (const nlohmann::json::exception& e) {
    throw InputError(shards.front().first, 0, std::string("identity: ") + e.what());
  }
  nlohmann::json out = EvaluationResultJson(r, identity);
  out.erase("wall_time_s");  // not meaningful for a merge; the shards' own are in execution
  nlohmann::json walls = nlohmann::json::array();
  for (const auto& [path, j] : shards) walls.push_back(j.value("wall_time_s", 0.0));
  out["execution"] = {{"merged_shards", set.count()}, {"shard_wall_time_s", walls}};
  return out;
}

}  // namespace safelane
