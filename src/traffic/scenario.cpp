#include "traffic/scenario_json.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "safelane/core/error.hpp"
#include "core/strict_json.hpp"

namespace safelane {

namespace {

using nlohmann::json;

// The JSON text of scenarios/*.json, embedded at configure time (src/traffic/CMakeLists.txt).
#include "builtin_scenarios.inc"

std::string Show(double v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

// Reads one JSON object (detail::StrictJsonObject); Finish() rejects the keys never asked for.
class Reader {
 public:
  Reader(const json& j, std::string path, const std::string& source) : object_(j), path_(std::move(path)), source_(source) {
    if (!object_.json().is_object()) Fail("", "must be an object");
  }
  [[noreturn]] void Fail(const std::string& key, const std::string& why) const {
    throw InputError(source_, 0, Key(key) + ": " + why);
  }
  std::string Key(const std::string& key) const {
    if (key.empty()) return path_.empty() ? "(top level)" : path_;
    return path_.empty() ? key : path_ + "." + key;
  }
  const std::string& source() const { return source_; }
  bool Has(const std::string& key) const { return object_.json().contains(key); }
  const json* Get(const std::string& key) { return object_.Find(key); }
  double Number(const std::string& key, double def, double lo, double hi) {
    const json* v = Get(key);
    if (!v) return def;
    return Check(key, *v, lo, hi);
  }
  double RequiredNumber(const std::string& key, double lo, double hi) {
    const json* v = Get(key);
    if (!v) Fail(key, "is required");
    return Check(key, *v, lo, hi);
  }
  int Int(const std::string& key, int def, int lo, int hi) {
    const json* v = Get(key);
    if (!v) return def;
    return CheckInt(key, *v, lo, hi);
  }
  int RequiredInt(const std::string& key, int lo, int hi) {
    const json* v = Get(key);
    if (!v) Fail(key, "is required");
    return CheckInt(key, *v, lo, hi);
  }
  std::string String(const std::string& key, const std::string& def, bool required = false) {
    const json* v = Get(key);
    if (!v) {
      if (required) Fail(key, "is required");
      return def;
    }
    if (!v->is_string()) Fail(key, "must be a string");
    return v->get<std::string>();
  }
  bool Bool(const std::string& key, bool def) {
    const json* v = Get(key);
    if (!v) return def;
    if (!v->is_boolean()) Fail(key, "must be true or false");
    return v->get<bool>();
  }
  std::optional<UniformRange> Range(const std::string& key, double lo, double hi) {
    const json* v = Get(key);
    if (!v) return std::nullopt;
    if (!v->is_array() || v->size() != 2 || !(*v)[0].is_number() || !(*v)[1].is_number())
      Fail(key, "must be [min, max]");
    UniformRange r{(*v)[0].get<double>(), (*v)[1].get<double>()};
    if (!(r.min >= lo && r.max <= hi) || r.max < r.min)
      Fail(key, "must satisfy " + Show(lo) + " <= min <= max <= " + Show(hi) + ", got [" + Show(r.min) + ", " +
                    Show(r.max) + "]");
    return r;
  }
  void Finish() const {
    if (const auto unknown = object_.FirstUnknownKey()) Fail(*unknown, "unknown key");
  }

 private:
  double Check(const std::string& key, const json& v, double lo, double hi) const {
    if (!v.is_number()) Fail(key, "must be a number");
    const double x = v.get<double>();
    if (!std::isfinite(x) || x < lo || x > hi)
      Fail(key, "must be in [" + Show(lo) + ", " + Show(hi) + "], got " + Show(x));
    return x;
  }
  int CheckInt(const std::string& key, const json& v, int lo, int hi) const {
    if (!v.is_number_integer()) Fail(key, "must be an integer");
    const long long x = v.get<long long>();
    if (x < lo || x > hi)
      Fail(key, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + std::to_string(x));
    return static_cast<int>(x);
  }
  detail::StrictJsonObject object_;
  std::string path_;
  const std::string& source_;
};

DriverParameters ParseDriver(Reader& r, AgentType type, double speed_mps) {
  DriverParameters d = DriverDistribution::For(type).Nominal();
  d.idm.desired_speed_mps = r.Number("desired_speed_mps", std::max(speed_mps, 1.0), 0.5, 70.0);
  d.idm.time_headway_s = r.Number("time_headway_s", d.idm.time_headway_s, 0.1, 5.0);
  d.idm.min_gap_m = r.Number("min_gap_m", d.idm.min_gap_m, 0.0, 20.0);
  d.idm.max_accel_mps2 = r.Number("max_accel_mps2", d.idm.max_accel_mps2, 0.05, 10.0);
  d.idm.comfortable_decel_mps2 = r.Number("comfortable_decel_mps2", d.idm.comfortable_decel_mps2, 0.05, 10.0);
  d.idm.exponent = r.Number("exponent", d.idm.exponent, 1.0, 10.0);
  d.mobil.politeness = r.Number("politeness", d.mobil.politeness, -1.0, 2.0);
  d.mobil.threshold_mps2 = r.Number("threshold_mps2", d.mobil.threshold_mps2, 0.0, 5.0);
  d.mobil.safe_decel_mps2 = r.Number("safe_decel_mps2", d.mobil.safe_decel_mps2, 0.5, 12.0);
  d.mobil.keep_right_bias_mps2 = r.Number("keep_right_bias_mps2", d.mobil.keep_right_bias_mps2, 0.0, 5.0);
  d.lane_change_duration_s = r.Number("lane_change_duration_s", d.lane_change_duration_s, 1.0, 15.0);
  d.min_time_between_changes_s = r.Number("min_time_between_changes_s", d.min_time_between_changes_s, 0.0, 600.0);
  d.mobil_enabled = r.Bool("mobil", true);
  const AgentVehicle v = AgentVehicle::For(type);
  if (d.idm.max_accel_mps2 > v.max_accel_mps2)
    r.Fail("max_accel_mps2", "exceeds the " + v.name + "'s limit of " + Show(v.max_accel_mps2) + " m/s^2");
  r.Finish();
  return d;
}

ScriptedEvent ParseEvent(Reader& r) {
  ScriptedEvent e;
  const std::string type = r.String("type", "", true);
  e.agent_id = r.RequiredInt("agent", 1, 1000000);
  e.time_s = r.RequiredNumber("time_s", 0.0, 3600.0);
  if (type == "brake") {
    e.kind = ScriptedEvent::Kind::kBrake;
    e.decel_mps2 = r.RequiredNumber("decel_mps2", 0.1, 12.0);
    e.duration_s = r.RequiredNumber("duration_s", 0.1, 3600.0);
    e.until_speed_mps = r.Number("until_speed_mps", 0.0, 0.0, 70.0);
  } else if (type == "cut_in" || type == "lane_change") {
    e.kind = type == "cut_in" ? ScriptedEvent::Kind::kCutIn : ScriptedEvent::Kind::kLaneChange;
    e.lane = r.RequiredInt("lane", 1, 20);
    e.duration_s = r.Number("duration_s", 0.0, 0.0, 15.0);
    if (e.duration_s != 0.0 && e.duration_s < 1.0) r.Fail("duration_s", "must be 0 (the driver's) or in [1, 15]");
  } else if (type == "speed_change") {
    e.kind = ScriptedEvent::Kind::kSpeedChange;
    e.desired_speed_mps = r.RequiredNumber("desired_speed_mps", 0.5, 70.0);
  } else {
    r.Fail("type", "must be one of brake, cut_in, lane_change, speed_change; got \"" + type + "\"");
  }
  r.Finish();
  return e;
}

}  // namespace

VehicleParameters Scenario::EgoVehicle() const { return VehicleParameters::Bmw320i(); }

VehicleState Scenario::EgoInitialState() const {
  VehicleState s;
  s.x_m = ego.x_m;
  s.y_m = Highway(road).LaneCenterY(ego.lane);
  s.vx_mps = ego.speed_mps;
  return s;
}

void Scenario::Validate() const {
  auto fail = [&](const std::string& key, const std::string& why) { throw InputError(source, 0, key + ": " + why); };
  try {
    road.Validate("road");
  } catch (const InvalidParameter& e) {
    fail(e.field(), e.what());
  }
  const int n = road.lane_count;
  if (ego.lane < 1 || ego.lane > n) fail("ego.lane", "must be in [1, " + std::to_string(n) + "]");
  if (ego.target_lane < 1 || ego.target_lane > n) fail("ego.target_lane", "must be in [1, " + std::to_string(n) + "]");
  if (ego.target_lane_time_s > duration_s) fail("ego.target_lane_time_s", "is after the end (duration_s)");
  if (ego.vehicle != "bmw-320i") fail("ego.vehicle", "must be \"bmw-320i\"");
  if (!(time_step_s > 0.0) || std::abs(std::round(duration_s / time_step_s) * time_step_s - duration_s) > 1e-9)
    fail("duration_s", "must be a whole number of time steps (time_step_s)");
  std::map<int, const AgentSpec*> by_id;
  const VehicleGeometry ego_geom = EgoVehicle().geometry;
  for (std::size_t i = 0; i < agents.size(); ++i) {
    const AgentSpec& a = agents[i];
    const std::string k = "agents[" + std::to_string(i) + "]";
    if (!by_id.emplace(a.id, &a).second) fail(k + ".id", "duplicate id " + std::to_string(a.id));
    if (a.lane < 1 || a.lane > n) fail(k + ".lane", "must be in [1, " + std::to_string(n) + "]");
    const double la = AgentVehicle::For(a.type).geometry.length_m;
    if (a.lane == ego.lane && std::abs(a.dx_m) < 0.5 * (la + ego_geom.length_m))
      fail(k + ".dx_m", "overlaps the ego at t = 0");
    for (std::size_t j = 0; j < i; ++j) {
      const AgentSpec& b = agents[j];
      const double lb = AgentVehicle::For(b.type).geometry.length_m;
      if (a.lane == b.lane && std::abs(a.dx_m - b.dx_m) < 0.5 * (la + lb))
        fail(k + ".dx_m", "overlaps agents[" + std::to_string(j) + "] at t = 0");
    }
  }
  for (std::size_t i = 0; i < events.size(); ++i) {
    const ScriptedEvent& e = events[i];
    const std::string k = "events[" + std::to_string(i) + "]";
    const auto it = by_id.find(e.agent_id);
    if (it == by_id.end()) fail(k + ".agent", "no agent with id " + std::to_string(e.agent_id));
    if (e.time_s > duration_s) fail(k + ".time_s", "is after the end (duration_s)");
    if (e.kind == ScriptedEvent::Kind::kBrake) {
      const AgentVehicle v = AgentVehicle::For(it->second->type);
      if (e.decel_mps2 > v.max_decel_mps2 + 1e-12)
        fail(k + ".decel_mps2", "exceeds the " + v.name + "'s braking limit of " + Show(v.max_decel_mps2) + " m/s^2");
    }
    if ((e.kind == ScriptedEvent::Kind::kCutIn || e.kind == ScriptedEvent::Kind::kLaneChange) && (e.lane < 1 || e.lane > n))
      fail(k + ".lane", "must be in [1, " + std::to_string(n) + "]");
  }
}

Scenario ParseScenario(const json& j, const std::string& source) {
  Scenario s;
  s.source = source;
  Reader top(j, "", source);
  s.name = top.String("name", "", true);
  s.description = top.String("description", "");
  s.duration_s = top.RequiredNumber("duration_s", 0.1, 3600.0);
  s.time_step_s = top.Number("time_step_s", 0.1, 0.01, 0.5);
  s.seed = 0;
  if (const json* road = top.Get("road")) {
    Reader r(*road, "road", source);
    s.road.lane_count = r.Int("lane_count", s.road.lane_count, 1, 10);
    s.road.lane_width_m = r.Number("lane_width_m", s.road.lane_width_m, 2.5, 5.0);
    r.Finish();
  }
  // Lane 1's centre one lane width to the right of y = 0 puts lane 2 at y = 0, as Highway's default does.
  s.road.first_lane_center_y_m = -s.road.lane_width_m;
  {
    const json* ego = top.Get("ego");
    if (!ego) top.Fail("ego", "is required");
    Reader r(*ego, "ego", source);
    s.ego.lane = r.RequiredInt("lane", 1, 10);
    s.ego.x_m = r.Number("x_m", 0.0, -1e5, 1e5);
    s.ego.speed_mps = r.RequiredNumber("speed_mps", 0.0, 60.0);
    s.ego.desired_speed_mps = r.Number("desired_speed_mps", std::max(s.ego.speed_mps, 1.0), 1.0, 60.0);
    s.ego.target_lane = r.Int("target_lane", s.ego.lane, 1, 10);
    s.ego.target_lane_time_s = r.Number("target_lane_time_s", 0.0, 0.0, 3600.0);
    s.ego.vehicle = r.String("vehicle", "bmw-320i");
    r.Finish();
  }
  if (const json* agents = top.Get("agents")) {
    if (!agents->is_array()) top.Fail("agents", "must be an array");
    for (std::size_t i = 0; i < agents->size(); ++i) {
      Reader r((*agents)[i], "agents[" + std::to_string(i) + "]", source);
      AgentSpec a;
      a.id = r.RequiredInt("id", 1, 1000000);
      const std::string type = r.String("type", "car");
      if (type != "car" && type != "truck") r.Fail("type", "must be \"car\" or \"truck\", got \"" + type + "\"");
      a.type = AgentTypeFromString(type);
      a.lane = r.RequiredInt("lane", 1, 10);
      a.dx_m = r.RequiredNumber("dx_m", -2000.0, 2000.0);
      a.speed_mps = r.RequiredNumber("speed_mps", 0.0, 60.0);
      static const json kEmpty = json::object();
      const json* d = r.Get("driver");
      Reader dr(d ? *d : kEmpty, r.Key("driver"), source);
      a.driver = ParseDriver(dr, a.type, a.speed_mps);
      r.Finish();
      s.agents.push_back(a);
    }
  }
  if (const json* events = top.Get("events")) {
    if (!events->is_array()) top.Fail("events", "must be an array");
    for (std::size_t i = 0; i < events->size(); ++i) {
      Reader r((*events)[i], "events[" + std::to_string(i) + "]", source);
      s.events.push_back(ParseEvent(r));
    }
  }
  if (const json* fam = top.Get("family")) {
    Reader r(*fam, "family", source);
    ScenarioFamily f;
    f.gap_offset_m = r.Range("gap_offset_m", -500.0, 500.0);
    f.speed_offset_mps = r.Range("speed_offset_mps", -30.0, 30.0);
    f.ego_speed_mps = r.Range("ego_speed_mps", 0.0, 60.0);
    f.brake_decel_mps2 = r.Range("brake_decel_mps2", 0.1, 12.0);
    f.event_time_offset_s = r.Range("event_time_offset_s", -60.0, 60.0);
    f.desired_speed_factor = r.Range("desired_speed_factor", 0.5, 2.0);
    f.sample_drivers = r.Bool("sample_drivers", false);
    r.Finish();
    s.family = f;
  }
  top.Finish();
  s.Validate();
  return s;
}

Scenario ParseScenarioText(const std::string& text, const std::string& source) {
  return ParseScenario(detail::ParseJsonText(text, source), source);
}

Scenario LoadScenario(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, 0, "cannot open the scenario file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ParseScenarioText(ss.str(), path);
}

std::vector<std::string> BuiltinScenarioNames() { return {"emergency-braking", "lane-change"}; }

const std::string& BuiltinScenarioText(const std::string& name) {
  static const std::map<std::string, std::string> texts = {{"lane-change", kLaneChangeJson},
                                                           {"emergency-braking", kEmergencyBrakingJson}};
  const auto it = texts.find(name);
  if (it == texts.end())
    throw InvalidParameter("scenario", "unknown built-in scenario \"" + name + "\" (lane-change, emergency-braking)");
  return it->second;
}

Scenario BuiltinScenario(const std::string& name) { return ParseScenarioText(BuiltinScenarioText(name), "builtin:" + name); }

Scenario ResolveScenario(const std::string& name_or_path) {
  for (const auto& n : BuiltinScenarioNames())
    if (n == name_or_path) return BuiltinScenario(n);
  return LoadScenario(name_or_path);
}

Scenario SampleScenario(const Scenario& base, std::uint64_t seed) {
  if (!base.family) throw InputError(base.source, 0, "family: the scenario has no randomised family");
  const ScenarioFamily& f = *base.family;
  std::string last_error;
  for (int attempt = 0; attempt < 100; ++attempt) {
    SimRandom rng(SimRandom::Derive(seed, static_cast<std::uint64_t>(attempt)));
    Scenario s = base;
    s.seed = seed;
    s.member = seed;
    s.name = base.name + "#" + std::to_string(seed);
    if (f.ego_speed_mps) {
      s.ego.speed_mps = f.ego_speed_mps->Sample(rng);
      s.ego.desired_speed_mps = std::max(s.ego.speed_mps, 1.0);
    }
    for (AgentSpec& a : s.agents) {
      // Fixed draw order per agent: gap, speed, driver (7 draws), desired-speed factor.
      if (f.gap_offset_m) a.dx_m += f.gap_offset_m->Sample(rng);
      if (f.speed_offset_mps) a.speed_mps = std::max(0.0, a.speed_mps + f.speed_offset_mps->Sample(rng));
      if (f.sample_drivers) {
        const bool mobil = a.driver.mobil_enabled;
        a.driver = DriverDistribution::For(a.type).Sample(rng);
        a.driver.mobil_enabled = mobil;
        const double factor = f.desired_speed_factor ? f.desired_speed_factor->Sample(rng) : 1.0;
        a.driver.idm.desired_speed_mps = std::max(a.speed_mps * factor, 1.0);
      }
    }
    for (ScriptedEvent& e : s.events) {
      if (f.event_time_offset_s) e.time_s = std::clamp(e.time_s + f.event_time_offset_s->Sample(rng), 0.0, s.duration_s);
      if (e.kind == ScriptedEvent::Kind::kBrake && f.brake_decel_mps2) {
        const auto it = std::find_if(s.agents.begin(), s.agents.end(), [&](const AgentSpec& a) { return a.id == e.agent_id; });
        const double cap = it != s.agents.end() ? AgentVehicle::For(it->type).max_decel_mps2 : 12.0;
        e.decel_mps2 = std::min(f.brake_decel_mps2->Sample(rng), cap);
      }
    }
    try {
      s.Validate();
      return s;
    } catch (const InputError& e) {
      last_error = e.what();
      continue;  // overlapping draw: redraw
    }
  }
  throw InputError(base.source, 0, "family: no valid sample in 100 attempts; the last draw: " + last_error);
}

json SampledParametersJson(const Scenario& s) {
  json agents = json::object(), events = json::object();
  for (const AgentSpec& a : s.agents)
    agents[std::to_string(a.id)] = {{"dx_m", a.dx_m},
                                    {"speed_mps", a.speed_mps},
                                    {"desired_speed_mps", a.driver.idm.desired_speed_mps},
                                    {"time_headway_s", a.driver.idm.time_headway_s},
                                    {"min_gap_m", a.driver.idm.min_gap_m},
                                    {"max_accel_mps2", a.driver.idm.max_accel_mps2},
                                    {"comfortable_decel_mps2", a.driver.idm.comfortable_decel_mps2}};
  for (std::size_t i = 0; i < s.events.size(); ++i) {
    const ScriptedEvent& e = s.events[i];
    json j = {{"kind", ToString(e.kind)}, {"agent", e.agent_id}, {"time_s", e.time_s}};
    if (e.kind == ScriptedEvent::Kind::kBrake) j["decel_mps2"] = e.decel_mps2;
    events[std::to_string(i)] = std::move(j);
  }
  return {{"member", s.member ? json(*s.member) : json(nullptr)},
          {"ego_speed_mps", s.ego.speed_mps},
          {"agents", std::move(agents)},
          {"events", std::move(events)}};
}

json ScenarioToJson(const Scenario& s) {
  json j;
  j["name"] = s.name;
  j["description"] = s.description;
  j["duration_s"] = s.duration_s;
  j["time_step_s"] = s.time_step_s;
  j["road"] = {{"lane_count", s.road.lane_count}, {"lane_width_m", s.road.lane_width_m}};
  j["ego"] = {{"lane", s.ego.lane},
              {"x_m", s.ego.x_m},
              {"speed_mps", s.ego.speed_mps},
              {"desired_speed_mps", s.ego.desired_speed_mps},
              {"target_lane", s.ego.target_lane},
              {"target_lane_time_s", s.ego.target_lane_time_s},
              {"vehicle", s.ego.vehicle}};
  j["agents"] = json::array();
  for (const AgentSpec& a : s.agents) {
    const DriverParameters& d = a.driver;
    j["agents"].push_back({{"id", a.id},
                           {"type", ToString(a.type)},
                           {"lane", a.lane},
                           {"dx_m", a.dx_m},
                           {"speed_mps", a.speed_mps},
                           {"driver",
                            {{"desired_speed_mps", d.idm.desired_speed_mps},
                             {"time_headway_s", d.idm.time_headway_s},
                             {"min_gap_m", d.idm.min_gap_m},
                             {"max_accel_mps2", d.idm.max_accel_mps2},
                             {"comfortable_decel_mps2", d.idm.comfortable_decel_mps2},
                             {"exponent", d.idm.exponent},
                             {"politeness", d.mobil.politeness},
                             {"threshold_mps2", d.mobil.threshold_mps2},
                             {"safe_decel_mps2", d.mobil.safe_decel_mps2},
                             {"keep_right_bias_mps2", d.mobil.keep_right_bias_mps2},
                             {"lane_change_duration_s", d.lane_change_duration_s},
                             {"min_time_between_changes_s", d.min_time_between_changes_s},
                             {"mobil", d.mobil_enabled}}}});
  }
  j["events"] = json::array();
  for (const ScriptedEvent& e : s.events) {
    json ej = {{"type", ToString(e.kind)}, {"agent", e.agent_id}, {"time_s", e.time_s}};
    switch (e.kind) {
      case ScriptedEvent::Kind::kBrake:
        ej["decel_mps2"] = e.decel_mps2;
        ej["duration_s"] = e.duration_s;
        ej["until_speed_mps"] = e.until_speed_mps;
        break;
      case ScriptedEvent::Kind::kCutIn:
      case ScriptedEvent::Kind::kLaneChange:
        ej["lane"] = e.lane;
        ej["duration_s"] = e.duration_s;
        break;
      case ScriptedEvent::Kind::kSpeedChange:
        ej["desired_speed_mps"] = e.desired_speed_mps;
        break;
    }
    j["events"].push_back(ej);
  }
  if (s.family) {
    json f;
    auto put = [&](const char* k, const std::optional<UniformRange>& r) {
      if (r) f[k] = {r->min, r->max};
    };
    put("gap_offset_m", s.family->gap_offset_m);
    put("speed_offset_mps", s.family->speed_offset_mps);
    put("ego_speed_mps", s.family->ego_speed_mps);
    put("brake_decel_mps2", s.family->brake_decel_mps2);
    put("event_time_offset_s", s.family->event_time_offset_s);
    put("desired_speed_factor", s.family->desired_speed_factor);
    f["sample_drivers"] = s.family->sample_drivers;
    j["family"] = f;
  }
  return j;
}

TrafficWorld MakeTrafficWorld(const Scenario& s) {
  const Highway highway(s.road);
  std::vector<AgentState> agents;
  for (const AgentSpec& spec : s.agents) {
    AgentState a;
    a.id = spec.id;
    a.type = spec.type;
    a.vehicle = AgentVehicle::For(spec.type);
    a.driver = spec.driver;
    a.x_m = s.ego.x_m + spec.dx_m;
    a.y_m = highway.LaneCenterY(spec.lane);
    a.speed_mps = spec.speed_mps;
    a.lane = a.from_lane = spec.lane;
    agents.push_back(a);
  }
  TrafficWorld world(highway, agents, s.events);
  world.SetEgo(s.EgoInitialState(), 0.0, s.EgoVehicle().geometry);
  return world;
}

}  // namespace safelane

namespace safelane {

std::string ScenarioToJsonText(const Scenario& s) { return ScenarioToJson(s).dump(2); }

}  // namespace safelane
