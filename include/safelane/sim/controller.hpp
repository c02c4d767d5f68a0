#pragma once
// The ego's controller interface for the closed loop, and a baseline implementation.
//
// An EgoController is called once per control period with what the ego knows (EgoObservation)
// and returns the command for the next period; the MPC variants (LSTM-MPC, NIO-MPC, CV-MPC,
// oracle-MPC) implement it in the control module's closed loop. The ground-truth world is in the
// observation only for the oracle predictor and for diagnostics: a controller that is compared on
// prediction must use `scene`.
//
// IdmLaneController is the traffic-only baseline: IDM on the observed leader for the speed, a
// lane change toward the target lane when both gaps exceed the Gipps safe distance with body
// length (safelane/safety/gipps.hpp), executed along a quintic lateral reference, aborted while
// the ego is still in its lane if a gap closes below a fraction of the safe distance, and pure
// pursuit (Coulter, "Implementation of the pure pursuit path tracking algorithm", CMU-RI-TR-92-01,
// 1992) on that reference for the steering.
#include <optional>
#include <string>

#include "safelane/core/highway.hpp"
#include "safelane/core/state.hpp"
#include "safelane/dynamics/vehicle_parameters.hpp"
#include "safelane/prediction/predictor.hpp"
#include "safelane/safety/gipps.hpp"
#include "safelane/traffic/idm.hpp"
#include "safelane/traffic/lateral_profile.hpp"
#include "safelane/traffic/traffic_world.hpp"

namespace safelane {

struct EgoObservation {
  double time_s = 0.0;
  VehicleState ego;                          ///< the plant's state now
  ControlInput last_input;                   ///< applied over the last period
  int target_lane = 1;                       ///< where the ego must drive now
  double desired_speed_mps = 0.0;            ///< the scenario's cruise speed for the ego
  double period_s = 0.1;                     ///< the control period
  const PredictionScene* scene = nullptr;    ///< observed surrounding vehicles (V2V), never null in RunEpisode
  const TrafficWorld* world = nullptr;       ///< ground truth: oracle predictor and diagnostics only
  const VehicleParameters* vehicle = nullptr;///< the ego's parameters, never null in RunEpisode
};

class EgoController {
 public:
  virtual ~EgoController() = default;
  /// Short stable name for tables and result files ("idm-pure-pursuit", "lstm-mpc", ...).
  virtual std::string name() const = 0;
  /// Called once before the first Step of an episode.
  virtual void Reset() {}
  virtual ControlInput Step(const EgoObservation& obs) = 0;
};

/// The baseline ego's IDM: T = 1.5 s, s0 = 2 m, a = 1.5 m/s^2, b = 1.5 m/s^2 (project choice).
inline IdmParameters DefaultEgoIdm() {
  IdmParameters p;
  p.max_accel_mps2 = 1.5;
  return p;
}

struct IdmLaneControllerOptions {
  IdmParameters idm = DefaultEgoIdm();     ///< desired speed taken from the observation each step
  GippsParameters gap_acceptance;          ///< safe distances a change needs in the target lane
  double abort_gap_fraction = 0.6;         ///< abort if a gap falls below this x d_safe before crossing (project choice)
  double lane_change_duration_s = 4.0;     ///< quintic reference duration (as the traffic agents' nominal)
  double retry_delay_s = 2.0;              ///< after an abort, wait this long before trying again
  double lookahead_time_s = 1.0;           ///< pure-pursuit look-ahead distance = max(min, time x speed)
  double min_lookahead_m = 10.0;
  void Validate(const std::string& prefix = "idm_lane_controller") const;
};

class IdmLaneController : public EgoController {
 public:
  explicit IdmLaneController(const IdmLaneControllerOptions& options = {});
  std::string name() const override { return "idm-pure-pursuit"; }
  void Reset() override;
  ControlInput Step(const EgoObservation& obs) override;

  /// State for tests and logs.
  bool changing_lanes() const { return manoeuvre_.has_value(); }
  int reference_lane() const { return reference_lane_; }
  int aborts() const { return aborts_; }

 private:
  struct Gaps {
    bool lead_ok = true, lag_ok = true;
    double lead_ratio = 1e9, lag_ratio = 1e9;  ///< gap / d_safe
  };
  Gaps CheckGaps(const EgoObservation& obs, int lane) const;
  IdmLaneControllerOptions options_;
  std::optional<LateralProfile> manoeuvre_;
  int reference_lane_ = 0;
  int source_lane_ = 0;
  double next_try_s_ = 0.0;
  int aborts_ = 0;
};

}  // namespace safelane
