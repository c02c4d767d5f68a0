// The learned lane-change planner (planning/lstm_lane_change_planner.hpp): the safety penalty
// in closed form, exact gradients of the whole loss against central differences, deterministic
// training, the penalty's effect on what is learned, the model file.
#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <random>

#include "safelane/core/error.hpp"
#include "safelane/planning/lstm_lane_change_planner.hpp"
#include "safelane/prediction/model.hpp"
#include "../support/finite_difference.hpp"

using namespace safelane;

namespace {

// A synthetic example: random window, a quintic-like lateral profile, duration linked to the
// first feature, and the given neighbours.
LaneChangeExample MakeExample(std::mt19937_64& rng, const LstmPlannerArchitecture& a, std::vector<LaneChangeNeighbour> n = {}) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  LaneChangeExample e;
  e.lane_width_m = 3.5 + 0.2 * u(rng);
  e.start_speed_mps = 15.0 + 3.0 * u(rng);
  e.window.resize(static_cast<std::size_t>(a.window_steps * kLaneChangeFeatureCount));
  for (double& x : e.window) x = u(rng);
  for (int s = 0; s < a.window_steps; ++s) e.window[static_cast<std::size_t>(s * kLaneChangeFeatureCount + kLcSpeed)] = e.start_speed_mps;
  e.duration_s = 5.0 + 0.1 * e.start_speed_mps - 1.5 + 0.3 * u(rng);
  for (int k = 1; k <= a.profile_points; ++k) {
    const double s = static_cast<double>(k) / a.profile_points;
    e.lateral_fraction.push_back(s * s * s * (10.0 - 15.0 * s + 6.0 * s * s) + 0.02 * u(rng));
    e.longitudinal_residual_m.push_back(3.0 * u(rng) * s);  // drivers' residuals span metres
  }
  e.neighbours = std::move(n);
  return e;
}

std::vector<const LaneChangeExample*> Pointers(const std::vector<LaneChangeExample>& v) {
  std::vector<const LaneChangeExample*> p;
  for (const auto& e : v) p.push_back(&e);
  return p;
}

LaneChangeNeighbour Neighbour(LaneChangeNeighbour::Lane lane, bool ahead, double gap, double speed) {
  LaneChangeNeighbour n;
  n.lane = lane;
  n.ahead = ahead;
  n.gap_m = gap;
  n.speed_mps = speed;
  return n;
}

}  // namespace

