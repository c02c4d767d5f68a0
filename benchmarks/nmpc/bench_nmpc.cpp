// bench_nmpc: runs the NMPC benchmark cases (cold t0 solves, closed loop warm and cold) on the
// reference and/or default problem R times and prints one line per case and run, so the
// run-to-run spread on a shared machine is visible. `safelane benchmark nmpc` is the same
// measurement with JSON output; this program exists to compare Ipopt options quickly.
#include <cstdlib>
#include <cstring>
#include <iomanip>
#include <iostream>
#include <string>

#include "control/nmpc_problems.hpp"

using namespace safelane;

namespace {
void Line(const char* name, const MpcRunSummary& r) {
  std::cout << "  " << std::left << std::setw(17) << name << std::right << " solved " << std::setw(3) << r.solved << "/"
            << r.solves << " fb " << r.fallbacks << "  iter med " << std::setw(4) << r.iterations_median << " max "
            << std::setw(4) << r.iterations_max << "  J " << std::setprecision(9) << r.objective << std::fixed
            << std::setprecision(3) << "  ms min " << r.solve_ms_min << " med " << r.solve_ms_median << " p90 "
            << r.solve_ms_p90 << " p99 " << r.solve_ms_p99 << " max " << r.solve_ms_max << " cpu " << r.cpu_ms_mean << "  eval "
            << 100.0 * r.eval_fraction << " %  over limit " << r.over_controller_limit << " period " << r.over_period << "\n"
            << std::defaultfloat;
}
}  // namespace

int main(int argc, char** argv) {
  std::string only = "all";
  int runs = 1, steps = 100, cold_repeats = 50;
  std::string warm_mode = "default";
  double wall_limit = 0.0, ws_mu = 0.0, ws_push = 0.0;
  int ws_max_iter = 0;
  bool trace = false, ipopt_defaults = false;
  IpoptSettings extra;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::cerr << a << " needs a value\n";
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--only") only = next();
    else if (a == "--runs") runs = std::atoi(next().c_str());
    else if (a == "--steps") steps = std::atoi(next().c_str());
    else if (a == "--cold-repeats") cold_repeats = std::atoi(next().c_str());
    else if (a == "--warm-start") warm_mode = next();  // default | primal | primal-dual
    else if (a == "--wall-limit") wall_limit = std::atof(next().c_str());
    else if (a == "--trace") trace = true;
    else if (a == "--ipopt-defaults") ipopt_defaults = true;
    else if (a == "--ws-mu") ws_mu = std::atof(next().c_str());
    else if (a == "--ws-push") ws_push = std::atof(next().c_str());
    else if (a == "--ws-max-iter") ws_max_iter = std::atoi(next().c_str());
    else if (a == "--ipopt") {
      const std::string spec = next();
      const auto eq = spec.find('=');
      const std::string name = spec.substr(0, eq), value = spec.substr(eq + 1);
      char* end = nullptr;
      const long iv = std::strtol(value.c_str(), &end, 10);
      if (*end == '\0') {
        extra.integer_options.emplace_back(name, static_cast<int>(iv));
        continue;
      }
      const double dv = std::strtod(value.c_str(), &end);
      if (*end == '\0') extra.numeric_options.emplace_back(name, dv);
      else extra.string_options.emplace_back(name, value);
    } else {
      std::cerr << "unknown argument " << a << "\n";
      return 2;
    }
  }
  std::cout << MumpsBlasLine() << "\n";
  for (int run = 0; run < runs; ++run) {
    for (const char* which : {"reference", "default"}) {
      if (only != "all" && only != which) continue;
      MpcScenario sc = std::string(which) == "reference" ? NmpcReferenceScenario() : NmpcDefaultScenario();
      for (MpcSettings* settings : {&sc.settings, &sc.closed_loop_settings}) {
        IpoptSettings& ip = settings->ipopt;
        if (warm_mode != "default") ip.warm_start_multipliers = warm_mode == "primal-dual";
        if (ws_mu > 0.0) ip.warm_start_mu_init = ws_mu;
        if (ws_push > 0.0) ip.warm_start_bound_push = ip.warm_start_bound_frac = ip.warm_start_mult_bound_push =
            ip.warm_start_slack_bound_push = ip.warm_start_slack_bound_frac = ws_push;
        if (ws_max_iter > 0) ip.warm_start_max_iter = ws_max_iter;
        if (ipopt_defaults) ip.UseIpoptDefaults();
        for (const auto& o : extra.integer_options) ip.integer_options.push_back(o);
        for (const auto& o : extra.numeric_options) ip.numeric_options.push_back(o);
        for (const auto& o : extra.string_options) ip.string_options.push_back(o);
      }
      if (trace) {  // one line per warm closed-loop step
        sc.closed_loop_settings.ipopt.max_wall_time_s = wall_limit > 0.0 ? wall_limit : kNoWallClockLimit_s;  // as RunMpcBenchmark
        auto mpc = MakeMpc(sc, sc.closed_loop_settings);
        for (const ClosedLoopStep& st : RunClosedLoop(sc, *mpc, steps, MpcStart::kWarm))
          std::cout << "t " << st.t_s << " it " << st.stats.iterations << " " << ToString(st.stats.status) << " "
                    << st.stats.ipopt_status_name << " fb " << ToString(st.stats.fallback) << " mult "
                    << st.stats.multipliers_warm_started << " safety " << st.stats.max_safety_violation << " ms "
                    << 1e3 * st.stats.wall_time_s << " x " << st.x.transpose() << "\n";
        continue;
      }
      // RunMpcBenchmark solves without a wall-clock limit unless given one (--wall-limit).
      const MpcBenchmarkCases c = RunMpcBenchmark(sc, steps, cold_repeats, wall_limit > 0.0 ? wall_limit : kNoWallClockLimit_s);
      std::cout << which << " (run " << run + 1 << ")\n";
      Line("cold", c.cold);
      Line("closed_loop_warm", c.closed_loop_warm);
      Line("closed_loop_cold", c.closed_loop_cold);
    }
  }
  return 0;
}
