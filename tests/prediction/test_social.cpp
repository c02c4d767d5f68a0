// The social network's gradients against central differences, its masking, deterministic
// training for a seed, its model file and its use of the scene's neighbours.
#include <catch2/catch.hpp>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <functional>
#include <random>

#include <nlohmann/json.hpp>

#include "safelane/prediction/model.hpp"
#include "safelane/prediction/neighbour_grid.hpp"
#include "safelane/prediction/evaluation.hpp"
#include "safelane/prediction/networks.hpp"
#include "safelane/prediction/predictors.hpp"
#include "safelane/prediction/training.hpp"
#include "support/finite_difference.hpp"

using namespace safelane;
using M = nn::Matrix<double>;

namespace {
constexpr int S = kNeighbourSlots, G = kNeighbourFeatureCount;
}  // namespace

namespace {

constexpr std::uint64_t kSeed = 20261221;
// As for the other networks (test_nn.cpp): central differences in double err by ~1e-10
// relatively, a missing term by O(1).
constexpr double kGradientRelativeTolerance = 1e-4;

M Random(Eigen::Index r, Eigen::Index c, std::mt19937_64& rng, double scale = 1.0) {
  return test::RandomUniformMatrix(r, c, rng, scale);
}

// A batch of B samples; slot s of sample j present (mask 1) at steps >= first[s, j].
Batch<double> SocialBatch(std::mt19937_64& rng, int F, int steps, int future, int B) {
  Batch<double> b;
  for (int t = 0; t < steps; ++t) b.history.push_back(Random(F, B, rng));
  b.target = Random(2 * future, B, rng);
  std::uniform_int_distribution<int> first(0, steps);  // = steps: absent
  std::vector<int> from(S * B);
  for (int& v : from) v = first(rng);
  for (int t = 0; t < steps; ++t) {
    M x = Random(G, S * B, rng);
    for (int c = 0; c < S * B; ++c) x(0, c) = t >= from[c] ? 1.0 : 0.0;
    b.neighbours.push_back(x);
  }
  return b;
}

}  // namespace

TEST_CASE("Social network: loss gradients match central differences", "[unit][prediction]") {
  // Both poolings, with and without per-sample loss weights (TrainOptions::interacting_weight).
  const auto pooling = GENERATE(NeighbourPooling::kConcat, NeighbourPooling::kMean);
  const bool weighted = GENERATE(false, true);
  std::mt19937_64 rng(kSeed);
  SocialEncoderDecoder<double> net(4, G, S, 5, 3, 6, 3, pooling);
  net.Initialize(rng);
  for (auto* p : net.Parameters()) p->value = Random(p->value.rows(), p->value.cols(), rng, 0.6);
  Batch<double> b = SocialBatch(rng, 4, 4, 3, 3);
  if (weighted) b.sample_weights = {1.0, 5.0, 0.5};
  nn::ZeroGradients(net.Parameters());
  net.LossAndGradient(b);
  std::vector<double*> slots;
  std::vector<double> analytic;
  for (auto* p : net.Parameters())
    for (Eigen::Index i = 0; i < p->value.size(); ++i) {
      slots.push_back(p->value.data() + i);
      analytic.push_back(p->grad.data()[i]);
    }
  Eigen::VectorXd x(slots.size()), g = Eigen::Map<Eigen::VectorXd>(analytic.data(), analytic.size());
  for (std::size_t i = 0; i < slots.size(); ++i) x(i) = *slots[i];
  const Eigen::MatrixXd J = test::CentralDifferenceJacobian(
      [&](const Eigen::VectorXd& z) {
        for (std::size_t i = 0; i < slots.size(); ++i) *slots[i] = z(i);
        SocialEncoderDecoder<double> copy = net;
        Eigen::VectorXd v(1);
        v(0) = copy.LossAndGradient(b);
        return v;
      },
      x);
  const Eigen::VectorXd numeric = J.row(0).transpose();
  CHECK((g - numeric).norm() / std::max(g.norm(), numeric.norm()) <= kGradientRelativeTolerance);
  // The neighbour encoder gets a gradient (the pooled context reaches the loss).
  const auto params = net.Parameters();
  REQUIRE(params[2]->name == "social.neighbour.W");
  CHECK(params[2]->grad.norm() > 1e-3);
  // The inference path gives the training forward pass.
  SocialEncoderDecoder<double>::Cache k;
  constexpr double kInferenceTolerance = 1e-12;  // only the summation order differs
  CHECK((net.Forward(b, k) - net.Predict(b)).cwiseAbs().maxCoeff() <= kInferenceTolerance);
  // The weighted loss is the weighted mean of the samples' plain losses.
  if (weighted) {
    double sum = 0.0;
    for (Eigen::Index j = 0; j < 3; ++j) {
      Batch<double> one = b;
      one.sample_weights.clear();
      one.target = b.target.col(j);
      for (auto& h : one.history) h = M(h.col(j));
      for (auto& step : one.neighbours) {
        M c(G, S);
        for (int s = 0; s < S; ++s) c.col(s) = step.col(s * 3 + j);
        step = c;
      }
      SocialEncoderDecoder<double> copy = net;
      sum += b.sample_weights[j] * copy.LossAndGradient(one);
    }
    SocialEncoderDecoder<double> copy = net;
    CHECK(copy.LossAndGradient(b) == Approx(sum / 6.5).epsilon(1e-12));
  }
}

