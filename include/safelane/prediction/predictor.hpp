#pragma once
// One interface for every motion predictor (constant velocity, constant acceleration, NIO,
// LSTM, intention-conditioned LSTM, and the true future in simulation): the observed history
// of a scene in, a time-stamped predicted trajectory with its footprint out. The MPC consumes
// the output (VehicleTrack) whatever produced it, so LSTM-MPC, NIO-MPC and CV-MPC differ only
// in the Predictor they are given.
//
// What a predictor needs (docs/prediction.md):
//  - "cv", "ca": only the present sample (speed, heading, acceleration).
//  - the networks ("nio-ngsim", "lstm-ngsim", "intention-ngsim", or a model file): 3 s of
//    history at 5 Hz, i.e. 16 samples 0.2 s apart whose last one is the present. Any other
//    rate is accepted and resampled at present - 0.2 k s (k = 15..0) by linear interpolation;
//    a shorter history is extended backwards at the oldest sample's velocity (less accurate:
//    give the full 3 s). heading_rad should be the direction of motion; leader_gap_m and
//    leader_speed_mps are inputs of the networks (NaN = no leader).
//  - Road frame: x along the road, y to the left; lanes from scene.highway (the networks use
//    the lateral offset from the centre of the agent's present lane).
// Output: Predict() answers at exactly the requested absolute times; the networks predict
// 5 s at 5 Hz, interpolate in between and continue at constant velocity beyond 5 s.
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "safelane/core/geometry.hpp"
#include "safelane/core/highway.hpp"
#include "safelane/core/trajectory.hpp"

namespace safelane {

/// One observed sample of a vehicle, with the interaction information the data holds.
struct HistorySample {
  TrajectoryPoint state;  ///< position, heading, speed, acceleration at state.t_s
  double leader_gap_m = std::numeric_limits<double>::quiet_NaN();      ///< front-to-front gap to the vehicle ahead in its lane; NaN = none
  double leader_speed_mps = std::numeric_limits<double>::quiet_NaN();  ///< that vehicle's speed; NaN = unknown
};

/// A vehicle's observed past at a fixed rate, oldest first; the last sample is the present.
struct AgentHistory {
  int id = 0;
  VehicleGeometry geometry;
  std::vector<HistorySample> samples;
  const HistorySample& present() const { return samples.back(); }
};

/// Everything a predictor may use: all observed vehicles at one instant, and the road.
struct PredictionScene {
  double time_s = 0.0;  ///< the present
  std::vector<AgentHistory> agents;  ///< the vehicles to predict
  /// The observing vehicle's own history (the ego in the closed loop), when given: not predicted,
  /// but a neighbour of the predicted vehicles like any other for the predictors that look at neighbours
  /// (the social model, neighbour_grid.hpp); the others ignore it.
  std::optional<AgentHistory> ego;
  Highway highway;
};

/// Probabilities of the agent's next manoeuvre (a lane crossing within 4 s ahead).
struct LaneChangeIntention {
  double keep = 1.0;
  double left = 0.0;   ///< towards +y
  double right = 0.0;  ///< towards -y
};

class Predictor {
 public:
  virtual ~Predictor() = default;
  /// Short stable name used in tables and result files ("cv", "ca", "nio", "lstm", ...).
  virtual std::string name() const = 0;
  /// Predicted motion of scene.agents[agent_index] at the absolute times `times_s` (each after
  /// scene.time_s, increasing), with the agent's footprint. Throws std::invalid_argument on
  /// misuse (bad index, empty history, times not increasing).
  virtual VehicleTrack Predict(const PredictionScene& scene, std::size_t agent_index,
                               const std::vector<double>& times_s) const = 0;
  /// All agents of the scene; predictors that batch (the networks) override this.
  virtual std::vector<VehicleTrack> PredictAll(const PredictionScene& scene, const std::vector<double>& times_s) const {
    std::vector<VehicleTrack> out;
    out.reserve(scene.agents.size());
    for (std::size_t i = 0; i < scene.agents.size(); ++i) out.push_back(Predict(scene, i, times_s));
    return out;
  }
  /// True when a vehicle's forecast depends on the other vehicles of the scene (the social model):
  /// then a scene must hold their real neighbours, not unrelated vehicles batched together.
  virtual bool uses_neighbours() const { return false; }
  /// True when PredictIntentions() is a learned estimate (the intention model).
  virtual bool has_intention() const { return false; }
  /// Lane-change intention of every agent; predictors without one answer "keep" for all.
  virtual std::vector<LaneChangeIntention> PredictIntentions(const PredictionScene& scene) const {
    return std::vector<LaneChangeIntention>(scene.agents.size());
  }
};

/// "cv", "ca", a shipped model's name ("nio-ngsim", "lstm-ngsim", "intention-ngsim", found as
/// in FindModelFile, safelane/prediction/model.hpp) or a model file path. Throws InputError
/// for an unknown name or a corrupt file.
std::unique_ptr<Predictor> MakePredictor(const std::string& name_or_file);

}  // namespace safelane
