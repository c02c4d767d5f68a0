// The ego's observation (PredictionScene) and the oracle predictor.
#include <catch2/catch.hpp>
#include <cmath>

#include "safelane/sim/observer.hpp"
#include "safelane/sim/oracle_predictor.hpp"
#include "safelane/traffic/scenario.hpp"

using namespace safelane;

namespace {
constexpr double kDt = 0.1;

// Advances the world with the ego at constant velocity (what the oracle assumes).
void StepWithCvEgo(TrafficWorld& w) {
  EgoSlot e = *w.ego();
  e.state.x_m += e.state.vx_mps * kDt;
  w.Step(kDt);
  w.SetEgo(e.state, 0.0, e.geometry);
}
}  // namespace

TEST_CASE("Histories are sampled at the given period with the given length", "[unit][sim]") {
  TrafficWorld w = MakeTrafficWorld(BuiltinScenario("lane-change"));
  ObserverOptions o;
  o.sample_period_s = 0.2;
  o.history_length = 16;
  o.backfill_at_start = false;
  Observer obs(o);
  for (int k = 0; k <= 40; ++k) {
    obs.Observe(w);
    if (k < 40) StepWithCvEgo(w);
  }
  const PredictionScene s = obs.Scene(w);
  CHECK(s.time_s == Approx(4.0));
  REQUIRE(s.agents.size() == 3);
  for (const AgentHistory& h : s.agents) {
    REQUIRE(h.samples.size() == 16);
    for (std::size_t i = 1; i < h.samples.size(); ++i)
      CHECK(h.samples[i].state.t_s - h.samples[i - 1].state.t_s == Approx(0.2));
    CHECK(h.present().state.t_s == Approx(4.0));
    const AgentState* a = w.FindAgent(h.id);
    CHECK(h.present().state.x_m == a->x_m);  // no noise: exact
  }
  // Agent 3 (lane 3, ahead of agent 1) has no leader; agent 2 follows the ego or agent 1.
  for (const AgentHistory& h : s.agents) {
    if (h.id == 3) CHECK(std::isnan(h.present().leader_gap_m));
    if (h.id == 1) {
      CHECK(h.present().leader_gap_m == Approx(w.FindAgent(3)->x_m - w.FindAgent(1)->x_m));  // same length: front-to-front
      CHECK(h.present().leader_speed_mps == Approx(w.FindAgent(3)->speed_mps));
    }
  }
}

TEST_CASE("Backfill gives full constant-velocity histories at the start", "[unit][sim]") {
  TrafficWorld w = MakeTrafficWorld(BuiltinScenario("lane-change"));
  Observer obs;  // defaults: 0.1 s, 31 samples (3 s of history and the present), backfill
  REQUIRE(obs.options().sample_period_s == 0.1);
  REQUIRE(obs.options().history_length == 31);
  obs.Observe(w);
  const PredictionScene s = obs.Scene(w);
  for (const AgentHistory& h : s.agents) {
    REQUIRE(h.samples.size() == 31);
    const double v = h.present().state.speed_mps;
    CHECK(h.samples[0].state.t_s == Approx(-3.0));
    CHECK(h.samples[0].state.x_m == Approx(h.present().state.x_m - 3.0 * v));
  }
}

TEST_CASE("Measurement noise is seeded: same seed same scene, other seed other scene", "[unit][sim]") {
  auto scene = [](std::uint64_t seed) {
    TrafficWorld w = MakeTrafficWorld(BuiltinScenario("lane-change"));
    ObserverOptions o;
    o.position_noise_m = 0.3;
    o.speed_noise_mps = 0.2;
    o.noise_seed = seed;
    Observer obs(o);
    obs.Observe(w);
    return obs.Scene(w);
  };
  const PredictionScene a = scene(3), b = scene(3), c = scene(4);
  CHECK(a.agents[0].present().state.x_m == b.agents[0].present().state.x_m);
  CHECK(a.agents[0].present().state.x_m != c.agents[0].present().state.x_m);
  const TrafficWorld w = MakeTrafficWorld(BuiltinScenario("lane-change"));
  CHECK(a.agents[0].present().state.x_m != w.agents()[0].x_m);  // noise was applied
}

TEST_CASE("Vehicles beyond the V2V range are not observed", "[unit][sim]") {
  TrafficWorld w = MakeTrafficWorld(BuiltinScenario("lane-change"));
  ObserverOptions o;
  o.range_m = 50.0;  // agent 3 is 75 m ahead
  Observer obs(o);
  obs.Observe(w);
  const PredictionScene s = obs.Scene(w);
  CHECK(s.agents.size() == 2);
  for (const AgentHistory& h : s.agents) CHECK(h.id != 3);
}

