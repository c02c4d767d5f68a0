// safelane.Predictor (subclassable in Python), safelane.Scene (what a predictor sees, as NumPy
// arrays), the library's predictors by name or model file, and register_variant.
#include <cmath>
#include <mutex>
#include <set>
#include <stdexcept>

#include "common.hpp"
#include "safelane/core/error.hpp"
#include "safelane/experiment/variants.hpp"
#include "safelane/prediction/predictor.hpp"

namespace safelane::python {

namespace {

/// A scene as Python sees it: a copy of the C++ scene (valid after predict returns), its arrays
/// made when asked for.
struct SceneView {
  std::shared_ptr<const PredictionScene> scene;
};

constexpr int kHistoryColumns = 8;  // t_s, x_m, y_m, heading_rad, speed_mps, accel_mps2, leader_gap_m, leader_speed_mps
constexpr int kPresentColumns = 6;  // t_s, x_m, y_m, heading_rad, speed_mps, accel_mps2
constexpr int kForecastColumns = 5; // x_m, y_m, heading_rad, speed_mps, accel_mps2 (accel optional from Python)

py::array_t<double> HistoryArray(const AgentHistory& a) {
  py::array_t<double> out({static_cast<py::ssize_t>(a.samples.size()), static_cast<py::ssize_t>(kHistoryColumns)});
  auto r = out.mutable_unchecked<2>();
  for (std::size_t k = 0; k < a.samples.size(); ++k) {
    const HistorySample& h = a.samples[k];
    const double row[kHistoryColumns] = {h.state.t_s,       h.state.x_m,        h.state.y_m,  h.state.heading_rad,
                                         h.state.speed_mps, h.state.accel_mps2, h.leader_gap_m, h.leader_speed_mps};
    for (int c = 0; c < kHistoryColumns; ++c) r(static_cast<py::ssize_t>(k), c) = row[c];
  }
  return out;
}

AgentHistory HistoryFromArray(const py::array_t<double, py::array::c_style | py::array::forcecast>& a, int id,
                              double length_m, double width_m) {
  if (a.ndim() != 2 || a.shape(0) < 1 || (a.shape(1) != kPresentColumns && a.shape(1) != kHistoryColumns))
    throw InvalidParameter("histories", "each history must be an array of shape (samples >= 1, 6 or 8): t_s, x_m, y_m, "
                                        "heading_rad, speed_mps, accel_mps2[, leader_gap_m, leader_speed_mps]");
  AgentHistory h;
  h.id = id;
  h.geometry.length_m = length_m;
  h.geometry.width_m = width_m;
  h.geometry.Validate("geometry");
  const auto r = a.unchecked<2>();
  for (py::ssize_t k = 0; k < a.shape(0); ++k) {
    HistorySample s;
    s.state = {r(k, 0), r(k, 1), r(k, 2), r(k, 3), r(k, 4), r(k, 5)};
    if (a.shape(1) == kHistoryColumns) {
      s.leader_gap_m = r(k, 6);
      s.leader_speed_mps = r(k, 7);
    }
    h.samples.push_back(s);
  }
  return h;
}

py::array_t<double> ArrayFromTracks(const std::vector<VehicleTrack>& tracks, std::size_t times) {
  py::array_t<double> out({static_cast<py::ssize_t>(tracks.size()), static_cast<py::ssize_t>(times),
                           static_cast<py::ssize_t>(kForecastColumns)});
  auto r = out.mutable_unchecked<3>();
  for (std::size_t i = 0; i < tracks.size(); ++i)
    for (std::size_t k = 0; k < times; ++k) {
      const TrajectoryPoint& p = tracks[i].trajectory[k];
      const double row[kForecastColumns] = {p.x_m, p.y_m, p.heading_rad, p.speed_mps, p.accel_mps2};
      for (int c = 0; c < kForecastColumns; ++c) r(static_cast<py::ssize_t>(i), static_cast<py::ssize_t>(k), c) = row[c];
    }
  return out;
}

/// Python subclasses of safelane.Predictor: name() and predict(scene, times) -> (agents, times, 4|5).
class PyPredictor : public Predictor {
 public:
  std::string name() const override {
    py::gil_scoped_acquire gil;
    const py::function f = py::get_override(static_cast<const Predictor*>(this), "name");
    if (!f) return "python";
    return f().cast<std::string>();
  }
  VehicleTrack Predict(const PredictionScene& scene, std::size_t agent_index, const std::vector<double>& times_s) const override {
    if (agent_index >= scene.agents.size()) throw std::invalid_argument("Predict: agent index out of range");
    return PredictAll(scene, times_s)[agent_index];
  }
  std::vector<VehicleTrack> PredictAll(const PredictionScene& scene, const std::vector<double>& times_s) const override {
    py::gil_scoped_acquire gil;  // the closed loop runs without the GIL
    const py::function f = py::get_override(static_cast<const Predictor*>(this), "predict");
    if (!f) throw std::runtime_error("a Python safelane.Predictor must define predict(self, scene, times)");
    py::array_t<double> times(static_cast<py::ssize_t>(times_s.size()), times_s.data());
    const py::object result = f(SceneView{std::make_shared<const PredictionScene>(scene)}, times);
    std::vector<int> ids;
    std::vector<VehicleGeometry> geometries;
    for (const AgentHistory& a : scene.agents) {
      ids.push_back(a.id);
      geometries.push_back(a.geometry);
    }
    try {
      return TracksFromArray(ids, geometries, times_s, result, "predict");
    } catch (const std::invalid_argument& e) {  // named after the predictor only when wrong
      throw std::invalid_argument(name() + "." + e.what());
    }
  }
};

/// A Python predictor (an instance, kept alive by the holder) as the library's shared pointer.
std::shared_ptr<const Predictor> HeldPredictor(py::object obj) {
  Predictor* raw = obj.cast<Predictor*>();
  auto holder = std::make_shared<HeldObject>(std::move(obj));
  return std::shared_ptr<const Predictor>(holder, raw);
}

std::vector<double> TimesFrom(const py::object& times) {
  return py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(times).cast<std::vector<double>>();
}

std::mutex g_python_variants_mutex;
std::set<std::string> g_python_variants;

}  // namespace

std::vector<VehicleTrack> TracksFromArray(const std::vector<int>& ids, const std::vector<VehicleGeometry>& geometries,
                                          const std::vector<double>& times, const py::object& array, const std::string& what) {
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(array);
  const auto n = static_cast<py::ssize_t>(ids.size()), m = static_cast<py::ssize_t>(times.size());
  if (!a || a.ndim() != 3 || a.shape(0) != n || a.shape(1) != m || (a.shape(2) != 4 && a.shape(2) != kForecastColumns)) {
    std::string got = "not an array of numbers";
    if (a) {
      got = "shape (";
      for (py::ssize_t d = 0; d < a.ndim(); ++d) got += (d ? ", " : "") + std::to_string(a.shape(d));
      got += ")";
    }
    throw std::invalid_argument(what + ": needs an array of shape (vehicles, times, 4 or 5) = (" + std::to_string(n) +
                                ", " + std::to_string(m) + ", 4 or 5): x_m, y_m, heading_rad, speed_mps[, accel_mps2]; got " + got);
  }
  const auto r = a.unchecked<3>();
  const bool accel = a.shape(2) == kForecastColumns;
  std::vector<VehicleTrack> out(ids.size());
  for (py::ssize_t i = 0; i < n; ++i) {
    VehicleTrack& t = out[static_cast<std::size_t>(i)];
    t.id = ids[static_cast<std::size_t>(i)];
    t.geometry = geometries[static_cast<std::size_t>(i)];
    std::vector<TrajectoryPoint> points(times.size());
    for (py::ssize_t k = 0; k < m; ++k)
      points[static_cast<std::size_t>(k)] = {times[static_cast<std::size_t>(k)], r(i, k, 0), r(i, k, 1), r(i, k, 2),
                                             r(i, k, 3), accel ? r(i, k, 4) : 0.0};
    t.trajectory = Trajectory(std::move(points));
  }
  return out;
}

bool IsPythonVariant(const std::string& name) {
  std::lock_guard<std::mutex> lock(g_python_variants_mutex);
  return g_python_variants.count(name) > 0;
}

void BindPrediction(py::module_& m) {
  py::class_<SceneView>(m, "Scene",
                        "What a predictor sees at one instant: every observed vehicle's history (oldest first, the "
                        "last sample is the present) and the road. Arrays are copies.")
      .def(py::init([](double time_s, const std::vector<py::array_t<double, py::array::c_style | py::array::forcecast>>& histories,
                       std::vector<int> ids, std::vector<double> length_m, std::vector<double> width_m, int lane_count,
                       double lane_width_m, double first_lane_center_y_m) {
             const std::size_t n = histories.size();
             if (ids.empty()) for (std::size_t i = 0; i < n; ++i) ids.push_back(static_cast<int>(i) + 1);
             if (length_m.empty()) length_m.assign(n, VehicleGeometry().length_m);
             if (width_m.empty()) width_m.assign(n, VehicleGeometry().width_m);
             if (ids.size() != n || length_m.size() != n || width_m.size() != n)
               throw InvalidParameter("ids", "ids, length_m and width_m need one value per history");
             HighwayParameters road;
             road.lane_count = lane_count;
             road.lane_width_m = lane_width_m;
             road.first_lane_center_y_m = first_lane_center_y_m;
             road.Validate("road");
             auto s = std::make_shared<PredictionScene>();
             s->time_s = time_s;
             s->highway = Highway(road);
             for (std::size_t i = 0; i < n; ++i) s->agents.push_back(HistoryFromArray(histories[i], ids[i], length_m[i], width_m[i]));
             return SceneView{s};
           }),
           py::arg("time_s"), py::arg("histories"), py::arg("ids") = std::vector<int>{}, py::arg("length_m") = std::vector<double>{},
           py::arg("width_m") = std::vector<double>{}, py::arg("lane_count") = 3, py::arg("lane_width_m") = 3.75,
           py::arg("first_lane_center_y_m") = -3.75,
           "histories: one array per vehicle, shape (samples, 6 or 8): t_s, x_m, y_m, heading_rad, speed_mps, accel_mps2"
           "[, leader_gap_m, leader_speed_mps]")
      .def_property_readonly("time_s", [](const SceneView& v) { return v.scene->time_s; })
      .def("__len__", [](const SceneView& v) { return v.scene->agents.size(); })
      .def_property_readonly("ids", [](const SceneView& v) {
        py::array_t<int> out(static_cast<py::ssize_t>(v.scene->agents.size()));
        auto r = out.mutable_unchecked<1>();
        for (std::size_t i = 0; i < v.scene->agents.size(); ++i) r(static_cast<py::ssize_t>(i)) = v.scene->agents[i].id;
        return out;
      })
      .def_property_readonly("present", [](const SceneView& v) {
        py::array_t<double> out({static_cast<py::ssize_t>(v.scene->agents.size()), static_cast<py::ssize_t>(kPresentColumns)});
        auto r = out.mutable_unchecked<2>();
        for (std::size_t i = 0; i < v.scene->agents.size(); ++i) {
          const TrajectoryPoint& p = v.scene->agents[i].present().state;
          const double row[kPresentColumns] = {p.t_s, p.x_m, p.y_m, p.heading_rad, p.speed_mps, p.accel_mps2};
          for (int c = 0; c < kPresentColumns; ++c) r(static_cast<py::ssize_t>(i), c) = row[c];
        }
        return out;
      }, "(agents, 6): t_s, x_m, y_m, heading_rad, speed_mps, accel_mps2 of each vehicle's present sample")
      .def("history", [](const SceneView& v, std::size_t i) {
        if (i >= v.scene->agents.size()) throw py::index_error("agent index out of range");
        return HistoryArray(v.scene->agents[i]);
      }, py::arg("agent"), "(samples, 8): t_s, x_m, y_m, heading_rad, speed_mps, accel_mps2, leader_gap_m, leader_speed_mps")
      .def_property_readonly("length_m", [](const SceneView& v) {
        std::vector<double> out;
        for (const AgentHistory& a : v.scene->agents) out.push_back(a.geometry.length_m);
        return py::array_t<double>(static_cast<py::ssize_t>(out.size()), out.data());
      })
      .def_property_readonly("width_m", [](const SceneView& v) {
        std::vector<double> out;
        for (const AgentHistory& a : v.scene->agents) out.push_back(a.geometry.width_m);
        return py::array_t<double>(static_cast<py::ssize_t>(out.size()), out.data());
      })
      .def_property_readonly("lane_count", [](const SceneView& v) { return v.scene->highway.lane_count(); })
      .def_property_readonly("lane_width_m", [](const SceneView& v) { return v.scene->highway.lane_width_m(); })
      .def("lane_center_y", [](const SceneView& v, int lane) { return v.scene->highway.LaneCenterY(lane); }, py::arg("lane"));

  py::class_<Predictor, PyPredictor, std::shared_ptr<Predictor>>(
      m, "Predictor",
      "A motion predictor. Subclass it in Python (call super().__init__()) and define name(self) and "
      "predict(self, scene, times) returning an array (agents, times, 4 or 5): x_m, y_m, heading_rad, "
      "speed_mps[, accel_mps2] of every vehicle of the scene at the absolute times.")
      .def(py::init<>())
      .def("name", &Predictor::name)
      .def("predict",
           [](const Predictor& p, const SceneView& scene, const py::object& times) {
             const std::vector<double> t = TimesFrom(times);
             std::vector<VehicleTrack> tracks;
             {
               py::gil_scoped_release release;
               tracks = p.PredictAll(*scene.scene, t);
             }
             return ArrayFromTracks(tracks, t.size());
           },
           py::arg("scene"), py::arg("times"),
           "(agents, times, 5): x_m, y_m, heading_rad, speed_mps, accel_mps2 at the absolute times (after scene.time_s)")
      .def_property_readonly("has_intention", &Predictor::has_intention);

  m.def("load_predictor", [](const std::string& name_or_file) -> std::shared_ptr<Predictor> {
        return std::shared_ptr<Predictor>(MakePredictor(name_or_file));
      }, py::arg("name_or_file"),
      "\"cv\", \"ca\", a shipped model's name (\"lstm-ngsim\", \"nio-sim\", ...) or a model file");

  m.def("register_variant",
        [](const std::string& name, py::object predictor_or_factory) {
          // An instance: the same predictor in every episode; a callable: called at each
          // episode's first step (under the GIL) for that episode's predictor.
          if (py::isinstance<Predictor>(predictor_or_factory)) {
            const std::shared_ptr<const Predictor> p = HeldPredictor(predictor_or_factory);
            RegisterVariant(name, [p](const ComparisonOptions&) -> MpcController::PredictorFactory {
              return [p](const EgoObservation&) { return p; };
            });
            std::lock_guard<std::mutex> lock(g_python_variants_mutex);
            g_python_variants.insert(name);
            return;
          }
          if (!PyCallable_Check(predictor_or_factory.ptr()))
            throw InvalidParameter("variant", "register_variant needs a safelane.Predictor or a callable returning one");
          auto factory = std::make_shared<HeldObject>(predictor_or_factory);
          RegisterVariant(name, [factory](const ComparisonOptions&) -> MpcController::PredictorFactory {
            return [factory](const EgoObservation&) -> std::shared_ptr<const Predictor> {
              py::gil_scoped_acquire gil;
              py::object made = factory->get()();
              if (!py::isinstance<Predictor>(made))
                throw std::invalid_argument("the factory of a registered variant must return a safelane.Predictor");
              return HeldPredictor(std::move(made));
            };
          });
          std::lock_guard<std::mutex> lock(g_python_variants_mutex);
          g_python_variants.insert(name);
        },
        py::arg("name"), py::arg("predictor_or_factory"),
        "Makes a Predictor (or a callable returning one per episode) the variant NAME of simulate and of the "
        "Monte-Carlo sweeps, like a built-in one");
  m.def("variant_names", &VariantNames, "Every registered variant: the built-ins, then those registered by code");
}

}  // namespace safelane::python
