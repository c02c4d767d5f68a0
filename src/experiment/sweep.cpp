#include "experiment/sweep.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>

#include "safelane/core/error.hpp"
#include "safelane/core/statistics.hpp"

namespace safelane {

namespace {
using nlohmann::json;
constexpr const char* kJournalFormat = "safelane-sweep-journal";
constexpr const char* kShardFormat = "safelane-sweep-shard";
}  // namespace

json SweepIdentity::ToJson() const {
  return {{"scenario", scenario}, {"seed", seed},     {"episodes", episodes},      {"variants", variants},
          {"models", models},     {"commit", commit}, {"config_hash", config_hash}, {"variant_specs", variant_specs}};
}

SweepIdentity SweepIdentity::FromJson(const json& j, const std::string& source) {
  SweepIdentity id;
  try {
    id.scenario = j.at("scenario").get<std::string>();
    id.seed = j.at("seed").get<long long>();
    id.episodes = j.at("episodes").get<int>();
    id.variants = j.at("variants").get<std::vector<std::string>>();
    id.models = j.at("models").get<std::string>();
    id.commit = j.at("commit").get<std::string>();
    id.config_hash = j.at("config_hash").get<std::string>();
    // Absent in files of earlier versions: they differ from every sweep of this one.
    id.variant_specs = j.value("variant_specs", json::array());
  } catch (const json::exception& e) {
    throw InputError(source, 0, std::string("bad sweep identity: ") + e.what());
  }
  return id;
}

std::string SweepIdentity::Difference(const SweepIdentity& o) const {
  const json a = ToJson(), b = o.ToJson();
  for (const auto& [k, v] : a.items())
    if (v != b.at(k)) return k + ": " + v.dump() + " here, " + b.at(k).dump() + " there";
  return "";
}

// ---- journal ----------------------------------------------------------------------------------

SweepJournal::SweepJournal(std::string path, const SweepIdentity& identity, const ShardSpec& shard, bool resume)
    : path_(std::move(path)) {
  namespace fs = std::filesystem;
  const json header = {{"format", kJournalFormat}, {"sweep", identity.ToJson()}, {"shard", shard.ToString()}};
  std::error_code ec;
  const bool exists = fs::exists(path_, ec);
  if (exists && !resume)
    throw InputError(path_, 0,
                     "a journal of an unfinished sweep exists: pass --resume to continue it, or delete it to start over");
  std::uintmax_t keep = 0;  // bytes of complete lines to keep
  if (exists) {
    std::ifstream in(path_, std::ios::binary);
    if (!in) throw InputError(path_, 0, "cannot read the journal");
    std::string line;
    long number = 0;
    std::uintmax_t offset = 0;
    while (std::getline(in, line)) {
      ++number;
      const bool complete = !in.eof();  // a last line without '\n' was torn by an interruption
      if (!complete) break;
      json j;
      try {
        j = json::parse(line);
      } catch (const json::exception& e) {
        throw InputError(path_, number, std::string("corrupt journal line: ") + e.what());
      }
      if (number == 1) {
        if (j.value("format", "") != kJournalFormat) throw InputError(path_, 1, "not a safelane sweep journal");
        const SweepIdentity theirs = SweepIdentity::FromJson(j.at("sweep"), path_);
        const std::string diff = identity.Difference(theirs);
        if (!diff.empty())
          throw InputError(path_, 1, "the journal belongs to another sweep (" + diff +
                                         " in the journal); delete it or write this sweep elsewhere");
        if (j.value("shard", "") != shard.ToString())
          throw InputError(path_, 1, "the journal belongs to shard " + j.value("shard", std::string("?")) +
                                         ", this run is shard " + shard.ToString());
      } else {
        if (!j.contains("episode") || !j["episode"].is_number_integer())
          throw InputError(path_, number, "journal line without an episode index");
        const int e = j["episode"].get<int>();
        if (e < 0 || e >= identity.episodes || !shard.Contains(e))
          throw InputError(path_, number, "episode " + std::to_string(e) + " is not one of this sweep's shard");
        recorded_[e] = std::move(j);
      }
      offset += line.size() + 1;
    }
    keep = offset;
  }
  if (keep == 0) {  // new journal, or one torn inside its header: start it
    file_ = std::fopen(path_.c_str(), "wb");
    if (!file_) throw std::runtime_error("cannot create journal " + path_ + ": " + std::strerror(errno));
    const std::string h = header.dump() + "\n";
    std::fwrite(h.data(), 1, h.size(), file_);
    std::fflush(file_);
    return;
  }
  fs::resize_file(path_, keep, ec);  // drop a torn last line
  if (ec) throw std::runtime_error("cannot truncate journal " + path_ + ": " + ec.message());
  file_ = std::fopen(path_.c_str(), "ab");
  if (!file_) throw std::runtime_error("cannot append to journal " + path_ + ": " + std::strerror(errno));
}

SweepJournal::~SweepJournal() {
  if (file_) std::fclose(file_);
}

void SweepJournal::Append(const json& record) {
  const std::string line = record.dump() + "\n";
  if (!file_ || std::fwrite(line.data(), 1, line.size(), file_) != line.size() || std::fflush(file_) != 0)
    throw std::runtime_error("cannot write journal " + path_ + ": " + std::strerror(errno));
}

void SweepJournal::Remove() {
  if (file_) std::fclose(file_);
  file_ = nullptr;
  std::error_code ec;
  std::filesystem::remove(path_, ec);
}

// ---- aggregation ------------------------------------------------------------------------------

const std::vector<std::string>& SweepAggregatedMetrics() {
  static const std::vector<std::string> names = {
      "max_rai_gap", "mean_rai_gap", "max_rai_field", "mean_rai_field", "max_rai_gap_predicted", "min_gap_m",
      "min_ttc_s", "max_decel_mps2", "rms_jerk_mps3", "lane_change_completion_s", "mean_speed_mps",
      "prediction_ade_m", "prediction_fde_m", "solve_ms_median", "solve_ms_p99", "iterations_median", "fallbacks",
      "realtime_factor",  // timing: machine-dependent like solve_ms_*, and left out of the --jobs comparisons
      "lane_change_reversals", "min_thw_s", "max_drac_mps2", "time_lost_s", "distance_m", "braking_onset_delay_s",
      "jerk_sign_changes_per_s", "accel_second_difference_rms_mps2", "lane_change_tracking_rms_m",
      "lane_change_tracking_max_m",
      "solve_ms_max", "solve_ms_p999", "steps_over_half_period", "steps_over_period", "iterations_max"};  // timing, as solve_ms_*  // timing: machine-dependent like solve_ms_*, and left out of the --jobs comparisons
  return names;
}

const char* const kSummaryCi95Method =
    "Student t interval of the mean (n - 1 degrees of freedom, 95 %), intersected with the observed [min, max]; "
    "null for n < 2";

json SummaryStatistics(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty())
    return {{"n", 0},          {"mean", nullptr}, {"median", nullptr}, {"p95", nullptr},
            {"min", nullptr},  {"max", nullptr},  {"ci95", nullptr}};
  std::sort(v.begin(), v.end());  // also fixes the order of the sums below
  const auto q = [&](double p) { return Quantile(v, p, NonFinite::kDrop, std::numeric_limits<double>::quiet_NaN()); };
  const std::size_t n = v.size();
  double mean = 0;
  for (double x : v) mean += x;
  mean /= n;
  json ci = nullptr;
  if (n >= 2) {
    double var = 0;
    for (double x : v) var += (x - mean) * (x - mean);
    var /= n - 1;
    const double half = StudentTCritical(static_cast<int>(n - 1), 0.95) * std::sqrt(var / n);
    ci = {std::max(v.front(), mean - half), std::min(v.back(), mean + half)};
  }
  return {{"n", n},          {"mean", mean},       {"median", q(0.5)}, {"p95", q(0.95)},
          {"min", v.front()}, {"max", v.back()},   {"ci95", ci}};
}

