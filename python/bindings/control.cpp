// One MPC solve from Python: the closed loop's nonlinear MPC (dynamic bicycle of the BMW 320i,
// ClosedLoopMpcSettings with a configuration's mpc section over it), its plan, status and
// statistics as NumPy arrays and a dict.
#include <memory>

#include "common.hpp"
#include "safelane/control/mpc.hpp"
#include "safelane/control/reference.hpp"
#include "safelane/core/error.hpp"
#include "safelane/dynamics/vehicle_parameters.hpp"
#include "safelane/sim/mpc_controller.hpp"

namespace safelane::python {

namespace {

py::array_t<double> Matrix(const Eigen::MatrixXd& m) {
  py::array_t<double> out({static_cast<py::ssize_t>(m.rows()), static_cast<py::ssize_t>(m.cols())});
  auto r = out.mutable_unchecked<2>();
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j) r(i, j) = m(i, j);
  return out;
}

py::dict StatsDict(const SolveStats& s) {
  py::dict d;
  d["status"] = ToString(s.status);
  d["solved"] = IsSolved(s.status);
  d["fallback"] = ToString(s.fallback);
  d["ipopt_status"] = s.ipopt_status_name;
  d["iterations"] = s.iterations;
  d["attempts"] = s.attempts;
  d["cost"] = s.cost;
  d["max_constraint_violation"] = s.max_constraint_violation;
  d["max_safety_violation"] = s.max_safety_violation;
  d["wall_time_s"] = s.wall_time_s;
  d["eval_time_s"] = s.eval_time_s;
  d["solver_time_s"] = s.solver_time_s;
  d["warm_started"] = s.warm_started;
  d["multipliers_warm_started"] = s.multipliers_warm_started;
  d["rebuilt"] = s.rebuilt;
  d["obstacles_in_nlp"] = s.obstacles_in_nlp;
  d["obstacles_omitted"] = s.obstacles_omitted;
  d["message"] = s.message;
  return d;
}

/// The MPC of one Python object. NonlinearMpc holds the process-wide Ipopt lock for its life and
/// must be used and destroyed by the thread that made it (mpc.hpp).
struct PyMpc {
  MpcSettings settings;
  std::unique_ptr<NonlinearMpc> mpc;
};

}  // namespace