TEST_CASE("lstm planner: the safety penalty in closed form", "[lstm_planner]") {
  LstmPlannerArchitecture a;
  a.window_steps = 2;
  a.profile_points = 5;
  std::mt19937_64 rng(3);
  // Ego and leader at 20 m/s, 10 m front to front: bumper gap 10 - 4.508 m at every instant; the
  // Gipps bumper distance is v tau + v^2/(2b) - v^2/(2b_hat) + d0 = 20 * 0.6 + 2 = 14 m.
  LaneChangeExample e = MakeExample(rng, a, {Neighbour(LaneChangeNeighbour::Lane::kSource, true, 10.0, 20.0)});
  e.start_speed_mps = 20.0;
  LstmPlannerNormalisation n;
  n.output_mean.assign(static_cast<std::size_t>(a.outputs()), 0.0);
  n.output_std.assign(static_cast<std::size_t>(a.outputs()), 1.0);
  n.output_mean[static_cast<std::size_t>(2 * a.profile_points)] = 5.0;  // z = 0: D = 5 s, f = 0, r = 0
  LaneChangeSafetyPenalty p;
  p.timing = SafetyPenaltyTiming::kPlanned;  // f, r and D from z (the driver's timing below)
  p.smoothing_m = 1e-4;     // the hinge: softplus -> max(0, e) to 1e-4 m
  p.occupancy_width = 1e-4; // the occupancy: a step
  const double violation = 14.0 - (10.0 - 4.508);
  nn::Matrix<double> z = nn::Matrix<double>::Zero(a.outputs(), 1);
  // Still in the source lane at every instant: mean of violation^2.
  CHECK(SafetyPenalty<double>(z, {&e}, n, p, nullptr) == Approx(violation * violation).epsilon(1e-6));
  // Already in the target lane at every instant: no exposure to the source lane's leader.
  for (int k = 0; k < a.profile_points; ++k) z(k, 0) = 1.0;
  CHECK(SafetyPenalty<double>(z, {&e}, n, p, nullptr) == Approx(0.0).margin(1e-12));
  // In the source lane for the first two of five instants.
  z(0, 0) = z(1, 0) = 0.0;
  CHECK(SafetyPenalty<double>(z, {&e}, n, p, nullptr) == Approx(0.4 * violation * violation).epsilon(1e-6));
  // Keeping 10 m further back (r = -10 m) makes the gap safe.
  for (int k = 0; k < a.profile_points; ++k) z(a.profile_points + k, 0) = -10.0;
  CHECK(SafetyPenalty<double>(z, {&e}, n, p, nullptr) == Approx(0.0).margin(1e-12));
  // A target-lane follower 30 m behind at 30 m/s (Gipps bumper distance 30 * 0.6 + (900 - 400)/14 + 2):
  // exposed from the instants the ego is in the target lane, and closing at 10 m/s over D = 5 s.
  LaneChangeExample f = e;
  f.neighbours = {Neighbour(LaneChangeNeighbour::Lane::kTarget, false, -30.0, 30.0)};
  for (int k = 0; k < a.profile_points; ++k) z(k, 0) = 1.0, z(a.profile_points + k, 0) = 0.0;
  const double req = 30.0 * 0.6 + (900.0 - 400.0) / 14.0 + 2.0;
  double expect = 0.0;
  for (int k = 1; k <= a.profile_points; ++k) {
    const double t = 5.0 * k / a.profile_points, gap = (20.0 * t - 4.508) - (-30.0 + 30.0 * t);
    expect += std::pow(std::max(0.0, req - gap), 2) / a.profile_points;
  }
  CHECK(SafetyPenalty<double>(z, {&f}, n, p, nullptr) == Approx(expect).epsilon(1e-6));

  // The driver's timing: f and D are the example's whatever z says. The driver here stays in
  // the source lane for the first two of five instants and takes 5 s, the plan says it is in
  // the target lane throughout and takes 1 s: the penalty is the driver's timing's.
  LaneChangeExample g = e;
  g.duration_s = 5.0;
  g.lateral_fraction = {0.0, 0.0, 1.0, 1.0, 1.0};
  for (int k = 0; k < a.profile_points; ++k) z(k, 0) = 1.0, z(a.profile_points + k, 0) = 0.0;
  z(2 * a.profile_points, 0) = -4.0;
  p.timing = SafetyPenaltyTiming::kDriver;
  CHECK(SafetyPenalty<double>(z, {&g}, n, p, nullptr) == Approx(0.4 * violation * violation).epsilon(1e-6));
  CHECK(SafetyPenalty<double>(z, {&g}, n, p.AsPlanned(), nullptr) == Approx(0.0).margin(1e-12));
  // ... and the longitudinal plan is the network's: keeping 10 m back makes it safe.
  for (int k = 0; k < a.profile_points; ++k) z(a.profile_points + k, 0) = -10.0;
  CHECK(SafetyPenalty<double>(z, {&g}, n, p, nullptr) == Approx(0.0).margin(1e-12));
}

