#pragma once
// Configuration files (docs/configuration.md): every tunable of the toolkit's parameter structs
// as JSON, with the structs' defaults as the documented defaults. A configuration file is one
// JSON object whose members are sections:
//
//   closed_loop  ComparisonOptions: predictor models, MPC controller (MPC settings with weights,
//                bounds, keep-out constraints with their Gipps parameters, Ipopt options), the
//                lane-change planner, the decision layer, the episode (observer, plant with its
//                tyre model and CVODE options); read by `simulate` and `benchmark closed-loop`
//   ipopt        IpoptSettings overrides for both problems of `benchmark nmpc`
//   train        TrainOptions (architecture, Adam, epochs, ...); read by `train`
//   protocol     ProtocolOptions (NGSIM windows and splits); read by `train` and `evaluate`
//   vehicle, truck, gipps, rss, rai, planner, mpc
//                the parameter sets on their own, for programs that use the library
//                (LoadConfigSection); the closed loop reads its copies from closed_loop
//
// Reading is strict: a key that the struct does not have, a value of the wrong type and a value
// that the struct's Validate() rejects are InputErrors naming the file and the dotted key
// ("cfg.json: closed_loop.controller.mpc.weights.heading: must be non-negative"). Keys that a
// file leaves out keep the value they had before (the defaults, or what an earlier layer set),
// so a file needs only the values it changes. Infinite values are written as the strings "inf"
// and "-inf" (JSON has no infinity); numbers are written with enough digits to read back
// identically, so defaults -> file -> load gives the same structs.
#include <memory>
#include <string>
#include <vector>

#include "safelane/control/mpc.hpp"
#include "safelane/dynamics/vehicle_parameters.hpp"
#include "safelane/planning/lane_change_planner.hpp"
#include "safelane/prediction/dataset.hpp"
#include "safelane/prediction/training.hpp"
#include "safelane/safety/gipps.hpp"
#include "safelane/safety/risk.hpp"
#include "safelane/safety/rss.hpp"
#include "safelane/experiment/comparison.hpp"

namespace safelane {

/// The sections a configuration file can have (and "all" for `config --defaults`). The JSON of
/// each parameter struct (ConfigToJson, ConfigFromJson, DefaultConfig) is in
/// src/experiment/config_json.hpp: nlohmann/json stays out of the public headers.
const std::vector<std::string>& ConfigSectionNames();
/// The complete default file of a section (`{"<section>": {...}}`, indented JSON text), or of
/// all sections; "scenario" gives the scenario file itself. Throws InvalidParameter for another name.
std::string DefaultConfigText(const std::string& section);

/// The parsed sections of a configuration file (defined in src/experiment/config_json.hpp).
struct ConfigSections;

/// A parsed configuration file. A result file of the toolkit (simulate's summary.json, the
/// benchmarks' and evaluate's JSON) records its effective configuration in a "config" member:
/// given such a file, the configuration is that member, so a result reruns with
/// `--config result.json`.
struct ConfigFile {
  std::string path;      ///< for error messages
  bool recorded = false; ///< the configuration recorded in a result or model file (not a plain configuration file)
  std::shared_ptr<const ConfigSections> sections;
  bool Has(const std::string& section) const;
  std::vector<std::string> SectionNames() const;
};

/// Reads and checks a configuration file: a missing file, bad JSON, an unknown section, an
/// unknown key or a value out of range in any section is an InputError naming the file (and the
/// line, for bad JSON) and the dotted key.
ConfigFile LoadConfigFile(const std::string& path);
ConfigFile ParseConfigText(const std::string& text, const std::string& source);

/// Applies the section `section` of `file` (if present) onto `out` and validates the result with
/// the struct's Validate(section); errors are InputErrors naming the file and the key.
/// Returns whether the section was present.
template <typename T>
bool LoadConfigSection(const ConfigFile& file, const std::string& section, T& out);

}  // namespace safelane
