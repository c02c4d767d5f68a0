#pragma once
// What the MPC tracks: a time-parametrised reference of lateral position, heading and speed
// (docs/mpc.md). The lane-change planner's path x(t), y(t), psi(t) plugs in through this
// interface; the constant-lane reference (target lane centre, heading 0, desired speed) is the
// one the NMPC reference problem uses.
#include <string>
#include <vector>

#include "safelane/planning/lane_change_path.hpp"

namespace safelane {

/// The reference at one instant.
struct MpcTarget {
  double y_m = 0.0;          ///< lateral position to track
  double heading_rad = 0.0;  ///< heading to track
  double speed_mps = 0.0;    ///< speed to track
};

struct TimedTarget {
  double t_s = 0.0;
  MpcTarget target;
};

class MpcReference {
 public:
  virtual ~MpcReference() = default;
  /// The target at absolute time t_s (the MPC samples it at t0 + k dt).
  virtual MpcTarget Sample(double t_s) const = 0;
};

/// Keep the centre of one lane at a desired speed: y = lane centre, heading 0.
class ConstantLaneReference : public MpcReference {
 public:
  ConstantLaneReference(double lane_center_y_m, double speed_mps);
  MpcTarget Sample(double) const override { return target_; }

 private:
  MpcTarget target_;
};

/// Time-stamped targets, linearly interpolated, held constant outside their time span: the
/// adapter for any planner that produces a sampled path (y(t), psi(t), v(t)).
class TabulatedReference : public MpcReference {
 public:
  /// Throws std::invalid_argument when empty or when times do not increase.
  explicit TabulatedReference(std::vector<TimedTarget> samples);
  MpcTarget Sample(double t_s) const override;

 private:
  std::vector<TimedTarget> samples_;
};

/// The lane-change planner's time-parametrised cubic path (planning/lane_change_path.hpp, the
/// paper's eq. 2) as what the MPC tracks: the path's lateral offset and heading, and a speed
/// target. After the path's end it holds y_f with heading 0.
class CubicLaneChangeReference : public MpcReference {
 public:
  CubicLaneChangeReference(const LaneChangeReference& path, double speed_mps);
  /// A change starting now: from (0, y0) at t0 with heading theta over `length_m` to y_final,
  /// driven at constant speed.
  CubicLaneChangeReference(double t0_s, double y0_m, double y_final_m, double length_m, double speed_mps,
                           double initial_heading_rad = 0.0);
  MpcTarget Sample(double t_s) const override;
  const LaneChangeReference& path() const { return path_; }

 private:
  LaneChangeReference path_;
  double speed_mps_;
};

/// Any lane change the decision layer drives (planning/lane_change_path.hpp: the cubic
/// planner's or the learned planner's LaneChangeManoeuvre) as what the MPC tracks: its lateral
/// offset and heading, and a speed target (the decision layer's, not the plan's longitudinal
/// profile, as for the cubic). Refers to the manoeuvre, which must outlive it.
class ManoeuvreReference : public MpcReference {
 public:
  ManoeuvreReference(const LaneChangeManoeuvre& manoeuvre, double speed_mps);
  MpcTarget Sample(double t_s) const override;

 private:
  const LaneChangeManoeuvre& manoeuvre_;
  double speed_mps_;
};

}  // namespace safelane
