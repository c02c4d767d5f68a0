// Sweep bookkeeping: shard arithmetic, the sweep identity, the journal (resume, torn lines,
// refusal of another sweep's journal), the aggregation, and the merge of shards with each of
// its error cases. Synthetic episode records stand in for closed-loop episodes (fast).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "safelane/core/error.hpp"
#include "experiment/sweep.hpp"

using namespace safelane;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

SweepIdentity Identity(int episodes = 7, long long seed = 1) {
  SweepIdentity id;
  id.scenario = "emergency-braking";
  id.seed = seed;
  id.episodes = episodes;
  id.variants = {"cv", "oracle"};
  id.models = "ngsim";
  id.commit = "abc123";
  id.SetConfig({{"duration_s", 2.0}});
  return id;
}

// An episode record with every aggregated metric; values depend on the episode and variant so
// that a wrong order or a lost episode changes the statistics.
json Record(int episode, const SweepIdentity& id) {
  json r = {{"episode", episode}, {"seed", id.seed + episode}, {"variants", json::object()}};
  int k = 0;
  for (const std::string& v : id.variants) {
    json m = {{"collision", episode % 5 == 3}, {"fallbacks", episode % 2}, {"status", "completed"}};
    int f = 0;
    for (const std::string& name : SweepAggregatedMetrics())
      m[name] = 0.1 * episode + 0.01 * (++f) + k + (episode % 3) * 0.37;
    m["min_ttc_s"] = episode == 2 ? json(nullptr) : json(4.0 + episode);  // null = infinite / none
    r["variants"][v] = m;
    ++k;
  }
  return r;
}

std::map<int, json> Records(const SweepIdentity& id, const ShardSpec& shard = {}) {
  std::map<int, json> out;
  for (int i : shard.Episodes(id.episodes)) out[i] = Record(i, id);
  return out;
}

json Shard(const SweepIdentity& id, const ShardSpec& s) {
  return ShardResultJson(id, s, json{{"name", id.scenario}}, Records(id, s), json{{"commit", id.commit}},
                         json{{"wall_s", 1.5}});
}

