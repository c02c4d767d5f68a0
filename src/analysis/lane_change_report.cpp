#include "analysis/lane_change_report.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "safelane/core/error.hpp"
#include "safelane/core/statistics.hpp"

namespace safelane {

namespace {

nlohmann::json Num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json Comfort(const ComfortFigures& c) {
  return {{"duration_s", c.duration_s},
          {"distance_m", c.distance_m},
          {"peak_lat_acc_mps2", c.peak_lat_acc_mps2},
          {"rms_lat_acc_mps2", c.rms_lat_acc_mps2},
          {"peak_lat_jerk_mps3", c.peak_lat_jerk_mps3},
          {"rms_lat_jerk_mps3", c.rms_lat_jerk_mps3}};
}

nlohmann::json Path(const std::vector<ComparisonSample>& p) {
  nlohmann::json t = nlohmann::json::array(), x = nlohmann::json::array(), y = nlohmann::json::array();
  for (const ComparisonSample& s : p) {
    t.push_back(s.t_s);
    x.push_back(s.x_m);
    y.push_back(s.y_m);
  }
  return {{"t_s", t}, {"x_m", x}, {"y_m", y}};
}

double Get(const nlohmann::json& j, const char* object, const char* field, std::size_t record) {
  const std::string where = "records[" + std::to_string(record) + "]." + object + "." + field;
  if (!j.contains(object) || !j[object].is_object() || !j[object].contains(field))
    throw InvalidParameter(where, "missing");
  const nlohmann::json& v = j[object][field];
  if (v.is_null()) return std::numeric_limits<double>::quiet_NaN();
  if (!v.is_number()) throw InvalidParameter(where, "not a number");
  return v.get<double>();
}

// Non-finite figures are left out of the statistics; with none left, median and p95 are null.
nlohmann::json Stat(const std::vector<double>& v) {
  const auto q = [&](double p) { return Num(Quantile(v, p, NonFinite::kDrop, std::numeric_limits<double>::quiet_NaN())); };
  return {{"median", q(0.5)}, {"p95", q(0.95)}};
}

}  // namespace

nlohmann::json LaneChangeRecordJson(const HumanLaneChange& h, const PlannedComparison& c, bool with_paths) {
  nlohmann::json human = Comfort(c.human);
  human["from_lane"] = h.from_lane;
  human["to_lane"] = h.to_lane;
  human["direction"] = h.direction > 0 ? "left" : "right";
  human["start_time_s"] = h.start_time_s;
  human["end_time_s"] = h.end_time_s;
  human["lateral_displacement_m"] = h.lateral_displacement_m;
  human["start_speed_mps"] = h.start_speed_mps;
  human["start_heading_rad"] = h.start_heading_rad;
  human["mean_accel_mps2"] = h.mean_accel_mps2;
  human["start_bounded"] = h.start_bounded;
  human["end_bounded"] = h.end_bounded;
  human["leader_gap_m"] = Num(h.leader_gap_m);
  human["leader_speed_mps"] = Num(h.leader_speed_mps);
  nlohmann::json j = {{"vehicle_id", h.vehicle_id},
                      {"human", human},
                      {"planner_status", c.status},
                      {"planner_message", c.message},
                      {"leader_constrained", c.leader_constrained},
                      {"gap_rejected_with_leader", c.gap_rejected_with_leader},
                      {"planned", c.planned ? Comfort(c.plan) : nlohmann::json(nullptr)},
                      {"tracking", nullptr},
                      {"tracked", nullptr}};
  if (c.tracked) {
    const TrackingError& t = c.tracking;
    j["tracking"] = {{"lateral_rms_m", t.lateral_rms_m},     {"lateral_max_m", t.lateral_max_m},
                     {"heading_rms_rad", t.heading_rms_rad}, {"heading_max_rad", t.heading_max_rad},
                     {"steps", t.steps},                     {"mpc_not_solved", t.mpc_not_solved},
                     {"mpc_fallbacks", t.mpc_fallbacks},     {"peak_lat_acc_mps2", t.peak_lat_acc_mps2},
                     {"mean_solve_ms", t.mean_solve_ms},     {"first_failure", t.first_failure},
                     {"reached_target", t.reached_target},   {"final_lateral_error_m", t.final_lateral_error_m},
                     {"lateral_time_rms_m", t.lateral_time_rms_m}};
    j["tracked"] = Comfort(c.tracked_comfort);
  }
  if (with_paths)
    j["paths"] = {{"human", Path(c.human_path)}, {"planned", Path(c.planned_path)}, {"simulated", Path(c.simulated_path)}};
  return j;
}

nlohmann::json SummariseLaneChanges(const std::vector<nlohmann::json>& records) {
  const char* fields[] = {"duration_s", "peak_lat_acc_mps2", "rms_lat_acc_mps2", "peak_lat_jerk_mps3"};
  std::vector<double> hv[4], pv[4], tv[4], rms, mx, hrms, hmax;
  int tracked_comfortable = 0, reached = 0;
  std::vector<double> rms_reached, max_reached;
  int planned = 0, tracked = 0, comfortable = 0, lower_acc = 0, lower_jerk = 0, faster = 0, rejected = 0,
      with_leader = 0, not_solved = 0, steps = 0;
  for (std::size_t i = 0; i < records.size(); ++i) {
    const nlohmann::json& r = records[i];
    if (!r.contains("planned")) throw InvalidParameter("records[" + std::to_string(i) + "].planned", "missing");
    if (r.value("gap_rejected_with_leader", false)) ++rejected;
    if (r.value("leader_constrained", false)) ++with_leader;
    if (r["planned"].is_null()) continue;
    ++planned;
    double h[4], p[4];
    for (int k = 0; k < 4; ++k) {
      h[k] = Get(r, "human", fields[k], i);
      p[k] = Get(r, "planned", fields[k], i);
      hv[k].push_back(h[k]);
      pv[k].push_back(p[k]);
    }
    if (p[1] < h[1]) ++lower_acc;
    if (p[3] < h[3]) ++lower_jerk;
    if (p[1] < h[1] && p[3] < h[3]) ++comfortable;
    if (p[0] < h[0]) ++faster;
    if (r.contains("tracking") && !r["tracking"].is_null()) {
      ++tracked;
      rms.push_back(Get(r, "tracking", "lateral_rms_m", i));
      mx.push_back(Get(r, "tracking", "lateral_max_m", i));
      hrms.push_back(Get(r, "tracking", "heading_rms_rad", i));
      hmax.push_back(Get(r, "tracking", "heading_max_rad", i));
      not_solved += static_cast<int>(Get(r, "tracking", "mpc_not_solved", i));
      if (r["tracking"].value("reached_target", false)) {
        ++reached;
        rms_reached.push_back(rms.back());
        max_reached.push_back(mx.back());
      }
      if (r.contains("tracked") && r["tracked"].is_object()) {
        double t[4];
        for (int k = 0; k < 4; ++k) tv[k].push_back(t[k] = Get(r, "tracked", fields[k], i));
        if (t[1] < h[1] && t[3] < h[3]) ++tracked_comfortable;
      }
      steps += static_cast<int>(Get(r, "tracking", "steps", i));
    }
  }
  nlohmann::json human = nlohmann::json::object(), plan = nlohmann::json::object(), trk = nlohmann::json::object();
  for (int k = 0; k < 4; ++k) {
    human[fields[k]] = Stat(hv[k]);
    plan[fields[k]] = Stat(pv[k]);
    trk[fields[k]] = Stat(tv[k]);
  }
  const double n = planned;
  auto frac = [&](int c) { return planned > 0 ? nlohmann::json(c / n) : nlohmann::json(nullptr); };
  const double tracked_below = static_cast<double>(std::count_if(rms.begin(), rms.end(), [](double v) { return v < 0.2; }));
  return {{"lane_changes", static_cast<int>(records.size())},
          {"planned_count", planned},
          {"tracked_count", tracked},
          {"with_leader_count", with_leader},
          {"gap_rejected_with_leader_count", rejected},
          {"human", human},
          {"planned", plan},
          {"tracked", trk},
          {"tracked_more_comfortable_fraction",
           tv[0].empty() ? nlohmann::json(nullptr) : nlohmann::json(tracked_comfortable / static_cast<double>(tv[0].size()))},
          {"tracking_error_m", {{"rms", Stat(rms)}, {"max", Stat(mx)}}},
          {"tracking_error_heading_rad", {{"rms", Stat(hrms)}, {"max", Stat(hmax)}}},
          {"tracking_reached_target_count", reached},
          {"tracking_error_m_reached_target", {{"rms", Stat(rms_reached)}, {"max", Stat(max_reached)}}},
          {"tracking_rms_below_0_2_m_fraction", tracked > 0 ? nlohmann::json(tracked_below / tracked) : nlohmann::json(nullptr)},
          {"mpc_not_solved_steps", not_solved},
          {"mpc_steps", steps},
          {"planned_more_comfortable_fraction", frac(comfortable)},
          {"planned_lower_peak_lat_acc_fraction", frac(lower_acc)},
          {"planned_lower_peak_lat_jerk_fraction", frac(lower_jerk)},
          {"planned_faster_fraction", frac(faster)}};
}

}  // namespace safelane
