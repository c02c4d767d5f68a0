// Every predictor on synthetic motion with a known answer: CV exact on constant velocity,
// CA exact on constant acceleration (and standing still after a stop), the networks exact on
// the constant-velocity answer when their output layer is zero (which checks the features,
// the residual convention and the trajectory sampling), and the interface contract.
#include <catch2/catch.hpp>
#include <cmath>

#include "safelane/prediction/predictors.hpp"

using namespace safelane;

namespace {
constexpr double kExact = 1e-9;      // double arithmetic on metre-scale values
constexpr double kFloatNet = 1e-3;   // float networks on positions up to ~100 m

AgentHistory Motion(double v0, double a0, double heading, double period, int n, double t_present) {
  AgentHistory h;
  h.id = 42;
  h.geometry.length_m = 4.8;
  const double c = std::cos(heading), s = std::sin(heading);
  for (int k = 0; k < n; ++k) {
    const double tau = -(n - 1 - k) * period;  // relative to the present
    HistorySample x;
    x.state.t_s = t_present + tau;
    const double d = v0 * tau + 0.5 * a0 * tau * tau;
    x.state.x_m = 10.0 + d * c;
    x.state.y_m = -5.0 + d * s;
    x.state.heading_rad = heading;
    x.state.speed_mps = v0 + a0 * tau;
    x.state.accel_mps2 = a0;
    h.samples.push_back(x);
  }
  return h;
}

PredictionScene Scene(AgentHistory a, double t) {
  PredictionScene s;
  s.time_s = t;
  s.agents.push_back(std::move(a));
  s.highway = Highway(NgsimUs101Highway());
  return s;
}

std::vector<double> Grid(double t0, double step, int n) {
  std::vector<double> g;
  for (int k = 1; k <= n; ++k) g.push_back(t0 + step * k);
  return g;
}

// A network model with a zero output layer: it must answer constant velocity.
PredictionModel ZeroResidualModel(ModelKind kind) {
  ArchitectureOptions a;
  a.encoder_hidden = 6;
  a.decoder_hidden = 6;
  a.classifier_hidden = 5;
  a.nio_hidden = 4;
  PredictionModel m(kind, a);
  std::mt19937_64 rng(3);
  if (m.networks.nio) m.networks.nio->Initialize(rng);
  if (m.networks.classifier) m.networks.classifier->Initialize(rng);
  if (m.networks.trajectory) m.networks.trajectory->Initialize(rng);
  for (auto* p : m.networks.Parameters())
    if (p->name.rfind("output.", 0) == 0 || p->name.rfind("nio.output.", 0) == 0 || p->name.rfind("classifier.output.", 0) == 0)
      p->value.setZero();
  m.name = "zero-" + ToString(kind);
  m.normalisation.input_mean.assign(kFeatureCount, 0.0);
  m.normalisation.input_std.assign(kFeatureCount, 1.0);
  m.normalisation.target_scale_m = 1.0;
  return m;
}
}  // namespace

TEST_CASE("Constant velocity is exact on constant-velocity motion", "[unit][prediction]") {
  const double heading = 0.05;
  const PredictionScene s = Scene(Motion(20.0, 0.0, heading, 0.2, 16, 3.0), 3.0);
  ConstantVelocityPredictor cv;
  const VehicleTrack t = cv.Predict(s, 0, Grid(3.0, 0.1, 60));
  CHECK(t.id == 42);
  CHECK(t.geometry.length_m == 4.8);
  REQUIRE(t.trajectory.size() == 60);
  for (std::size_t k = 0; k < t.trajectory.size(); ++k) {
    const double tau = 0.1 * (k + 1);
    CHECK(t.trajectory[k].x_m == Approx(10.0 + 20.0 * tau * std::cos(heading)).margin(kExact));
    CHECK(t.trajectory[k].y_m == Approx(-5.0 + 20.0 * tau * std::sin(heading)).margin(kExact));
    CHECK(t.trajectory[k].speed_mps == Approx(20.0));
  }
}

TEST_CASE("Constant acceleration is exact on constant acceleration and stops at standstill", "[unit][prediction]") {
  ConstantAccelerationPredictor ca;
  const PredictionScene s = Scene(Motion(15.0, 1.5, 0.0, 0.2, 16, 0.0), 0.0);
  const VehicleTrack t = ca.Predict(s, 0, Grid(0.0, 0.5, 10));
  for (std::size_t k = 0; k < t.trajectory.size(); ++k) {
    const double tau = 0.5 * (k + 1);
    CHECK(t.trajectory[k].x_m == Approx(10.0 + 15.0 * tau + 0.75 * tau * tau).margin(kExact));
    CHECK(t.trajectory[k].speed_mps == Approx(15.0 + 1.5 * tau).margin(kExact));
  }
  const PredictionScene b = Scene(Motion(10.0, -4.0, 0.0, 0.2, 1, 0.0), 0.0);
  const VehicleTrack stop = ca.Predict(b, 0, {1.0, 2.5, 5.0});
  CHECK(stop.trajectory[0].x_m == Approx(10.0 + 10.0 - 2.0).margin(kExact));
  CHECK(stop.trajectory[1].x_m == Approx(10.0 + 12.5).margin(kExact));  // stopped at 2.5 s after 12.5 m
  CHECK(stop.trajectory[2].x_m == Approx(10.0 + 12.5).margin(kExact));
  CHECK(stop.trajectory[2].speed_mps == 0.0);
}