TEST_CASE("Social network: the concatenation keeps the slots apart, the mean does not", "[unit][prediction]") {
  // The same neighbour in the left leader's slot or in the right follower's: the mean pools both
  // to the same context, the concatenation tells them apart.
  for (const auto pooling : {NeighbourPooling::kConcat, NeighbourPooling::kMean}) {
    std::mt19937_64 rng(kSeed + 2);
    SocialEncoderDecoder<double> net(4, G, S, 5, 3, 6, 3, pooling);
    net.Initialize(rng);
    for (auto* p : net.Parameters()) p->value = Random(p->value.rows(), p->value.cols(), rng, 0.6);
    Batch<double> left = SocialBatch(rng, 4, 4, 3, 1);
    for (auto& x : left.neighbours) {
      x.setZero();
      x.col(static_cast<int>(NeighbourSlot::kLeftLeader)) = Random(G, 1, rng);
      x(0, static_cast<int>(NeighbourSlot::kLeftLeader)) = 1.0;
    }
    Batch<double> right = left;
    for (auto& x : right.neighbours) x.col(static_cast<int>(NeighbourSlot::kRightFollower)).swap(x.col(static_cast<int>(NeighbourSlot::kLeftLeader)));
    const double d = (net.Predict(left) - net.Predict(right)).cwiseAbs().maxCoeff();
    if (pooling == NeighbourPooling::kConcat) CHECK(d > 1e-3);
    else CHECK(d == 0.0);
  }
}

TEST_CASE("Social network: masked slots equal no neighbours at all", "[unit][prediction]") {
  std::mt19937_64 rng(kSeed + 1);
  SocialEncoderDecoder<double> net(4, G, S, 5, 3, 6, 3);
  net.Initialize(rng);
  for (auto* p : net.Parameters()) p->value = Random(p->value.rows(), p->value.cols(), rng, 0.6);
  Batch<double> none = SocialBatch(rng, 4, 4, 3, 2);
  Batch<double> masked = none;
  for (auto& x : none.neighbours) x.setZero();  // what NeighbourFeatures writes without neighbours
  for (auto& x : masked.neighbours) x.row(0).setZero();  // every slot filled with values, all masked
  const M y_none = net.Predict(none);
  CHECK((net.Predict(masked) - y_none).cwiseAbs().maxCoeff() == 0.0);
  // A slot present only at the last steps: the values left in its masked earlier steps are
  // ignored too (what the neighbour's history does not reach back to).
  Batch<double> late_zero = masked, late_junk = masked;
  for (std::size_t t = 0; t < masked.neighbours.size(); ++t) {
    const bool observed = t + 2 >= masked.neighbours.size();
    late_junk.neighbours[t].row(0).setConstant(observed ? 1.0 : 0.0);
    late_zero.neighbours[t] = late_junk.neighbours[t];
    if (!observed) late_zero.neighbours[t].bottomRows(G - 1).setZero();
  }
  CHECK((net.Predict(late_junk) - net.Predict(late_zero)).cwiseAbs().maxCoeff() == 0.0);
  CHECK((net.Predict(late_zero) - y_none).cwiseAbs().maxCoeff() > 1e-3);
  // Unmasked, the same values change the forecast.
  Batch<double> present = masked;
  for (auto& x : present.neighbours) x.row(0).setOnes();
  CHECK((net.Predict(present) - y_none).cwiseAbs().maxCoeff() > 1e-3);
}

