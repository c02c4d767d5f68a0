// The safelane program end to end on short sweeps (2 s episodes of the emergency-braking family,
// the CV-MPC only, so that each run takes a few seconds): result files are identical field by
// field (timing keys excluded by name) across runs and --jobs values, for `benchmark
// closed-loop` and `simulate`; an interrupted sweep leaves no result file and resumes to the
// same result; another sweep's journal is refused; shards merge into the unsharded result and
// merge refuses missing, doubled and foreign shards; 2 MPI ranks give the same result.
#include <catch2/catch.hpp>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "safelane/traffic/scenario.hpp"
#include "experiment/sweep.hpp"

using nlohmann::json;
namespace fs = std::filesystem;

namespace {

// 2 s episodes (20 control steps) of the randomised emergency-braking family, CV-MPC only.
const std::string kSweep = std::string(SAFELANE_CLI) +
                           " benchmark closed-loop --scenario emergency-braking --variant cv --models ngsim"
                           " --duration 2 --quiet";
constexpr int kEpisodes = 4;

struct TempDir {
  fs::path path;
  // The process id in the name: two test runs on one machine (two build trees) must not share it.
  explicit TempDir(const std::string& name)
      : path(fs::temp_directory_path() / (name + "-" + std::to_string(::getpid()))) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
  std::string operator/(const std::string& f) const { return (path / f).string(); }
};

/// Runs a shell command, stderr to `err` if given; returns the exit code.
int Run(const std::string& cmd, const std::string& err = "") {
  const std::string full = err.empty() ? cmd : cmd + " 2>" + err;
  const int status = std::system(full.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string Slurp(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

json ReadJson(const std::string& p) {
  std::ifstream in(p);
  REQUIRE(in);
  return json::parse(in);
}

std::string Sweep(int episodes, const std::string& json_path, const std::string& extra = "", int seed = 11) {
  return kSweep + " --seed " + std::to_string(seed) + " --episodes " + std::to_string(episodes) + " --json " + json_path +
         " " + extra;
}

/// The two result files agree field by field once the timing and execution keys are removed
/// (by name, safelane::NonDeterministicResultKeys); a difference is reported as a JSON patch.
void CheckSameResult(const std::string& a, const std::string& b) {
  const json ja = safelane::WithoutNonDeterministicKeys(ReadJson(a));
  const json jb = safelane::WithoutNonDeterministicKeys(ReadJson(b));
  const json patch = json::diff(ja, jb);
  INFO(a << " vs " << b << ": " << patch.dump());
  CHECK(patch.empty());
}

/// The CSV without the column named `column` (found by its header).
std::string WithoutCsvColumn(const std::string& csv, const std::string& column) {
  std::istringstream in(csv);
  std::ostringstream out;
  long drop = -1;
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    if (drop < 0) {
      const auto it = std::find(cells.begin(), cells.end(), column);
      REQUIRE(it != cells.end());
      drop = it - cells.begin();
    }
    cells.erase(cells.begin() + drop);
    for (const auto& c : cells) out << c << ',';
    out << '\n';
  }
  return out.str();
}

/// The CSV without the timing columns (safelane::NonDeterministicResultKeys, by header name).
std::string CsvWithoutTimingColumns(const std::string& csv) {
  std::istringstream in(csv);
  std::ostringstream out;
  std::vector<bool> keep;
  const auto& skip = safelane::NonDeterministicResultKeys();
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    if (line.back() == ',') cells.emplace_back();
    if (keep.empty())
      for (const auto& c : cells) keep.push_back(std::find(skip.begin(), skip.end(), c) == skip.end());
    REQUIRE(cells.size() == keep.size());
    for (std::size_t i = 0; i < cells.size(); ++i)
      if (keep[i]) out << cells[i] << ',';
    out << '\n';
  }
  return out.str();
}

/// Every episode's record is in the result (ascending, with its sampled parameters and the
/// variant's metrics and status) and in FILE.episodes.csv beside it, one row per episode, the
/// same as in the reference `ref` apart from the timing columns.
void CheckEpisodeRecords(const std::string& result, const std::string& ref) {
  INFO(result);
  const json j = ReadJson(result);
  REQUIRE(j.contains("episode_records"));
  const json& r = j["episode_records"];
  REQUIRE(r.size() == static_cast<std::size_t>(kEpisodes));
  for (int i = 0; i < kEpisodes; ++i) {
    CHECK(r[i].at("episode") == i);
    CHECK(r[i].at("seed") == 11 + i);
    CHECK(r[i].at("sampled").at("member") == 11 + i);
    CHECK(r[i].at("sampled").at("ego_speed_mps").is_number());
    CHECK(r[i].at("variants").at("cv").at("status").is_string());
    CHECK(r[i].at("variants").at("cv").at("max_rai_gap").is_number());
  }
  // The records differ between episodes (the family is sampled), so the checks above see them.
  CHECK(r[0]["sampled"]["ego_speed_mps"] != r[1]["sampled"]["ego_speed_mps"]);
  const std::string csv_path = safelane::EpisodeRecordsCsvPath(result);
  CHECK(csv_path.size() > 13);
  CHECK(csv_path.substr(csv_path.size() - 13) == ".episodes.csv");
  const std::string csv = Slurp(csv_path);
  CHECK(std::count(csv.begin(), csv.end(), '\n') == kEpisodes + 1);
  CHECK_THAT(csv.substr(0, csv.find('\n')), Catch::Contains("episode,seed,variant,error,") &&
                                                Catch::Contains("sampled.ego_speed_mps") &&
                                                Catch::Contains("max_rai_gap"));
  if (result != ref) CHECK(CsvWithoutTimingColumns(csv) == CsvWithoutTimingColumns(Slurp(safelane::EpisodeRecordsCsvPath(ref))));
}

/// The reference: an uninterrupted, unsharded run with one worker.
std::string Reference(const TempDir& dir) {
  const std::string ref = dir / "ref.json";
  REQUIRE(Run(Sweep(kEpisodes, ref, "--jobs 1")) == 0);
  const json j = ReadJson(ref);
  REQUIRE(j["variants"]["cv"]["episodes"] == kEpisodes);
  REQUIRE(j["errors"].empty());
  CheckEpisodeRecords(ref, ref);
  return ref;
}

}  // namespace

TEST_CASE("benchmark closed-loop results are identical across runs and --jobs", "[integration][scale]") {
  TempDir dir("safelane-test-scale-jobs");
  const std::string ref = Reference(dir);
  REQUIRE(Run(Sweep(kEpisodes, dir / "again.json", "--jobs 1")) == 0);
  REQUIRE(Run(Sweep(kEpisodes, dir / "jobs2.json", "--jobs 2")) == 0);
  REQUIRE(Run(Sweep(kEpisodes, dir / "jobs3.json", "--jobs 3")) == 0);
  CheckSameResult(ref, dir / "again.json");
  CheckSameResult(ref, dir / "jobs2.json");
  CheckSameResult(ref, dir / "jobs3.json");
  CheckEpisodeRecords(dir / "jobs2.json", ref);
  // The comparison sees the numbers: another seed gives another result.
  REQUIRE(Run(Sweep(kEpisodes, dir / "seed12.json", "--jobs 2", 12)) == 0);
  CHECK_FALSE(json::diff(safelane::WithoutNonDeterministicKeys(ReadJson(ref)),
                         safelane::WithoutNonDeterministicKeys(ReadJson(dir / "seed12.json")))
                  .empty());
  CHECK(ReadJson(dir / "jobs2.json")["execution"]["jobs"] == 2);
  CHECK_FALSE(fs::exists(dir / "ref.json.partial.jsonl"));  // the journal goes once the result is complete
}

TEST_CASE("simulate results are identical across runs", "[integration][scale]") {
  TempDir dir("safelane-test-scale-simulate");
  json s = json::parse(safelane::BuiltinScenarioText("emergency-braking"));
  // 3 s with the truck's braking moved from 15 s to 1 s (as tests/closed_loop shortens it).
  s["duration_s"] = 3.0;
  double first = 1e9;
  for (const json& e : s["events"]) first = std::min(first, e["time_s"].get<double>());
  for (json& e : s["events"]) e["time_s"] = e["time_s"].get<double>() - first + 1.0;
  { std::ofstream(dir / "short.json") << s.dump(2); }
  for (const char* out : {"a", "b"})
    REQUIRE(Run(std::string(SAFELANE_CLI) + " simulate --scenario " + (dir / "short.json") +
                " --variant cv --models ngsim --seed 5 --quiet --out " + (dir / out)) == 0);
  CheckSameResult(dir / "a/summary.json", dir / "b/summary.json");
  // The per-run folder is named after the sampled scenario (e.g. "emergency-braking#5").
  std::string run;
  for (const auto& e : fs::directory_iterator(dir.path / "a"))
    if (e.is_directory()) run = e.path().filename().string();
  REQUIRE_FALSE(run.empty());
  const std::string a = dir / ("a/" + run + "/cv/"), b = dir / ("b/" + run + "/cv/");
  CheckSameResult(a + "summary.json", b + "summary.json");
  CHECK(Slurp(a + "agents.csv") == Slurp(b + "agents.csv"));
  const std::string ts = Slurp(a + "timeseries.csv");
  CHECK(ts.size() > 1000);
  CHECK(WithoutCsvColumn(ts, "solve_ms") == WithoutCsvColumn(Slurp(b + "timeseries.csv"), "solve_ms"));
}

TEST_CASE("a sweep stopped part-way writes no result and resumes to the same result", "[integration][scale]") {
  TempDir dir("safelane-test-scale-resume");
  const std::string ref = Reference(dir), out = dir / "mc.json", journal = out + ".partial.jsonl";
  CHECK(Run(Sweep(kEpisodes, out, "--jobs 2 --max-new-episodes 2"), dir / "err") == 1);
  CHECK_FALSE(fs::exists(out));
  CHECK_THAT(Slurp(dir / "err"), Catch::Contains("--resume"));
  std::ifstream in(journal);
  int lines = 0;
  for (std::string l; std::getline(in, l); ++lines) CHECK_NOTHROW(json::parse(l));
  CHECK(lines == 1 + 2);  // header + 2 episodes
  // Without --resume the journal is not overwritten.
  CHECK(Run(Sweep(kEpisodes, out, "--jobs 2"), dir / "err") == 3);
  CHECK_THAT(Slurp(dir / "err"), Catch::Contains("--resume"));
  // Another sweep (here: another seed) refuses the journal and names the field.
  CHECK(Run(Sweep(kEpisodes, out, "--resume", 12), dir / "err") == 3);
  CHECK_THAT(Slurp(dir / "err"), Catch::Contains("another sweep") && Catch::Contains("seed"));
  REQUIRE(Run(Sweep(kEpisodes, out, "--jobs 1 --resume")) == 0);
  const json j = ReadJson(out);
  CHECK(j["execution"]["resumed_episodes"] == 2);
  CHECK(j["execution"]["new_episodes"] == kEpisodes - 2);
  CheckSameResult(ref, out);
  CHECK_FALSE(fs::exists(journal));
}

TEST_CASE("a killed sweep leaves only its journal and resumes from it", "[integration][scale]") {
  TempDir dir("safelane-test-scale-kill");
  const std::string ref = Reference(dir), out = dir / "mc.json", journal = out + ".partial.jsonl";
  const pid_t pid = fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    setpgid(0, 0);  // its own process group, so that the kill reaches the workers too
    execl("/bin/sh", "sh", "-c", ("exec " + Sweep(kEpisodes, out, "--jobs 1")).c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  setpgid(pid, pid);
  // Wait until the journal holds the header and at least one episode (bounded: 120 s), then kill.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  int lines = 0;
  while (lines < 2 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    std::ifstream in(journal);
    lines = 0;
    for (std::string l; std::getline(in, l);) ++lines;
  }
  kill(-pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  REQUIRE(lines >= 2);
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) {
    WARN("the sweep finished before it could be killed; the resume is not exercised");
    return;
  }
  CHECK_FALSE(fs::exists(out));
  REQUIRE(fs::exists(journal));
  REQUIRE(Run(Sweep(kEpisodes, out, "--jobs 2 --resume")) == 0);
  CHECK(ReadJson(out)["execution"]["resumed_episodes"] >= 1);
  CheckSameResult(ref, out);
}

TEST_CASE("shards merge into exactly the unsharded result", "[integration][scale]") {
  TempDir dir("safelane-test-scale-shards");
  const std::string ref = Reference(dir);
  for (int i = 0; i < 3; ++i)
    REQUIRE(Run(Sweep(kEpisodes, dir / ("s" + std::to_string(i) + ".json"), "--shard " + std::to_string(i) + "/3")) == 0);
  const json s1 = ReadJson(dir / "s1.json");
  CHECK(s1["shard"] == "1/3");
  CHECK(s1["episodes"].size() == 1);  // episodes 0..3: shard 1 of 3 has episode 1 only
  const std::string merge = std::string(SAFELANE_CLI) + " merge --quiet ";
  REQUIRE(Run(merge + (dir / "merged.json") + " " + (dir / "s2.json") + " " + (dir / "s0.json") + " " + (dir / "s1.json")) == 0);
  CheckSameResult(ref, dir / "merged.json");
  CheckEpisodeRecords(dir / "merged.json", ref);
  const std::string shard_csv = Slurp(dir / "s1.episodes.csv");  // the shard's own records: header + episode 1
  CHECK(std::count(shard_csv.begin(), shard_csv.end(), '\n') == 2);

  {  // a missing shard
    CHECK(Run(merge + (dir / "m.json") + " " + (dir / "s0.json") + " " + (dir / "s1.json"), dir / "err") == 3);
    CHECK_THAT(Slurp(dir / "err"), Catch::Contains("shard 2/3 is missing"));
  }
  {  // a doubled shard
    CHECK(Run(merge + (dir / "m.json") + " " + (dir / "s0.json") + " " + (dir / "s1.json") + " " + (dir / "s1.json") +
                  " " + (dir / "s2.json"),
              dir / "err") == 3);
    CHECK_THAT(Slurp(dir / "err"), Catch::Contains("given twice"));
  }
  {  // a shard of another sweep
    REQUIRE(Run(Sweep(kEpisodes, dir / "other.json", "--shard 1/3", 12)) == 0);
    CHECK(Run(merge + (dir / "m.json") + " " + (dir / "s0.json") + " " + (dir / "other.json") + " " + (dir / "s2.json"),
              dir / "err") == 3);
    CHECK_THAT(Slurp(dir / "err"), Catch::Contains("another sweep") && Catch::Contains("seed"));
  }
  {  // a complete result instead of a shard
    CHECK(Run(merge + (dir / "m.json") + " " + ref, dir / "err") == 3);
    CHECK_THAT(Slurp(dir / "err"), Catch::Contains("not a shard result"));
  }
  CHECK_FALSE(fs::exists(dir / "m.json"));
}

#ifdef SAFELANE_MPIEXEC
TEST_CASE("2 MPI ranks give the single-process result", "[integration][scale]") {
  TempDir dir("safelane-test-scale-mpi");
  const std::string ref = Reference(dir), out = dir / "mpi.json";
  const std::string mpirun = std::string(SAFELANE_MPIEXEC) + " --oversubscribe --allow-run-as-root -np 2 ";
  REQUIRE(Run(mpirun + Sweep(kEpisodes, out), dir / "err") == 0);
  INFO(Slurp(dir / "err"));
  const json j = ReadJson(out);
  CHECK(j["execution"]["mpi_ranks"] == 2);
  CheckSameResult(ref, out);
  CheckEpisodeRecords(out, ref);
  // Resume and shards work under MPI as well: half the sweep, then the rest with 2 ranks.
  const std::string part = dir / "part.json";
  CHECK(Run(Sweep(kEpisodes, part, "--max-new-episodes 1"), dir / "err") == 1);
  REQUIRE(Run(mpirun + Sweep(kEpisodes, part, "--resume"), dir / "err") == 0);
  CheckSameResult(ref, part);
}

TEST_CASE("3 MPI ranks dealt more episodes than they hold ahead give the single-process result", "[integration][scale]") {
  // 9 episodes: each of ranks 1 and 2 holds 2 ahead, so at least 5 are dealt as records come
  // back or run by rank 0: a lost, doubled or misfiled record changes the result.
  TempDir dir("safelane-test-scale-mpi-dealt");
  constexpr int kMany = 9;
  const std::string ref = dir / "ref.json", out = dir / "mpi.json";
  REQUIRE(Run(Sweep(kMany, ref, "--jobs 1")) == 0);
  const std::string mpirun = std::string(SAFELANE_MPIEXEC) + " --oversubscribe --allow-run-as-root -np 3 ";
  REQUIRE(Run(mpirun + Sweep(kMany, out), dir / "err") == 0);
  INFO(Slurp(dir / "err"));
  const json j = ReadJson(out);
  CHECK(j["execution"]["mpi_ranks"] == 3);
  CHECK(j["execution"]["new_episodes"] == kMany);
  CheckSameResult(ref, out);  // the episode records included
}
#endif

// ---- safelane report ---------------------------------------------------------------------------

namespace {

const std::string kReport = std::string(SAFELANE_CLI) + " report --quiet --resamples 500 ";

/// The table rows (lines starting with '|') of a Markdown table: the caption names the files.
std::string TableRows(const std::string& path) {
  std::istringstream in(Slurp(path));
  std::string rows;
  for (std::string l; std::getline(in, l);)
    if (!l.empty() && l[0] == '|') rows += l + "\n";
  return rows;
}

}  // namespace

TEST_CASE("report: paired comparisons from the episode records of a whole, a sharded and a merged sweep",
          "[integration][scale][report]") {
  TempDir dir("safelane-test-report-paired");
  // Every variant on 3 episodes of 2 s (the paired comparisons need several variants).
  const std::string all = std::string(SAFELANE_CLI) +
                          " benchmark closed-loop --scenario emergency-braking --models sim --duration 2 --quiet"
                          " --seed 5 --episodes 3 --json ";
  REQUIRE(Run(all + (dir / "whole.json") + " --jobs 2") == 0);
  REQUIRE(Run(all + (dir / "s0.json") + " --shard 0/2") == 0);
  REQUIRE(Run(all + (dir / "s1.json") + " --shard 1/2") == 0);
  REQUIRE(Run(std::string(SAFELANE_CLI) + " merge --quiet " + (dir / "merged.json") + " " + (dir / "s1.json") + " " +
              (dir / "s0.json")) == 0);
  CHECK(ReadJson(dir / "merged.json")["episode_records"].size() == 3);
  REQUIRE(Run(kReport + (dir / "whole.json") + " --out " + (dir / "r-whole"), dir / "err") == 0);
  REQUIRE(Run(kReport + (dir / "merged.json") + " --no-figures --out " + (dir / "r-merged")) == 0);
  REQUIRE(Run(kReport + (dir / "s0.json") + " " + (dir / "s1.json") + " --no-figures --out " + (dir / "r-shards")) == 0);
  const std::string tables = "/monte-carlo-emergency-braking/tables/";
  const std::string paired = TableRows(dir / ("r-whole" + tables + "paired.md"));
  INFO(paired);
  // Every variant against CV-MPC and LSTM-MPC against NIO-MPC, Holm-corrected, on the 3 episodes.
  for (const char* row : {"| max RAI_gap [-] | LSTM-MPC − CV-MPC | 3 |", "| max RAI_gap [-] | NIO-MPC − CV-MPC | 3 |",
                          "| max RAI_gap [-] | oracle-MPC − CV-MPC | 3 |", "| min gap [m] | LSTM-MPC − NIO-MPC | 3 |"})
    CHECK_THAT(paired, Catch::Contains(row));
  CHECK_THAT(Slurp(dir / ("r-whole" + tables + "paired.md")), Catch::Contains("Holm-corrected"));
  CHECK_THAT(paired, !Catch::Contains("solve time"));  // timing is not tested
  // The same records, whether from the whole sweep, the merged shards or the shards themselves.
  CHECK(TableRows(dir / ("r-merged" + tables + "paired.md")) == paired);
  CHECK(TableRows(dir / ("r-shards" + tables + "paired.md")) == paired);
  CHECK(TableRows(dir / ("r-shards" + tables + "counts.md")) == TableRows(dir / ("r-whole" + tables + "counts.md")));
  // LaTeX with booktabs, the method in the caption; figures in three formats at two widths.
  const std::string tex = Slurp(dir / ("r-whole" + tables + "means.tex"));
  CHECK_THAT(tex, Catch::Contains("\\toprule") && Catch::Contains("\\bottomrule") && Catch::Contains("BCa bootstrap") &&
                      Catch::Contains("500 resamples"));
  for (const char* fig : {"risk-efficiency", "distributions-risk", "paired-risk"})
    for (const char* width : {"1col", "2col"})
      for (const char* fmt : {"pdf", "svg", "png"}) {
        const std::string f = dir / ("r-whole/monte-carlo-emergency-braking/figures/" + std::string(fig) + "-" + width + "." + fmt);
        INFO(f);
        CHECK(fs::file_size(f) > 1000);
      }
  CHECK(fs::exists(dir / "r-whole/report.md"));
  CHECK_FALSE(fs::exists(dir / "r-whole.partial"));
}

TEST_CASE("report refuses to combine runs that differ, unless --allow-mixed", "[integration][scale][report]") {
  TempDir dir("safelane-test-report-mixed");
  REQUIRE(Run(Sweep(2, dir / "a.json", "", 11)) == 0);
  REQUIRE(Run(Sweep(2, dir / "b.json", "", 21)) == 0);                   // another seed: poolable
  REQUIRE(Run(std::string(SAFELANE_CLI) +  // another scenario definition: 2.5 s episodes
              " benchmark closed-loop --scenario emergency-braking --variant cv --models ngsim --duration 2.5 --quiet"
              " --seed 31 --episodes 2 --json " + (dir / "c.json")) == 0);
  {  // a result of another commit (the field edited: a second build is not at hand in a test)
    json j = ReadJson(dir / "a.json");
    j["provenance"]["commit"] = "0123456789abcdef";
    for (json& r : j["episode_records"]) r["seed"] = r["seed"].get<int>() + 100;  // distinct episodes
    std::ofstream(dir / "other-commit.json") << j.dump();
  }
  // The same sweep's files pool their episodes.
  REQUIRE(Run(kReport + (dir / "a.json") + " " + (dir / "b.json") + " --no-figures --out " + (dir / "ok")) == 0);
  CHECK_THAT(Slurp(dir / "ok/monte-carlo-emergency-braking/tables/means.md"), Catch::Contains("4 episodes"));
  // Another scenario definition: refused, naming both files and the field.
  CHECK(Run(kReport + (dir / "a.json") + " " + (dir / "c.json") + " --out " + (dir / "bad"), dir / "err") == 3);
  std::string err = Slurp(dir / "err");
  CHECK_THAT(err, Catch::Contains("refusing to combine") && Catch::Contains("a.json") && Catch::Contains("c.json") &&
                      Catch::Contains("sweep.config_hash") && Catch::Contains("--allow-mixed"));
  CHECK_FALSE(fs::exists(dir / "bad"));
  CHECK_FALSE(fs::exists(dir / "bad.partial"));
  // Another commit: refused too.
  CHECK(Run(kReport + (dir / "a.json") + " " + (dir / "other-commit.json") + " --out " + (dir / "bad"), dir / "err") == 3);
  CHECK_THAT(Slurp(dir / "err"), Catch::Contains("provenance.commit") && Catch::Contains("other-commit.json"));
  // The same episodes twice: refused, --allow-mixed or not.
  CHECK(Run(kReport + (dir / "a.json") + " " + (dir / "a.json") + " --allow-mixed --out " + (dir / "bad"), dir / "err") == 3);
  CHECK_THAT(Slurp(dir / "err"), Catch::Contains("seed 11") && Catch::Contains("twice"));
  CHECK_FALSE(fs::exists(dir / "bad"));
  // --allow-mixed: a warning naming the difference, and the captions say so.
  REQUIRE(Run(kReport + (dir / "a.json") + " " + (dir / "c.json") + " --allow-mixed --no-figures --out " + (dir / "mixed"),
              dir / "err") == 0);
  CHECK_THAT(Slurp(dir / "err"), Catch::Contains("warning") && Catch::Contains("sweep.config_hash"));
  CHECK_THAT(Slurp(dir / "mixed/monte-carlo-emergency-braking/tables/means.md"), Catch::Contains("--allow-mixed"));
  // Bad input: a file that is not a result, named; an existing folder that is not a report.
  { std::ofstream(dir / "junk.json") << "{\"x\": 1}"; }
  CHECK(Run(kReport + (dir / "junk.json") + " --out " + (dir / "bad"), dir / "err") == 3);
  CHECK_THAT(Slurp(dir / "err"), Catch::Contains("junk.json") && Catch::Contains("not a result file"));
  fs::create_directories(dir / "notes");
  { std::ofstream(dir / "notes/keep.txt") << "mine"; }
  CHECK(Run(kReport + (dir / "a.json") + " --no-figures --out " + (dir / "notes"), dir / "err") == 2);
  CHECK(Slurp(dir / "notes/keep.txt") == "mine");
}