TEST_CASE("lstm planner: exact gradients of the whole loss against central differences", "[lstm_planner]") {
  const SafetyPenaltyTiming timing = GENERATE(SafetyPenaltyTiming::kDriver, SafetyPenaltyTiming::kPlanned);
  INFO("timing " << ToString(timing));
  LstmPlannerArchitecture a;
  a.window_steps = 3;
  a.profile_points = 4;
  a.hidden = 3;
  std::mt19937_64 rng(11);
  using L = LaneChangeNeighbour::Lane;
  std::vector<LaneChangeExample> ex = {
      MakeExample(rng, a, {Neighbour(L::kSource, true, 12.0, 14.0), Neighbour(L::kTarget, false, -15.0, 20.0)}),
      MakeExample(rng, a, {Neighbour(L::kTarget, true, 8.0, 12.0), Neighbour(L::kSource, false, -10.0, 18.0)}),
      MakeExample(rng, a, {Neighbour(L::kSource, true, 25.0, 15.0)}),
      MakeExample(rng, a)};
  const auto ptr = Pointers(ex);
  const LstmPlannerNormalisation norm = ComputePlannerNormalisation(ptr, a);
  LaneChangeSafetyPenalty p;
  p.weight = 0.5;
  p.timing = timing;
  // Wider than the defaults so that the second derivatives stay moderate for the central
  // differences' O(h^2) error; the code path is the same.
  p.smoothing_m = 1.0;
  p.occupancy_width = 0.3;
  LstmLaneChangeNetwork<double> net(a);
  std::mt19937_64 init(5);
  net.Initialize(init);
  const PlannerBatch<double> b = MakePlannerBatch<double>(ptr, norm, a);
  auto params = net.Parameters();
  nn::ZeroGradients(params);
  const PlannerLoss l0 = net.LossAndGradient(b, norm, p);
  REQUIRE(l0.safety * p.weight > 0.1 * l0.imitation);  // the safety term is a real part of the loss
  double worst = 0.0;
  for (auto* q : params)
    for (Eigen::Index i = 0; i < q->value.size(); ++i) {
      const double x = q->value.data()[i], h = test::CentralStep(x);
      auto loss_at = [&](double v) {
        q->value.data()[i] = v;
        LstmLaneChangeNetwork<double> copy = net;
        auto cp = copy.Parameters();
        nn::ZeroGradients(cp);
        return copy.LossAndGradient(b, norm, p).total;
      };
      const double numeric = (loss_at(x + h) - loss_at(x - h)) / (2.0 * h);
      q->value.data()[i] = x;
      worst = std::max(worst, std::abs(q->grad.data()[i] - numeric) / std::max(1.0, std::abs(numeric)));
    }
  CHECK(worst < test::kCentralDifferenceTolerance);

  // The safety term alone, in the outputs (lateral, longitudinal and duration paths).
  nn::Matrix<double> z = net.Predict(b.window), dz;
  SafetyPenalty<double>(z, ptr, norm, p, &dz);
  double worst_z = 0.0, largest = 0.0;
  for (Eigen::Index i = 0; i < z.size(); ++i) {
    const double x = z.data()[i], h = test::CentralStep(x);
    z.data()[i] = x + h;
    const double up = SafetyPenalty<double>(z, ptr, norm, p, nullptr);
    z.data()[i] = x - h;
    const double down = SafetyPenalty<double>(z, ptr, norm, p, nullptr);
    z.data()[i] = x;
    const double numeric = (up - down) / (2.0 * h);
    largest = std::max(largest, std::abs(numeric));
    worst_z = std::max(worst_z, std::abs(dz.data()[i] - numeric) / std::max(1.0, std::abs(numeric)));
  }
  CHECK(largest > 0.01);
  CHECK(worst_z < test::kCentralDifferenceTolerance);
  if (timing == SafetyPenaltyTiming::kPlanned) {
    // The duration's gradient is not zero (the leader's extrapolation depends on it).
    CHECK(dz.row(2 * a.profile_points).cwiseAbs().maxCoeff() > 1e-3);
  } else {
    // The driver's timing: only the longitudinal residuals carry a gradient.
    CHECK(dz.topRows(a.profile_points).cwiseAbs().maxCoeff() == 0.0);
    CHECK(dz.row(2 * a.profile_points).cwiseAbs().maxCoeff() == 0.0);
    CHECK(dz.middleRows(a.profile_points, a.profile_points).cwiseAbs().maxCoeff() > 1e-3);
  }
}

namespace {

struct TinySet {
  LstmPlannerArchitecture a;
  std::vector<LaneChangeExample> train, val;
  TinySet() {
    a.window_steps = 4;
    a.profile_points = 6;
    a.hidden = 8;
    std::mt19937_64 rng(21);
    for (int i = 0; i < 24; ++i)
      train.push_back(MakeExample(rng, a, {Neighbour(LaneChangeNeighbour::Lane::kSource, true, 9.0 + i % 5, 15.0)}));
    for (int i = 0; i < 6; ++i)
      val.push_back(MakeExample(rng, a, {Neighbour(LaneChangeNeighbour::Lane::kSource, true, 10.0, 15.0)}));
  }
  LstmPlannerTrainOptions Options(std::uint64_t seed, double weight) const {
    LstmPlannerTrainOptions o;
    o.architecture = a;
    o.seed = seed;
    o.safety.weight = weight;
    o.max_epochs = 15;
    o.batch_size = 8;
    o.adam.learning_rate = 1e-2;
    return o;
  }
};

std::vector<float> Weights(LstmLaneChangePlannerModel& m) {
  std::vector<float> w;
  for (auto* p : m.network.Parameters()) w.insert(w.end(), p->value.data(), p->value.data() + p->value.size());
  return w;
}

}  // namespace

