#pragma once
// The JSON of the configuration files (safelane/experiment/config.hpp): each parameter struct
// to and from its section, the default files, and the parsed sections of a ConfigFile. Private
// to src/ (and the tests): nlohmann/json stays out of the public headers.
#include <nlohmann/json.hpp>
#include <string>

#include "safelane/experiment/config.hpp"

namespace safelane {

struct ConfigSections {
  nlohmann::json root;  ///< the sections, a JSON object
};

/// The sections of a parsed file (an empty object for a default-constructed ConfigFile).
const nlohmann::json& ConfigRoot(const ConfigFile& file);
/// A ConfigFile of the sections `root` (not checked: LoadConfigSection checks what it reads);
/// `path` names it in errors.
ConfigFile ConfigFileOf(const std::string& path, nlohmann::json root);

/// JSON of each parameter struct (every field, in declaration order).
nlohmann::json ConfigToJson(const VehicleParameters& p);
nlohmann::json ConfigToJson(const TyreParameters& p);
nlohmann::json ConfigToJson(const GippsParameters& p);
nlohmann::json ConfigToJson(const RssParameters& p);
nlohmann::json ConfigToJson(const RaiParameters& p);
nlohmann::json ConfigToJson(const LaneChangePlannerParameters& p);
nlohmann::json ConfigToJson(const IpoptSettings& p);
nlohmann::json ConfigToJson(const MpcSettings& p);
nlohmann::json ConfigToJson(const MpcControllerOptions& p);
nlohmann::json ConfigToJson(const EpisodeOptions& p);  ///< without the on_step hook and `record`
nlohmann::json ConfigToJson(const ComparisonOptions& p);
nlohmann::json ConfigToJson(const TrainOptions& p);    ///< without checkpoint_path and resume (command-line only)
nlohmann::json ConfigToJson(const ProtocolOptions& p);

/// Reads the members present in `j` into `out` (absent members keep their value). An unknown
/// member or a value of the wrong type throws InvalidParameter naming `key` + ".member"; the
/// values are not validated here (LoadConfigSection does that).
void ConfigFromJson(const nlohmann::json& j, VehicleParameters& out, const std::string& key = "vehicle");
void ConfigFromJson(const nlohmann::json& j, TyreParameters& out, const std::string& key = "tyre");
void ConfigFromJson(const nlohmann::json& j, GippsParameters& out, const std::string& key = "gipps");
void ConfigFromJson(const nlohmann::json& j, RssParameters& out, const std::string& key = "rss");
void ConfigFromJson(const nlohmann::json& j, RaiParameters& out, const std::string& key = "rai");
void ConfigFromJson(const nlohmann::json& j, LaneChangePlannerParameters& out, const std::string& key = "planner");
void ConfigFromJson(const nlohmann::json& j, IpoptSettings& out, const std::string& key = "ipopt");
void ConfigFromJson(const nlohmann::json& j, MpcSettings& out, const std::string& key = "mpc");
void ConfigFromJson(const nlohmann::json& j, MpcControllerOptions& out, const std::string& key = "controller");
void ConfigFromJson(const nlohmann::json& j, EpisodeOptions& out, const std::string& key = "episode");
void ConfigFromJson(const nlohmann::json& j, ComparisonOptions& out, const std::string& key = "closed_loop");
void ConfigFromJson(const nlohmann::json& j, TrainOptions& out, const std::string& key = "train");
void ConfigFromJson(const nlohmann::json& j, ProtocolOptions& out, const std::string& key = "protocol");

/// The complete default file of a section (`{"<section>": {...}}`), or of all sections;
/// "scenario" gives the scenario file itself. Throws InvalidParameter for another name.
nlohmann::json DefaultConfig(const std::string& section);

}  // namespace safelane
