#pragma once
// Shared by the binding files of safelane._core (docs/python.md): conversions only.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>
#include <string>

#include "safelane/experiment/comparison.hpp"
#include "safelane/experiment/config.hpp"

namespace safelane::python {

namespace py = pybind11;

/// A Python object held from C++ code that may run without the GIL: copies of the holder share
/// one reference (no reference counting without the GIL); the last one drops it under the GIL,
/// or leaks it once the interpreter has been finalised (static destructors at exit).
class HeldObject {
 public:
  explicit HeldObject(py::object o) : object_(std::move(o)) {}
  HeldObject(const HeldObject&) = delete;
  HeldObject& operator=(const HeldObject&) = delete;
  ~HeldObject() {
    if (!Py_IsInitialized()) {
      object_.release();
      return;
    }
    py::gil_scoped_acquire gil;
    object_ = py::object();
  }
  const py::object& get() const { return object_; }

 private:
  py::object object_;
};

/// A configuration given from Python: None (the defaults), a path (str or os.PathLike) or a dict
/// of sections ({"closed_loop": {...}}), read as `--config` reads a file. Plain configurations
/// may hold only the sections in `reads` (the command's message), as on the command line.
ConfigFile ConfigFromPython(const py::object& config, const std::vector<std::string>& reads);
/// The closed loop's options of `config` (its closed_loop section over the defaults) and `models`.
ComparisonOptions ComparisonFromPython(const py::object& config, const py::object& models);

/// Whether variant `name` was registered from Python (its predictor runs Python code).
bool IsPythonVariant(const std::string& name);

/// Tracks from a forecast array (vehicles, times, 4 or 5: x_m, y_m, heading_rad, speed_mps
/// [, accel_mps2]) with the vehicles' ids and footprints; `what` names the array in the error.
std::vector<VehicleTrack> TracksFromArray(const std::vector<int>& ids, const std::vector<VehicleGeometry>& geometries,
                                          const std::vector<double>& times, const py::object& array, const std::string& what);

void BindErrors(py::module_& m);
void BindScenario(py::module_& m);
void BindPrediction(py::module_& m);
void BindExperiment(py::module_& m);
void BindDataset(py::module_& m);
void BindControl(py::module_& m);

}  // namespace safelane::python
