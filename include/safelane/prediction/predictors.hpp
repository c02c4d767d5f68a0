#pragma once
// The predictors behind the Predictor interface (predictor.hpp): two physics baselines and
// the trained networks.
//   cv: constant velocity, p(t) = p0 + v0 (cos psi0, sin psi0)(t - t0) -- the paper's
//       "conventional MPC" prediction.
//   ca: constant acceleration along the present heading, s(t) = v0 tau + a0 tau^2 / 2, held at
//       standstill once a braking vehicle would stop (tau_stop = -v0 / a0).
//   NetworkPredictor: a model file (nio, lstm, intention or social), see networks.hpp and model.hpp;
//       the social model also looks at each predicted vehicle's neighbours among the scene's others
//       and its ego (neighbour_grid.hpp).
#include <memory>
#include <string>
#include <vector>

#include "safelane/prediction/model.hpp"
#include "safelane/prediction/predictor.hpp"

namespace safelane {

class ConstantVelocityPredictor final : public Predictor {
 public:
  std::string name() const override { return "cv"; }
  VehicleTrack Predict(const PredictionScene& scene, std::size_t agent_index, const std::vector<double>& times_s) const override;
};

class ConstantAccelerationPredictor final : public Predictor {
 public:
  std::string name() const override { return "ca"; }
  VehicleTrack Predict(const PredictionScene& scene, std::size_t agent_index, const std::vector<double>& times_s) const override;
};

class NetworkPredictor final : public Predictor {
 public:
  explicit NetworkPredictor(PredictionModel model);
  static std::unique_ptr<NetworkPredictor> FromFile(const std::string& path);

  std::string name() const override { return model_.name; }
  VehicleTrack Predict(const PredictionScene& scene, std::size_t agent_index, const std::vector<double>& times_s) const override;
  /// One batched network pass for all agents.
  std::vector<VehicleTrack> PredictAll(const PredictionScene& scene, const std::vector<double>& times_s) const override;
  bool has_intention() const override { return model_.kind == ModelKind::kIntention; }
  bool uses_neighbours() const override { return model_.kind == ModelKind::kSocial; }
  std::vector<LaneChangeIntention> PredictIntentions(const PredictionScene& scene) const override;

  const PredictionModel& model() const { return model_; }
  /// The network's raw answer for agents `agents` of the scene: per agent the future positions
  /// at 1..future_steps periods after its present (absolute road frame, 2 x future), and the
  /// intention probabilities (3 x n; keep = 1 for models without intention).
  void Run(const PredictionScene& scene, const std::vector<std::size_t>& agents,
           std::vector<Eigen::Matrix2Xd>& positions, Eigen::Matrix3Xd& intentions) const;

 private:
  PredictionModel model_;
};

/// Checks the arguments shared by all predictors (index, non-empty history, increasing finite
/// times); throws std::invalid_argument.
void CheckPredictArguments(const PredictionScene& scene, std::size_t agent_index, const std::vector<double>& times_s);

}  // namespace safelane
