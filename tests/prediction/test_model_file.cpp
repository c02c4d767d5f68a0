// Model files: a save/load round trip keeps every weight, the normalisation and the metadata;
// a corrupt file (bad JSON, a changed digit), another format version and weights that do not
// fit the architecture are clear errors; names are found through SAFELANE_MODELS_DIR.
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "safelane/core/checksum.hpp"
#include "safelane/core/error.hpp"
#include "safelane/prediction/model.hpp"
#include "safelane/prediction/predictors.hpp"

using namespace safelane;
namespace fs = std::filesystem;

namespace {

std::string TempPath(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("safelane-test-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return (dir / name).string();
}

PredictionModel SmallModel(ModelKind kind) {
  ArchitectureOptions a;
  a.encoder_hidden = 5;
  a.decoder_hidden = 4;
  a.classifier_hidden = 3;
  a.nio_hidden = 6;
  PredictionModel m(kind, a);
  std::mt19937_64 rng(11);
  if (m.networks.nio) m.networks.nio->Initialize(rng);
  if (m.networks.classifier) m.networks.classifier->Initialize(rng);
  if (m.networks.trajectory) m.networks.trajectory->Initialize(rng);
  m.name = "small-" + ToString(kind);
  for (int f = 0; f < kFeatureCount; ++f) {
    m.normalisation.input_mean.push_back(0.1 * f);
    m.normalisation.input_std.push_back(1.0 + f);
  }
  m.normalisation.target_scale_m = 2.5;
  m.training_json = R"({"seed":7,"command":"safelane train ..."})";
  m.metrics_json = R"({"test":{"rmse_m":[1,2,3,4,5]}})";
  return m;
}

std::string Read(const std::string& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
void Write(const std::string& p, const std::string& s) { std::ofstream(p) << s; }

std::string WithChecksum(nlohmann::json file) {  // the file format's checksum (docs/prediction.md)
  file["checksum_fnv1a64"] = Fnv1a64Hex(file["content"].dump(), kModelFileFnvOffsetBasis);
  return file.dump();
}

}  // namespace

TEST_CASE("Model file round trip keeps weights, normalisation and metadata", "[unit][prediction]") {
  for (ModelKind kind : {ModelKind::kNio, ModelKind::kLstm, ModelKind::kIntention}) {
    INFO("model " << ToString(kind));
    PredictionModel m = SmallModel(kind);
    const std::string path = TempPath("m-" + ToString(kind) + ".json");
    SaveModel(m, path);
    PredictionModel r = LoadModel(path);
    CHECK(r.name == m.name);
    CHECK(r.kind == kind);
    CHECK(r.architecture.encoder_hidden == 5);
    CHECK(r.normalisation.input_std == m.normalisation.input_std);
    CHECK(r.normalisation.target_scale_m == 2.5);
    CHECK(nlohmann::json::parse(r.training_json)["seed"] == 7);
    CHECK(nlohmann::json::parse(r.metrics_json)["test"]["rmse_m"].size() == 5);
    auto a = m.networks.Parameters(), b = r.networks.Parameters();
    REQUIRE(a.size() == b.size());
    for (std::size_t k = 0; k < a.size(); ++k) CHECK(a[k]->value == b[k]->value);  // bit-exact floats
  }
}

TEST_CASE("Corrupt or mismatched model files are clear errors", "[unit][prediction]") {
  const std::string path = TempPath("good.json");
  SaveModel(SmallModel(ModelKind::kLstm), path);
  const std::string good = Read(path);
  const std::string bad = TempPath("bad.json");

  SECTION("truncated") {
    Write(bad, good.substr(0, good.size() / 2));
    CHECK_THROWS_WITH(LoadModel(bad), Catch::Contains("bad.json") && Catch::Contains("not valid JSON"));
  }
  SECTION("one weight changed") {
    nlohmann::json j = nlohmann::json::parse(good);
    j["content"]["parameters"][0]["values"][3] = 0.125;
    Write(bad, j.dump());
    CHECK_THROWS_WITH(LoadModel(bad), Catch::Contains("checksum mismatch"));
  }
  SECTION("other format version") {
    nlohmann::json j = nlohmann::json::parse(good);
    j["format_version"] = 99;
    Write(bad, j.dump());
    CHECK_THROWS_WITH(LoadModel(bad), Catch::Contains("version 99"));
  }
  SECTION("weights that do not fit the architecture") {
    nlohmann::json j = nlohmann::json::parse(good);
    j["content"]["architecture"]["encoder_hidden"] = 6;
    Write(bad, WithChecksum(j));  // a consistent checksum: the mismatch itself must be caught
    CHECK_THROWS_WITH(LoadModel(bad), Catch::Contains("does not match the architecture"));
  }
  SECTION("not a model") {
    Write(bad, R"({"hello": 1})");
    CHECK_THROWS_AS(LoadModel(bad), InputError);
  }
  SECTION("the unchanged file loads") { CHECK_NOTHROW(LoadModel(path)); }
}

TEST_CASE("Model names are found through SAFELANE_MODELS_DIR", "[unit][prediction]") {
  const std::string dir = fs::path(TempPath("x")).parent_path() / "models";
  fs::create_directories(dir);
  SaveModel(SmallModel(ModelKind::kNio), dir + "/tiny-nio.json");
  ::setenv("SAFELANE_MODELS_DIR", dir.c_str(), 1);
  CHECK(FindModelFile("tiny-nio") == dir + "/tiny-nio.json");
  const auto p = MakePredictor("tiny-nio");
  CHECK(p->name() == "small-nio");
  CHECK_THROWS_WITH(FindModelFile("no-such"), Catch::Contains(dir));
  ::unsetenv("SAFELANE_MODELS_DIR");
}
