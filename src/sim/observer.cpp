#include "safelane/sim/observer.hpp"

#include <cmath>
#include <limits>

#include "safelane/core/error.hpp"

namespace safelane {

namespace {
constexpr double kGridTolerance_s = 1e-6;  // world times are sums of 0.1 s steps: far below one step
}

void ObserverOptions::Validate(const std::string& prefix) const {
  detail::RequireInRange(sample_period_s, 0.01, 5.0, prefix + ".sample_period_s");
  if (history_length < 1 || history_length > 1000)
    throw InvalidParameter(prefix + ".history_length", "must be in [1, 1000]");
  detail::RequirePositive(range_m, prefix + ".range_m");
  detail::RequireNonNegative(position_noise_m, prefix + ".position_noise_m");
  detail::RequireNonNegative(speed_noise_mps, prefix + ".speed_noise_mps");
}

Observer::Observer(const ObserverOptions& options)
    : options_(options), rng_(options.noise_seed), last_sample_s_(std::numeric_limits<double>::quiet_NaN()) {
  options_.Validate();
}

HistorySample Observer::Measure(const TrafficWorld& world, const AgentState& a) {
  HistorySample s;
  s.state = a.Point(world.time_s());
  if (options_.position_noise_m > 0.0) {
    s.state.x_m += rng_.Normal(0.0, options_.position_noise_m);
    s.state.y_m += rng_.Normal(0.0, options_.position_noise_m);
  }
  if (options_.speed_noise_mps > 0.0) s.state.speed_mps = std::max(0.0, s.state.speed_mps + rng_.Normal(0.0, options_.speed_noise_mps));
  // Leader in its lane, front to front as in NGSIM's Space_Headway.
  const Neighbour l = world.Leader(a.id);
  if (l.exists()) {
    s.leader_gap_m = (l.x_m + 0.5 * l.length_m) - (a.x_m + 0.5 * a.vehicle.geometry.length_m);
    s.leader_speed_mps = l.speed_mps;
  }
  return s;
}

void Observer::Observe(const TrafficWorld& world) {
  const double t = world.time_s();
  const double k = std::round(t / options_.sample_period_s);
  if (std::abs(t - k * options_.sample_period_s) > kGridTolerance_s) return;
  if (last_sample_s_ == t) return;  // already sampled at this instant
  const bool first = !started_;
  started_ = true;
  last_sample_s_ = t;
  const double ex = world.ego() ? world.ego()->state.x_m : 0.0;
  const double ey = world.ego() ? world.ego()->state.y_m : 0.0;
  std::map<int, AgentHistory> next;
  for (const AgentState& a : world.agents()) {
    if (world.ego() && std::hypot(a.x_m - ex, a.y_m - ey) > options_.range_m) continue;
    auto it = histories_.find(a.id);
    AgentHistory h;
    if (it != histories_.end()) h = std::move(it->second);
    h.id = a.id;
    h.geometry = a.vehicle.geometry;
    Append(h, Measure(world, a), t, first);
    next.emplace(a.id, std::move(h));
  }
  histories_ = std::move(next);  // vehicles out of range are forgotten
  if (world.ego()) {  // the ego's own history, exact (it knows its own state): a neighbour for the social model
    HistorySample now;
    now.state = world.ego()->Point(t);
    ego_.id = 0;
    ego_.geometry = world.ego()->geometry;
    Append(ego_, now, t, first);
  }
}

PredictionScene Observer::Scene(const TrafficWorld& world) const {
  PredictionScene scene;
  scene.time_s = std::isnan(last_sample_s_) ? world.time_s() : last_sample_s_;
  scene.highway = world.highway();
  scene.agents.reserve(histories_.size());
  for (const auto& kv : histories_) scene.agents.push_back(kv.second);
  if (!ego_.samples.empty()) scene.ego = ego_;
  return scene;
}

void Observer::Append(AgentHistory& h, const HistorySample& now, double t_s, bool first) const {
  if (h.samples.empty() && first && options_.backfill_at_start) {
    for (int j = options_.history_length - 1; j >= 1; --j) {
      HistorySample past = now;
      const double dt = j * options_.sample_period_s;
      past.state.t_s = t_s - dt;
      past.state.x_m -= now.state.speed_mps * std::cos(now.state.heading_rad) * dt;
      past.state.y_m -= now.state.speed_mps * std::sin(now.state.heading_rad) * dt;
      past.state.accel_mps2 = 0.0;
      h.samples.push_back(past);
    }
  }
  h.samples.push_back(now);
  if (static_cast<int>(h.samples.size()) > options_.history_length)
    h.samples.erase(h.samples.begin(), h.samples.end() - options_.history_length);
}

}  // namespace safelane