namespace {
// Two lanes of simultaneous straight tracks (NGSIM format, 10 Hz, one scene): the followers of
// each lane slow down towards their leader, so that the neighbours carry information.
std::vector<NgsimTrack> TwoLaneTraffic() {
  std::vector<NgsimTrack> tracks;
  for (int i = 0; i < 12; ++i) {
    NgsimTrack t;
    t.vehicle_id = 10 + i;
    const double y = i % 2 ? -5.3 : -1.8, speed = 10.0 + 0.5 * i;
    for (long f = 0; f < 120; ++f) {
      NgsimRecord r;
      r.vehicle_id = t.vehicle_id;
      r.frame = f;
      r.global_time_ms = 1000000 + 100 * f;
      r.x_m = 25.0 * i + speed * 0.1 * f - 0.002 * i * f * f * 0.01;
      r.y_m = y;
      r.speed_mps = speed - 0.0004 * i * f;
      r.lane = i % 2 ? 2 : 1;
      t.records.push_back(r);
    }
    tracks.push_back(t);
  }
  return tracks;
}
}  // namespace

TEST_CASE("Social model: training is deterministic for a seed and the model file round-trips", "[unit][prediction]") {
  ProtocolOptions protocol;
  const Dataset d = BuildDataset(TwoLaneTraffic(), protocol, "two lanes");
  // Every window of the scene has neighbours among the other tracks of its frame.
  const FrameIndex index(d);
  std::vector<float> f(16 * S * G);
  const Window& w = d.windows.at(d.Select(-1, true, false).at(0));
  WindowNeighbourFeatures(d, index, w.track, w.present, 16, NeighbourGridOptions{}, f.data());
  int present = 0;
  for (int s = 0; s < S; ++s) present += f[(15 * S + s) * G] == 1.0f;
  CHECK(present >= 2);

  TrainOptions o;
  o.kind = ModelKind::kSocial;
  o.architecture.encoder_hidden = 6;
  o.architecture.decoder_hidden = 6;
  o.architecture.neighbour_hidden = 4;
  o.max_epochs = 2;
  o.batch_size = 32;
  o.train_stride = 3;
  o.seed = 7;
  const PredictionModel a = TrainModel(d, o), b = TrainModel(d, o);
  auto pa = const_cast<PredictionModel&>(a).networks.Parameters(), pb = const_cast<PredictionModel&>(b).networks.Parameters();
  REQUIRE(pa.size() == 8);
  for (std::size_t k = 0; k < pa.size(); ++k) CHECK(pa[k]->value == pb[k]->value);
  o.seed = 8;
  const PredictionModel c = TrainModel(d, o);
  CHECK(const_cast<PredictionModel&>(c).networks.Parameters()[0]->value != pa[0]->value);

  const std::string path = "social-model-" + std::to_string(::getpid()) + ".json";
  SaveModel(a, path);
  const PredictionModel loaded = LoadModel(path);
  CHECK(loaded.kind == ModelKind::kSocial);
  CHECK(loaded.architecture.neighbour_hidden == 4);
  CHECK(loaded.architecture.neighbour_pooling == NeighbourPooling::kConcat);
  CHECK(loaded.architecture.neighbours.ahead_m == 100.0);
  {  // A file of another slot layout or pooling is refused, naming the field.
    nlohmann::json content = nlohmann::json::parse(ReadModelFileContent(path));
    const auto refused = [&](const char* key, const nlohmann::json& value) {
      nlohmann::json bad = content;
      bad["architecture"][key] = value;
      WriteModelFileContent(path, bad.dump());
      CHECK_THROWS_WITH(LoadModel(path), Catch::Contains(std::string("architecture.") + key));
    };
    refused("neighbour_pooling", "max");
    refused("neighbour_features", {"present", "rel_x_m", "rel_y_m", "rel_speed_mps"});
    refused("neighbour_slots", {"leader"});
    std::remove(path.c_str());
  }
  // Through the Predictor interface: the window's scene with and without its neighbours differ.
  const NetworkPredictor p(loaded);
  CHECK(p.uses_neighbours());
  PredictionScene alone, together;
  alone.highway = together.highway = Highway(d.options.highway);
  const auto history_of = [&](int track) {
    AgentHistory h;
    h.id = d.tracks[track].vehicle_id;
    const int at = w.present - (d.tracks[track].frames[0] - d.tracks[w.track].frames[0]) / 2;
    for (int k = std::max(0, at - 15); k <= at; ++k) h.samples.push_back(d.tracks[track].samples[k]);
    return h;
  };
  alone.agents.push_back(history_of(w.track));
  together = alone;
  for (std::size_t t = 0; t < d.tracks.size(); ++t)
    if (static_cast<int>(t) != w.track) together.agents.push_back(history_of(static_cast<int>(t)));
  const std::vector<double> times = {1.0, 5.0};
  const VehicleTrack ya = p.Predict(alone, 0, times), yt = p.Predict(together, 0, times);
  CHECK(std::abs(ya.trajectory[1].x_m - yt.trajectory[1].x_m) + std::abs(ya.trajectory[1].y_m - yt.trajectory[1].y_m) > 1e-6);
}