json AggregateSweep(const SweepIdentity& id, const json& scenario_definition, const std::map<int, json>& records,
                    const std::string& source) {
  for (int i = 0; i < id.episodes; ++i)
    if (!records.count(i)) throw InputError(source, 0, "episode " + std::to_string(i) + " is missing");
  if (static_cast<int>(records.size()) != id.episodes)
    throw InputError(source, 0, std::to_string(records.size()) + " episode records for a sweep of " +
                                    std::to_string(id.episodes));
  json out = {{"scenario", id.scenario}, {"episodes", id.episodes}, {"seed", id.seed},
              {"models", id.models},     {"sweep", id.ToJson()},    {"variants", json::object()}};
  std::vector<std::string> errors;
  try {
    for (const auto& [i, j] : records)
      if (j.contains("error")) errors.push_back("episode " + std::to_string(i) + ": " + j["error"].get<std::string>());
    for (const std::string& v : id.variants) {
      int n = 0, collisions = 0, fallbacks = 0, needed = 0, completed = 0, reversed = 0;
      std::map<std::string, std::vector<double>> values;
      for (const auto& [i, j] : records) {
        if (!j.at("variants").contains(v)) continue;
        const json& m = j["variants"][v];
        ++n;
        collisions += m.at("collision").get<bool>() ? 1 : 0;
        fallbacks += m.at("fallbacks").get<int>();
        if (m.value("lane_change_needed", false)) {  // absent in records of older versions
          ++needed;
          completed += m.at("lane_change_completed").get<bool>() ? 1 : 0;
          reversed += m.at("lane_change_reversals").get<int>() > 0 ? 1 : 0;
        }
        for (const std::string& k : SweepAggregatedMetrics())
          values[k].push_back(m.at(k).is_null() ? std::numeric_limits<double>::quiet_NaN() : m[k].get<double>());
      }
      json metrics = json::object();
      for (const std::string& k : SweepAggregatedMetrics()) metrics[k] = SummaryStatistics(values[k]);
      // Lane changes: of the episodes that needed one, how many ended completed, how many
      // did not (completion_s is averaged over the completed ones only), how many reversed.
      out["variants"][v] = {{"episodes", n},
                            {"collisions", collisions},
                            {"fallbacks", fallbacks},
                            {"lane_change_needed", needed},
                            {"lane_change_completed", completed},
                            {"lane_change_not_completed", needed - completed},
                            {"lane_change_reversed", reversed},
                            {"metrics", metrics}};
    }
  } catch (const json::exception& e) {
    throw InputError(source, 0, std::string("malformed episode record: ") + e.what());
  }
  out["errors"] = errors;
  json specs = json::object();  // what each variant ran: kind, model file, SHA-256
  for (const json& v : id.variant_specs)
    if (v.is_object() && v.contains("name")) specs[v["name"].get<std::string>()] = v;
  out["variant_specs"] = specs;
  out["scenario_definition"] = scenario_definition;
  out["ci95_method"] = kSummaryCi95Method;
  json episode_records = json::array();
  for (const auto& [i, j] : records) episode_records.push_back(j);
  out["episode_records"] = std::move(episode_records);
  return out;
}

