#include "safelane/sim/oracle_predictor.hpp"

#include <cmath>
#include <stdexcept>

#include "safelane/core/error.hpp"

namespace safelane {

namespace {
constexpr double kTimeTolerance_s = 1e-9;  // far below any step
}

void OracleOptions::Validate(const std::string& prefix) const { detail::RequireInRange(step_s, 1e-3, 1.0, prefix + ".step_s"); }

OraclePredictor::OraclePredictor(const TrafficWorld* world, const OracleOptions& options)
    : world_(world), options_(options) {
  if (!world_) throw std::invalid_argument("OraclePredictor: world must not be null");
  options_.Validate();
}

void OraclePredictor::Rollout(const std::vector<double>& times) const {
  const double t0 = world_->time_s();
  if (cache_time_s_ == t0 && cache_times_ == times) return;
  for (std::size_t k = 0; k < times.size(); ++k) {
    if (!std::isfinite(times[k]) || times[k] < t0 - kTimeTolerance_s || (k > 0 && times[k] <= times[k - 1]))
      throw std::invalid_argument("OraclePredictor: times must be increasing and not before the world's present");
  }
  TrafficWorld sim = *world_;
  if (!options_.events_known_before_onset) sim.DropPendingEvents();
  std::map<int, VehicleTrack> tracks;
  for (const AgentState& a : sim.agents()) tracks[a.id] = VehicleTrack{a.id, a.vehicle.geometry, {}};
  for (double target : times) {
    while (sim.time_s() < target - kTimeTolerance_s) {
      double dt = options_.step_s;
      if (sim.time_s() + dt > target + kTimeTolerance_s) dt = target - sim.time_s();
      if (sim.ego()) {  // the ego continues at constant velocity in the road frame
        EgoSlot e = *sim.ego();
        const double c = std::cos(e.state.heading_rad), s = std::sin(e.state.heading_rad);
        e.state.x_m += (e.state.vx_mps * c - e.state.vy_mps * s) * dt;
        e.state.y_m += (e.state.vx_mps * s + e.state.vy_mps * c) * dt;
        e.state.yaw_rate_radps = 0.0;
        sim.Step(dt);
        sim.SetEgo(e.state, 0.0, e.geometry);
      } else {
        sim.Step(dt);
      }
    }
    for (const AgentState& a : sim.agents()) {
      TrajectoryPoint p = a.Point(target);
      tracks[a.id].trajectory.Append(p);
    }
  }
  cache_ = std::move(tracks);
  cache_time_s_ = t0;
  cache_times_ = times;
  ++rollouts_;
}

VehicleTrack OraclePredictor::Predict(const PredictionScene& scene, std::size_t agent_index,
                                      const std::vector<double>& times_s) const {
  if (agent_index >= scene.agents.size()) throw std::invalid_argument("OraclePredictor: agent index out of range");
  if (scene.agents[agent_index].samples.empty()) throw std::invalid_argument("OraclePredictor: empty history");
  if (times_s.empty()) throw std::invalid_argument("OraclePredictor: no times requested");
  Rollout(times_s);
  const auto it = cache_.find(scene.agents[agent_index].id);
  if (it == cache_.end())
    throw std::invalid_argument("OraclePredictor: agent " + std::to_string(scene.agents[agent_index].id) +
                                " is not in the simulated world");
  return it->second;
}

std::vector<VehicleTrack> OraclePredictor::PredictAll(const PredictionScene& scene,
                                                      const std::vector<double>& times_s) const {
  std::vector<VehicleTrack> out;
  out.reserve(scene.agents.size());
  for (std::size_t i = 0; i < scene.agents.size(); ++i) out.push_back(Predict(scene, i, times_s));
  return out;
}

}  // namespace safelane