void BindControl(py::module_& m) {
  py::class_<PyMpc>(m, "Mpc",
                    "The closed loop's nonlinear MPC (docs/mpc.md): the dynamic bicycle of the BMW 320i, "
                    "ClosedLoopMpcSettings with config's mpc section over it (a file or a dict {\"mpc\": {...}}), "
                    "min_y_m, max_y_m: bounds on the ego centre's y (default: those of a three-lane road). Use it from the thread that made it.")
      .def(py::init([](const py::object& config, const py::object& min_y_m, const py::object& max_y_m) {
             auto p = std::make_unique<PyMpc>();
             p->settings = ClosedLoopMpcSettings();  // the three-lane road's bounds
             if (!min_y_m.is_none()) p->settings.min_y_m = min_y_m.cast<double>();
             if (!max_y_m.is_none()) p->settings.max_y_m = max_y_m.cast<double>();
             LoadConfigSection(ConfigFromPython(config, {"mpc"}), "mpc", p->settings);
             p->settings.Validate();
             // Without the GIL: the constructor waits for the Ipopt lock, which a simulate of another
             // thread may hold while its Python predictor waits for the GIL.
             py::gil_scoped_release release;
             p->mpc = std::make_unique<NonlinearMpc>(DynamicBicycle(VehicleParameters::Bmw320i(), MpcDynamicBicycleOptions()),
                                                     p->settings);
             return p;
           }),
           py::arg("config") = py::none(), py::arg("min_y_m") = py::none(), py::arg("max_y_m") = py::none())
      .def_property_readonly("horizon_steps", [](const PyMpc& p) { return p.settings.horizon_steps; })
      .def_property_readonly("step_s", [](const PyMpc& p) { return p.settings.step_s; })
      .def_property_readonly("state_names", [](const PyMpc&) {
        return std::vector<std::string>{"x_m", "y_m", "heading_rad", "vx_mps", "vy_mps", "yaw_rate_radps"};
      })
      .def("reset", [](PyMpc& p) { p.mpc->Reset(); }, "Forget the previous solution (the next warm solve is cold)")
      .def("solve",
           [](PyMpc& p, const std::vector<double>& state, double t0_s, std::pair<double, double> u_prev,
              double lane_center_y_m, double speed_mps, const py::object& obstacles, const py::object& obstacle_times,
              std::vector<double> obstacle_length_m, std::vector<double> obstacle_width_m, const std::string& start) {
             if (state.size() != DynamicBicycle::kStates)
               throw InvalidParameter("state", "needs the 6 states x_m, y_m, heading_rad, vx_mps, vy_mps, yaw_rate_radps");
             if (start != "warm" && start != "cold") throw InvalidParameter("start", "must be warm or cold");
             std::vector<VehicleTrack> tracks;
             if (!obstacles.is_none()) {
               const py::array a = py::array::ensure(obstacles);
               const std::size_t n = a ? static_cast<std::size_t>(a.shape(0)) : 0;
               if (obstacle_length_m.empty()) obstacle_length_m.assign(n, VehicleGeometry().length_m);
               if (obstacle_width_m.empty()) obstacle_width_m.assign(n, VehicleGeometry().width_m);
               if (obstacle_length_m.size() != n || obstacle_width_m.size() != n)
                 throw InvalidParameter("obstacle_length_m", "needs one value per obstacle");
               std::vector<int> ids;
               std::vector<VehicleGeometry> geometries;
               for (std::size_t i = 0; i < n; ++i) {
                 ids.push_back(static_cast<int>(i) + 1);
                 geometries.push_back({obstacle_length_m[i], obstacle_width_m[i]});
               }
               std::vector<double> times;
               if (obstacle_times.is_none())
                 for (int k = 0; k <= p.settings.horizon_steps; ++k) times.push_back(t0_s + k * p.settings.step_s);
               else
                 times = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(obstacle_times)
                             .cast<std::vector<double>>();
               tracks = TracksFromArray(ids, geometries, times, obstacles, "obstacles");
             }
             const Eigen::VectorXd x = Eigen::Map<const Eigen::VectorXd>(state.data(), DynamicBicycle::kStates);
             const ConstantLaneReference reference(lane_center_y_m, speed_mps);
             MpcSolution sol;
             {
               py::gil_scoped_release release;
               sol = p.mpc->Solve(t0_s, x, {u_prev.first, u_prev.second}, reference, tracks,
                                  start == "warm" ? MpcStart::kWarm : MpcStart::kCold);
             }
             py::dict out = StatsDict(sol.stats);
             out["first_input"] = py::make_tuple(sol.first_input.steering_rad, sol.first_input.accel_mps2);
             out["times_s"] = py::array_t<double>(static_cast<py::ssize_t>(sol.times_s.size()), sol.times_s.data());
             out["states"] = Matrix(sol.states);
             out["inputs"] = Matrix(sol.inputs);
             return out;
           },
           py::arg("state"), py::arg("t0_s") = 0.0, py::arg("u_prev") = std::pair<double, double>{0.0, 0.0},
           py::arg("lane_center_y_m") = 0.0, py::arg("speed_mps") = 25.0, py::arg("obstacles") = py::none(),
           py::arg("obstacle_times") = py::none(), py::arg("obstacle_length_m") = std::vector<double>{},
           py::arg("obstacle_width_m") = std::vector<double>{}, py::arg("start") = "warm",
           "Plans from `state` at t0_s tracking the centre line y = lane_center_y_m at speed_mps, keeping clear of "
           "`obstacles` (forecasts (vehicles, times, 4 or 5) at obstacle_times, default the MPC grid t0 + k dt, "
           "as Predictor.predict returns them). Returns status, fallback, statistics, first_input (steering_rad, "
           "accel_mps2), times_s (N+1), states (N+1, 6: state_names), inputs (N, 2: steering_rad, accel_mps2).");
}

}  // namespace safelane::python