TEST_CASE("lstm planner: training is deterministic for a seed and lowers the loss", "[lstm_planner]") {
  const TinySet s;
  const auto tr = Pointers(s.train), va = Pointers(s.val);
  std::vector<PlannerLoss> first;
  LstmLaneChangePlannerModel a = TrainLstmLaneChangePlanner(tr, va, s.Options(7, 0.05), [&](const LstmPlannerProgress& p) {
    first.push_back(p.train);
  });
  LstmLaneChangePlannerModel b = TrainLstmLaneChangePlanner(tr, va, s.Options(7, 0.05));
  LstmLaneChangePlannerModel c = TrainLstmLaneChangePlanner(tr, va, s.Options(8, 0.05));
  CHECK(Weights(a) == Weights(b));
  CHECK(Weights(a) != Weights(c));
  REQUIRE(first.size() >= 2);
  CHECK(first.back().total < first.front().total);
  CHECK(first.back().safety < first.front().safety);
}

TEST_CASE("lstm planner: the safety weight lowers the learned plans' violation", "[lstm_planner]") {
  // Every training change has a leader too close (9-13 m at 15 m/s, the ego at 12-18 m/s): the
  // penalised planner should learn plans that violate the Gipps distance less than the drivers',
  // measured on the plans as planned (with the default driver's timing it can only keep back).
  const TinySet s;
  const auto tr = Pointers(s.train), va = Pointers(s.val);
  LstmPlannerTrainOptions o0 = s.Options(3, 0.0), o1 = s.Options(3, 1.0);
  o0.max_epochs = o1.max_epochs = 40;
  const LstmLaneChangePlannerModel plain = TrainLstmLaneChangePlanner(tr, va, o0);
  const LstmLaneChangePlannerModel safe = TrainLstmLaneChangePlanner(tr, va, o1);
  LstmLaneChangePlannerModel probe = plain;  // the penalty of each model's plans as planned, measured alike
  probe.safety = o1.safety.AsPlanned();
  const double v_plain = EvaluatePlannerLoss(probe, tr).safety;
  probe = safe;
  probe.safety = o1.safety.AsPlanned();
  const double v_safe = EvaluatePlannerLoss(probe, tr).safety;
  CHECK(v_safe < 0.8 * v_plain);
}

TEST_CASE("lstm planner: an input constant over the training set is not used", "[lstm_planner]") {
  // As the target lane's vehicles would be in data that never has them: the network's weights on
  // such an input are never trained, so a value it has not seen must not move the plan.
  TinySet s;
  const auto set_feature = [&](LaneChangeExample& e, int f, double v) {
    for (int st = 0; st < e.window_steps(); ++st) e.window[static_cast<std::size_t>(st * kLaneChangeFeatureCount + f)] = v;
  };
  for (LaneChangeExample& e : s.train) set_feature(e, kLcTargetLeaderGap, kLcMaxGap_m);
  const LstmLaneChangePlannerModel m = TrainLstmLaneChangePlanner(Pointers(s.train), Pointers(s.val), s.Options(1, 0.05));
  for (int f = 0; f < kLaneChangeFeatureCount; ++f) CHECK(m.normalisation.input_used[f] == (f != kLcTargetLeaderGap));
  LaneChangeExample probe = s.val[0];
  set_feature(probe, kLcTargetLeaderGap, 20.0);
  const LearnedLaneChangePlan seen = PlanWithLstm(m, s.val[0]), unseen = PlanWithLstm(m, probe);
  CHECK(unseen.duration_s == seen.duration_s);
  CHECK(unseen.lateral_fraction == seen.lateral_fraction);
  // A used input does move it (the check above is not vacuous).
  set_feature(probe, kLcLeaderGap, 20.0);
  CHECK(PlanWithLstm(m, probe).lateral_fraction != seen.lateral_fraction);
}

