#include "safelane/sim/config.hpp"

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <type_traits>
#include <utility>

#include "safelane/core/error.hpp"
#include "safelane/dynamics/tyre.hpp"
#include "safelane/sim/scenario.hpp"
#include "sim/strict_json.hpp"

namespace safelane {

namespace {

using nlohmann::json;

// Each struct's fields are listed once, in Fields(visitor, struct): the Writer turns them into
// JSON, the Reader reads them back (and rejects the members it was not asked for).
struct Writer;
struct Reader;
template <typename V, typename T>
using Ref = std::conditional_t<std::is_same_v<V, Writer>, const T&, T&>;

template <typename E>
using EnumNames = std::vector<std::pair<const char*, E>>;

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
  void Finish() const {
    if (const auto unknown = object.FirstUnknownKey()) throw InvalidParameter(key + "." + *unknown, "unknown key");
  }
};

// ---- the field lists (keep in step with the structs' declarations)
template <typename V>
void Fields(V& v, Ref<V, VehicleGeometry> s) {
  v("length_m", s.length_m);
  v("width_m", s.width_m);
}
template <typename V>
void Fields(V& v, Ref<V, TyreParameters> s) {
  v("B", s.B);
  v("C", s.C);
  v("D", s.D);
  v("E", s.E);
}
template <typename V>
void Fields(V& v, Ref<V, VehicleParameters> s) {
  v("name", s.name);
  v("geometry", s.geometry);
  v("mass_kg", s.mass_kg);
  v("yaw_inertia_kgm2", s.yaw_inertia_kgm2);
  v("cg_to_front_axle_m", s.cg_to_front_axle_m);
  v("cg_to_rear_axle_m", s.cg_to_rear_axle_m);
  v("cg_height_m", s.cg_height_m);
  v("max_steering_rad", s.max_steering_rad);
  v("max_steering_rate_radps", s.max_steering_rate_radps);
  v("max_accel_mps2", s.max_accel_mps2);
  v("max_decel_mps2", s.max_decel_mps2);
  v("front_tyre", s.front_tyre);
  v("rear_tyre", s.rear_tyre);
}
template <typename V>
void Fields(V& v, Ref<V, GippsParameters> s) {
  v("reaction_time_s", s.reaction_time_s);
  v("follower_max_decel_mps2", s.follower_max_decel_mps2);
  v("leader_max_decel_estimate_mps2", s.leader_max_decel_estimate_mps2);
  v("standstill_margin_m", s.standstill_margin_m);
}
template <typename V>
void Fields(V& v, Ref<V, RssParameters> s) {
  v("response_time_s", s.response_time_s);
  v("max_accel_during_response_mps2", s.max_accel_during_response_mps2);
  v("follower_min_brake_mps2", s.follower_min_brake_mps2);
  v("leader_max_brake_mps2", s.leader_max_brake_mps2);
  v("standstill_margin_m", s.standstill_margin_m);
}
template <typename V>
void Fields(V& v, Ref<V, RaiParameters> s) {
  v("lateral_margin_m", s.lateral_margin_m);
  v("field_amplitude", s.field_amplitude);
  v("field_sigma_s0_m", s.field_sigma_s0_m);
  v("field_kappa_s", s.field_kappa_s);
  v("field_sigma_d_m", s.field_sigma_d_m);
}
template <typename V>
void Fields(V& v, Ref<V, LaneChangeCostWeights> s) {
  v("lateral_accel_s3pm2", s.lateral_accel_s3pm2);
  v("lateral_jerk_s5pm2", s.lateral_jerk_s5pm2);
  v("time_1ps", s.time_1ps);
  v("distance_1pm", s.distance_1pm);
}
template <typename V>
void Fields(V& v, Ref<V, LaneChangePlannerParameters> s) {
  v("weights", s.weights);
  v("max_lateral_accel_mps2", s.max_lateral_accel_mps2);
  v("min_duration_s", s.min_duration_s);
  v("max_duration_s", s.max_duration_s);
  v("max_start_delay_s", s.max_start_delay_s);
  v("safety_buffer_m", s.safety_buffer_m);
  v("constraint_samples", s.constraint_samples);
  v("grid_durations", s.grid_durations);
  v("grid_delays", s.grid_delays);
  v("relevance_range_m", s.relevance_range_m);
  v.Enum("algorithm", s.algorithm,
         EnumNames<LaneChangeAlgorithm>{{"slsqp", LaneChangeAlgorithm::kGradientSlsqp},
                                        {"cobyla", LaneChangeAlgorithm::kDerivativeFreeCobyla}});
  v("xtol_rel", s.xtol_rel);
  v("max_evaluations", s.max_evaluations);
  v("verification_step_s", s.verification_step_s);
}
template <typename V>
void Fields(V& v, Ref<V, MpcWeights> s) {
  v("lateral_offset", s.lateral_offset);
  v("heading", s.heading);
  v("speed", s.speed);
  v("speed_along_road", s.speed_along_road);
  v("steering", s.steering);
  v("accel", s.accel);
  v("steering_change", s.steering_change);
  v("accel_change", s.accel_change);
  v("terminal_factor", s.terminal_factor);
  v("penalise_first_input_change", s.penalise_first_input_change);
}
template <typename V>
void Fields(V& v, Ref<V, MpcSafetyOptions> s) {
  v.Enum("kind", s.kind,
         EnumNames<MpcSafetyOptions::Kind>{{"gipps", MpcSafetyOptions::Kind::kGipps},
                                           {"ellipse", MpcSafetyOptions::Kind::kEllipse}});
  v("gipps", s.gipps);
  v("lateral_margin_m", s.lateral_margin_m);
  v("lateral_exponent", s.lateral_exponent);
  v("gipps_floor_smoothing_m", s.gipps_floor_smoothing_m);
  v("keep_behind_when_beside_unreachable", s.keep_behind_when_beside_unreachable);
  v("omit_unreachable_obstacles", s.omit_unreachable_obstacles);
  v("ellipse_semi_axis_x_m", s.ellipse_semi_axis_x_m);
  v("ellipse_semi_axis_y_m", s.ellipse_semi_axis_y_m);
  v("soft", s.soft);
  v("l1_penalty", s.l1_penalty);
  v("quadratic_penalty", s.quadratic_penalty);
}
template <typename V>
void Fields(V& v, Ref<V, MpcRealTimeOptions> s) {
  v("enabled", s.enabled);
  v("deadline_s", s.deadline_s);
  v("max_violation", s.max_violation);
}
template <typename V>
void Fields(V& v, Ref<V, IpoptSettings> s) {
  v("tol", s.tol);
  v("acceptable_tol", s.acceptable_tol);
  v("acceptable_iter", s.acceptable_iter);
  v("acceptable_constr_viol_tol", s.acceptable_constr_viol_tol);
  v("max_iter", s.max_iter);
  v("max_wall_time_s", s.max_wall_time_s);
  v("mu_strategy", s.mu_strategy);
  v("mu_init", s.mu_init);
  v("mumps_mem_percent", s.mumps_mem_percent);
  v("mumps_pivot_order", s.mumps_pivot_order);
  v("min_refinement_steps", s.min_refinement_steps);
  v("constr_mult_init_max", s.constr_mult_init_max);
  v("print_level", s.print_level);
  v("warm_start_multipliers", s.warm_start_multipliers);
  v("warm_start_bound_push", s.warm_start_bound_push);
  v("warm_start_bound_frac", s.warm_start_bound_frac);
  v("warm_start_mult_bound_push", s.warm_start_mult_bound_push);
  v("warm_start_slack_bound_push", s.warm_start_slack_bound_push);
  v("warm_start_slack_bound_frac", s.warm_start_slack_bound_frac);
  v("warm_start_mu_init", s.warm_start_mu_init);
  v("warm_start_max_iter", s.warm_start_max_iter);
  v("warm_start_primal_above_violation", s.warm_start_primal_above_violation);
  v("real_time", s.real_time);
  v("string_options", s.string_options);
  v("numeric_options", s.numeric_options);
  v("integer_options", s.integer_options);
}
template <typename V>
void Fields(V& v, Ref<V, MpcSettings> s) {
  v("horizon_steps", s.horizon_steps);
  v("step_s", s.step_s);
  v("rk4_substeps", s.rk4_substeps);
  v("weights", s.weights);
  v("max_steering_rad", s.max_steering_rad);
  v("max_steering_rate_radps", s.max_steering_rate_radps);
  v("min_accel_mps2", s.min_accel_mps2);
  v("max_accel_mps2", s.max_accel_mps2);
  v("min_y_m", s.min_y_m);
  v("max_y_m", s.max_y_m);
  v("min_speed_mps", s.min_speed_mps);
  v("max_lateral_accel_mps2", s.max_lateral_accel_mps2);
  v("ego_geometry", s.ego_geometry);
  v("safety", s.safety);
  v("ipopt", s.ipopt);
  v("fallback_decel_mps2", s.fallback_decel_mps2);
  v("max_shifted_plan_fallbacks", s.max_shifted_plan_fallbacks);
}
template <typename V>
void Fields(V& v, Ref<V, MpcControllerOptions> s) {
  v("mpc", s.mpc);
  v("mpc_model", s.mpc_model);
  v("planner", s.planner);
  v("replan_period_s", s.replan_period_s);
  v("obstacle_range_m", s.obstacle_range_m);
  v("abort_safe_distance_fraction", s.abort_safe_distance_fraction);
  v("abort_check_step_s", s.abort_check_step_s);
  v("commit_after_crossing", s.commit_after_crossing);
  v("max_plausible_speed_mps", s.max_plausible_speed_mps);
  v("confine_to_lanes", s.confine_to_lanes);
  v("lane_overhang_m", s.lane_overhang_m);
  v("follow_leader", s.follow_leader);
  v("follow_gap_closing_time_s", s.follow_gap_closing_time_s);
  v("follow_time_margin_s", s.follow_time_margin_s);
}
template <typename V>
void Fields(V& v, Ref<V, ObserverOptions> s) {
  v("sample_period_s", s.sample_period_s);
  v("history_length", s.history_length);
  v("range_m", s.range_m);
  v("position_noise_m", s.position_noise_m);
  v("speed_noise_mps", s.speed_noise_mps);
  v("noise_seed", s.noise_seed);
  v("backfill_at_start", s.backfill_at_start);
}
template <typename V>
void Fields(V& v, Ref<V, DynamicBicycleOptions> s) {
  v.Enum("tyre_model", s.tyre_model,
         EnumNames<TyreModel>{{"linear", TyreModel::kLinear}, {"fiala", TyreModel::kFiala}, {"pacejka", TyreModel::kPacejka}});
  v("blend_speed_low_mps", s.blend_speed_low_mps);
  v("blend_speed_high_mps", s.blend_speed_high_mps);
  v("kinematic_relaxation_time_s", s.kinematic_relaxation_time_s);
}
template <typename V>
void Fields(V& v, Ref<V, CvodeOptions> s) {
  v.Enum("method", s.method,
         EnumNames<CvodeOptions::Method>{{"bdf", CvodeOptions::Method::kBdf}, {"adams", CvodeOptions::Method::kAdams}});
  v("relative_tolerance", s.relative_tolerance);
  v("absolute_tolerance", s.absolute_tolerance);
  v("max_steps", s.max_steps);
  v("max_step_s", s.max_step_s);
}
template <typename V>
void Fields(V& v, Ref<V, EgoPlantOptions> s) {
  v("period_s", s.period_s);
  v("model", s.model);
  v("cvode", s.cvode);
}
template <typename V>
void Fields(V& v, Ref<V, EpisodeOptions> s) {
  v("observer", s.observer);
  v("plant", s.plant);
  v("stop_on_collision", s.stop_on_collision);
  v("stop_on_leaving_road", s.stop_on_leaving_road);
}
template <typename V>
void Fields(V& v, Ref<V, ComparisonOptions> s) {
  v("models", s.models);
  v("controller", s.controller);
  v("episode", s.episode);
  v("lane_centre_tolerance_m", s.lane_centre_tolerance_m);
}
template <typename V>
void Fields(V& v, Ref<V, ArchitectureOptions> s) {
  v("features", s.features);
  v("history_steps", s.history_steps);
  v("future_steps", s.future_steps);
  v("period_s", s.period_s);
  v("nio_delays", s.nio_delays);
  v("nio_hidden", s.nio_hidden);
  v("encoder_hidden", s.encoder_hidden);
  v("decoder_hidden", s.decoder_hidden);
  v("classifier_hidden", s.classifier_hidden);
}
template <typename V>
void Fields(V& v, Ref<V, nn::AdamOptions> s) {
  v("learning_rate", s.learning_rate);
  v("beta1", s.beta1);
  v("beta2", s.beta2);
  v("epsilon", s.epsilon);
}
template <typename V>
void Fields(V& v, Ref<V, TrainOptions> s) {
  v.Enum("kind", s.kind,
         EnumNames<ModelKind>{{"lstm", ModelKind::kLstm}, {"nio", ModelKind::kNio}, {"intention", ModelKind::kIntention}});
  v("architecture", s.architecture);
  v("adam", s.adam);
  v("batch_size", s.batch_size);
  v("max_epochs", s.max_epochs);
  v("patience", s.patience);
  v("clip_norm", s.clip_norm);
  v("learning_rate_decay", s.learning_rate_decay);
  v("train_stride", s.train_stride);
  v("class_weight_power", s.class_weight_power);
  v("seed", s.seed);
  v("max_minutes", s.max_minutes);
}
template <typename V>
void Fields(V& v, Ref<V, HighwayParameters> s) {
  v("lane_count", s.lane_count);
  v("lane_width_m", s.lane_width_m);
  v("first_lane_center_y_m", s.first_lane_center_y_m);
  v("reference_y_m", s.reference_y_m);
}
template <typename V>
void Fields(V& v, Ref<V, ProtocolOptions> s) {
  v("frame_period_s", s.frame_period_s);
  v("frame_stride", s.frame_stride);
  v("history_steps", s.history_steps);
  v("future_steps", s.future_steps);
  v("min_lane_dwell_s", s.min_lane_dwell_s);
  v("intention_horizon_s", s.intention_horizon_s);
  v("heading_window_s", s.heading_window_s);
  v("max_gap_rate_mps", s.max_gap_rate_mps);
  v("train_fraction", s.train_fraction);
  v("validation_fraction", s.validation_fraction);
  v("split_seed", s.split_seed);
  v("highway", s.highway);
}

template <typename T>
json ToJ(const T& x) {
  Writer w;
  Fields<Writer>(w, x);
  return w.j;
}
template <typename T>
void FromJ(const json& j, T& x, const std::string& key) {
  if (!j.is_object()) throw InvalidParameter(key, "must be an object, got " + j.dump());
  Reader r{detail::StrictJsonObject(j), key};
  Fields<Reader>(r, x);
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
  if (!f.root.is_object()) throw InputError(f.path, 0, "a configuration file must be a JSON object of sections");
  for (const auto& item : f.root.items()) {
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
  const auto it = file.root.find(section);
  if (it == file.root.end()) return false;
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

ConfigFile ParseConfigText(const std::string& text, const std::string& source) {
  ConfigFile f;
  f.path = source;
  try {
    f.root = json::parse(text);
  } catch (const json::parse_error& e) {
    // byte offset -> line
    long line = 1;
    for (std::size_t i = 0; i < text.size() && i < e.byte; ++i)
      if (text[i] == '\n') ++line;
    throw InputError(source, line, std::string("invalid JSON: ") + e.what());
  } catch (const json::exception& e) {  // e.g. out_of_range 406: a number too large for a double (1e999)
    throw InputError(source, 0, std::string("invalid JSON: ") + e.what());
  }
  // A result file: its recorded configuration.
  if (f.root.is_object() && f.root.contains("config") && f.root.contains("provenance")) {
    const json cfg = f.root["config"];
    if (!cfg.is_object()) throw InputError(source, 0, "config: the recorded configuration must be an object");
    f.root = cfg;
    f.recorded = true;
  } else if (f.root.is_object() && f.root.contains("content") && f.root["content"].is_object() &&
             f.root["content"].contains("training") && f.root["content"]["training"].is_object()) {
    // A model file (prediction/model.hpp): the training record's configuration.
    const json& training = f.root["content"]["training"];
    if (!training.contains("config") || !training["config"].is_object())
      throw InputError(source, 0, "content.training.config: this model file records no configuration (trained before it was recorded)");
    f.root = json(training["config"]);
    f.recorded = true;
  }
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
