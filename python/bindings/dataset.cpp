// The NGSIM protocol's data sets from Python: tracks, windows and the network tensors of the
// C++ training (MakeWindowTensors), so a model trained in Python sees exactly the C++ windows;
// and Evaluate on any predictor.
#include <chrono>

#include "common.hpp"
#include "safelane/core/error.hpp"
#include "safelane/prediction/dataset.hpp"
#include "safelane/prediction/evaluation.hpp"
#include "safelane/prediction/training.hpp"

namespace safelane::python {

namespace {

int SplitFromName(const std::string& name) {
  if (name == "train") return static_cast<int>(Split::kTrain);
  if (name == "validation") return static_cast<int>(Split::kValidation);
  if (name == "test") return static_cast<int>(Split::kTest);
  if (name == "all") return -1;
  throw InvalidParameter("split", "must be train, validation, test or all, got \"" + name + "\"");
}

template <typename T>
py::array_t<T> Array(const std::vector<T>& v) {
  return py::array_t<T>(static_cast<py::ssize_t>(v.size()), v.data());
}

ProtocolOptions ProtocolFromPython(const py::object& config) {
  ProtocolOptions o;
  LoadConfigSection(ConfigFromPython(config, {"protocol"}), "protocol", o);
  return o;
}

}  // namespace

void BindDataset(py::module_& m) {
  py::class_<Dataset, std::shared_ptr<Dataset>>(m, "Dataset",
                                                "NGSIM tracks at the protocol's 5 Hz, their windows and splits "
                                                "(docs/data.md, docs/prediction.md)")
      .def_readonly("source", &Dataset::source)
      .def_property_readonly("track_count", [](const Dataset& d) { return d.tracks.size(); })
      .def_property_readonly("window_count", [](const Dataset& d) { return d.windows.size(); })
      .def_property_readonly("sample_period_s", [](const Dataset& d) { return d.options.sample_period_s(); })
      .def_property_readonly("history_steps", [](const Dataset& d) { return d.options.history_steps; })
      .def_property_readonly("future_steps", [](const Dataset& d) { return d.options.future_steps; })
      .def("select",
           [](const Dataset& d, const std::string& split, bool need_future, bool need_label) {
             return Array(d.Select(SplitFromName(split), need_future, need_label));
           },
           py::arg("split") = "all", py::arg("need_future") = true, py::arg("need_label") = false,
           "Indices of the windows of a split (train, validation, test, all) with the requirements, as training selects them")
      .def("windows",
           [](const Dataset& d) {
             std::vector<int> track, present, has_future, label, label_known;
             std::vector<double> to_change, since_change;
             for (const Window& w : d.windows) {
               track.push_back(w.track);
               present.push_back(w.present);
               has_future.push_back(w.has_future);
               label.push_back(static_cast<int>(w.label));
               label_known.push_back(w.label_known);
               to_change.push_back(w.time_to_change_s);
               since_change.push_back(w.time_since_change_s);
             }
             py::dict out;
             out["track"] = Array(track);
             out["present"] = Array(present);
             out["has_future"] = py::array(Array(has_future)).attr("astype")("bool");
             out["label"] = Array(label);
             out["label_known"] = py::array(Array(label_known)).attr("astype")("bool");
             out["time_to_change_s"] = Array(to_change);
             out["time_since_change_s"] = Array(since_change);
             return out;
           },
           "Every window: its track and present sample, whether the future exists, the manoeuvre label "
           "(0 keep, 1 left, 2 right) and whether it is known, the times to and since a lane change")
      .def("track",
           [](const Dataset& d, std::size_t i) {
             if (i >= d.tracks.size()) throw py::index_error("track index out of range");
             const ProcessedTrack& t = d.tracks[i];
             py::array_t<double> samples({static_cast<py::ssize_t>(t.samples.size()), py::ssize_t{8}});
             auto r = samples.mutable_unchecked<2>();
             for (std::size_t k = 0; k < t.samples.size(); ++k) {
               const HistorySample& h = t.samples[k];
               const double row[8] = {h.state.t_s,       h.state.x_m,        h.state.y_m,  h.state.heading_rad,
                                      h.state.speed_mps, h.state.accel_mps2, h.leader_gap_m, h.leader_speed_mps};
               for (int c = 0; c < 8; ++c) r(static_cast<py::ssize_t>(k), c) = row[c];
             }
             py::dict out;
             out["vehicle_id"] = t.vehicle_id;
             out["length_m"] = t.geometry.length_m;
             out["width_m"] = t.geometry.width_m;
             out["split"] = ToString(t.split);
             out["samples"] = samples;
             out["frames"] = Array(t.frames);
             return out;
           },
           py::arg("index"),
           "One track: vehicle_id, length_m, width_m, split, samples (n, 8): t_s, x_m, y_m, heading_rad, speed_mps, "
           "accel_mps2, leader_gap_m, leader_speed_mps; frames")
      .def("tensors",
           [](const Dataset& d, const py::object& windows, const std::string& split, bool need_label) {
             const std::vector<int> ids = windows.is_none() ? d.Select(SplitFromName(split), true, need_label)
                                                            : windows.cast<std::vector<int>>();
             for (int w : ids)
               if (w < 0 || static_cast<std::size_t>(w) >= d.windows.size() || !d.windows[static_cast<std::size_t>(w)].has_future)
                 throw InvalidParameter("windows", "window " + std::to_string(w) + " does not exist or has no future");
             WindowTensors t;
             {
               py::gil_scoped_release release;
               t = MakeWindowTensors(d, ids, d.options.history_steps, d.options.future_steps);
             }
             const auto n = static_cast<py::ssize_t>(ids.size());
             const py::ssize_t steps = d.options.history_steps, future = d.options.future_steps;
             // Eigen's column-major columns are windows: (features x steps) step-major per column,
             // i.e. C-order (N, steps, features); the residuals (N, future, 2).
             py::array_t<float> history({n, steps, static_cast<py::ssize_t>(kFeatureCount)});
             py::array_t<float> residual({n, future, py::ssize_t{2}});
             std::copy(t.history.data(), t.history.data() + t.history.size(), history.mutable_data());
             std::copy(t.residual.data(), t.residual.data() + t.residual.size(), residual.mutable_data());
             py::dict out;
             out["windows"] = Array(ids);
             out["history"] = history;
             out["residual"] = residual;
             out["labels"] = Array(t.labels);
             out["feature_names"] = std::vector<std::string>(FeatureNames().begin(), FeatureNames().end());
             return out;
           },
           py::arg("windows") = py::none(), py::arg("split") = "train", py::arg("need_label") = false,
           "The network inputs and targets of the C++ training (MakeWindowTensors) for the windows (default: the "
           "split's windows with a future): history (N, history_steps, 9) raw features (feature_names), residual "
           "(N, future_steps, 2): the future position less the constant-velocity extrapolation [m], labels (N,)");

  m.def("load_dataset",
        [](const std::string& path, const py::object& protocol) {
          const ProtocolOptions o = ProtocolFromPython(protocol);
          py::gil_scoped_release release;
          return std::make_shared<Dataset>(LoadDataset(path, o));
        },
        py::arg("path"), py::arg("config") = py::none(),
        "An NGSIM data set: a folder of the metric subset or an official export file, with the protocol of "
        "config's protocol section (a file or a dict; default: the documented protocol)");

  m.def("evaluate_text",
        [](const Predictor& predictor, const Dataset& data, const std::string& split, const std::vector<double>& horizons_s,
           int shard_index, int shard_count) {
          EvaluationOptions o;
          o.horizons_s = horizons_s;
          o.shard_index = shard_index;
          o.shard_count = shard_count;
          const int s = SplitFromName(split);
          py::gil_scoped_release release;  // a Python predictor takes the GIL back
          return EvaluationToJsonText(Evaluate(predictor, data, s, o));
        },
        py::arg("predictor"), py::arg("dataset"), py::arg("split"), py::arg("horizons_s"), py::arg("shard_index"),
        py::arg("shard_count"));
}

}  // namespace safelane::python
