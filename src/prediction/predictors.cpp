#include "safelane/prediction/predictors.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "safelane/core/error.hpp"
#include "safelane/core/math.hpp"

namespace safelane {

void CheckPredictArguments(const PredictionScene& scene, std::size_t agent_index, const std::vector<double>& times_s) {
  if (agent_index >= scene.agents.size())
    throw std::invalid_argument("agent index " + std::to_string(agent_index) + " out of range (" +
                                std::to_string(scene.agents.size()) + " agents)");
  if (scene.agents[agent_index].samples.empty())
    throw std::invalid_argument("agent " + std::to_string(scene.agents[agent_index].id) + " has an empty history");
  for (std::size_t k = 0; k < times_s.size(); ++k) {
    if (!std::isfinite(times_s[k])) throw std::invalid_argument("prediction time is not finite");
    if (k > 0 && !(times_s[k] > times_s[k - 1])) throw std::invalid_argument("prediction times must increase strictly");
  }
}

namespace {
VehicleTrack StartTrack(const AgentHistory& a) {
  VehicleTrack t;
  t.id = a.id;
  t.geometry = a.geometry;
  return t;
}
}  // namespace

VehicleTrack ConstantVelocityPredictor::Predict(const PredictionScene& scene, std::size_t i, const std::vector<double>& times_s) const {
  CheckPredictArguments(scene, i, times_s);
  const AgentHistory& a = scene.agents[i];
  const TrajectoryPoint& p0 = a.present().state;
  VehicleTrack out = StartTrack(a);
  const double c = std::cos(p0.heading_rad), s = std::sin(p0.heading_rad);
  for (double t : times_s) {
    TrajectoryPoint p = p0;
    const double tau = t - p0.t_s;
    p.t_s = t;
    p.x_m = p0.x_m + p0.speed_mps * c * tau;
    p.y_m = p0.y_m + p0.speed_mps * s * tau;
    p.accel_mps2 = 0.0;
    out.trajectory.Append(p);
  }
  return out;
}

VehicleTrack ConstantAccelerationPredictor::Predict(const PredictionScene& scene, std::size_t i, const std::vector<double>& times_s) const {
  CheckPredictArguments(scene, i, times_s);
  const AgentHistory& a = scene.agents[i];
  const TrajectoryPoint& p0 = a.present().state;
  VehicleTrack out = StartTrack(a);
  const double c = std::cos(p0.heading_rad), s = std::sin(p0.heading_rad);
  const double v0 = p0.speed_mps, a0 = p0.accel_mps2;
  const bool stops = a0 < 0.0 && v0 >= 0.0;
  const double t_stop = stops ? -v0 / a0 : 0.0;
  for (double t : times_s) {
    double tau = t - p0.t_s;
    double acc = a0;
    if (stops && tau > t_stop) {
      tau = t_stop;  // standing still from then on
      acc = 0.0;
    }
    const double dist = v0 * tau + 0.5 * a0 * tau * tau;
    TrajectoryPoint p = p0;
    p.t_s = t;
    p.x_m = p0.x_m + dist * c;
    p.y_m = p0.y_m + dist * s;
    p.speed_mps = stops ? std::max(0.0, v0 + a0 * tau) : v0 + a0 * tau;
    p.accel_mps2 = acc;
    out.trajectory.Append(p);
  }
  return out;
}

NetworkPredictor::NetworkPredictor(PredictionModel model) : model_(std::move(model)) { model_.architecture.Validate(); }

std::unique_ptr<NetworkPredictor> NetworkPredictor::FromFile(const std::string& path) {
  return std::make_unique<NetworkPredictor>(LoadModel(path));
}

void NetworkPredictor::Run(const PredictionScene& scene, const std::vector<std::size_t>& agents,
                           std::vector<Eigen::Matrix2Xd>& positions, Eigen::Matrix3Xd& intentions) const {
  const ArchitectureOptions& arch = model_.architecture;
  const int H = arch.history_steps, F = arch.features, N = arch.future_steps;
  const Eigen::Index B = static_cast<Eigen::Index>(agents.size());
  Batch<float> batch;
  batch.history.assign(H, nn::Matrix<float>(F, B));
  std::vector<float> feat(static_cast<std::size_t>(H) * F);
  std::vector<TrajectoryPoint> present(B);
  // The social model: every vehicle of the scene (and the ego) resampled once, the slots of each
  // predicted vehicle among them.
  const bool social = model_.kind == ModelKind::kSocial;
  std::unique_ptr<SceneNeighbours> around;
  std::vector<float> slot_features;
  constexpr int S = kNeighbourSlots, G = kNeighbourFeatureCount;
  if (social) {
    around = std::make_unique<SceneNeighbours>(scene, H, arch.period_s);
    batch.neighbours.assign(H, nn::Matrix<float>(G, S * B));
    slot_features.resize(static_cast<std::size_t>(H) * S * G);
  }
  for (Eigen::Index j = 0; j < B; ++j) {
    const AgentHistory& a = scene.agents[agents[j]];
    const std::vector<HistorySample> h = social ? around->history(agents[j]) : ResampleHistory(a, H, arch.period_s);
    present[j] = h.back().state;
    HistoryFeatures(h.data(), H, scene.highway, feat.data());
    for (int k = 0; k < H; ++k)
      for (int f = 0; f < F; ++f)
        batch.history[k](f, j) = static_cast<float>((feat[k * F + f] - model_.normalisation.input_mean[f]) / model_.normalisation.input_std[f]);
    if (social) {
      around->Features(agents[j], scene.highway, arch.neighbours, slot_features.data());
      for (int k = 0; k < H; ++k)
        for (int s = 0; s < S; ++s)
          for (int g = 0; g < G; ++g)
            batch.neighbours[k](g, s * B + j) = static_cast<float>(slot_features[(k * S + s) * G + g] / kNeighbourInputScale[g]);
    }
  }
  auto& nets = const_cast<ModelNetworks<float>&>(model_.networks);
  intentions = Eigen::Matrix3Xd::Zero(3, B);
  intentions.row(0).setOnes();
  nn::Matrix<float> y;
  if (nets.classifier) {
    const nn::Matrix<float> p = nets.classifier->Predict(batch);
    intentions = p.cast<double>();
    batch.condition = p;
  }
  if (nets.nio) y = nets.nio->Predict(batch);
  else if (nets.social) y = nets.social->Predict(batch);
  else y = nets.trajectory->Predict(batch);
  positions.assign(B, Eigen::Matrix2Xd(2, N));
  const double scale = model_.normalisation.target_scale_m;
  for (Eigen::Index j = 0; j < B; ++j) {
    for (int k = 0; k < N; ++k) {
      double dx = 0, dy = 0;
      ConstantVelocityOffset(present[j], (k + 1) * arch.period_s, dx, dy);
      positions[j](0, k) = present[j].x_m + dx + scale * y(2 * k, j);
      positions[j](1, k) = present[j].y_m + dy + scale * y(2 * k + 1, j);
    }
  }
}

namespace {
// The network's 5 s at 5 Hz as a trajectory (present first), sampled at the requested times.
// The network gives positions only; velocity (speed and heading) and acceleration are their
// second-order finite differences: central inside, one-sided three-point at the end, so that
// both are exact on constant-acceleration motion. The two-point difference (p_k - p_k-1) / T
// is the speed at k - 1/2: a vehicle forecast to brake at 6 m/s^2 then got a speed 0.6 m/s too
// high, and the MPC's Gipps distance of a leader (which falls with v_l^2 / 2 b) 1.8 m too short.
VehicleTrack ToTrack(const AgentHistory& a, const TrajectoryPoint& p0, const Eigen::Matrix2Xd& pos, double period_s,
                     const std::vector<double>& times_s) {
  const Eigen::Index n = pos.cols();
  Eigen::Matrix2Xd p(2, n + 1);  // the present, then the forecast
  p.col(0) << p0.x_m, p0.y_m;
  p.rightCols(n) = pos;
  std::vector<TrajectoryPoint> pts(n + 1);
  pts[0] = p0;  // the observed present keeps its measured speed, heading and acceleration
  const auto rate = [&](auto value, Eigen::Index k) -> decltype(value(k)) {  // d value / dt at point k >= 1
    if (k < n) return (value(k + 1) - value(k - 1)) / (2.0 * period_s);
    if (n >= 2) return (3.0 * value(k) - 4.0 * value(k - 1) + value(k - 2)) / (2.0 * period_s);
    return (value(k) - value(k - 1)) / period_s;
  };
  for (Eigen::Index k = 1; k <= n; ++k) {
    const Eigen::Vector2d vel = rate([&](Eigen::Index j) -> Eigen::Vector2d { return p.col(j); }, k);
    TrajectoryPoint& q = pts[k];
    q.t_s = p0.t_s + k * period_s;
    q.x_m = p(0, k);
    q.y_m = p(1, k);
    q.speed_mps = vel.norm();
    q.heading_rad = vel.norm() * period_s > 1e-6 ? std::atan2(vel.y(), vel.x()) : pts[k - 1].heading_rad;
  }
  for (Eigen::Index k = 1; k <= n; ++k)
    pts[k].accel_mps2 = rate([&](Eigen::Index j) { return pts[j].speed_mps; }, k);
  const Trajectory path(std::move(pts));
  VehicleTrack out;
  out.id = a.id;
  out.geometry = a.geometry;
  for (double t : times_s) out.trajectory.Append(path.Sample(t));
  return out;
}

TrajectoryPoint PresentOnGrid(const AgentHistory& a) { return a.present().state; }
}  // namespace

VehicleTrack NetworkPredictor::Predict(const PredictionScene& scene, std::size_t i, const std::vector<double>& times_s) const {
  CheckPredictArguments(scene, i, times_s);
  std::vector<Eigen::Matrix2Xd> pos;
  Eigen::Matrix3Xd intent;
  Run(scene, {i}, pos, intent);
  return ToTrack(scene.agents[i], PresentOnGrid(scene.agents[i]), pos[0], model_.architecture.period_s, times_s);
}

std::vector<VehicleTrack> NetworkPredictor::PredictAll(const PredictionScene& scene, const std::vector<double>& times_s) const {
  std::vector<std::size_t> idx(scene.agents.size());
  for (std::size_t i = 0; i < idx.size(); ++i) {
    CheckPredictArguments(scene, i, times_s);
    idx[i] = i;
  }
  std::vector<VehicleTrack> out;
  if (idx.empty()) return out;
  std::vector<Eigen::Matrix2Xd> pos;
  Eigen::Matrix3Xd intent;
  Run(scene, idx, pos, intent);
  out.reserve(idx.size());
  for (std::size_t i = 0; i < idx.size(); ++i)
    out.push_back(ToTrack(scene.agents[i], PresentOnGrid(scene.agents[i]), pos[i], model_.architecture.period_s, times_s));
  return out;
}

std::vector<LaneChangeIntention> NetworkPredictor::PredictIntentions(const PredictionScene& scene) const {
  std::vector<std::size_t> idx(scene.agents.size());
  for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = i;
  std::vector<LaneChangeIntention> out(idx.size());
  if (idx.empty()) return out;
  std::vector<Eigen::Matrix2Xd> pos;
  Eigen::Matrix3Xd intent;
  Run(scene, idx, pos, intent);
  for (std::size_t i = 0; i < idx.size(); ++i) out[i] = {intent(0, i), intent(1, i), intent(2, i)};
  return out;
}

std::unique_ptr<Predictor> MakePredictor(const std::string& name_or_file) {
  if (name_or_file == "cv") return std::make_unique<ConstantVelocityPredictor>();
  if (name_or_file == "ca") return std::make_unique<ConstantAccelerationPredictor>();
  return NetworkPredictor::FromFile(FindModelFile(name_or_file));
}

}  // namespace safelane