namespace {

// Leaves of `j` as (path, value), paths joined with '.'; empty objects and arrays give none.
void Flatten(const json& j, const std::string& prefix, std::vector<std::pair<std::string, json>>& out) {
  if (j.is_object()) {
    for (const auto& [k, v] : j.items()) Flatten(v, prefix.empty() ? k : prefix + "." + k, out);
  } else if (j.is_array()) {
    for (std::size_t i = 0; i < j.size(); ++i) Flatten(j[i], prefix + "." + std::to_string(i), out);
  } else {
    out.emplace_back(prefix, j);
  }
}

std::string CsvCell(const json& v) {
  if (v.is_null()) return "";
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  if (!v.is_string()) return v.dump();  // numbers: the shortest text that reads back the same double
  const std::string s = v.get<std::string>();
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

}  // namespace

std::string EpisodeRecordsCsv(const std::vector<std::string>& variants, const std::map<int, json>& records) {
  using Row = std::map<std::string, json>;
  std::vector<Row> rows;
  std::set<std::string> sampled_columns, metric_columns;
  for (const auto& [i, r] : records) {
    std::vector<std::pair<std::string, json>> sampled;
    if (r.contains("sampled")) Flatten(r["sampled"], "sampled", sampled);
    for (const auto& [k, v] : sampled) sampled_columns.insert(k);
    for (const std::string& variant : variants) {
      Row row;
      row["episode"] = i;
      row["seed"] = r.value("seed", json());
      row["variant"] = variant;
      row["error"] = r.value("error", json());
      for (const auto& [k, v] : sampled) row[k] = v;
      if (r.contains("variants") && r["variants"].contains(variant)) {
        std::vector<std::pair<std::string, json>> metrics;
        Flatten(r["variants"][variant], "", metrics);
        for (auto& [k, v] : metrics) {
          metric_columns.insert(k);
          row[k] = std::move(v);
        }
      } else if (!r.contains("error")) {
        continue;  // a variant not run in this episode (not part of the sweep)
      }
      rows.push_back(std::move(row));
    }
  }
  std::vector<std::string> columns = {"episode", "seed", "variant", "error"};
  columns.insert(columns.end(), sampled_columns.begin(), sampled_columns.end());
  columns.insert(columns.end(), metric_columns.begin(), metric_columns.end());
  std::string out;
  for (std::size_t c = 0; c < columns.size(); ++c) out += (c ? "," : "") + CsvCell(columns[c]);
  out += "\n";
  for (const Row& row : rows) {
    for (std::size_t c = 0; c < columns.size(); ++c) {
      if (c) out += ",";
      const auto it = row.find(columns[c]);
      if (it != row.end()) out += CsvCell(it->second);
    }
    out += "\n";
  }
  return out;
}

std::string SweepResultText(const json& result) {
  if (!result.is_object() || !result.contains("episode_records") || result.size() < 2) return result.dump(2) + "\n";
  json rest = result;
  const json records = rest["episode_records"];
  rest.erase("episode_records");
  std::string text = rest.dump(2);  // "{\n  ...\n}"
  std::string tail = ",\n  \"episode_records\": [";
  for (std::size_t i = 0; i < records.size(); ++i) tail += (i ? ",\n    " : "\n    ") + records[i].dump();
  tail += records.empty() ? "]" : "\n  ]";
  text.insert(text.size() - 2, tail);
  return text + "\n";
}

std::string EpisodeRecordsCsvPath(const std::string& json_path) {
  const std::string ext = ".json";
  if (json_path.size() > ext.size() && json_path.compare(json_path.size() - ext.size(), ext.size(), ext) == 0)
    return json_path.substr(0, json_path.size() - ext.size()) + ".episodes.csv";
  return json_path + ".episodes.csv";
}

json ShardResultJson(const SweepIdentity& id, const ShardSpec& shard, const json& scenario_definition,
                     const std::map<int, json>& records, const json& provenance, const json& execution) {
  json episodes = json::array();
  for (const auto& [i, j] : records) episodes.push_back(j);
  return {{"format", kShardFormat}, {"sweep", id.ToJson()},       {"shard", shard.ToString()},
          {"scenario_definition", scenario_definition},           {"episodes", std::move(episodes)},
          {"provenance", provenance},                             {"execution", execution}};
}

MergedShards MergeShards(const std::vector<std::pair<std::string, json>>& shards) {
  if (shards.empty()) throw InvalidParameter("merge", "no shard files given");
  MergedShards out;
  ShardSet set;
  for (const auto& [file, j] : shards) {
    if (!j.is_object() || j.value("format", "") != kShardFormat)
      throw InputError(file, 0, "not a shard result (format \"" + std::string(kShardFormat) +
                                    "\"; write one with benchmark closed-loop --shard I/N --json FILE)");
    SweepIdentity id;
    std::string shard_text;
    try {
      id = SweepIdentity::FromJson(j.at("sweep"), file);
      shard_text = j.at("shard").get<std::string>();
    } catch (const json::exception& e) {
      throw InputError(file, 0, std::string("malformed shard: ") + e.what());
    }
    const bool first = set.first_file().empty();
    if (!first) {
      const std::string diff = id.Difference(out.identity);
      if (!diff.empty()) throw InputError(file, 0, "belongs to another sweep than " + set.first_file() + " (" + diff + ")");
    }
    const ShardSpec spec = set.Add(file, shard_text);
    if (first) {
      out.identity = id;
      out.scenario_definition = j.value("scenario_definition", json());
      out.provenance = j.value("provenance", json());
      out.shard_executions = json::array();
      for (int k = 0; k < spec.count; ++k) out.shard_executions.push_back(nullptr);
    }
    const std::vector<int> expected = spec.Episodes(id.episodes);
    std::set<int> got;
    try {
      for (const json& r : j.at("episodes")) {
        const int e = r.at("episode").get<int>();
        if (!spec.Contains(e) || e < 0 || e >= id.episodes)
          throw InputError(file, 0, "episode " + std::to_string(e) + " does not belong to shard " + spec.ToString());
        if (!got.insert(e).second) throw InputError(file, 0, "episode " + std::to_string(e) + " is recorded twice");
        out.records[e] = r;
      }
    } catch (const json::exception& e) {
      throw InputError(file, 0, std::string("malformed episode record: ") + e.what());
    }
    for (int e : expected)
      if (!got.count(e)) throw InputError(file, 0, "episode " + std::to_string(e) + " of shard " + spec.ToString() + " is missing");
    out.shard_executions[spec.index] = j.value("execution", json());
  }
  set.CheckComplete();
  return out;
}

const std::vector<std::string>& NonDeterministicResultKeys() {
  // "timing": the wall-clock split of an episode's summary.json (controller, plant, traffic).
  static const std::vector<std::string> keys = {"wall_s",          "execution",     "timing",
                                                "solve_ms_median", "solve_ms_p99",  "solve_ms_max",
                                                "solve_ms_p999",   "realtime_factor", "steps_over_half_period",
                                                "steps_over_period", "slowest_step_t_s"};
  return keys;
}

json WithoutNonDeterministicKeys(const json& j) {
  if (j.is_object()) {
    json out = json::object();
    const auto& skip = NonDeterministicResultKeys();
    for (const auto& [k, v] : j.items())
      if (std::find(skip.begin(), skip.end(), k) == skip.end()) out[k] = WithoutNonDeterministicKeys(v);
    return out;
  }
  if (j.is_array()) {
    json out = json::array();
    for (const json& v : j) out.push_back(WithoutNonDeterministicKeys(v));
    return out;
  }
  return j;
}

}  // namespace safelane
