#include "experiment/config_json.hpp"

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <type_traits>
#include <utility>

#include "safelane/core/error.hpp"
#include "safelane/dynamics/tyre.hpp"
#include "safelane/traffic/scenario.hpp"
#include "core/strict_json.hpp"

namespace safelane {

namespace {

using nlohmann::json;

// Each struct lists its fields once, in its VisitFields (safelane/core/fields.hpp): the Writer
// turns them into JSON, the Reader reads them back (and rejects the members it was not asked for).
template <typename E>
using EnumNames = FieldEnumNames<E>;

// ---- values -> JSON
json ToJ(double x) {
  if (std::isnan(x)) return "nan";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  return x;
}
json ToJ(int x) { return x; }
json ToJ(long x) { return x; }
json ToJ(std::uint64_t x) { return x; }
json ToJ(bool x) { return x; }
json ToJ(const std::string& x) { return x; }
template <typename T>
json ToJ(const std::vector<std::pair<std::string, T>>& x) {
  json j = json::object();
  for (const auto& [k, v] : x) j[k] = ToJ(v);
  return j;
}
template <typename T>
json ToJ(const T& x);  // a struct: its Fields

// ---- JSON -> values; errors name the dotted key
void FromJ(const json& j, double& x, const std::string& key) {
  if (j.is_number()) {
    x = j.get<double>();
    return;
  }
  if (j.is_string()) {
    const std::string s = j.get<std::string>();
    if (s == "inf" || s == "+inf" || s == "infinity") {
      x = std::numeric_limits<double>::infinity();
      return;
    }
    if (s == "-inf" || s == "-infinity") {
      x = -std::numeric_limits<double>::infinity();
      return;
    }
  }
  throw InvalidParameter(key, "must be a number (or \"inf\", \"-inf\"), got " + j.dump());
}
template <typename I>
void FromInteger(const json& j, I& x, const std::string& key) {
  if (!j.is_number_integer()) throw InvalidParameter(key, "must be an integer, got " + j.dump());
  if (j.is_number_unsigned()) {
    const auto u = j.get<std::uint64_t>();
    if (u > static_cast<std::uint64_t>(std::numeric_limits<I>::max()))
      throw InvalidParameter(key, "is out of range, got " + j.dump());
    x = static_cast<I>(u);
    return;
  }
  const auto v = j.get<std::int64_t>();
  if (std::is_unsigned_v<I> && v < 0) throw InvalidParameter(key, "must not be negative, got " + j.dump());
  if (v < static_cast<std::int64_t>(std::numeric_limits<I>::min()) ||
      (!std::is_unsigned_v<I> && v > static_cast<std::int64_t>(std::numeric_limits<I>::max())))
    throw InvalidParameter(key, "is out of range, got " + j.dump());
  x = static_cast<I>(v);
}
void FromJ(const json& j, int& x, const std::string& key) { FromInteger(j, x, key); }
void FromJ(const json& j, long& x, const std::string& key) { FromInteger(j, x, key); }
void FromJ(const json& j, std::uint64_t& x, const std::string& key) { FromInteger(j, x, key); }
void FromJ(const json& j, bool& x, const std::string& key) {
  if (!j.is_boolean()) throw InvalidParameter(key, "must be true or false, got " + j.dump());
  x = j.get<bool>();
}
void FromJ(const json& j, std::string& x, const std::string& key) {
  if (!j.is_string()) throw InvalidParameter(key, "must be a string, got " + j.dump());
  x = j.get<std::string>();
}
template <typename T>
void FromJ(const json& j, std::vector<std::pair<std::string, T>>& x, const std::string& key) {
  if (!j.is_object()) throw InvalidParameter(key, "must be an object of option names and values");
  x.clear();
  for (const auto& [k, v] : j.items()) {
    T value{};
    FromJ(v, value, key + "." + k);
    x.emplace_back(k, value);
  }
}
template <typename T>
void FromJ(const json& j, T& x, const std::string& key);  // a struct: its Fields

struct Writer {
  json j = json::object();
  template <typename T>
  void operator()(const char* name, const T& x) {
    j[name] = ToJ(x);
  }
  template <typename E>
  void Enum(const char* name, const E& x, const EnumNames<E>& names) {
    for (const auto& [n, e] : names)
      if (e == x) {
        j[name] = n;
        return;
      }
    j[name] = nullptr;
  }
  void Skip(const char*) {}
};

struct Reader {
  detail::StrictJsonObject object;
  std::string key;
  template <typename T>
  void operator()(const char* name, T& x) {
    if (const json* v = object.Find(name)) FromJ(*v, x, key + "." + name);
  }
  template <typename E>
  void Enum(const char* name, E& x, const EnumNames<E>& names) {
    const json* it = object.Find(name);
    if (!it) return;
    std::string list;
    for (const auto& [n, e] : names) {
      if (it->is_string() && it->get<std::string>() == n) {
        x = e;
        return;
      }
      list += (list.empty() ? "" : ", ") + std::string(n);
    }
    throw InvalidParameter(key + "." + name, "expected one of " + list + "; got " + it->dump());
  }
  void Skip(const char*) {}
  void Finish() const {
    if (const auto unknown = object.FirstUnknownKey()) throw InvalidParameter(key + "." + *unknown, "unknown key");
  }
};

template <typename T>
json ToJ(const T& x) {
  Writer w;
  T::VisitFields(w, x);
  return w.j;
}
template <typename T>
void FromJ(const json& j, T& x, const std::string& key) {
  if (!j.is_object()) throw InvalidParameter(key, "must be an object, got " + j.dump());
  Reader r{detail::StrictJsonObject(j), key};
  T::VisitFields(r, x);
  r.Finish();
}

// ---- validation of a loaded section, with the section's name as the prefix
void ValidateAs(const VehicleParameters& p, const std::string& k) { p.Validate(k); }
void ValidateAs(const GippsParameters& p, const std::string& k) { p.Validate(k); }
void ValidateAs(const RssParameters& p, const std::string& k) { p.Validate(k); }
void ValidateAs(const RaiParameters& p, const std::string& k) { p.Validate(k); }
void ValidateAs(const LaneChangePlannerParameters& p, const std::string& k) { p.Validate(k); }
void ValidateAs(const IpoptSettings& p, const std::string& k) { p.Validate(k); }
void ValidateAs(const MpcSettings& p, const std::string& k) { p.Validate(k); }
void ValidateAs(const ComparisonOptions& p, const std::string& k) {
  p.Validate(k);
  p.episode.observer.Validate(k + ".episode.observer");
  p.episode.plant.Validate(k + ".episode.plant");
}
void ValidateAs(const TrainOptions& p, const std::string& k) { p.Validate(k); }
void ValidateAs(const ProtocolOptions& p, const std::string& k) { p.Validate(k); }

// Section name -> how to check it against its defaults.
template <typename T>
void CheckSection(const ConfigFile& f, const std::string& section, T defaults) {
  LoadConfigSection(f, section, defaults);
}

void CheckAllSections(const ConfigFile& f) {
  const json& root = ConfigRoot(f);
  if (!root.is_object()) throw InputError(f.path, 0, "a configuration file must be a JSON object of sections");
  for (const auto& item : root.items()) {
    const std::string& s = item.key();
    if (s == "closed_loop") CheckSection(f, s, ComparisonOptions{});
    else if (s == "ipopt") CheckSection(f, s, IpoptSettings{});
    else if (s == "train") CheckSection(f, s, TrainOptions{});
    else if (s == "protocol") CheckSection(f, s, ProtocolOptions{});
    else if (s == "vehicle") CheckSection(f, s, VehicleParameters::Bmw320i());
    else if (s == "truck") CheckSection(f, s, VehicleParameters::RigidTruck());
    else if (s == "gipps") CheckSection(f, s, GippsParameters{});
    else if (s == "rss") CheckSection(f, s, RssParameters{});
    else if (s == "rai") CheckSection(f, s, RaiParameters{});
    else if (s == "planner") CheckSection(f, s, LaneChangePlannerParameters{});
    else if (s == "mpc") CheckSection(f, s, MpcSettings{});
    else
      throw InputError(f.path, 0,
                       s + ": unknown section (closed_loop, ipopt, train, protocol, vehicle, truck, gipps, rss, rai, "
                           "planner, mpc; scenarios are separate files given with --scenario)");
  }
}

}  // namespace

#define SAFELANE_CONFIG_IO(Type)                                                                       \
  nlohmann::json ConfigToJson(const Type& p) { return ToJ(p); }                                       \
  void ConfigFromJson(const nlohmann::json& j, Type& out, const std::string& key) { FromJ(j, out, key); } \
  template bool LoadConfigSection<Type>(const ConfigFile&, const std::string&, Type&);

template <typename T>
bool LoadConfigSection(const ConfigFile& file, const std::string& section, T& out) {
  const json& root = ConfigRoot(file);
  const auto it = root.find(section);
  if (it == root.end()) return false;
  try {
    T value = out;
    FromJ(*it, value, section);
    ValidateAs(value, section);
    out = value;
  } catch (const InvalidParameter& e) {
    throw InputError(file.path, 0, e.what());
  } catch (const json::exception& e) {  // a value JSON cannot convert to the field's type
    throw InputError(file.path, 0, section + ": " + e.what());
  }
  return true;
}

SAFELANE_CONFIG_IO(VehicleParameters)
SAFELANE_CONFIG_IO(GippsParameters)
SAFELANE_CONFIG_IO(RssParameters)
SAFELANE_CONFIG_IO(RaiParameters)
SAFELANE_CONFIG_IO(LaneChangePlannerParameters)
SAFELANE_CONFIG_IO(IpoptSettings)
SAFELANE_CONFIG_IO(MpcSettings)
SAFELANE_CONFIG_IO(ComparisonOptions)
SAFELANE_CONFIG_IO(TrainOptions)
SAFELANE_CONFIG_IO(ProtocolOptions)
#undef SAFELANE_CONFIG_IO

nlohmann::json ConfigToJson(const TyreParameters& p) { return ToJ(p); }
void ConfigFromJson(const nlohmann::json& j, TyreParameters& out, const std::string& key) { FromJ(j, out, key); }
nlohmann::json ConfigToJson(const MpcControllerOptions& p) { return ToJ(p); }
void ConfigFromJson(const nlohmann::json& j, MpcControllerOptions& out, const std::string& key) { FromJ(j, out, key); }
nlohmann::json ConfigToJson(const EpisodeOptions& p) { return ToJ(p); }
void ConfigFromJson(const nlohmann::json& j, EpisodeOptions& out, const std::string& key) { FromJ(j, out, key); }

const std::vector<std::string>& ConfigSectionNames() {
  static const std::vector<std::string> names = {"closed_loop", "ipopt", "train",  "protocol", "vehicle", "truck",
                                                 "gipps",       "rss",   "rai",    "planner",  "mpc",     "scenario"};
  return names;
}

nlohmann::json DefaultConfig(const std::string& section) {
  if (section == "all") {
    json all = json::object();
    for (const std::string& s : ConfigSectionNames())
      if (s != "scenario") all[s] = DefaultConfig(s)[s];
    return all;
  }
  if (section == "scenario") return json::parse(BuiltinScenarioText("lane-change"));
  json v;
  if (section == "closed_loop") v = ToJ(ComparisonOptions{});
  else if (section == "ipopt") v = ToJ(IpoptSettings{});
  else if (section == "train") v = ToJ(TrainOptions{});
  else if (section == "protocol") v = ToJ(ProtocolOptions{});
  else if (section == "vehicle") v = ToJ(VehicleParameters::Bmw320i());
  else if (section == "truck") v = ToJ(VehicleParameters::RigidTruck());
  else if (section == "gipps") v = ToJ(GippsParameters{});
  else if (section == "rss") v = ToJ(RssParameters{});
  else if (section == "rai") v = ToJ(RaiParameters{});
  else if (section == "planner") v = ToJ(LaneChangePlannerParameters{});
  else if (section == "mpc") v = ToJ(MpcSettings{});
  else {
    std::string list;
    for (const std::string& s : ConfigSectionNames()) list += s + ", ";
    throw InvalidParameter("section", "unknown section \"" + section + "\" (" + list + "all)");
  }
  return json{{section, v}};
}

const json& ConfigRoot(const ConfigFile& file) {
  static const json kEmpty = json::object();
  return file.sections ? file.sections->root : kEmpty;
}

ConfigFile ConfigFileOf(const std::string& path, json root) {
  ConfigFile f;
  f.path = path;
  f.sections = std::make_shared<const ConfigSections>(ConfigSections{std::move(root)});
  return f;
}

bool ConfigFile::Has(const std::string& section) const { return ConfigRoot(*this).contains(section); }

std::vector<std::string> ConfigFile::SectionNames() const {
  std::vector<std::string> names;
  const json& root = ConfigRoot(*this);
  if (root.is_object())
    for (const auto& item : root.items()) names.push_back(item.key());
  return names;
}

std::string DefaultConfigText(const std::string& section) { return DefaultConfig(section).dump(2); }

// A plain configuration file, or the configuration recorded in a result or a model file.
ConfigFile ParseConfigText(const std::string& text, const std::string& source) {
  json root = detail::ParseJsonText(text, source);
  bool recorded = false;
  if (root.is_object() && root.contains("config") && root.contains("provenance")) {  // a result file
    json cfg = root["config"];
    if (!cfg.is_object()) throw InputError(source, 0, "config: the recorded configuration must be an object");
    root = std::move(cfg);
    recorded = true;
  } else if (root.is_object() && root.contains("content") && root["content"].is_object() &&
             root["content"].contains("training") && root["content"]["training"].is_object()) {
    // A model file (prediction/model.hpp): the training record's configuration.
    const json& training = root["content"]["training"];
    if (!training.contains("config") || !training["config"].is_object())
      throw InputError(source, 0, "content.training.config: this model file records no configuration (trained before it was recorded)");
    root = json(training["config"]);
    recorded = true;
  }
  ConfigFile f = ConfigFileOf(source, std::move(root));
  f.recorded = recorded;
  try {
    CheckAllSections(f);
  } catch (const json::exception& e) {
    throw InputError(source, 0, e.what());
  }
  return f;
}

ConfigFile LoadConfigFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path, 0, "cannot open the configuration file");
  std::stringstream ss;
  ss << in.rdbuf();
  return ParseConfigText(ss.str(), path);
}

}  // namespace safelane
