// Adding a predictor (docs/extending.md): a "lane-keeping constant velocity" predictor, which
// assumes every vehicle keeps its speed and stays on its lane's centre line (unlike "cv", which
// extrapolates the heading and so any lateral drift). It implements the one Predictor interface
// (safelane/prediction/predictor.hpp), is checked against the contract (answers at exactly the
// requested times, with the agent's footprint), and is then given to the closed-loop MPC in the
// paper's lane-change scenario, registered as the variant "cv-lane" (RegisterVariant) and run
// with RunVariant next to the toolkit's constant-velocity variant.
//
// Usage: example_custom_predictor [DURATION_S]   (default: the scenario's 20 s)
// Prints the new predictor's forecast for one vehicle of the first scene, then for both
// variants in the closed loop: collision, smallest gap to the leader, the lane change's outcome
// and the episode's status. Writes nothing.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <stdexcept>

#include "safelane/prediction/predictors.hpp"
#include "safelane/experiment/comparison.hpp"
#include "safelane/sim/episode.hpp"
#include "safelane/sim/mpc_controller.hpp"

namespace {

using namespace safelane;

class LaneKeepingPredictor final : public Predictor {
 public:
  std::string name() const override { return "cv-lane"; }
  VehicleTrack Predict(const PredictionScene& scene, std::size_t agent_index,
                       const std::vector<double>& times_s) const override {
    if (agent_index >= scene.agents.size() || scene.agents[agent_index].samples.empty())
      throw std::invalid_argument("LaneKeepingPredictor: bad agent index or empty history");
    const AgentHistory& agent = scene.agents[agent_index];
    const TrajectoryPoint& now = agent.present().state;
    // The centre of the lane the vehicle is in now (Highway::LaneAt / LaneCenterY).
    const double lane_y = scene.highway.LaneCenterY(scene.highway.LaneAt(now.y_m));
    const double vx = now.speed_mps * std::cos(now.heading_rad);
    VehicleTrack track;
    track.id = agent.id;
    track.geometry = agent.geometry;
    for (double t : times_s) {
      TrajectoryPoint p;
      p.t_s = t;
      p.x_m = now.x_m + vx * (t - now.t_s);
      p.y_m = lane_y;
      p.heading_rad = 0.0;
      p.speed_mps = vx;
      track.trajectory.Append(p);  // throws when the times do not increase
    }
    return track;
  }
};

}  // namespace

int main(int argc, char** argv) {
  Scenario scenario = BuiltinScenario("lane-change");
  if (argc > 1) {
    scenario.duration_s = std::atof(argv[1]);
    std::vector<ScriptedEvent> kept;
    for (const ScriptedEvent& e : scenario.events)
      if (e.time_s < scenario.duration_s) kept.push_back(e);
    scenario.events = kept;
  }

  // 1. The forecast of one vehicle of the first scene the ego sees.
  const auto predictor = std::make_shared<LaneKeepingPredictor>();
  {
    PredictionScene scene;
    scene.highway = Highway(scenario.road);
    AgentHistory a;
    a.id = 7;
    HistorySample s;
    s.state.t_s = 0.0;
    s.state.x_m = 30.0;
    s.state.y_m = scene.highway.LaneCenterY(2) + 0.4;  // drifting 0.4 m left of its lane centre
    s.state.heading_rad = 0.02;
    s.state.speed_mps = 25.0;
    a.samples.push_back(s);
    scene.agents.push_back(a);
    const std::vector<double> times = {1.0, 2.0, 3.0};
    const VehicleTrack ours = predictor->Predict(scene, 0, times);
    const VehicleTrack cv = ConstantVelocityPredictor().Predict(scene, 0, times);
    for (std::size_t k = 0; k < times.size(); ++k) {
      if (ours.trajectory[k].t_s != times[k]) return 1;  // the contract: exactly the requested times
      std::printf("t = %.0f s: cv-lane (x %.2f, y %.2f)   cv (x %.2f, y %.2f)\n", times[k], ours.trajectory[k].x_m,
                  ours.trajectory[k].y_m, cv.trajectory[k].x_m, cv.trajectory[k].y_m);
    }
  }

  // 2. In the closed loop: the same MPC, two predictors. Registered as a variant (no edit of the
  //    library: safelane/experiment/variants.hpp), it runs through RunVariant like the built-in
  //    "cv", with the comparison's metrics; a sweep takes it in MonteCarloOptions::variants.
  RegisterVariant("cv-lane", [predictor](const ComparisonOptions&) -> MpcController::PredictorFactory {
    return [predictor](const EgoObservation&) { return predictor; };
  });
  ComparisonOptions options;
  for (const char* variant : {"cv-lane", "cv"}) {
    const VariantRun run = RunVariant(scenario, variant, options);
    std::printf("%-8s (%s) collision %-3s  min gap to leader %6.2f m  lane change %s  (%s)\n", variant,
                ToString(run.spec.kind).c_str(), run.metrics.collision ? "YES" : "no", run.metrics.min_gap_m,
                run.metrics.lane_change_outcome.c_str(), run.episode.status.c_str());
  }
  return 0;
}
