#pragma once
// The upper-bound predictor: the true future of every agent, obtained by re-simulating the
// traffic forward from the live world's present state (a copy of the TrafficWorld, scripted
// events included), with the ego continuing at constant velocity. Because the traffic has no
// random element, this is exactly what happens if the ego does drive at constant velocity; when
// the ego does something else, agents that react to it deviate from the oracle's answer, which
// is the honest meaning of "knowing the others' future" in an interactive simulation.
//
// It predicts from the world's present, which may be newer than the scene's last sample (when
// the observer samples more slowly than the 10 Hz control); requested times must not precede it.
// One rollout serves all agents of a call (PredictAll) and is cached for later Predict calls at
// the same world time and times. Not thread-safe (the cache is mutable state).
#include <map>
#include <string>
#include <vector>

#include "safelane/prediction/predictor.hpp"
#include "safelane/traffic/traffic_world.hpp"
#include "safelane/core/fields.hpp"

namespace safelane {

struct OracleOptions {
  double step_s = 0.1;  ///< rollout step; the episode's traffic step for an exact replay
  /// true: the rollout runs every scripted event, so the oracle knows of a brake event before
  /// it begins (the upper bound). false: a scripted event enters the rollout only once its time
  /// has come (TrafficWorld::DropPendingEvents): the oracle learns of the truck's braking at its
  /// onset, and knows everything after it (the drivers' models, the event's level and end). The
  /// bound on what a predictor that does not anticipate the braking can do (docs/closed-loop.md,
  /// "Jerk").
  bool events_known_before_onset = true;
  void Validate(const std::string& prefix = "oracle") const;

  /// Every field by name, once (safelane/core/fields.hpp): configuration files are read and
  /// written from this list.
  template <typename Visitor, typename Self>
  static void VisitFields(Visitor& v, Self& s) {
    v("step_s", s.step_s);
    v("events_known_before_onset", s.events_known_before_onset);
  }
};

class OraclePredictor : public Predictor {
 public:
  /// `world` must outlive the predictor; it is read, never changed.
  explicit OraclePredictor(const TrafficWorld* world, const OracleOptions& options = {});
  std::string name() const override { return "oracle"; }
  VehicleTrack Predict(const PredictionScene& scene, std::size_t agent_index,
                       const std::vector<double>& times_s) const override;
  std::vector<VehicleTrack> PredictAll(const PredictionScene& scene, const std::vector<double>& times_s) const override;
  /// Number of rollouts run so far (a cache test hook).
  int rollouts() const { return rollouts_; }

 private:
  void Rollout(const std::vector<double>& times_s) const;
  const TrafficWorld* world_;
  OracleOptions options_;
  mutable double cache_time_s_ = -1e300;
  mutable std::vector<double> cache_times_;
  mutable std::map<int, VehicleTrack> cache_;
  mutable int rollouts_ = 0;
};

}  // namespace safelane
