// The gap sweep: monotone acceptance in the gap, RAI range, validation.
#include <catch2/catch.hpp>
#include <cmath>
#include <map>

#include "safelane/analysis/gap_sweep.hpp"
#include "safelane/core/error.hpp"

using namespace safelane;

namespace {
GapSweepOptions SmallSweep() {
  GapSweepOptions o;
  o.gaps_m = {0, 5, 10, 20, 30, 45, 60, 90};
  o.relative_speeds_mps = {-4, 0, 4};
  return o;
}
}  // namespace

namespace {
using Rows = std::map<std::pair<std::string, double>, std::vector<const GapSweepCell*>>;
Rows ByRow(const std::vector<GapSweepCell>& cells) {
  Rows rows;
  for (const GapSweepCell& c : cells) rows[{c.sweep, c.relative_speed_mps}].push_back(&c);
  return rows;
}
// The vehicle keeps its order relative to the ego whatever the ego does within the window:
// the current-lane leader (the ego may not pass it), a target-lane lead that is not slower, a
// lag that is not faster. Then a larger gap makes every distance larger at every instant.
bool OrderKept(const std::string& sweep, double dv) {
  return sweep == "leader" || (sweep == "lead" && dv >= 0.0) || (sweep == "lag" && dv <= 0.0);
}
}  // namespace

TEST_CASE("a larger gap is never rejected where a smaller one was accepted, all else equal", "[unit][analysis]") {
  const std::vector<GapSweepCell> cells = RunGapSweep(SmallSweep());
  REQUIRE(cells.size() == 3 * 3 * 8);
  std::map<std::string, int> accepted, rejected;
  for (const auto& [key, row] : ByRow(cells)) {
    if (!OrderKept(key.first, key.second)) continue;
    bool seen_accept = false;
    for (std::size_t i = 0; i < row.size(); ++i) {
      INFO(key.first << " dv " << key.second << " gap " << row[i]->gap_m);
      if (i > 0) CHECK(row[i]->gap_m > row[i - 1]->gap_m);
      if (seen_accept) CHECK(row[i]->accepted);
      seen_accept = seen_accept || row[i]->accepted;
      ++(row[i]->accepted ? accepted : rejected)[key.first];
    }
  }
  // The sweep is informative: each vehicle's gap decides somewhere in the range.
  for (const char* s : {"lead", "lag", "leader"}) {
    INFO(s);
    CHECK(accepted[s] > 0);
    CHECK(rejected[s] > 0);
  }
}

TEST_CASE("without a start delay acceptance is monotone in the gap for every relative speed", "[unit][analysis]") {
  GapSweepOptions o = SmallSweep();
  o.planner.max_start_delay_s = 0.0;
  const auto sweep = RunGapSweep(o);  // ByRow points into it: it must outlive the loop
  for (const auto& [key, row] : ByRow(sweep)) {
    bool seen_accept = false;
    for (const GapSweepCell* c : row) {
      INFO(key.first << " dv " << key.second << " gap " << c->gap_m);
      if (seen_accept) CHECK(c->accepted);
      seen_accept = seen_accept || c->accepted;
    }
  }
}

TEST_CASE("with a start delay, a slower lead at a smaller gap can be better: it falls behind", "[unit][analysis]") {
  // Not a planner bug but the geometry: lead 4 m/s slower, bumper to bumper 0 m. Waiting lets
  // it fall behind and become the lag vehicle; at 5 m it is still alongside when the window
  // ends. Documented in docs/lane-change-analysis.md.
  GapSweepScene s;
  s.lag.present = false;
  s.leader.present = false;
  s.lead = {true, 0.0, -4.0};
  const LaneChangePlanner planner;
  const GapSweepCell at0 = EvaluateGapScene(s, planner);
  s.lead.gap_m = 5.0;
  const GapSweepCell at5 = EvaluateGapScene(s, planner);
  CHECK(at0.accepted);
  CHECK(at0.start_delay_s > 1.0);
  CHECK_FALSE(at5.accepted);
}

TEST_CASE("gap-sweep cells: accepted ones have a plan and an RAI in [0, 1]", "[unit][analysis]") {
  for (const GapSweepCell& c : RunGapSweep(SmallSweep())) {
    if (c.accepted) {
      CHECK(c.duration_s > 0.0);
      CHECK(c.time_to_complete_s == Approx(c.start_delay_s + c.duration_s));
      CHECK(c.peak_lat_acc_mps2 > 0.0);
      CHECK(c.max_rai_gap >= 0.0);
      CHECK(c.max_rai_gap <= 1.0);
      CHECK(c.min_safety_margin_m >= 0.0);
    } else {
      CHECK(std::isnan(c.duration_s));
      CHECK(c.status == std::string("gap_rejected"));
    }
  }
}

TEST_CASE("an empty road is accepted at once, with no risk", "[unit][analysis]") {
  GapSweepScene s;
  s.lead.present = s.lag.present = s.leader.present = false;
  const LaneChangePlanner planner;
  const GapSweepCell c = EvaluateGapScene(s, planner);
  CHECK(c.accepted);
  CHECK(c.start_delay_s == Approx(0.0).margin(1e-6));
  CHECK(c.max_rai_gap == 0.0);
}

TEST_CASE("gap-sweep options are validated, naming the field", "[unit][analysis]") {
  GapSweepOptions o = SmallSweep();
  o.sweeps = {"lead", "behind"};
  CHECK_THROWS_AS(RunGapSweep(o), InvalidParameter);
  o = SmallSweep();
  o.relative_speeds_mps = {-30};
  try {
    o.Validate();
    FAIL("no throw");
  } catch (const InvalidParameter& e) {
    CHECK(std::string(e.what()).find("relative_speeds_mps") != std::string::npos);
  }
}
