#pragma once
// The rule-based check and correction of a learned lane-change plan (docs/lane-change-planner.md,
// "The rule-based correction"): the plan of the LSTM planner (planning/lstm_lane_change_planner.hpp)
// is checked with the same safe distances as the cubic planner (a SafeDistanceModel: Gipps with
// body lengths by default) against the predicted traffic; where it violates them it is delayed,
// and where no delay within the window makes it safe the change falls back to the NLopt-tuned
// cubic planner (planning/lane_change_planner.hpp), which may still reject the gap. Each
// correction is recorded.
//
// The check: the plan in the road frame from the request's state, x(t) = x_0 + v_0 (t - t_0) +
// r(tau), y(t) = y_0 + (y_target - y_0) f(tau), tau = t - t_0 - t_d (the ego keeps its lane and
// speed before tau = 0), sampled every check_step_s up to the plan's end; at each sample, every
// predicted vehicle whose body overlaps the ego's laterally (|dy| < (w_e + w_o)/2, as the
// decision layer's abort check) must be at least safe_distance_fraction times the model's
// centre-to-centre safe distance away along x, in its order (ahead: the ego follows at v_0;
// behind: it follows the ego), and, whatever the lateral overlap, with the cubic planner's roles
// fixed at the request: the source lane's nearest leader as the ego's leader over the whole plan
// (passing it is a violation), the target lane's vehicles from the start of the change. The
// margin is the smallest centre distance minus that distance.
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "safelane/core/highway.hpp"
#include "safelane/core/trajectory.hpp"
#include "safelane/planning/lane_change_planner.hpp"
#include "safelane/planning/lstm_lane_change_planner.hpp"

namespace safelane {

/// A learned plan in the road frame, as the decision layer and the MPC drive it (the mapping of
/// the header's check): from the request's state (t_0, x_0, y_0, v_0), x(t) = x_0 + v_0 (t - t_0)
/// + r(tau), y(t) = y_0 + (y_target - y_0) f(tau), tau = t - t_0 - t_d, straight at v_0 before
/// tau = 0 and in the target lane's centre after the plan's end. Heading, speed, curvature and
/// the lateral acceleration and jerk from the plan's exact derivatives (the monotone cubic's).
class LearnedLaneChangeReference : public LaneChangeManoeuvre {
 public:
  /// Throws InvalidParameter for an empty plan, a non-positive duration or a non-finite state.
  LearnedLaneChangeReference(const LearnedLaneChangePlan& plan, const TrajectoryPoint& start, double target_y_m,
                             double start_delay_s = 0.0);
  ReferencePoint Sample(double t_s) const override;
  double lane_change_end_time_s() const override { return start_.t_s + start_delay_s_ + plan_.duration_s; }
  const LearnedLaneChangePlan& plan() const { return plan_; }

 private:
  LearnedLaneChangePlan plan_;
  TrajectoryPoint start_;
  double target_y_m_, start_delay_s_;
};

struct LearnedPlanCorrectionOptions {
  double check_step_s = 0.1;             ///< spacing of the check along the plan
  double safe_distance_fraction = 1.0;   ///< of the model's safe distance (the planner's own check: 1)
  double delay_step_s = 0.5;             ///< delays tried: delay_step_s, 2 delay_step_s, ...
  double max_start_delay_s = 4.0;        ///< ... up to this (the cubic planner's default window)
  bool fallback_to_cubic = true;         ///< false: a plan no delay makes safe is rejected
  void Validate(const std::string& prefix = "correction") const;
};

struct LearnedPlanMargin {
  double margin_m = std::numeric_limits<double>::infinity();  ///< +inf: no vehicle overlaps the plan
  int critical_obstacle_id = -1;
  double critical_time_s = std::numeric_limits<double>::quiet_NaN();
};

/// The check of the header for a start delay `start_delay_s`. Throws InvalidParameter for an
/// unknown target lane or an empty plan.
LearnedPlanMargin CheckLearnedPlan(const LearnedLaneChangePlan& plan, const LaneChangeRequest& request, const Highway& road,
                                   const std::vector<VehicleTrack>& predicted, const SafeDistanceModel& model,
                                   double start_delay_s, const LearnedPlanCorrectionOptions& options = {});

enum class LearnedPlanOutcome {
  kLearned,         ///< the learned plan is safe as it is
  kLearnedDelayed,  ///< safe after a start delay
  kCubicFallback,   ///< no delay made it safe: the cubic planner's plan replaces it
  kRejected,        ///< neither is safe: no change now
};
const char* ToString(LearnedPlanOutcome o);

/// The record of one check and its correction.
struct LearnedPlanCorrection {
  LearnedPlanOutcome outcome = LearnedPlanOutcome::kRejected;
  double start_delay_s = 0.0;        ///< of the learned plan used (kLearned, kLearnedDelayed)
  LearnedPlanMargin undelayed;       ///< the learned plan's check as planned (delay 0)
  LearnedPlanMargin used;            ///< the check of the learned plan used (kLearned, kLearnedDelayed)
  int delays_tried = 0;
  std::optional<LaneChangePlan> cubic;  ///< the fallback's plan (kCubicFallback, kRejected with fallback on)
};

/// Checks the learned plan and corrects it (header). `cubic` is the fallback planner (its safe
/// distance model is the check's).
LearnedPlanCorrection CorrectLearnedPlan(const LearnedLaneChangePlan& plan, const LaneChangeRequest& request,
                                         const std::vector<VehicleTrack>& predicted, const LaneChangePlanner& cubic,
                                         const LearnedPlanCorrectionOptions& options = {});

}  // namespace safelane
