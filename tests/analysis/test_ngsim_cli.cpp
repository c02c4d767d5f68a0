// `safelane analyze lane-changes` on the first tracks of the shared NGSIM subset: the result
// file's shape, the trackability target, and exit code 3 for a bad data folder. Unset
// SAFELANE_SHARED_DATA = a user's clone: skipped with a message; set but missing data = failure.
#include <sys/wait.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "support/provenance.hpp"
#include "support/shared_data.hpp"

namespace {
int Run(const std::string& args) {
  const std::string cmd = std::string(SAFELANE_ANALYSIS_CLI) + " " + args + " > /dev/null 2>&1";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}
std::filesystem::path TempDir(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() / ("safelane-analysis-" + name + "-" + std::to_string(getpid()));
  std::filesystem::create_directories(d);
  return d;
}
// The target for the planned path's trackability (docs/lane-change-analysis.md).
constexpr double kTrackabilityTarget_m = 0.2;
}  // namespace

TEST_CASE("analyze lane-changes on four subset tracks writes the documented result", "[integration][analysis]") {
  SAFELANE_REQUIRE_SHARED_SUBSET(data, "");
  REQUIRE(std::filesystem::is_directory(data + "/tracks"));
  const auto dir = TempDir("lc");
  const std::string json = (dir / "lc.json").string();
  REQUIRE(Run("analyze lane-changes --data " + data + " --json " + json + " --max-tracks 4 --no-plot --quiet") == 0);
  std::ifstream in(json);
  const nlohmann::json j = nlohmann::json::parse(in);
  CHECK(j["tracks"] == 4);
  REQUIRE(j["lane_changes"].get<int>() >= 1);
  for (const char* who : {"human", "planned"})
    for (const char* f : {"duration_s", "peak_lat_acc_mps2", "rms_lat_acc_mps2", "peak_lat_jerk_mps3"}) {
      INFO(who << "." << f);
      CHECK(j[who][f]["median"].is_number());
      CHECK(j[who][f]["p95"].is_number());
    }
  CHECK(j["planned_more_comfortable_fraction"].is_number());
  CHECK(j["planned_faster_fraction"].is_number());
  CHECK(j["records"].size() == j["lane_changes"].get<std::size_t>());
  safelane::test::CheckProvenanceBlock(j.at("provenance"));
  CHECK(j["settings"]["smoothing"]["filter"] == "savitzky-golay");
  REQUIRE(j["tracked_count"].get<int>() >= 1);
  CHECK(j["tracking_error_m"]["rms"]["median"].get<double>() < kTrackabilityTarget_m);
  // These four tracks change lanes at 14-21 m/s, where the MPC converges: every change executed.
  CHECK(j["tracking_reached_target_count"] == j["tracked_count"]);
  CHECK(j["mpc_not_solved_steps"] == 0);
  std::filesystem::remove_all(dir);
}

TEST_CASE("analyze lane-changes: a missing data folder is bad input (exit 3), nothing written", "[integration][analysis]") {
  const auto dir = TempDir("bad");
  const std::string json = (dir / "out.json").string();
  CHECK(Run("analyze lane-changes --data " + (dir / "no-such-folder").string() + " --json " + json + " --no-plot") == 3);
  CHECK_FALSE(std::filesystem::exists(json));
  // A folder without CSV files.
  CHECK(Run("analyze lane-changes --data " + dir.string() + " --json " + json + " --no-plot") == 3);
  CHECK_FALSE(std::filesystem::exists(json));
  std::filesystem::remove_all(dir);
}

TEST_CASE("analyze gap-sweep writes its cells", "[integration][analysis]") {
  const auto dir = TempDir("sweep");
  const std::string json = (dir / "sweep.json").string();
  REQUIRE(Run("analyze gap-sweep --json " + json + " --gaps 5,40 --relative-speeds 0 --no-plot --quiet") == 0);
  std::ifstream in(json);
  const nlohmann::json j = nlohmann::json::parse(in);
  CHECK(j["cells"].size() == 2 * 1 * 3);
  safelane::test::CheckProvenanceBlock(j.at("provenance"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("train --model lc-planner and analyze lc-planner on the subset write the documented files", "[integration][analysis]") {
  SAFELANE_REQUIRE_SHARED_SUBSET(data, "");
  const auto dir = TempDir("lc-planner");
  const std::string model = (dir / "lc.json").string(), json = (dir / "test.json").string();
  // Three epochs: the files' shape, not the model's quality (docs/lane-change-planner.md has that).
  REQUIRE(Run("train --data " + data + "/tracks --model lc-planner --out " + model + " --epochs 3 --seed 2 --quiet") == 0);
  {
    std::ifstream in(model);
    const nlohmann::json m = nlohmann::json::parse(in);
    CHECK(m["format"] == "safelane-prediction-model");
    CHECK(m["content"]["kind"] == "lc-planner");
    CHECK(m["content"]["training"]["epochs"] == 3);
    CHECK(m["content"]["training"]["data"]["examples"]["train"].get<int>() > 100);
    CHECK(m["content"]["metrics"]["drivers_safety"]["test"].is_number());
  }
  // A planner model is not a predictor: evaluate refuses it as bad input.
  CHECK(Run("evaluate --data " + data + "/tracks --model " + model) != 0);
  REQUIRE(Run("analyze lc-planner --data " + data + " --model " + model + " --json " + json + " --quiet") == 0);
  std::ifstream in(json);
  const nlohmann::json j = nlohmann::json::parse(in);
  CHECK(j["split"] == "test");
  REQUIRE(j["compared"].get<int>() > 20);
  CHECK(j["records"].size() == j["compared"].get<std::size_t>());
  for (const char* who : {"driver", "cubic", "lstm"})
    for (const char* f : {"duration_s", "peak_lat_acc_mps2", "rms_lat_acc_mps2", "peak_lat_jerk_mps3"}) {
      INFO(who << "." << f);
      const nlohmann::json& s = j["summary"][who][f];
      CHECK(s["mean"].is_number());
      CHECK(s["ci95"][0].get<double>() <= s["mean"].get<double>());
      CHECK(s["ci95"][1].get<double>() >= s["mean"].get<double>());
    }
  CHECK(j["summary"]["lstm"]["lateral_rmse_vs_driver_m"]["mean"].get<double>() > 0.0);
  CHECK(j["summary"]["cubic"]["lateral_rmse_vs_driver_m"]["mean"].get<double>() > 0.0);
  CHECK(j["rmse_lstm_minus_cubic_m"]["pairs"] == j["cubic_planned"]);
  safelane::test::CheckProvenanceBlock(j.at("provenance"));
  std::filesystem::remove_all(dir);
}