TEST_CASE("Predictor contract: bad index, empty history and unordered times throw", "[unit][prediction]") {
  PredictionScene s = Scene(Motion(10, 0, 0, 0.2, 16, 0), 0);
  ConstantVelocityPredictor cv;
  CHECK_THROWS_AS(cv.Predict(s, 1, {1.0}), std::invalid_argument);
  CHECK_THROWS_AS(cv.Predict(s, 0, {1.0, 0.5}), std::invalid_argument);
  s.agents[0].samples.clear();
  CHECK_THROWS_AS(cv.Predict(s, 0, {1.0}), std::invalid_argument);
  CHECK(MakePredictor("cv")->name() == "cv");
  CHECK(MakePredictor("ca")->name() == "ca");
  CHECK_THROWS(MakePredictor("no-such-model"));
}

TEST_CASE("A network's forecast gets exact speed and acceleration on constant deceleration", "[unit][prediction]") {
  // The NIO's output bias (zero weights) is the residual of a car braking at 3 m/s^2 from 20 m/s
  // along heading 0.1 rad: the forecast positions are those of exact constant deceleration,
  // and the speeds and accelerations the predictor derives from them must be too (the two-point
  // difference gave the speed half a period late: 0.3 m/s too high).
  PredictionModel m = ZeroResidualModel(ModelKind::kNio);
  const double v0 = 20.0, decel = 3.0, heading = 0.1, period = m.architecture.period_s;
  const int steps = m.architecture.future_steps;
  for (auto* p : m.networks.Parameters())
    if (p->name == "nio.output.b")
      for (int k = 0; k < steps; ++k) {
        const double tau = (k + 1) * period, back = -0.5 * decel * tau * tau;
        p->value(2 * k, 0) = static_cast<float>(back * std::cos(heading));
        p->value(2 * k + 1, 0) = static_cast<float>(back * std::sin(heading));
      }
  const NetworkPredictor net(std::move(m));
  const PredictionScene s = Scene(Motion(v0, -decel, heading, 0.2, 16, 2.0), 2.0);
  const std::vector<double> times = Grid(2.0, period, steps);  // the forecast's own points, the last one included
  const VehicleTrack t = net.Predict(s, 0, times);
  constexpr double kFloatRate = 1e-3;  // float residuals (< 40 m, ~3e-6 m rounding) differenced over 0.4 s, twice for accel
  for (std::size_t k = 0; k < times.size(); ++k) {
    const double tau = times[k] - 2.0;
    INFO("t = " << times[k]);
    CHECK(t.trajectory[k].x_m == Approx(10.0 + (v0 * tau - 0.5 * decel * tau * tau) * std::cos(heading)).margin(kFloatNet));
    CHECK(t.trajectory[k].speed_mps == Approx(v0 - decel * tau).margin(kFloatRate));
    CHECK(t.trajectory[k].heading_rad == Approx(heading).margin(1e-3));
    // At and beyond its last point a Trajectory extrapolates at constant velocity (accel 0).
    if (k + 1 < times.size()) CHECK(t.trajectory[k].accel_mps2 == Approx(-decel).margin(kFloatRate));
  }
}

TEST_CASE("Network predictors with a zero output layer answer constant velocity", "[unit][prediction]") {
  for (ModelKind kind : {ModelKind::kNio, ModelKind::kLstm, ModelKind::kIntention}) {
    INFO("model " << ToString(kind));
    const NetworkPredictor net(ZeroResidualModel(kind));
    const double heading = 0.02;
    // 10 Hz history: resampled to 5 Hz by the predictor
    PredictionScene s = Scene(Motion(25.0, 0.0, heading, 0.1, 31, 7.0), 7.0);
    s.agents.push_back(Motion(12.0, 0.0, -0.01, 0.1, 31, 7.0));
    const std::vector<double> times = Grid(7.0, 0.25, 28);  // 7 s: beyond the 5 s the network predicts
    const auto all = net.PredictAll(s, times);
    REQUIRE(all.size() == 2);
    const VehicleTrack one = net.Predict(s, 1, times);
    for (std::size_t k = 0; k < times.size(); ++k) {
      const double tau = times[k] - 7.0;
      CHECK(all[0].trajectory[k].x_m == Approx(10.0 + 25.0 * tau * std::cos(heading)).margin(kFloatNet));
      CHECK(all[0].trajectory[k].y_m == Approx(-5.0 + 25.0 * tau * std::sin(heading)).margin(kFloatNet));
      CHECK(one.trajectory[k].x_m == Approx(all[1].trajectory[k].x_m).margin(kFloatNet));
      CHECK(all[0].trajectory[k].t_s == times[k]);
    }
    const auto intent = net.PredictIntentions(s);
    REQUIRE(intent.size() == 2);
    if (kind == ModelKind::kIntention) {
      CHECK(net.has_intention());
      CHECK(intent[0].left == Approx(1.0 / 3.0));  // zero logits: uniform
    } else {
      CHECK(!net.has_intention());
      CHECK(intent[0].keep == 1.0);
    }
  }
}
