// The result file's shape and its statistics.
#include <catch2/catch.hpp>
#include <cmath>

#include "analysis/lane_change_report.hpp"
#include "safelane/core/error.hpp"

using namespace safelane;

namespace {
PlannedComparison Comparison(double human_peak, double plan_peak, double human_T, double plan_T, bool tracked) {
  PlannedComparison c;
  c.planned = true;
  c.status = "optimal";
  c.human.duration_s = human_T;
  c.human.peak_lat_acc_mps2 = human_peak;
  c.human.peak_lat_jerk_mps3 = 2.0;
  c.plan.duration_s = plan_T;
  c.plan.peak_lat_acc_mps2 = plan_peak;
  c.plan.peak_lat_jerk_mps3 = 1.0;
  c.tracked = tracked;
  c.tracking.lateral_rms_m = 0.1;
  c.tracking.lateral_max_m = 0.3;
  return c;
}
}  // namespace

TEST_CASE("the summary has the issue's shape and counts the fractions over planned changes", "[unit][analysis]") {
  HumanLaneChange h;
  h.direction = 1;
  std::vector<nlohmann::json> recs = {LaneChangeRecordJson(h, Comparison(1.0, 0.5, 4.0, 5.0, true), false),
                                      LaneChangeRecordJson(h, Comparison(1.0, 1.5, 6.0, 5.0, true), true)};
  PlannedComparison none;
  none.status = "invalid_request";
  recs.push_back(LaneChangeRecordJson(h, none, false));
  const nlohmann::json s = SummariseLaneChanges(recs);
  CHECK(s["lane_changes"] == 3);
  CHECK(s["planned_count"] == 2);
  for (const char* who : {"human", "planned"})
    for (const char* f : {"duration_s", "peak_lat_acc_mps2", "rms_lat_acc_mps2", "peak_lat_jerk_mps3"}) {
      INFO(who << "." << f);
      REQUIRE(s[who].contains(f));
      CHECK(s[who][f].contains("median"));
      CHECK(s[who][f].contains("p95"));
    }
  CHECK(s["tracking_error_m"]["rms"]["median"].get<double>() == Approx(0.1));
  CHECK(s["tracking_error_m"]["max"]["p95"].get<double>() == Approx(0.3));
  CHECK(s["planned_more_comfortable_fraction"].get<double>() == Approx(0.5));
  CHECK(s["planned_faster_fraction"].get<double>() == Approx(0.5));
  CHECK(s["planned"]["duration_s"]["median"].get<double>() == Approx(5.0));
  CHECK(s["human"]["duration_s"]["median"].get<double>() == Approx(5.0));
  CHECK(recs[1].contains("paths"));
  CHECK_FALSE(recs[0].contains("paths"));
  CHECK(recs[2]["planned"].is_null());
}

TEST_CASE("a record without a field is an error naming it", "[unit][analysis]") {
  HumanLaneChange h;
  nlohmann::json r = LaneChangeRecordJson(h, Comparison(1.0, 0.5, 4.0, 5.0, false), false);
  r["human"].erase("peak_lat_acc_mps2");
  try {
    SummariseLaneChanges({r});
    FAIL("no throw");
  } catch (const InvalidParameter& e) {
    CHECK(std::string(e.what()).find("records[0].human.peak_lat_acc_mps2") != std::string::npos);
  }
}
