// The Monte-Carlo sweep as a library (safelane/experiment/monte_carlo.hpp), without the CLI:
// the result does not depend on the number of worker processes, a sweep stopped after some
// episodes resumes from its journal to the same result, shards run from the library merge into
// it, and bad options name their field before anything is written. Short episodes (2 s) of one
// variant keep it fast.
#include <catch2/catch.hpp>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "experiment/sweep.hpp"
#include "safelane/core/error.hpp"
#include "safelane/experiment/monte_carlo.hpp"

using namespace safelane;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

fs::path TempDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("safelane-mc-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

MonteCarloOptions Short(const fs::path& result) {
  MonteCarloOptions o;
  o.scenario = "lane-change";
  o.episodes = 3;
  o.seed = 5;
  o.variants = {"cv"};
  o.duration_s = 2.0;
  o.result_path = result.string();
  return o;
}

json Deterministic(const std::string& text) { return WithoutNonDeterministicKeys(json::parse(text)); }

json ReadDeterministic(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return Deterministic(ss.str());
}

}  // namespace

TEST_CASE("a library sweep does not depend on its worker processes and resumes to the same result", "[integration][scale]") {
  const fs::path dir = TempDir("library");
  MonteCarloOptions one = Short(dir / "one.json");
  const MonteCarloOutcome a = RunMonteCarlo(one);
  REQUIRE(a.state == MonteCarloOutcome::State::kComplete);
  REQUIRE(a.ok());
  CHECK(a.recorded == 3);
  CHECK(a.processes == 1);
  CHECK(fs::exists(dir / "one.json"));
  CHECK(fs::exists(dir / "one.episodes.csv"));
  CHECK_FALSE(fs::exists(dir / "one.json.partial.jsonl"));
  CHECK(ReadDeterministic(dir / "one.json") == Deterministic(a.result_text));

  MonteCarloOptions two = Short(dir / "two.json");
  two.jobs = 2;
  const MonteCarloOutcome b = RunMonteCarlo(two);
  CHECK(b.processes == 2);
  CHECK(json::diff(Deterministic(a.result_text), Deterministic(b.result_text)).empty());

  MonteCarloOptions part = Short(dir / "resumed.json");
  part.max_new_episodes = 1;
  std::size_t progress_calls = 0;
  const MonteCarloOutcome stopped = RunMonteCarlo(part, [&](const MonteCarloProgress& g) {
    ++progress_calls;
    CHECK(g.expected == 3);
  });
  CHECK(stopped.state == MonteCarloOutcome::State::kStopped);
  CHECK(progress_calls == 1);
  CHECK(stopped.recorded == 1);
  CHECK_FALSE(fs::exists(dir / "resumed.json"));  // no result file until the sweep is complete
  CHECK(fs::exists(stopped.journal_path));
  part.max_new_episodes = 0;
  part.resume = true;
  const MonteCarloOutcome resumed = RunMonteCarlo(part);
  REQUIRE(resumed.state == MonteCarloOutcome::State::kComplete);
  CHECK(resumed.resumed == 1);
  CHECK(resumed.new_episodes == 2);
  CHECK(json::diff(Deterministic(a.result_text), Deterministic(resumed.result_text)).empty());

  // Two shards from the library, merged by the one merge of sweep shards.
  std::vector<std::pair<std::string, json>> shards;
  for (const char* s : {"0/2", "1/2"}) {
    MonteCarloOptions o = Short(dir / (std::string("shard-") + s[0] + ".json"));
    o.shard = s;
    const MonteCarloOutcome r = RunMonteCarlo(o);
    REQUIRE(r.state == MonteCarloOutcome::State::kShardWritten);
    shards.emplace_back(o.result_path, json::parse(r.result_text));
  }
  const MergedShards m = MergeShards(shards);
  CHECK(m.records.size() == 3);
  const json merged = WithoutNonDeterministicKeys(AggregateSweep(m.identity, m.scenario_definition, m.records));
  CHECK(json::diff(merged.at("variants"), Deterministic(a.result_text).at("variants")).empty());
  fs::remove_all(dir);
}

TEST_CASE("bad sweep options name their field before anything is written", "[integration][scale]") {
  const fs::path dir = TempDir("bad");
  auto field_of = [](MonteCarloOptions o) {
    try {
      RunMonteCarlo(o);
    } catch (const InvalidParameter& e) {
      return e.field();
    }
    return std::string("(none)");
  };
  MonteCarloOptions o = Short(dir / "r.json");
  o.episodes = 0;
  CHECK(field_of(o) == "episodes");
  o = Short(dir / "r.json");
  o.jobs = 0;
  CHECK(field_of(o) == "jobs");
  o = Short("");
  o.resume = true;
  CHECK(field_of(o) == "resume");
  o = Short("");
  o.shard = "1/2";
  CHECK(field_of(o) == "shard");
  o = Short(dir / "r.json");
  o.variants = {"kalman"};
  CHECK(field_of(o) == "variants");
  o = Short(dir / "r.json");
  o.duration_s = 1.0;  // the family's lane request comes later
  CHECK(field_of(o) == "duration_s");
  CHECK(fs::is_empty(dir));
  fs::remove_all(dir);
}