TEST_CASE("lstm planner: the model file round trip and its checks", "[lstm_planner]") {
  const TinySet s;
  const auto tr = Pointers(s.train), va = Pointers(s.val);
  LstmLaneChangePlannerModel m = TrainLstmLaneChangePlanner(tr, va, s.Options(1, 0.05));
  m.name = "tiny";
  const std::string dir = (std::filesystem::temp_directory_path() / ("safelane_lstm_planner_" + std::to_string(::getpid()))).string();
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/tiny.json";
  SaveLstmLaneChangePlanner(m, path);
  LstmLaneChangePlannerModel r = LoadLstmLaneChangePlanner(path);
  CHECK(r.name == "tiny");
  CHECK(Weights(r) == Weights(m));
  CHECK(r.safety.timing == SafetyPenaltyTiming::kDriver);
  const LearnedLaneChangePlan p1 = PlanWithLstm(m, s.val[0]), p2 = PlanWithLstm(r, s.val[0]);
  CHECK(p1.duration_s == p2.duration_s);
  CHECK(p1.lateral_fraction == p2.lateral_fraction);
  // The interpolated plan passes through its points, starts at 0 and holds after the end.
  CHECK(p1.LateralFraction(0.0) == 0.0);
  CHECK(p1.LateralFraction(p1.duration_s * 3 / s.a.profile_points) == Approx(p1.lateral_fraction[2]).margin(1e-12));
  CHECK(p1.LateralFraction(p1.duration_s + 1.0) == p1.lateral_fraction.back());
  // Not a prediction model, and a prediction model's loader says so.
  CHECK_THROWS_WITH(LoadModel(path), Catch::Contains("lane-change planner model"));
  // Valid checksums over invalid settings: named, before anything is allocated.
  const std::string content = ReadModelFileContent(path);
  const std::size_t h = content.find("\"hidden\":");
  REQUIRE(h != std::string::npos);
  const std::size_t comma = content.find_first_of(",}", h);
  WriteModelFileContent(path, content.substr(0, h) + "\"hidden\":2.5" + content.substr(comma));
  CHECK_THROWS_WITH(LoadLstmLaneChangePlanner(path), Catch::Contains("architecture.hidden must be an integer"));
  WriteModelFileContent(path, content.substr(0, h) + "\"hidden\":100000" + content.substr(comma));
  CHECK_THROWS_WITH(LoadLstmLaneChangePlanner(path), Catch::Contains("hidden") && Catch::Contains("[1, 4096]"));
  const std::size_t tm = content.find("\"timing\":\"driver\"");
  REQUIRE(tm != std::string::npos);
  WriteModelFileContent(path, content.substr(0, tm) + "\"timing\":\"later\"" + content.substr(tm + 17));
  CHECK_THROWS_WITH(LoadLstmLaneChangePlanner(path), Catch::Contains("safety.timing") && Catch::Contains("'later'"));
  const std::size_t used = content.find("\"input_used\":[true");
  REQUIRE(used != std::string::npos);
  WriteModelFileContent(path, content.substr(0, used) + "\"input_used\":[1" + content.substr(used + 18));
  CHECK_THROWS_WITH(LoadLstmLaneChangePlanner(path), Catch::Contains("normalisation.input_used must hold booleans"));
  const std::size_t features = content.find("\"features\":");
  REQUIRE(features != std::string::npos);
  const std::size_t fend = content.find_first_of(",}", features);
  WriteModelFileContent(path, content.substr(0, features) + "\"features\":8" + content.substr(fend));
  CHECK_THROWS_WITH(LoadLstmLaneChangePlanner(path), Catch::Contains("architecture.features must be 14") && Catch::Contains("train it again"));
  SaveLstmLaneChangePlanner(m, path);
  // A changed byte of the content: checksum mismatch.
  std::string text;
  {
    std::ifstream in(path);
    text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  const std::size_t at = text.find("\"tiny\"");
  REQUIRE(at != std::string::npos);
  text.replace(at, 6, "\"tinz\"");
  {
    std::ofstream out(path);
    out << text;
  }
  CHECK_THROWS_WITH(LoadLstmLaneChangePlanner(path), Catch::Contains("checksum mismatch"));
  std::filesystem::remove_all(dir);
}