std::string MergeError(const std::vector<std::pair<std::string, json>>& shards) {
  try {
    MergeShards(shards);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

struct TempDir {
  fs::path path;
  explicit TempDir(const std::string& name) : path(fs::temp_directory_path() / name) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
};

std::vector<std::string> Lines(const fs::path& p) {
  std::ifstream in(p);
  std::vector<std::string> out;
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

}  // namespace

TEST_CASE("shard I/N is parsed and its episodes partition the sweep", "[unit][scale]") {
  const ShardSpec s = ShardSpec::Parse("2/3");
  CHECK(s.index == 2);
  CHECK(s.count == 3);
  CHECK(s.Episodes(8) == std::vector<int>{2, 5});
  CHECK(ShardSpec::Parse("0/1").whole());
  for (const char* bad : {"3/3", "1", "-1/2", "1/0", "a/b", "1/2/3", "", "1/ 2"}) {
    INFO(bad);
    CHECK_THROWS_AS(ShardSpec::Parse(bad), InvalidParameter);
  }
  std::set<int> all;
  std::size_t total = 0;
  for (int i = 0; i < 4; ++i) {
    const auto e = ShardSpec{i, 4}.Episodes(10);
    total += e.size();
    all.insert(e.begin(), e.end());
  }
  CHECK(total == 10);
  CHECK(all.size() == 10);
}

TEST_CASE("the sweep identity names the first differing field", "[unit][scale]") {
  const SweepIdentity a = Identity();
  CHECK(a.Difference(a).empty());
  CHECK(a.Difference(SweepIdentity::FromJson(a.ToJson(), "x")).empty());
  CHECK(a.Difference(Identity(7, 2)).find("seed") == 0);
  SweepIdentity b = a;
  b.SetConfig({{"duration_s", 3.0}});
  CHECK(a.Difference(b).find("config_hash") == 0);
  CHECK_THROWS_AS(SweepIdentity::FromJson(json{{"scenario", "x"}}, "file.json"), InputError);
}

TEST_CASE("the journal records episodes and resumes from them", "[unit][scale]") {
  TempDir dir("safelane-test-journal");
  const std::string path = (dir.path / "mc.json.partial.jsonl").string();
  const SweepIdentity id = Identity();
  {
    SweepJournal j(path, id, {}, false);
    CHECK(j.recorded().empty());
    j.Append(Record(0, id));
    j.Append(Record(3, id));
  }
  CHECK(Lines(path).size() == 3);  // header + 2 episodes, flushed
  SECTION("resume reads them back") {
    SweepJournal j(path, id, {}, true);
    REQUIRE(j.recorded().size() == 2);
    CHECK(j.recorded().at(3) == Record(3, id));
    j.Append(Record(1, id));
    j.Remove();
    CHECK_FALSE(fs::exists(path));
  }
  SECTION("a torn last line is dropped, and appending continues after the last complete line") {
    { std::ofstream(path, std::ios::app) << R"({"episode": 5, "seed)"; }
    {
      SweepJournal j(path, id, {}, true);
      CHECK(j.recorded().size() == 2);
      j.Append(Record(5, id));
    }
    SweepJournal again(path, id, {}, true);
    CHECK(again.recorded().size() == 3);
    CHECK(Lines(path).size() == 4);
  }
  SECTION("another sweep's journal is refused, naming the field") {
    try {
      SweepJournal j(path, Identity(7, 2), {}, true);
      FAIL("accepted another sweep's journal");
    } catch (const InputError& e) {
      CHECK_THAT(e.what(), Catch::Contains("another sweep") && Catch::Contains("seed"));
    }
    CHECK_THROWS_WITH(SweepJournal(path, id, ShardSpec{1, 2}, true), Catch::Contains("shard"));
  }
  SECTION("without --resume an existing journal is never overwritten") {
    CHECK_THROWS_WITH(SweepJournal(path, id, {}, false), Catch::Contains("--resume"));
    CHECK(Lines(path).size() == 3);
  }
  SECTION("a journal line of an episode outside the sweep is refused") {
    { std::ofstream(path, std::ios::app) << Record(9, id).dump() << "\n"; }
    CHECK_THROWS_WITH(SweepJournal(path, id, {}, true), Catch::Contains("episode 9"));
  }
}

TEST_CASE("aggregation needs every episode and ignores the record order", "[unit][scale]") {
  const SweepIdentity id = Identity();
  std::map<int, json> r = Records(id);
  const json a = AggregateSweep(id, json{{"name", "x"}}, r);
  CHECK(a["variants"]["cv"]["episodes"] == 7);
  CHECK(a["variants"]["cv"]["collisions"] == 1);  // episode 3
  CHECK(a["variants"]["cv"]["metrics"]["min_ttc_s"]["n"] == 6);  // the null is not a number
  CHECK(a["sweep"] == id.ToJson());
  r.erase(4);
  CHECK_THROWS_WITH(AggregateSweep(id, json(), r), Catch::Contains("episode 4 is missing"));
}

TEST_CASE("merged shards give exactly the unsharded aggregate", "[unit][scale]") {
  const SweepIdentity id = Identity();
  const json whole = AggregateSweep(id, json{{"name", id.scenario}}, Records(id));
  for (int n : {1, 2, 3, 7, 9}) {
    INFO(n << " shards");
    std::vector<std::pair<std::string, json>> shards;
    for (int i = n - 1; i >= 0; --i) shards.emplace_back("s" + std::to_string(i), Shard(id, {i, n}));  // any order
    const MergedShards m = MergeShards(shards);
    CHECK(m.identity.Difference(id).empty());
    CHECK(AggregateSweep(m.identity, m.scenario_definition, m.records) == whole);
    CHECK(m.shard_executions.size() == static_cast<std::size_t>(n));
  }
}

TEST_CASE("merge refuses shards of other sweeps, missing, doubled or foreign ones", "[unit][scale]") {
  const SweepIdentity id = Identity();
  const json s0 = Shard(id, {0, 3}), s1 = Shard(id, {1, 3}), s2 = Shard(id, {2, 3});
  CHECK(MergeError({{"a", s0}, {"b", s1}, {"c", s2}}).empty());
  CHECK_THAT(MergeError({{"a", s0}, {"c", s2}}), Catch::Contains("shard 1/3 is missing"));
  CHECK_THAT(MergeError({{"a", s0}, {"b", s1}, {"b2", s1}, {"c", s2}}), Catch::Contains("given twice"));
  CHECK_THAT(MergeError({{"a", s0}, {"b", Shard(Identity(7, 2), {1, 3})}, {"c", s2}}),
             Catch::Contains("another sweep") && Catch::Contains("seed"));
  CHECK_THAT(MergeError({{"a", s0}, {"b", Shard(id, {1, 2})}}), Catch::Contains("shards"));
  json missing = s1;
  missing["episodes"].erase(0);
  CHECK_THAT(MergeError({{"a", s0}, {"b", missing}, {"c", s2}}), Catch::Contains("episode 1 of shard 1/3 is missing"));
  json doubled = s1;
  doubled["episodes"].push_back(doubled["episodes"][0]);
  CHECK_THAT(MergeError({{"a", s0}, {"b", doubled}, {"c", s2}}), Catch::Contains("recorded twice"));
  json foreign = s1;
  foreign["episodes"].push_back(Record(2, id));
  CHECK_THAT(MergeError({{"a", s0}, {"b", foreign}, {"c", s2}}), Catch::Contains("does not belong"));
  CHECK_THAT(MergeError({{"a", s0}, {"r", json{{"scenario", "x"}}}}), Catch::Contains("not a shard result"));
  CHECK_THROWS_AS(MergeShards({}), InvalidParameter);
}

TEST_CASE("timing and execution keys are removed at every depth, nothing else", "[unit][scale]") {
  const json j = {{"wall_s", 1.0},
                  {"episodes", 3},
                  {"execution", {{"jobs", 2}}},
                  {"variants", {{"cv", {{"metrics", {{"solve_ms_median", {{"mean", 2}}}, {"min_gap_m", 4}}}}}}},
                  {"list", {{{"solve_ms_p99", 1}, {"x", 1}}}}};
  const json want = {{"episodes", 3},
                     {"variants", {{"cv", {{"metrics", {{"min_gap_m", 4}}}}}}},
                     {"list", {{{"x", 1}}}}};
  CHECK(WithoutNonDeterministicKeys(j) == want);
}

TEST_CASE("the summary's ci95 is Student's t and never leaves the observed range", "[unit][scale]") {
  // n = 4, mean 2.5, s = sqrt(5/3): t(0.975, 3) = 3.1824463 (1.96 would make it 38 % narrower).
  const json a = SummaryStatistics({1.0, 2.0, 3.0, 4.0});
  const double half = 3.182446305284263 * std::sqrt(5.0 / 3.0 / 4.0);
  CHECK(a["ci95"][0].get<double>() == Approx(std::max(1.0, 2.5 - half)));
  CHECK(a["ci95"][1].get<double>() == Approx(std::min(4.0, 2.5 + half)));
  CHECK(a["min"] == 1.0);
  // Many zeros and one large value (a max RAI): the t interval's lower end would be negative.
  const json b = SummaryStatistics({0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.9});
  CHECK(b["ci95"][0].get<double>() == 0.0);
  CHECK(b["ci95"][1].get<double>() == Approx(0.1125 + 2.364624251592785 * std::sqrt(0.10125 / 8.0)));
  // Without the clipping the lower bound is below the smallest value.
  CHECK(0.1125 - 2.364624251592785 * std::sqrt(0.10125 / 8.0) < 0.0);
  CHECK(SummaryStatistics({3.0})["ci95"].is_null());  // no interval from one episode
  CHECK(SummaryStatistics({3.0})["mean"] == 3.0);
}

TEST_CASE("the aggregate keeps every episode record and writes them as CSV", "[unit][scale]") {
  const SweepIdentity id = Identity();
  std::map<int, json> r = Records(id);
  r[2]["sampled"] = {{"member", 3}, {"ego_speed_mps", 20.5}, {"agents", {{"1", {{"dx_m", 30.0}}}}}};
  r[5] = {{"episode", 5}, {"seed", 6}, {"variants", json::object()}, {"error", "boom, \"quoted\""}};
  const json a = AggregateSweep(id, json{{"name", "x"}}, r);
  REQUIRE(a["episode_records"].size() == 7);
  for (int i = 0; i < 7; ++i) CHECK(a["episode_records"][i] == r[i]);
  const std::string csv = EpisodeRecordsCsv(id.variants, r);
  std::istringstream in(csv);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  REQUIRE(lines.size() == 1 + 7 * 2);  // header, then every episode x {cv, oracle}
  CHECK(lines[0].rfind("episode,seed,variant,error,sampled.agents.1.dx_m,sampled.ego_speed_mps,sampled.member,", 0) == 0);
  CHECK_THAT(lines[0], Catch::Contains(",max_rai_gap,") && Catch::Contains(",status,"));
  CHECK(lines[5].rfind("2,3,cv,,30.0,20.5,3,", 0) == 0);  // episode 2's sampled parameters
  CHECK(lines[1].rfind("0,1,cv,,,,,", 0) == 0);           // none recorded for episode 0
  CHECK(lines[11].rfind("5,6,cv,\"boom, \"\"quoted\"\"\",,,,", 0) == 0);  // the failed episode, quoted
  CHECK(EpisodeRecordsCsvPath("out/mc.json") == "out/mc.episodes.csv");
  CHECK(EpisodeRecordsCsvPath("mc") == "mc.episodes.csv");
}

TEST_CASE("a result file's text holds the same JSON with one episode record per line", "[unit][scale]") {
  const SweepIdentity id = Identity();
  const json a = AggregateSweep(id, json{{"name", "x"}}, Records(id));
  const std::string text = SweepResultText(a);
  CHECK(json::parse(text) == a);
  std::istringstream in(text);
  int record_lines = 0;
  for (std::string l; std::getline(in, l);) record_lines += l.rfind("    {\"episode\":", 0) == 0 ? 1 : 0;
  CHECK(record_lines == 7);  // each of the 7 records on its own line
  CHECK(text.find("\n    {\"episode\":3,") != std::string::npos);
  json empty = a;
  empty["episode_records"] = json::array();
  CHECK(json::parse(SweepResultText(empty)) == empty);
}
