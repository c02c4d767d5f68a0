// `evaluate --shard I/N` + `safelane merge`: an evaluation split by track over shards merges
// into the unsharded result (trajectory metrics and, for the intention model, the intention
// counts), and merge refuses a missing, a doubled and a foreign shard; `evaluate --forecasts`
// exports the windows, features and forecasts the metrics were computed from. Data: a small
// simulated data set written by `generate-dataset` (so the test does not need the NGSIM subset).
#include <catch2/catch.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

using nlohmann::json;
namespace fs = std::filesystem;

namespace {

// Shards add their sums in another order than the unsharded run, and a network predicts its
// windows in batches of another composition (Eigen's GEMM blocks them differently, in float):
// equal up to rounding. Measured: 1e-14 for cv, 1e-11 for intention-sim.
constexpr double kSumOrderRelTol = 1e-9;

int Run(const std::string& cmd) {
  const int status = std::system((cmd + " > /dev/null 2>&1").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

json ReadJson(const fs::path& p) {
  std::ifstream in(p);
  REQUIRE(in);
  return json::parse(in);
}

void CheckClose(const json& a, const json& b, const std::string& what) {
  INFO(what << ": " << a.dump() << " vs " << b.dump());
  if (a.is_array()) {
    REQUIRE(b.is_array());
    REQUIRE(a.size() == b.size());
    for (std::size_t i = 0; i < a.size(); ++i) CheckClose(a[i], b[i], what + "[" + std::to_string(i) + "]");
  } else if (a.is_number_float() || b.is_number_float()) {
    CHECK(b.get<double>() == Approx(a.get<double>()).epsilon(kSumOrderRelTol).margin(1e-300));
  } else {
    CHECK(a == b);
  }
}

struct Fixture {
  fs::path dir;
  std::string cli = SAFELANE_CLI;
  // ctest runs the test cases in parallel: one folder per case and process
  explicit Fixture(const std::string& name)
      : dir(fs::temp_directory_path() / ("safelane-evaluate-shards-" + name + "-" + std::to_string(getpid()))) {
    fs::remove_all(dir);
    fs::create_directories(dir);
    REQUIRE(Run(cli + " generate-dataset --out " + (dir / "data").string() + " --episodes 1 --duration 30 --seed 3 --quiet") == 0);
  }
  ~Fixture() { fs::remove_all(dir); }
  std::string Evaluate(const std::string& model, const std::string& out, const std::string& extra = "") const {
    return cli + " evaluate --data " + (dir / "data" / "tracks").string() + " --model " + model + " --split all --quiet --json " +
           (dir / out).string() + " " + extra;
  }
  std::string P(const std::string& f) const { return (dir / f).string(); }
};

}  // namespace

TEST_CASE("evaluation shards merge into the unsharded evaluation", "[integration][scale]") {
  Fixture f("merge");
  for (const std::string model : {"cv", "intention-sim"}) {
    INFO("model " << model);
    REQUIRE(Run(f.Evaluate(model, "full.json")) == 0);
    for (int i = 0; i < 3; ++i) REQUIRE(Run(f.Evaluate(model, "s" + std::to_string(i) + ".json", "--shard " + std::to_string(i) + "/3")) == 0);
    // any order
    REQUIRE(Run(f.cli + " merge " + f.P("merged.json") + " " + f.P("s2.json") + " " + f.P("s0.json") + " " + f.P("s1.json")) == 0);
    const json full = ReadJson(f.P("full.json")), merged = ReadJson(f.P("merged.json"));
    const json shard0 = ReadJson(f.P("s0.json"));
    CHECK(shard0["format"] == "safelane-evaluation-shard");
    CHECK(shard0["sums"]["samples"].get<long>() < full["samples"].get<long>());  // a shard is a part
    CHECK(merged["samples"] == full["samples"]);
    for (const char* key : {"model", "split", "horizons_s", "data", "model_source", "settings", "config"}) CHECK(merged[key] == full[key]);
    CheckClose(full["rmse_m"], merged["rmse_m"], "rmse_m");
    CheckClose(full["ade_m"], merged["ade_m"], "ade_m");
    CheckClose(full["fde_m"], merged["fde_m"], "fde_m");
    CHECK(full.contains("intention") == merged.contains("intention"));
    if (full.contains("intention")) {
      CHECK(model == "intention-sim");
      for (auto it = full["intention"].begin(); it != full["intention"].end(); ++it) CheckClose(it.value(), merged["intention"][it.key()], it.key());
    }
  }
}

TEST_CASE("merge refuses missing, doubled and foreign evaluation shards", "[integration][scale]") {
  Fixture f("refuse");
  for (int i = 0; i < 2; ++i) REQUIRE(Run(f.Evaluate("cv", "s" + std::to_string(i) + ".json", "--shard " + std::to_string(i) + "/2")) == 0);
  REQUIRE(Run(f.Evaluate("ca", "ca1.json", "--shard 1/2")) == 0);
  const std::string out = f.P("m.json");
  CHECK(Run(f.cli + " merge " + out + " " + f.P("s0.json")) == 3);                              // 1/2 missing
  CHECK(Run(f.cli + " merge " + out + " " + f.P("s0.json") + " " + f.P("s0.json")) == 3);       // doubled
  CHECK(Run(f.cli + " merge " + out + " " + f.P("s0.json") + " " + f.P("ca1.json")) == 3);      // another model
  CHECK_FALSE(fs::exists(out));
  CHECK(Run(f.Evaluate("cv", "x.json", "--shard 2/2")) == 3);                                   // index out of range
  CHECK(Run(f.cli + " merge " + out + " " + f.P("s0.json") + " " + f.P("s1.json")) == 0);
  CHECK(fs::exists(out));
}

namespace {

// An `evaluate --forecasts` CSV: its header and its rows (split column as NaN).
struct ForecastCsv {
  std::map<std::string, std::size_t> column;
  std::vector<std::vector<double>> rows;
  std::vector<std::string> splits;
  double at(std::size_t row, const std::string& name) const { return rows[row][column.at(name)]; }  // throws on a missing column
};

ForecastCsv ReadForecastCsv(const fs::path& p) {
  std::ifstream in(p);
  REQUIRE(in);
  ForecastCsv csv;
  std::string line, cell;
  REQUIRE(std::getline(in, line));
  std::istringstream header(line);
  for (std::size_t i = 0; std::getline(header, cell, ','); ++i) csv.column[cell] = i;
  while (std::getline(in, line)) {
    std::istringstream row(line);
    std::vector<double> values;
    for (std::size_t i = 0; std::getline(row, cell, ','); ++i) {
      if (i == 2) csv.splits.push_back(cell);
      values.push_back(i == 2 ? std::nan("") : std::stod(cell));
    }
    REQUIRE(values.size() == csv.column.size());
    csv.rows.push_back(std::move(values));
  }
  return csv;
}

// The CSV holds offsets with 9 significant digits: below 100 m to 5e-7 m. The squared errors
// summed from them against the JSON's sums of the exact values: relative 1e-5.
constexpr double kCsvOffsetTol_m = 1e-6;
constexpr double kCsvRmseRelTol = 1e-5;

}  // namespace

TEST_CASE("evaluate --forecasts exports the windows and forecasts the metrics were computed from", "[integration][scale]") {
  Fixture f("forecasts");
  for (const std::string model : {"cv", "lstm-sim"}) {
    INFO("model " << model);
    REQUIRE(Run(f.Evaluate(model, "e.json", "--forecasts " + f.P("w.csv"))) == 0);
    const json e = ReadJson(f.P("e.json"));
    const ForecastCsv csv = ReadForecastCsv(f.P("w.csv"));
    // 8 leading columns, 16 x 9 features, 25 x 2 true and 25 x 2 predicted offsets
    CHECK(csv.column.size() == 8 + 16 * 9 + 4 * 25);
    CHECK(csv.column.count("f15_leader_rel_speed_mps") == 1);
    CHECK(csv.column.count("pred_dy25_m") == 1);
    REQUIRE(static_cast<long>(csv.rows.size()) == e["samples"].get<long>());
    REQUIRE(csv.rows.size() > 1000);
    std::vector<double> se(25, 0.0);
    double cv_deviation_m = 0.0, present_dx_m = 0.0, present_speed_deviation = 0.0;
    long unnamed_splits = 0;
    for (std::size_t r = 0; r < csv.rows.size(); ++r) {
      unnamed_splits += csv.splits[r] != "train" && csv.splits[r] != "validation" && csv.splits[r] != "test";
      // the present is the last history step: zero offset, its own speed (a float)
      present_dx_m = std::max(present_dx_m, std::abs(csv.at(r, "f15_dx_m")));
      present_speed_deviation = std::max(present_speed_deviation, std::abs(csv.at(r, "f15_speed_mps") / csv.at(r, "speed_mps") - 1.0));
      for (int k = 1; k <= 25; ++k) {
        const std::string n = std::to_string(k);
        const double px = csv.at(r, "pred_dx" + n + "_m"), py = csv.at(r, "pred_dy" + n + "_m");
        const double ex = px - csv.at(r, "true_dx" + n + "_m"), ey = py - csv.at(r, "true_dy" + n + "_m");
        se[k - 1] += ex * ex + ey * ey;
        if (model == "cv") {  // p_k - p_0 = v_0 t_k (cos psi_0, sin psi_0)
          const double t = 0.2 * k, v = csv.at(r, "speed_mps"), psi = csv.at(r, "heading_rad");
          cv_deviation_m = std::max({cv_deviation_m, std::abs(px - v * std::cos(psi) * t), std::abs(py - v * std::sin(psi) * t)});
        }
      }
    }
    CHECK(unnamed_splits == 0);
    CHECK(present_dx_m == 0.0);
    CHECK(present_speed_deviation <= 1e-7);  // float rounding of the feature
    CHECK(cv_deviation_m <= kCsvOffsetTol_m);
    for (int h = 1; h <= 5; ++h) {
      INFO("horizon " << h << " s");
      CHECK(std::sqrt(se[5 * h - 1] / csv.rows.size()) == Approx(e["rmse_m"][h - 1].get<double>()).epsilon(kCsvRmseRelTol));
    }
  }
}
