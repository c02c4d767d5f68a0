#pragma once
// What the ego knows of the traffic: the V2V information of the paper (every vehicle within
// communication range broadcasts its position, speed, heading and acceleration), sampled at the
// predictor's rate and kept as a fixed-length history per vehicle, with optional Gaussian
// measurement noise. The result is a PredictionScene (safelane/prediction/predictor.hpp).
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "safelane/prediction/predictor.hpp"
#include "safelane/traffic/random.hpp"
#include "safelane/traffic/traffic_world.hpp"
#include "safelane/core/fields.hpp"

namespace safelane {

struct ObserverOptions {
  /// 10 Hz: V2V messages come at up to 10 Hz (SAE J2735 basic safety messages, ETSI CAMs), the
  /// control rate. The networks take 5 Hz (METHODS.md sec. 7) and resample the history at
  /// present - 0.2 k s (ResampleHistory), exactly the 10 Hz samples. Sampled at 5 Hz, every
  /// other control step planned against a forecast made from data 0.1 s older, and the
  /// commands of LSTM-, NIO- and CV-MPC zigzagged with a 0.2 s period (docs/closed-loop.md,
  /// "Smooth commands").
  double sample_period_s = 0.1;
  int history_length = 31;          ///< samples kept, the present included (3 s of history at 10 Hz)
  double range_m = 200.0;           ///< V2V range, centre to centre (project choice; DSRC reaches ~300 m)
  double position_noise_m = 0.0;    ///< standard deviation of x and y noise
  double speed_noise_mps = 0.0;     ///< standard deviation of speed noise
  std::uint64_t noise_seed = 1;
  /// At the first observation, fill the history backwards assuming each vehicle drove at constant
  /// velocity before (so predictors get full histories from t = 0). Vehicles that come into range
  /// later start with a short history.
  bool backfill_at_start = true;
  void Validate(const std::string& prefix = "observer") const;

  /// Every field by name, once (safelane/core/fields.hpp): configuration files are read and
  /// written from this list.
  template <typename Visitor, typename Self>
  static void VisitFields(Visitor& v, Self& s) {
    v("sample_period_s", s.sample_period_s);
    v("history_length", s.history_length);
    v("range_m", s.range_m);
    v("position_noise_m", s.position_noise_m);
    v("speed_noise_mps", s.speed_noise_mps);
    v("noise_seed", s.noise_seed);
    v("backfill_at_start", s.backfill_at_start);
  }
};

class Observer {
 public:
  explicit Observer(const ObserverOptions& options = {});

  /// Call after every world step (and once at the start): records a sample of every vehicle in
  /// range when world.time_s() is on the sampling grid (k * sample_period_s).
  void Observe(const TrafficWorld& world);
  /// The vehicles currently in range with their histories, ordered by id; the ego is not among
  /// them: its own history (exact, id 0) is scene.ego, which only the social model uses.
  PredictionScene Scene(const TrafficWorld& world) const;
  const ObserverOptions& options() const { return options_; }
  /// Last time a sample was taken (NaN before the first).
  double last_sample_time_s() const { return last_sample_s_; }

 private:
  HistorySample Measure(const TrafficWorld& world, const AgentState& a);
  /// Appends `now`, taken at t_s, to `h` (backfilled at constant velocity first when it is the
  /// episode's first sample and backfill_at_start is set); keeps the last history_length samples.
  void Append(AgentHistory& h, const HistorySample& now, double t_s, bool first) const;
  ObserverOptions options_;
  SimRandom rng_;
  std::map<int, AgentHistory> histories_;
  AgentHistory ego_;
  bool started_ = false;
  double last_sample_s_;
};

}  // namespace safelane
