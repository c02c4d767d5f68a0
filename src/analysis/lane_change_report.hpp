#pragma once
// The result file of `safelane analyze lane-changes` (docs/lane-change-analysis.md): one JSON
// record per lane change, and the summary the issue asks for:
//   {"lane_changes": n, "human": S, "planned": S, "tracking_error_m": {"rms": ST, "max": ST},
//    "planned_more_comfortable_fraction": x, "planned_faster_fraction": x, ...}
// S = {"duration_s", "peak_lat_acc_mps2", "rms_lat_acc_mps2", "peak_lat_jerk_mps3"} of ST,
// ST = {"median": x, "p95": x}. Human and planned statistics are over the changes that have a
// plan (so both sides describe the same changes); fractions likewise.
#include <nlohmann/json.hpp>
#include <vector>

#include "safelane/analysis/planner_vs_drivers.hpp"
#include "safelane/analysis/lane_change_detection.hpp"

namespace safelane {

/// One change as JSON: "vehicle_id", "human" {...}, "planned" {...} or null, "tracking" {...}
/// or null, flags; with `with_paths` the sampled paths for the overlay figures.
nlohmann::json LaneChangeRecordJson(const HumanLaneChange& h, const PlannedComparison& c, bool with_paths);

/// The summary over records made by LaneChangeRecordJson (throws InvalidParameter naming the
/// field when a record lacks one).
nlohmann::json SummariseLaneChanges(const std::vector<nlohmann::json>& records);

}  // namespace safelane