TEST_CASE("The oracle returns the true future when the ego drives at constant velocity", "[unit][sim]") {
  TrafficWorld w = MakeTrafficWorld(BuiltinScenario("lane-change"));
  for (int k = 0; k < 24; ++k) StepWithCvEgo(w);  // to t = 2.4 s (on the 0.2 s grid): the speed change (3 s) and brake (5 s) are ahead
  Observer obs;
  obs.Observe(w);
  const PredictionScene scene = obs.Scene(w);
  REQUIRE(scene.agents.size() == 3);
  const OraclePredictor oracle(&w);
  std::vector<double> times;
  for (int k = 1; k <= 40; ++k) times.push_back(w.time_s() + k * kDt);
  const std::vector<VehicleTrack> pred = oracle.PredictAll(scene, times);
  CHECK(oracle.rollouts() == 1);
  CHECK(oracle.name() == "oracle");
  // Replay: the same world stepped forward for real.
  TrafficWorld truth = w;
  double worst = 0.0, cv_worst = 0.0;
  for (int k = 1; k <= 40; ++k) {
    StepWithCvEgo(truth);
    for (std::size_t i = 0; i < scene.agents.size(); ++i) {
      const AgentState* a = truth.FindAgent(scene.agents[i].id);
      const TrajectoryPoint& p = pred[i].trajectory[static_cast<std::size_t>(k - 1)];
      CHECK(p.t_s == Approx(times[static_cast<std::size_t>(k - 1)]));
      worst = std::max(worst, std::hypot(p.x_m - a->x_m, p.y_m - a->y_m));
      const auto& now = scene.agents[i].present().state;
      cv_worst = std::max(cv_worst, std::abs(now.x_m + now.speed_mps * k * kDt - a->x_m));
    }
  }
  // The rollout repeats the same arithmetic: equal up to the rounding of the time grid.
  CHECK(worst < 1e-9);
  // and constant velocity is visibly wrong in this scenario (agent 2 accelerates, agent 1 brakes).
  CHECK(cv_worst > 1.0);
  // A second call at the same instant reuses the rollout.
  oracle.Predict(scene, 0, times);
  CHECK(oracle.rollouts() == 1);
  CHECK_THROWS_AS(oracle.Predict(scene, 7, times), std::invalid_argument);
  CHECK_THROWS_AS(oracle.Predict(scene, 0, {w.time_s() - 1.0}), std::invalid_argument);
}

TEST_CASE("The oracle that learns of a scripted event at its onset forecasts no braking before it and the truth from it on", "[unit][sim]") {
  // Base emergency braking: the truck (id 1) brakes at 5 m/s^2 from t = 15 s until 1 m/s.
  const Scenario sc = BuiltinScenario("emergency-braking");
  REQUIRE(sc.events.size() == 1);
  REQUIRE(sc.events[0].time_s == Approx(15.0));
  TrafficWorld w = MakeTrafficWorld(sc);
  OracleOptions at_onset;
  at_onset.events_known_before_onset = false;
  const auto truck_speeds = [](const std::vector<VehicleTrack>& tracks, const PredictionScene& scene) {
    for (std::size_t i = 0; i < scene.agents.size(); ++i)
      if (scene.agents[i].id == 1) return tracks[i];
    FAIL("the truck is not observed");
    return VehicleTrack{};
  };
  Observer obs;
  for (int k = 0; k < 130; ++k) {  // to t = 13 s: the braking is 2 s ahead, inside the 4 s horizon
    obs.Observe(w);
    StepWithCvEgo(w);
  }
  obs.Observe(w);
  std::vector<double> times;
  for (int k = 1; k <= 40; ++k) times.push_back(w.time_s() + k * kDt);
  {
    const PredictionScene scene = obs.Scene(w);
    const VehicleTrack full = truck_speeds(OraclePredictor(&w).PredictAll(scene, times), scene);
    const VehicleTrack onset = truck_speeds(OraclePredictor(&w, at_onset).PredictAll(scene, times), scene);
    const double v_now = w.FindAgent(1)->speed_mps;
    // The full oracle knows the braking: 2 s of it by t = 17 s, 10 m/s less (the truck's IDM
    // acceleration before it is well under 1 m/s^2: the speed 2 s after differs by under 2 m/s).
    CHECK(full.trajectory.points().back().speed_mps == Approx(v_now - 5.0 * 2.0).margin(2.0));
    // The one that learns of it at its onset forecasts the truck's undisturbed driving.
    CHECK(std::abs(onset.trajectory.points().back().speed_mps - v_now) < 2.0);
  }
  // The rollout is a copy: the live world still brakes the truck at 15 s.
  for (int k = 0; k < 20; ++k) {
    obs.Observe(w);
    StepWithCvEgo(w);
  }
  obs.Observe(w);
  REQUIRE(w.time_s() == Approx(15.0));
  times.clear();
  for (int k = 1; k <= 40; ++k) times.push_back(w.time_s() + k * kDt);
  const PredictionScene scene = obs.Scene(w);
  const VehicleTrack full = truck_speeds(OraclePredictor(&w).PredictAll(scene, times), scene);
  const VehicleTrack onset = truck_speeds(OraclePredictor(&w, at_onset).PredictAll(scene, times), scene);
  // At the onset (the event is due in the step that starts now) both know it: the same rollout.
  double worst = 0.0;
  for (std::size_t k = 0; k < times.size(); ++k)
    worst = std::max(worst, std::abs(full.trajectory[k].x_m - onset.trajectory[k].x_m) +
                                std::abs(full.trajectory[k].speed_mps - onset.trajectory[k].speed_mps));
  CHECK(worst < 1e-9);  // the same arithmetic
  CHECK(onset.trajectory[9].speed_mps == Approx(w.FindAgent(1)->speed_mps - 5.0 * 1.0).margin(1e-6));
  // And the world the predictors read was not changed by them: the truck brakes.
  StepWithCvEgo(w);
  CHECK(w.FindAgent(1)->braking);
}
