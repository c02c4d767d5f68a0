// A closed-loop lane change with each MPC variant: the paper's lane-change scenario (built in,
// also scenarios/lane-change.json) driven by the same nonlinear MPC with four predictors of the
// surrounding traffic: the LSTM (lstm-sim), the NIO network (nio-sim), constant velocity (cv) and
// the true future of the simulation (oracle, the bound no predictor can beat). The variants
// differ only in the predictor (safelane::RunVariant, docs/closed-loop.md).
//
// Usage: example_closed_loop_variants [DURATION_S]   (default: the scenario's 20 s)
// Prints one line per variant: collision, when the lane change completed (s after the request),
// the largest actual risk index RAI_gap, the smallest gap to the leader and the smallest time to
// collision, the largest deceleration, the MPC's median solve time and the number of fallbacks.
// Writes nothing.
#include <cstdio>
#include <cstdlib>

#include "safelane/experiment/comparison.hpp"

int main(int argc, char** argv) {
  using namespace safelane;
  Scenario scenario = BuiltinScenario("lane-change");
  if (argc > 1) {
    // A shorter run: keep the events that happen before the new end.
    scenario.duration_s = std::atof(argv[1]);
    std::vector<ScriptedEvent> kept;
    for (const ScriptedEvent& e : scenario.events)
      if (e.time_s < scenario.duration_s) kept.push_back(e);
    scenario.events = kept;
  }
  ComparisonOptions options;  // models "sim": the networks trained on the simulation's traffic
  std::printf("%s, %.1f s; the ego must move from lane %d to lane %d from t = %.1f s\n", scenario.name.c_str(),
              scenario.duration_s, scenario.ego.lane, scenario.ego.target_lane, scenario.ego.target_lane_time_s);
  std::printf("%-10s %-9s %10s %7s %9s %9s %8s %10s %5s\n", "variant", "collision", "change [s]", "maxRAI",
              "gap [m]", "TTC [s]", "dec", "solve [ms]", "fallb");
  for (const std::string& variant : VariantNames()) {
    const VariantRun run = RunVariant(scenario, variant, options);
    const EpisodeMetrics& m = run.metrics;
    std::printf("%-10s %-9s %10.2f %7.3f %9.2f %9.2f %8.2f %10.1f %5d\n", (variant + "-mpc").c_str(),
                m.collision ? "YES" : "no", m.lane_change_completion_s, m.max_rai_gap, m.min_gap_m, m.min_ttc_s,
                m.max_decel_mps2, m.solve_ms_median, m.fallbacks);
  }
  std::printf("change = NaN: not completed within the run; TTC = inf: never closing on a leader\n");
  return 0;
}
