#include "safelane/planning/lane_change_decision.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "safelane/core/error.hpp"
#include "safelane/prediction/model.hpp"

namespace safelane {

const char* ToString(LaneChangePlannerKind k) { return k == LaneChangePlannerKind::kLstm ? "lstm" : "cubic"; }

void LaneChangeDecisionOptions::Validate(const std::string& prefix) const {
  detail::RequirePositive(replan_period_s, prefix + ".replan_period_s");
  detail::RequireInRange(abort_safe_distance_fraction, 0.0, 1.0, prefix + ".abort_safe_distance_fraction");
  detail::RequirePositive(abort_check_step_s, prefix + ".abort_check_step_s");
  detail::RequireInRange(lane_overhang_m, 0.0, 2.0, prefix + ".lane_overhang_m");
  detail::RequirePositive(follow_gap_closing_time_s, prefix + ".follow_gap_closing_time_s");
  detail::RequireInRange(follow_time_margin_s, 0.0, 5.0, prefix + ".follow_time_margin_s");
  if (lane_change_planner == LaneChangePlannerKind::kLstm && lc_planner_model.empty())
    throw InvalidParameter(prefix + ".lc_planner_model", "must name a model file when lane_change_planner is lstm");
}

double FollowingSpeed(double t_s, const VehicleState& ego, const VehicleGeometry& ego_geometry, double desired_speed_mps,
                      const std::vector<VehicleTrack>& predicted, const Highway& road, int lane_lo, int lane_hi,
                      const SafeDistanceModel& model, double closing_time_s, double time_margin_s) {
  const double v = ego.speed_mps();
  double v_ref = desired_speed_mps;
  for (const VehicleTrack& o : predicted) {
    const TrajectoryPoint p = o.trajectory.Sample(t_s);
    const int lane = road.LaneAt(p.y_m);
    if (p.x_m <= ego.x_m || lane < lane_lo || lane > lane_hi) continue;
    const double surplus_m = (p.x_m - ego.x_m) - model.Distance(v, p.speed_mps, ego_geometry.length_m, o.geometry.length_m) -
                             time_margin_s * v;
    v_ref = std::min(v_ref, p.speed_mps + surplus_m / closing_time_s);
  }
  return std::max(v_ref, 0.0);
}

LaneChangeDecision::LaneChangeDecision(const LaneChangeDecisionOptions& options, const LaneChangePlannerParameters& planner,
                                       const Highway& road, double max_lateral_accel_mps2)
    : options_(options), planner_(planner, DefaultSafeDistanceModel(), road), road_(road),
      max_lateral_accel_mps2_(max_lateral_accel_mps2) {
  options_.Validate();
  if (options_.lane_change_planner == LaneChangePlannerKind::kLstm) {
    try {
      learned_file_ = FindModelFile(options_.lc_planner_model);
    } catch (const InputError& e) {
      // The lookup's message names the model and the folders searched; the key is the user's.
      throw InvalidParameter("lc_planner_model", e.what());
    }
    learned_ = std::make_shared<const LstmLaneChangePlannerModel>(LoadLstmLaneChangePlanner(learned_file_));
  }
}

void LaneChangeDecision::Reset() {
  manoeuvre_.reset();
  past_.clear();
  committed_ = false;
  plan_shortfall_m_ = 0.0;
  lane_ = 0;
  next_plan_s_ = 0.0;
  changes_started_ = 0;
  aborts_ = 0;
}

void LaneChangeDecision::Abort(double t_s, const char* rule, DecisionRecord& r) {
  manoeuvre_.reset();
  committed_ = false;
  ++aborts_;
  r.decision = "aborted";
  r.rule = rule;
  next_plan_s_ = t_s + 4.0 * options_.replan_period_s;  // let the situation settle before retrying
}

// A change being driven: committed past the marking, completed in the target lane, or given up.
void LaneChangeDecision::DriveChange(const DecisionInput& in, const std::vector<VehicleTrack>& predicted, DecisionRecord& r) {
  const int occupied = road_.NearestLane(in.ego.y_m);
  if (options_.commit_after_crossing && !committed_ &&
      (road_.LaneAt(in.ego.y_m) == target_lane_ || road_.LaneAt(LateralStopY(in.ego)) == target_lane_)) {
    // The point of no return (LaneChangeDecisionOptions::commit_after_crossing): the centre is
    // across the marking, or will be before the car can stop its lateral motion.
    committed_ = true;
    r.rule = "committed";
  }
  if (!committed_ && plan_shortfall_m_ > 0.5 * road_.lane_width_m()) {
    // The MPC turned back: its last plan ends more than half a lane short of the path, toward
    // the source lane (its keep-out constraints, with the full Gipps distance, would not let
    // it in). Completing the change now would hand it a target lane it is leaving.
    Abort(in.time_s, "abort-mpc-turned-back", r);
  } else if (in.time_s >= manoeuvre_->lane_change_end_time_s() && occupied == target_lane_ &&
             (!options_.confine_to_lanes || InLaneCorridor(in, target_lane_))) {
    // The path has ended and the ego is in the target lane: keep that lane from now on.
    lane_ = target_lane_;
    manoeuvre_.reset();
    committed_ = false;
    r.decision = "keep-lane";
    r.rule = "completed";
  } else if (!committed_ &&
             (occupied == source_lane_ || (options_.confine_to_lanes && !InLaneCorridor(in, target_lane_))) &&
             RemainingMargin(in, predicted) < 0.0) {
    // Not yet across and the gap is closing on the new predictions: give the change up.
    Abort(in.time_s, "abort-gap-closing", r);
  } else {
    r.decision = "changing";
  }
}

// Keeping a lane: ask the planner for a change toward the wanted lane (one lane at a time, every
// replan period) and accept a plan that starts now.
void LaneChangeDecision::KeepOrStartChange(const DecisionInput& in, const std::vector<VehicleTrack>& predicted,
                                           DecisionRecord& r) {
  const int wanted = in.target_lane;
  if (wanted == lane_ || in.time_s < next_plan_s_) {
    r.decision = wanted != lane_ ? "waiting-for-gap" : "keep-lane";
    return;
  }
  next_plan_s_ = in.time_s + options_.replan_period_s;
  const int next_lane = lane_ + (wanted > lane_ ? 1 : -1);
  LaneChangeRequest request;
  request.ego = {in.time_s, in.ego.x_m, in.ego.y_m, in.ego.heading_rad, in.ego.speed_mps(), in.last_accel_mps2};
  request.ego_geometry = in.ego_geometry;
  request.source_lane = lane_;
  request.target_lane = next_lane;
  const auto t_start = std::chrono::steady_clock::now();
  std::shared_ptr<const LaneChangeManoeuvre> start;
  if (learned_) {
    start = PlanLearned(in, request, predicted, r);
  } else {
    start = StartingNow(planner_.Plan(request, predicted), in.period_s);
  }
  r.planner_ms += 1e3 * std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  if (start) {
    manoeuvre_ = std::move(start);
    plan_shortfall_m_ = 0.0;
    source_lane_ = lane_;
    target_lane_ = next_lane;
    committed_ = false;
    ++changes_started_;
    r.decision = "changing";
    r.rule = "started";
  } else {
    r.decision = "waiting-for-gap";
  }
}

// The cubic planner's plan as the manoeuvre to start now: accepted and starting within half a
// control period (a later start is asked again at the next replanning); null otherwise.
std::shared_ptr<const LaneChangeManoeuvre> LaneChangeDecision::StartingNow(const LaneChangePlan& plan, double period_s) {
  if (!plan.accepted() || !plan.reference || plan.start_delay_s > 0.5 * period_s) return nullptr;
  return std::make_shared<const LaneChangeReference>(*plan.reference);
}

// The learned plan of a change that would start now, checked and corrected against the forecasts
// (CorrectLearnedPlan, the cubic planner as its fallback); a change starts only with a plan that
// starts now, as the cubic planner's (a delayed one is asked again at the next replanning).
std::shared_ptr<const LaneChangeManoeuvre> LaneChangeDecision::PlanLearned(const DecisionInput& in,
                                                                         const LaneChangeRequest& request,
                                                                         const std::vector<VehicleTrack>& predicted,
                                                                         DecisionRecord& r) {
  const double target_y = road_.LaneCenterY(request.target_lane);
  const LaneChangeExample situation = Situation(in.time_s, target_y);
  LearnedLaneChangePlan plan = PlanWithLstm(*learned_, situation);
  // The plan ends in the target lane's centre: the network's last lateral point is near, not
  // exactly at, 1, and the MPC would otherwise be left a few centimetres off the centre that
  // the kept lane's reference then asks for.
  if (const double end = plan.lateral_fraction.back(); end > 0.5)
    for (double& f : plan.lateral_fraction) f /= end;
  const LearnedPlanCorrection c = CorrectLearnedPlan(plan, request, predicted, planner_);
  r.plan_outcome = ToString(c.outcome);
  switch (c.outcome) {
    case LearnedPlanOutcome::kLearned:
      return std::make_shared<const LearnedLaneChangeReference>(plan, request.ego, target_y);
    case LearnedPlanOutcome::kCubicFallback:
      return c.cubic ? StartingNow(*c.cubic, in.period_s) : nullptr;
    case LearnedPlanOutcome::kLearnedDelayed:
    case LearnedPlanOutcome::kRejected:
      return nullptr;
  }
  return nullptr;
}

// The ego's speed, acceleration, lateral position and speed, its own-lane leader and the leaders
// and followers of the lanes beside it at this step (the features of LaneChangeExample; the
// target lane's are chosen from the sides once a change's direction is known).
void LaneChangeDecision::RecordPast(const DecisionInput& in, const std::vector<VehicleTrack>& predicted) {
  PastSample p;
  p.t_s = in.time_s;
  const double c = std::cos(in.ego.heading_rad), s = std::sin(in.ego.heading_rad);
  p.speed_mps = in.ego.vx_mps * c - in.ego.vy_mps * s;  // road-frame dx/dt, as the data's smoothed speed
  p.vy_mps = in.ego.vx_mps * s + in.ego.vy_mps * c;
  p.accel_mps2 = in.last_accel_mps2;
  p.y_m = in.ego.y_m;
  const int lane = road_.LaneAt(in.ego.y_m);
  const int side_lane[2] = {road_.LaneAt(in.ego.y_m + road_.lane_width_m()), road_.LaneAt(in.ego.y_m - road_.lane_width_m())};
  const auto nearer = [](PastNeighbour& n, double gap_m, double relative_speed_mps) {
    if (n.present && gap_m >= n.gap_m) return;
    n = {true, gap_m, relative_speed_mps};
  };
  for (const VehicleTrack& o : predicted) {
    const TrajectoryPoint q = o.trajectory.Sample(in.time_s);
    // Front to front, as NGSIM's positions and space headway the planner was trained on.
    const double dx = q.x_m - in.ego.x_m + 0.5 * (o.geometry.length_m - in.ego_geometry.length_m);
    const double dv = q.speed_mps - p.speed_mps;
    const int at = road_.LaneAt(q.y_m);
    if (at == lane && q.x_m > in.ego.x_m) nearer(p.leader, dx, dv);
    for (int k = 0; k < 2; ++k) {
      if (side_lane[k] == 0 || at != side_lane[k] || side_lane[k] == lane) continue;
      if (dx > 0.0)
        nearer(p.side_leader[k], dx, dv);
      else
        nearer(p.side_follower[k], -dx, dv);
    }
  }
  past_.push_back(p);
  const LstmPlannerArchitecture& a = learned_->architecture;
  const double keep_s = (a.window_steps - 1) * LaneChangeExample{}.window_period_s + in.period_s;
  while (past_.size() > 1 && past_.front().t_s < in.time_s - keep_s - 1e-9) past_.pop_front();
}

// The window of 0.2 s steps ending now; before the first step the ego is taken to have driven as
// at it (as the observer backfills the histories at the start).
LaneChangeExample LaneChangeDecision::Situation(double now_s, double target_y_m) const {
  LaneChangeExample e;
  const int steps = learned_->architecture.window_steps;
  const PastSample& present = past_.back();
  const double dir = target_y_m >= present.y_m ? 1.0 : -1.0;
  e.lane_width_m = std::abs(target_y_m - present.y_m);
  e.start_speed_mps = present.speed_mps;
  e.window.resize(static_cast<std::size_t>(steps * kLaneChangeFeatureCount));
  for (int k = 0; k < steps; ++k) {
    const double t = now_s - (steps - 1 - k) * e.window_period_s;
    // The recorded step nearest to t (control steps are 0.1 s apart, the window's 0.2 s).
    const PastSample* q = &past_.front();
    for (const PastSample& p : past_)
      if (std::abs(p.t_s - t) < std::abs(q->t_s - t)) q = &p;
    double* f = &e.window[static_cast<std::size_t>(k * kLaneChangeFeatureCount)];
    f[kLcSpeed] = q->speed_mps;
    f[kLcAccel] = q->accel_mps2;
    f[kLcTargetOffset] = dir * (q->y_m - target_y_m);
    f[kLcLateralSpeed] = dir * q->vy_mps;
    SetLaneChangeNeighbourFeatures(f, kLcLeaderPresent, q->leader.present, q->leader.gap_m, q->leader.relative_speed_mps);
    f[kLcLaneWidth] = e.lane_width_m;
    const int side = dir > 0.0 ? 0 : 1;
    const PastNeighbour& tl = q->side_leader[side];
    const PastNeighbour& tf = q->side_follower[side];
    SetLaneChangeNeighbourFeatures(f, kLcTargetLeaderPresent, tl.present, tl.gap_m, tl.relative_speed_mps);
    SetLaneChangeNeighbourFeatures(f, kLcTargetFollowerPresent, tf.present, tf.gap_m, tf.relative_speed_mps);
  }
  return e;
}

DecisionRecord LaneChangeDecision::Decide(const DecisionInput& in, const std::vector<VehicleTrack>& predicted) {
  DecisionRecord r;
  if (learned_) RecordPast(in, predicted);
  if (lane_ == 0) lane_ = road_.NearestLane(in.ego.y_m);
  if (manoeuvre_) DriveChange(in, predicted, r);
  const int occupied = road_.NearestLane(in.ego.y_m);
  if (!manoeuvre_ && r.decision.empty() && occupied != lane_ && !options_.confine_to_lanes) {
    // Not changing lanes, yet the ego is nearer another lane's centre (the MPC moved it there to
    // keep clear of a vehicle): that is the lane it is in now; a lane change out of it is
    // planned like any other rather than forced back along the old reference. (Confined to its
    // lanes the MPC cannot do that: a car across a marking is returning from an aborted change.)
    lane_ = occupied;
  }
  if (!manoeuvre_ && r.decision.empty()) KeepOrStartChange(in, predicted, r);
  r.reference_lane = manoeuvre_ ? target_lane_ : lane_;
  return r;
}

double LaneChangeDecision::RemainingMargin(const DecisionInput& in, const std::vector<VehicleTrack>& predicted) const {
  const SafeDistanceModel& model = planner_.safe_distance_model();
  const VehicleGeometry& ego = in.ego_geometry;
  const double speed = in.ego.speed_mps();
  double worst = std::numeric_limits<double>::infinity();
  // From now to the end of the path (at least now: the path may have ended before the ego arrived).
  const double end = std::max(in.time_s, manoeuvre_->lane_change_end_time_s());
  for (double t = in.time_s; t <= end; t += options_.abort_check_step_s) {
    const ReferencePoint ref = manoeuvre_->Sample(t);
    for (const VehicleTrack& o : predicted) {
      const TrajectoryPoint p = o.trajectory.Sample(t);
      if (std::abs(p.y_m - ref.y_m) >= 0.5 * (ego.width_m + o.geometry.width_m)) continue;
      const double dx = p.x_m - ref.x_m;
      const double d_safe = dx >= 0 ? model.Distance(speed, p.speed_mps, ego.length_m, o.geometry.length_m)
                                    : model.Distance(p.speed_mps, speed, o.geometry.length_m, ego.length_m);
      worst = std::min(worst, std::abs(dx) - options_.abort_safe_distance_fraction * d_safe);
    }
  }
  return worst;
}

// Confinement (options_.confine_to_lanes). The car's allowed outer edge is the lane marking plus
// the overhang; its centre then stays `reach` inside the lane's edges.
double LaneChangeDecision::LaneReach(double ego_width_m) const { return 0.5 * ego_width_m - options_.lane_overhang_m; }

bool LaneChangeDecision::InLaneCorridor(const DecisionInput& in, int lane) const {
  const double half_free = std::max(0.5 * road_.lane_width_m() - LaneReach(in.ego_geometry.width_m), 0.0);
  // A change completes only once the car is inside the bounds it will then keep and can stop
  // its lateral motion there: otherwise the first solves of the new lane start outside them, or
  // moving out faster than they allow, and are infeasible (both happened). Room to stop:
  // y'^2 / (2 a_y,max) plus 0.2 s at y' for the steering to turn (0.4 rad/s rate limit).
  const double offset = in.ego.y_m - road_.LaneCenterY(lane);
  const double stop_m = LateralStopY(in.ego) - in.ego.y_m;  // signed
  const double toward_edge = stop_m * offset >= 0.0 ? std::abs(stop_m) : 0.0;  // moving away from the centre
  return std::abs(offset) + toward_edge <= half_free;
}

std::pair<int, int> LaneChangeDecision::Lanes() const {
  // lane_ stays the source lane until a change completes; a committed change has left it.
  if (manoeuvre_ && committed_) return {target_lane_, target_lane_};
  const int target = manoeuvre_ ? target_lane_ : lane_;
  return {std::min(lane_, target), std::max(lane_, target)};
}

double LaneChangeDecision::LateralStopY(const VehicleState& e) const {
  const double y_rate = e.vx_mps * std::sin(e.heading_rad) + e.vy_mps * std::cos(e.heading_rad);
  const double a_lat = max_lateral_accel_mps2_;
  const double stop_m = (std::isfinite(a_lat) ? y_rate * y_rate / (2.0 * a_lat) : 0.0) + 0.2 * std::abs(y_rate);
  return e.y_m + std::copysign(stop_m, y_rate);
}

LateralBounds LaneChangeDecision::Bounds(const DecisionInput& in, double road_min_y_m, double road_max_y_m) const {
  if (!options_.confine_to_lanes) return {road_min_y_m, road_max_y_m};
  // The lanes the decision layer gives the car (the kept lane; source and target during a
  // change) and those its body is already in beyond the overhang and a tolerance for the
  // plant's deviation from the plan: a car across a marking (after an aborted change, or a
  // change the MPC held back from) may go either way, but a car in its lane cannot swerve into
  // the next one on the MPC's own initiative. "Already in" counts the body from where it is to
  // where it can stop its lateral motion: a change aborted while the car moves toward the
  // target lane at 1 m/s otherwise confined it to the source lane, whose bound it could no
  // longer keep (an infeasible solve and a fallback step: docs/closed-loop.md).
  const double ego_width_m = in.ego_geometry.width_m;
  const double y_stop = LateralStopY(in.ego);
  const double y_lo = std::min(in.ego.y_m, y_stop), y_hi = std::max(in.ego.y_m, y_stop);
  const double reach = LaneReach(ego_width_m);
  const double inset = options_.lane_overhang_m + kLaneDeviationTolerance_m;
  const auto lane_at = [&](double y) { return std::clamp(road_.LaneAt(y), 1, road_.lane_count()); };
  const int body_right = lane_at(std::min(y_lo, y_lo - 0.5 * ego_width_m + inset));
  const int body_left = lane_at(std::max(y_hi, y_hi + 0.5 * ego_width_m - inset));
  const auto [given_lo, given_hi] = Lanes();
  // A committed change may not go back: the part of the body still over the source lane does
  // not widen the corridor toward it; only the room the car needs to stop a lateral motion
  // toward the source lane is given (below), so the first solves stay feasible.
  const bool back_is_right = committed_ && source_lane_ < target_lane_;
  const bool back_is_left = committed_ && source_lane_ > target_lane_;
  const int a = back_is_right ? given_lo : std::min(given_lo, body_right);
  const int b = back_is_left ? given_hi : std::max(given_hi, body_left);
  const double half_lane = 0.5 * road_.lane_width_m();
  // A car beyond these (the plant strays from the plan) may stay where it is but not go farther
  // out: the problem widens its bounds to the present Y only. Widening by the car's outward
  // lateral speed instead lets it walk out of its lane step by step (it did).
  double lo = road_.LaneCenterY(a) - half_lane + reach;
  double hi = road_.LaneCenterY(b) + half_lane - reach;
  if (back_is_right) lo = std::min(lo, y_lo);
  if (back_is_left) hi = std::max(hi, y_hi);
  // A car wider than its lane (less the overhang) gets its lane centre: min < max must hold.
  const double mid = 0.5 * (lo + hi);
  return {std::max(road_min_y_m, std::min(lo, mid - 1e-3)), std::min(road_max_y_m, std::max(hi, mid + 1e-3))};
}

double LaneChangeDecision::ReferenceSpeed(const DecisionInput& in, const std::vector<VehicleTrack>& predicted) const {
  if (!options_.follow_leader) return in.desired_speed_mps;
  // Car following in the lanes the decision layer gives the MPC.
  const auto [lo, hi] = Lanes();
  return FollowingSpeed(in.time_s, in.ego, in.ego_geometry, in.desired_speed_mps, predicted, road_, lo, hi,
                        planner_.safe_distance_model(), options_.follow_gap_closing_time_s, options_.follow_time_margin_s);
}

std::vector<VehicleTrack> LaneChangeDecision::MpcObstacles(const DecisionInput& in, const std::vector<VehicleTrack>& predicted,
                                                           int& ignored) const {
  ignored = 0;
  // The lane the ego is in for good: the kept lane, or the target lane of a committed change.
  const int lane = manoeuvre_ ? (committed_ ? target_lane_ : 0) : lane_;
  if (!options_.ignore_followers_in_lane || lane == 0) return predicted;
  std::vector<VehicleTrack> out;
  out.reserve(predicted.size());
  for (const VehicleTrack& o : predicted) {
    const TrajectoryPoint p = o.trajectory.Sample(in.time_s);
    if (p.x_m < in.ego.x_m && road_.LaneAt(p.y_m) == lane)
      ++ignored;
    else
      out.push_back(o);
  }
  return out;
}

void LaneChangeDecision::NotePlanEnd(double t_s, double y_m) {
  if (!manoeuvre_ || !std::isfinite(y_m)) return;
  const double toward_target = target_lane_ > source_lane_ ? 1.0 : -1.0;
  plan_shortfall_m_ = toward_target * (manoeuvre_->Sample(t_s).y_m - y_m);
}

}  // namespace safelane
