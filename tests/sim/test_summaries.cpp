// The callers of Quantile (core/statistics.hpp) keep their own conventions for missing values:
// the Monte-Carlo statistics leave non-finite values out and give null without any, the NMPC
// benchmark's summary gives 0 for a run without solves.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "control/nmpc_problems.hpp"
#include "experiment/sweep.hpp"

using namespace safelane;

TEST_CASE("sweep statistics leave non-finite values out and are null without any", "[unit][sim]") {
  const double inf = std::numeric_limits<double>::infinity(), nan = std::numeric_limits<double>::quiet_NaN();
  const nlohmann::json s = SummaryStatistics({30, inf, 10, nan, 20, 40, 50});  // min TTC without a leader: inf
  CHECK(s["n"] == 5);
  CHECK(s["mean"].get<double>() == 30.0);
  CHECK(s["median"].get<double>() == 30.0);
  CHECK(s["p95"].get<double>() == Approx(48.0).epsilon(1e-15));  // h = 3.8: 40 + 0.8 (50 - 40)
  const nlohmann::json none = SummaryStatistics({nan, inf});
  CHECK(none["n"] == 0);
  CHECK(none["median"].is_null());
  CHECK(none["p95"].is_null());
}

TEST_CASE("the NMPC benchmark summary of solves uses the order statistics, and 0 without solves", "[unit][sim]") {
  std::vector<SolveStats> stats(4);
  const int iterations[] = {7, 1, 5, 3};
  for (int i = 0; i < 4; ++i) stats[i].iterations = iterations[i];
  const MpcRunSummary r = SummariseSolves(stats);
  CHECK(r.iterations_median == 4.0);  // (3 + 5) / 2
  CHECK(r.iterations_max == 7.0);
  const MpcRunSummary empty = SummariseSolves({});
  CHECK(empty.iterations_median == 0.0);
  CHECK(empty.solve_ms_p99 == 0.0);
  CHECK(empty.solve_ms_min == 0.0);
}
