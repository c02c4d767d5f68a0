// safelane._core: the compiled part of the Python package (docs/python.md). Each Bind* function
// is in the file of its module; this one has the errors, the configuration and the scenarios.
#include <pybind11/pybind11.h>

#include <algorithm>

#include "common.hpp"
#include "safelane/core/error.hpp"
#include "safelane/core/version.hpp"
#include "safelane/traffic/scenario.hpp"

namespace safelane::python {

namespace {
PyObject* g_invalid_parameter = nullptr;
PyObject* g_input_error = nullptr;
}  // namespace

void BindErrors(py::module_& m) {
  // safelane.InvalidParameter (a ValueError, with .field) and safelane.InputError (a ValueError,
  // with .file and .line): the library's exceptions with their messages.
  g_invalid_parameter = PyErr_NewExceptionWithDoc("safelane._core.InvalidParameter",
                                                  "A parameter or option is invalid; .field names it.", PyExc_ValueError, nullptr);
  g_input_error = PyErr_NewExceptionWithDoc("safelane._core.InputError",
                                            "An input file is malformed; .file and .line say where.", PyExc_ValueError, nullptr);
  m.add_object("InvalidParameter", py::handle(g_invalid_parameter));
  m.add_object("InputError", py::handle(g_input_error));
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InvalidParameter& e) {
      py::object exc = py::reinterpret_borrow<py::object>(g_invalid_parameter)(e.what());
      exc.attr("field") = e.field();
      PyErr_SetObject(g_invalid_parameter, exc.ptr());
    } catch (const InputError& e) {
      py::object exc = py::reinterpret_borrow<py::object>(g_input_error)(e.what());
      exc.attr("file") = e.file();
      exc.attr("line") = e.line();
      PyErr_SetObject(g_input_error, exc.ptr());
    }
  });
}

ConfigFile ConfigFromPython(const py::object& config, const std::vector<std::string>& reads) {
  if (config.is_none()) return ParseConfigText("{}", "<defaults>");
  ConfigFile f;
  if (py::isinstance<py::dict>(config)) {
    const std::string text = py::module_::import("json").attr("dumps")(config).cast<std::string>();
    f = ParseConfigText(text, "<config dict>");
  } else {
    f = LoadConfigFile(py::str(py::module_::import("os").attr("fspath")(config)).cast<std::string>());
  }
  // As `--config` (src/cli/common_options.hpp): a section the command would ignore would look
  // applied and silently not be; a result file records more than one command reads.
  if (!f.recorded)
    for (const std::string& name : f.SectionNames())
      if (std::find(reads.begin(), reads.end(), name) == reads.end()) {
        std::string list;
        for (const std::string& r : reads) list += (list.empty() ? "" : ", ") + r;
        throw InputError(f.path, 0, "section \"" + name + "\" is not read by this call (it reads " + list + ")");
      }
  return f;
}

ComparisonOptions ComparisonFromPython(const py::object& config, const py::object& models) {
  ComparisonOptions o;
  LoadConfigSection(ConfigFromPython(config, {"closed_loop"}), "closed_loop", o);
  if (!models.is_none()) o.models = models.cast<std::string>();
  o.Validate();
  return o;
}

void BindScenario(py::module_& m) {
  py::class_<HighwayParameters>(m, "Road", "The road of a scenario (HighwayParameters)")
      .def_readwrite("lane_count", &HighwayParameters::lane_count)
      .def_readwrite("lane_width_m", &HighwayParameters::lane_width_m)
      .def_readwrite("first_lane_center_y_m", &HighwayParameters::first_lane_center_y_m)
      .def_readwrite("reference_y_m", &HighwayParameters::reference_y_m);
  py::class_<EgoSpec>(m, "EgoSpec", "The ego's start and its target lane")
      .def_readwrite("lane", &EgoSpec::lane)
      .def_readwrite("x_m", &EgoSpec::x_m)
      .def_readwrite("speed_mps", &EgoSpec::speed_mps)
      .def_readwrite("desired_speed_mps", &EgoSpec::desired_speed_mps)
      .def_readwrite("target_lane", &EgoSpec::target_lane)
      .def_readwrite("target_lane_time_s", &EgoSpec::target_lane_time_s)
      .def_readwrite("vehicle", &EgoSpec::vehicle);
  py::class_<AgentSpec>(m, "AgentSpec", "A vehicle of the scenario's traffic")
      .def(py::init<>())
      .def_readwrite("id", &AgentSpec::id)
      .def_property(
          "type", [](const AgentSpec& a) { return std::string(ToString(a.type)); },
          [](AgentSpec& a, const std::string& t) { a.type = AgentTypeFromString(t); })
      .def_readwrite("lane", &AgentSpec::lane)
      .def_readwrite("dx_m", &AgentSpec::dx_m)
      .def_readwrite("speed_mps", &AgentSpec::speed_mps);
  py::class_<Scenario>(m, "Scenario",
                       "A scenario (docs/simulation.md): read and change its fields, validate() checks them with "
                       "the messages of the scenario files")
      .def(py::init([](const std::string& name_or_path) { return ResolveScenario(name_or_path); }),
           py::arg("name_or_path"), "A built-in scenario's name (lane-change, emergency-braking) or a scenario file")
      .def_static("builtin", &BuiltinScenario, py::arg("name"))
      .def_static("builtin_names", &BuiltinScenarioNames)
      .def_static("load", &LoadScenario, py::arg("path"))
      .def_static("from_json", &ParseScenarioText, py::arg("text"), py::arg("source") = "<string>")
      .def("to_json", &ScenarioToJsonText, "The scenario file's JSON text")
      .def("validate", &Scenario::Validate, "Throws InputError naming the source and the key")
      .def("sample", &SampleScenario, py::arg("seed"), "The member of the randomised family drawn with this seed")
      .def("copy", [](const Scenario& s) { return Scenario(s); })
      .def_readwrite("name", &Scenario::name)
      .def_readwrite("description", &Scenario::description)
      .def_readonly("source", &Scenario::source)
      .def_readwrite("duration_s", &Scenario::duration_s)
      .def_readwrite("time_step_s", &Scenario::time_step_s)
      .def_readonly("seed", &Scenario::seed)
      .def_readonly("member", &Scenario::member)
      .def_readwrite("road", &Scenario::road)
      .def_readwrite("ego", &Scenario::ego)
      .def_property(
          "agents",
          [](py::object self) {  // references into the scenario: s.agents[0].speed_mps = 20 changes it
            Scenario& s = self.cast<Scenario&>();
            py::list out;
            for (AgentSpec& a : s.agents) out.append(py::cast(&a, py::return_value_policy::reference_internal, self));
            return out;
          },
          [](Scenario& s, const std::vector<AgentSpec>& agents) { s.agents = agents; })
      .def_property_readonly("has_family", [](const Scenario& s) { return s.family.has_value(); })
      .def("__repr__", [](const Scenario& s) {
        return "<safelane.Scenario " + s.name + ": " + std::to_string(s.agents.size()) + " agents, " +
               std::to_string(s.duration_s) + " s>";
      });
}

}  // namespace safelane::python

PYBIND11_MODULE(_core, m) {
  namespace sp = safelane::python;
  m.doc() = "safelane's C++ library: scenarios, simulate, variants, Monte-Carlo sweeps, predictors, the MPC";
  m.attr("__version__") = safelane::GetBuildInfo().version;
  sp::BindErrors(m);
  sp::BindScenario(m);
  sp::BindPrediction(m);
  sp::BindExperiment(m);
  sp::BindDataset(m);
  sp::BindControl(m);
}