TEST_CASE("Interacting windows: a lane change into the target's lane ahead of it within the horizon", "[unit][prediction]") {
  // The target in NGSIM lane 2 at 15 m/s; another vehicle at the same speed, `dx` ahead, moves
  // from lane 1 into lane 2 at frame 60 (t = 6 s) and stays there.
  const auto make = [](double dx) {
    std::vector<NgsimTrack> tracks(2);
    for (int v = 0; v < 2; ++v) {
      tracks[v].vehicle_id = 1 + v;
      for (long f = 0; f < 120; ++f) {
        NgsimRecord r;
        r.vehicle_id = 1 + v;
        r.frame = f;
        r.global_time_ms = 5000000 + 100 * f;
        r.x_m = (v ? dx : 0.0) + 1.5 * f;
        r.speed_mps = 15.0;
        r.lane = v == 1 && f < 60 ? 1 : 2;
        r.y_m = r.lane == 1 ? -1.8 : -5.3;
        tracks[v].records.push_back(r);
      }
    }
    return BuildDataset(tracks, ProtocolOptions{}, "cut-in");
  };
  for (double dx : {20.0, -20.0, 150.0}) {
    const Dataset d = make(dx);
    REQUIRE(d.tracks.at(1).changes.size() == 1);
    const FrameIndex index(d);
    int interacting = 0, windows = 0;
    for (int w : d.Select(-1, true, false)) {
      if (d.windows[w].track != 0) continue;
      ++windows;
      const double t0 = d.tracks[0].samples[d.windows[w].present].state.t_s;
      const bool expected = dx > 0 && dx <= 100.0 && t0 < 6.0 - 1e-9;  // the crossing at 6 s within (t0, t0 + 5]
      CHECK(InteractingWindow(d, index, w, 100.0) == expected);
      interacting += InteractingWindow(d, index, w, 100.0);
    }
    CHECK(windows > 10);
    if (dx == 20.0) CHECK(interacting > 5);
  }

  SECTION("the interacting windows' loss weight") {
    // Ten such pairs, 1 km apart (no pair sees another), so that the split by vehicle has
    // training and validation vehicles.
    std::vector<NgsimTrack> tracks;
    for (int p = 0; p < 10; ++p)
      for (int v = 0; v < 2; ++v) {
        NgsimTrack t;
        t.vehicle_id = 1 + 2 * p + v;
        for (long f = 0; f < 120; ++f) {
          NgsimRecord r;
          r.vehicle_id = t.vehicle_id;
          r.frame = f;
          r.global_time_ms = 5000000 + 100 * f;
          r.x_m = 1000.0 * p + (v ? 20.0 : 0.0) + 1.5 * f;
          r.speed_mps = 15.0;
          r.lane = v == 1 && f < 60 ? 1 : 2;
          r.y_m = r.lane == 1 ? -1.8 : -5.3;
          t.records.push_back(r);
        }
        tracks.push_back(t);
      }
    const Dataset d = BuildDataset(tracks, ProtocolOptions{}, "cut-ins");
    TrainOptions o;
    o.architecture.encoder_hidden = o.architecture.decoder_hidden = 4;
    o.max_epochs = 1;
    o.batch_size = 16;
    o.interacting_weight = 0.5;
    CHECK_THROWS_WITH(TrainModel(d, o), Catch::Contains("train.interacting_weight"));
    o.interacting_weight = 1.0;
    const PredictionModel plain = TrainModel(d, o);
    o.interacting_weight = 5.0;
    const PredictionModel weighted = TrainModel(d, o);
    const nlohmann::json record = nlohmann::json::parse(weighted.training_json);
    CHECK(record.at("data").at("interacting_train_windows").get<long>() > 0);
    CHECK(record.at("settings").at("interacting_weight").get<double>() == 5.0);
    CHECK(const_cast<PredictionModel&>(plain).networks.Parameters()[0]->value !=
          const_cast<PredictionModel&>(weighted).networks.Parameters()[0]->value);
  }
}
