// Training survives an interruption: a run stopped in the middle of an epoch (the progress
// callback throws, as a kill would stop it) and resumed from its last checkpoint gives weights
// bit-identical to an uninterrupted run with the same seed, for every network kind (for the
// intention model also across its two training stages). Small networks on a strided part of
// the shared NGSIM subset ($SAFELANE_SHARED_DATA, which .ci/run sets; unset, as in a user's clone,
// the tests are skipped with a message, as the other NGSIM tests; set but missing data fails).
#include <catch2/catch.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "safelane/prediction/dataset.hpp"
#include "safelane/prediction/training.hpp"
#include "support/shared_data.hpp"

using namespace safelane;
namespace fs = std::filesystem;

namespace {

const Dataset& Data(const std::string& tracks_dir) {
  static const Dataset d = LoadDataset(tracks_dir);
  return d;
}

struct Interrupted {};

TrainOptions Options(ModelKind kind, const std::string& checkpoint) {
  TrainOptions o;
  o.kind = kind;
  o.architecture.encoder_hidden = 6;
  o.architecture.decoder_hidden = 6;
  o.architecture.classifier_hidden = 6;
  o.architecture.nio_hidden = 6;
  o.train_stride = 60;  // a few hundred windows: a second per run
  o.batch_size = 16;
  o.max_epochs = 3;
  o.patience = 100;  // no early stop: every epoch runs
  o.seed = 17;
  o.checkpoint_path = checkpoint;
  return o;
}

std::vector<Eigen::MatrixXf> Weights(PredictionModel& m) {
  std::vector<Eigen::MatrixXf> w;
  for (auto* p : m.networks.Parameters()) w.push_back(p->value);
  return w;
}

/// The training history without its wall-clock field.
nlohmann::json History(const PredictionModel& m) {
  nlohmann::json h = nlohmann::json::parse(m.training_json).at("history");
  for (auto& e : h) e.erase("elapsed_s");
  return h;
}

}  // namespace

TEST_CASE("training interrupted mid-epoch resumes to the uninterrupted weights", "[integration][scale]") {
  SAFELANE_REQUIRE_SHARED_SUBSET(tracks, "/tracks");
  const ModelKind kind = GENERATE(ModelKind::kNio, ModelKind::kLstm, ModelKind::kIntention);
  // intention: 2 stages x 3 epochs; stop in the classifier stage, at the stage boundary, or in the
  // trajectory stage. The others: stop in epoch 2 or 3.
  const int stop_after_epochs = kind == ModelKind::kIntention ? GENERATE(1, 3, 4) : GENERATE(1, 2);
  INFO(ToString(kind) << ", interrupted after " << stop_after_epochs << " epoch(s)");
  const fs::path dir = fs::temp_directory_path() / "safelane-test-train-resume";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string checkpoint = (dir / "ckpt.json").string();

  PredictionModel whole = TrainModel(Data(tracks), Options(kind, ""));

  int epochs_done = 0;
  bool stopped = false;
  const ProgressCallback stop = [&](const TrainProgress& p) {
    if (p.epoch_done) ++epochs_done;
    else if (epochs_done == stop_after_epochs && p.batch > 1) {  // inside the next epoch, before its checkpoint
      stopped = true;
      throw Interrupted{};
    }
  };
  CHECK_THROWS_AS(TrainModel(Data(tracks), Options(kind, checkpoint), stop), Interrupted);
  REQUIRE(stopped);
  REQUIRE(fs::exists(checkpoint));
  TrainOptions again = Options(kind, checkpoint);
  again.resume = true;
  PredictionModel resumed = TrainModel(Data(tracks), again);

  const auto a = Weights(whole), b = Weights(resumed);
  REQUIRE(a.size() == b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    INFO("parameter block " << k);
    CHECK((a[k].array() == b[k].array()).all());  // bit-identical, not merely close
  }
  CHECK(History(whole) == History(resumed));
  CHECK(nlohmann::json::parse(whole.metrics_json) == nlohmann::json::parse(resumed.metrics_json));
  fs::remove_all(dir);
}

TEST_CASE("the resume comparison sees a checkpoint that lost its batch-order state", "[integration][scale]") {
  SAFELANE_REQUIRE_SHARED_SUBSET(tracks, "/tracks");
  // The check above can fail: resuming with the RNG state of the checkpoint replaced (as a
  // resume that re-seeded the batch order would do) gives different weights.
  const fs::path dir = fs::temp_directory_path() / "safelane-test-train-resume-negative";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string checkpoint = (dir / "ckpt.json").string();
  PredictionModel whole = TrainModel(Data(tracks), Options(ModelKind::kNio, ""));
  int epochs_done = 0;
  const ProgressCallback stop = [&](const TrainProgress& p) {
    if (p.epoch_done) ++epochs_done;
    else if (epochs_done == 1 && p.batch > 1) throw Interrupted{};
  };
  CHECK_THROWS_AS(TrainModel(Data(tracks), Options(ModelKind::kNio, checkpoint), stop), Interrupted);
  nlohmann::json c;
  {
    std::ifstream in(checkpoint);
    c = nlohmann::json::parse(in);
  }
  c["rng"] = c["rng"].get<std::uint64_t>() ^ 1u;
  { std::ofstream(checkpoint) << c.dump(); }
  TrainOptions again = Options(ModelKind::kNio, checkpoint);
  again.resume = true;
  PredictionModel resumed = TrainModel(Data(tracks), again);
  const auto a = Weights(whole), b = Weights(resumed);
  bool all_equal = true;
  for (std::size_t k = 0; k < a.size(); ++k) all_equal = all_equal && (a[k].array() == b[k].array()).all();
  CHECK_FALSE(all_equal);
  fs::remove_all(dir);
}
