// simulate and the Monte-Carlo sweep (benchmark closed-loop) from Python: the library's
// RunSimulation and RunMonteCarlo, run without the GIL (Python predictors take it back).
#include "common.hpp"
#include "safelane/core/error.hpp"
#include "safelane/experiment/monte_carlo.hpp"
#include "safelane/experiment/simulation.hpp"
#include "safelane/traffic/scenario.hpp"

namespace safelane::python {

namespace {

std::string PathOrEmpty(const py::object& path) {
  if (path.is_none()) return {};
  return py::str(py::module_::import("os").attr("fspath")(path)).cast<std::string>();
}

/// The columns of timeseries.csv (WriteVariantOutputs), full precision, as NumPy arrays and, for
/// the text columns, lists of str.
py::dict TimeseriesColumns(const std::vector<StepRecord>& steps) {
  const auto n = static_cast<py::ssize_t>(steps.size());
  py::dict out;
  const auto number = [&](const char* name, auto get) {
    py::array_t<double> a(n);
    auto r = a.mutable_unchecked<1>();
    for (py::ssize_t i = 0; i < n; ++i) r(i) = static_cast<double>(get(steps[static_cast<std::size_t>(i)]));
    out[name] = a;
  };
  const auto integer = [&](const char* name, auto get) {
    py::array_t<long long> a(n);
    auto r = a.mutable_unchecked<1>();
    for (py::ssize_t i = 0; i < n; ++i) r(i) = static_cast<long long>(get(steps[static_cast<std::size_t>(i)]));
    out[name] = a;
  };
  const auto text = [&](const char* name, auto get) {
    py::list l;
    for (const StepRecord& s : steps) l.append(get(s));
    out[name] = l;
  };
  number("t_s", [](const StepRecord& s) { return s.t_s; });
  number("x_m", [](const StepRecord& s) { return s.ego.x_m; });
  number("y_m", [](const StepRecord& s) { return s.ego.y_m; });
  number("heading_rad", [](const StepRecord& s) { return s.ego.heading_rad; });
  number("vx_mps", [](const StepRecord& s) { return s.ego.vx_mps; });
  number("vy_mps", [](const StepRecord& s) { return s.ego.vy_mps; });
  integer("lane", [](const StepRecord& s) { return s.lane; });
  number("steering_rad", [](const StepRecord& s) { return s.command.steering_rad; });
  number("accel_mps2", [](const StepRecord& s) { return s.command.accel_mps2; });
  number("rai_gap_actual", [](const StepRecord& s) { return s.rai_gap_actual; });
  number("rai_gap_predicted", [](const StepRecord& s) { return s.rai_gap_predicted; });
  number("rai_field_actual", [](const StepRecord& s) { return s.rai_field_actual; });
  number("rai_field_predicted", [](const StepRecord& s) { return s.rai_field_predicted; });
  integer("relevant_id", [](const StepRecord& s) { return s.relevant_id; });
  number("gap_m", [](const StepRecord& s) { return s.gap_m; });
  number("ttc_s", [](const StepRecord& s) { return s.ttc_s; });
  number("solve_ms", [](const StepRecord& s) { return s.solve_ms; });
  integer("iterations", [](const StepRecord& s) { return s.iterations; });
  text("mpc_status", [](const StepRecord& s) { return s.mpc_status; });
  text("fallback", [](const StepRecord& s) { return s.fallback; });
  text("decision", [](const StepRecord& s) { return s.decision; });
  number("prediction_ade_m", [](const StepRecord& s) { return s.prediction_ade_m; });
  integer("attempts", [](const StepRecord& s) { return s.attempts; });
  text("last_start", [](const StepRecord& s) { return s.last_start; });
  integer("obstacles_in_nlp", [](const StepRecord& s) { return s.obstacles_in_nlp; });
  integer("obstacles_omitted", [](const StepRecord& s) { return s.obstacles_omitted; });
  number("reference_speed_mps", [](const StepRecord& s) { return s.reference_speed_mps; });
  text("decision_rule", [](const StepRecord& s) { return s.decision_rule; });
  number("thw_s", [](const StepRecord& s) { return s.thw_s; });
  number("drac_mps2", [](const StepRecord& s) { return s.drac_mps2; });
  integer("followers_ignored", [](const StepRecord& s) { return s.followers_ignored; });
  return out;
}

/// The forecasts the MPC planned against at every step, as forecasts.csv's columns.
py::dict ForecastColumns(const std::vector<MpcStepLog>& log) {
  std::vector<double> t, tf, x, y, h, v;
  std::vector<long long> id;
  for (const MpcStepLog& l : log)
    for (const VehicleTrack& track : l.predictions)
      for (const TrajectoryPoint& p : track.trajectory.points()) {
        t.push_back(l.t_s);
        id.push_back(track.id);
        tf.push_back(p.t_s);
        x.push_back(p.x_m);
        y.push_back(p.y_m);
        h.push_back(p.heading_rad);
        v.push_back(p.speed_mps);
      }
  const auto arr = [](const auto& vec) {
    using T = typename std::decay_t<decltype(vec)>::value_type;
    return py::array_t<T>(static_cast<py::ssize_t>(vec.size()), vec.data());
  };
  py::dict out;
  out["t_s"] = arr(t);
  out["id"] = arr(id);
  out["t_forecast_s"] = arr(tf);
  out["x_m"] = arr(x);
  out["y_m"] = arr(y);
  out["heading_rad"] = arr(h);
  out["speed_mps"] = arr(v);
  return out;
}

bool AnyPythonVariant(const std::vector<std::string>& specs) {
  for (const std::string& s : specs)
    if (IsPythonVariant(s.substr(0, s.find('=')))) return true;
  return false;
}

}  // namespace

void BindExperiment(py::module_& m) {
  py::class_<VariantRun>(m, "VariantRun", "One episode of one variant")
      .def_readonly("variant", &VariantRun::variant)
      .def_readonly("predictor", &VariantRun::predictor)
      .def_property_readonly("status", [](const VariantRun& r) { return r.episode.status; })
      .def_property_readonly("steps", [](const VariantRun& r) { return r.steps.size(); })
      .def_property_readonly("wall_s", [](const VariantRun& r) { return r.episode.wall_s; })
      .def_property_readonly("controller_wall_s", [](const VariantRun& r) { return r.episode.controller_wall_s; })
      .def("timeseries", [](const VariantRun& r) { return TimeseriesColumns(r.steps); },
           "timeseries.csv's columns (full precision)")
      .def("forecasts", [](const VariantRun& r) { return ForecastColumns(r.log); }, "forecasts.csv's columns");

  py::class_<SimulationResult>(m, "SimulationResult")
      .def_readonly("summary_text", &SimulationResult::summary_text)
      .def_property_readonly("scenario_names", [](const SimulationResult& r) {
        std::vector<std::string> out;
        for (const Scenario& s : r.scenarios) out.push_back(s.name);
        return out;
      })
      .def_property_readonly("variant_names", [](const SimulationResult& r) {
        std::vector<std::string> out;
        for (const VariantSpec& s : r.specs) out.push_back(s.name);
        return out;
      })
      .def("run", [](const SimulationResult& r, std::size_t scenario, std::size_t variant) -> const VariantRun& {
        return r.runs.at(scenario).at(variant);
      }, py::return_value_policy::reference_internal, py::arg("scenario"), py::arg("variant"));

  m.def("run_simulation",
        [](const std::vector<Scenario>& scenarios, const std::vector<std::string>& variants, const py::object& out,
           long long seed, const py::object& config, const py::object& models) {
          SimulationOptions o;
          o.variants = variants;
          o.out_dir = PathOrEmpty(out);
          o.seed = seed;
          o.comparison = ComparisonFromPython(config, models);
          py::gil_scoped_release release;  // Python predictors take the GIL back (PyPredictor)
          return RunSimulation(scenarios, o);
        },
        py::arg("scenarios"), py::arg("variants"), py::arg("out"), py::arg("seed"), py::arg("config"), py::arg("models"));

  py::class_<MonteCarloOutcome>(m, "MonteCarloOutcome")
      .def_property_readonly("state", [](const MonteCarloOutcome& o) {
        switch (o.state) {
          case MonteCarloOutcome::State::kComplete: return "complete";
          case MonteCarloOutcome::State::kShardWritten: return "shard-written";
          case MonteCarloOutcome::State::kStopped: return "stopped";
          case MonteCarloOutcome::State::kPeerRank: return "peer-rank";
        }
        return "?";
      })
      .def_readonly("scenario", &MonteCarloOutcome::scenario)
      .def_readonly("variants", &MonteCarloOutcome::variants)
      .def_readonly("processes", &MonteCarloOutcome::processes)
      .def_readonly("expected", &MonteCarloOutcome::expected)
      .def_readonly("recorded", &MonteCarloOutcome::recorded)
      .def_readonly("resumed", &MonteCarloOutcome::resumed)
      .def_readonly("new_episodes", &MonteCarloOutcome::new_episodes)
      .def_readonly("wall_s", &MonteCarloOutcome::wall_s)
      .def_readonly("journal_path", &MonteCarloOutcome::journal_path)
      .def_readonly("errors", &MonteCarloOutcome::errors)
      .def_readonly("result_text", &MonteCarloOutcome::result_text)
      .def_readonly("episodes_csv", &MonteCarloOutcome::episodes_csv)
      .def("ok", &MonteCarloOutcome::ok);

  m.def("run_monte_carlo",
        [](const std::string& scenario, int episodes, long long seed, const std::vector<std::string>& variants, int jobs,
           const py::object& out, const std::string& shard, bool resume, int max_new_episodes, double duration_s,
           const py::object& config, const py::object& models) {
          MonteCarloOptions o;
          o.scenario = scenario;
          o.episodes = episodes;
          o.seed = seed;
          o.variants = variants;
          o.jobs = jobs;
          o.result_path = PathOrEmpty(out);
          o.shard = shard;
          o.resume = resume;
          o.max_new_episodes = max_new_episodes;
          o.duration_s = duration_s;
          o.comparison = ComparisonFromPython(config, models);
          // The episodes run in processes forked by RunMonteCarlo (worker_processes.hpp): they
          // inherit the registry, Python predictors included. With one of those, the fork happens
          // while this thread holds the GIL, so that no other Python thread holds it in the
          // child, where that thread does not exist; without, the GIL is released for the sweep.
          if (AnyPythonVariant(variants)) return RunMonteCarlo(o);
          py::gil_scoped_release release;
          return RunMonteCarlo(o);
        },
        py::arg("scenario"), py::arg("episodes"), py::arg("seed"), py::arg("variants"), py::arg("jobs"), py::arg("out"),
        py::arg("shard"), py::arg("resume"), py::arg("max_new_episodes"), py::arg("duration_s"), py::arg("config"),
        py::arg("models"));
}

}  // namespace safelane::python
