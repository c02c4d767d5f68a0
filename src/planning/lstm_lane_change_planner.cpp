#include "safelane/planning/lstm_lane_change_planner.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <nlohmann/json.hpp>

#include "safelane/core/error.hpp"
#include "safelane/prediction/model.hpp"
#include "prediction/weight_blocks.hpp"

namespace safelane {

using nlohmann::json;

void LstmPlannerArchitecture::Validate(const std::string& prefix) const {
  // Upper bounds: far above any useful size, low enough that a corrupt file cannot make the
  // loader allocate gigabytes (as ArchitectureOptions').
  auto in = [&](int v, int lo, int hi, const char* f) {
    if (v < lo || v > hi)
      throw InvalidParameter(prefix + "." + f, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + std::to_string(v));
  };
  in(window_steps, 1, 1000, "window_steps");
  in(profile_points, 2, 1000, "profile_points");
  in(hidden, 1, 4096, "hidden");
}

const char* ToString(SafetyPenaltyTiming t) { return t == SafetyPenaltyTiming::kDriver ? "driver" : "planned"; }

SafetyPenaltyTiming ParseSafetyPenaltyTiming(const std::string& s, const std::string& field) {
  if (s == "driver") return SafetyPenaltyTiming::kDriver;
  if (s == "planned") return SafetyPenaltyTiming::kPlanned;
  throw InvalidParameter(field, "must be 'driver' or 'planned', got '" + s + "'");
}

void LaneChangeSafetyPenalty::Validate(const std::string& prefix) const {
  detail::RequireNonNegative(weight, prefix + ".weight");
  detail::RequirePositive(smoothing_m, prefix + ".smoothing_m");
  detail::RequirePositive(occupancy_width, prefix + ".occupancy_width");
  gipps.Validate(prefix + ".gipps");
}

void LstmPlannerTrainOptions::Validate(const std::string& prefix) const {
  architecture.Validate(prefix + ".architecture");
  safety.Validate(prefix + ".safety");
  detail::RequirePositive(adam.learning_rate, prefix + ".adam.learning_rate");
  if (batch_size < 1) throw InvalidParameter(prefix + ".batch_size", "must be at least 1");
  if (max_epochs < 1) throw InvalidParameter(prefix + ".max_epochs", "must be at least 1");
  if (patience < 1) throw InvalidParameter(prefix + ".patience", "must be at least 1");
  detail::RequireNonNegative(clip_norm, prefix + ".clip_norm");
}

LstmPlannerNormalisation ComputePlannerNormalisation(const std::vector<const LaneChangeExample*>& train,
                                                     const LstmPlannerArchitecture& a) {
  if (train.empty()) throw InvalidParameter("lc_planner_train", "no training examples");
  const int F = kLaneChangeFeatureCount, K = a.profile_points, O = a.outputs();
  LstmPlannerNormalisation n;
  std::vector<double> s(F, 0.0), ss(F, 0.0), so(O, 0.0), sso(O, 0.0);
  double count = 0.0;
  for (const LaneChangeExample* e : train) {
    if (e->window_steps() != a.window_steps || e->points() != K)
      throw InvalidParameter("lc_planner_train", "an example does not fit the architecture (window steps, profile points)");
    for (int st = 0; st < a.window_steps; ++st)
      for (int f = 0; f < F; ++f) {
        s[f] += e->Feature(st, f);
        ss[f] += e->Feature(st, f) * e->Feature(st, f);
      }
    count += a.window_steps;
    for (int k = 0; k < K; ++k) {
      so[k] += e->lateral_fraction[k];
      sso[k] += e->lateral_fraction[k] * e->lateral_fraction[k];
      so[K + k] += e->longitudinal_residual_m[k];
      sso[K + k] += e->longitudinal_residual_m[k] * e->longitudinal_residual_m[k];
    }
    so[2 * K] += e->duration_s;
    sso[2 * K] += e->duration_s * e->duration_s;
  }
  const double m = static_cast<double>(train.size());
  for (int f = 0; f < F; ++f) {
    const double mean = s[f] / count;
    const double sd = std::sqrt(std::max(0.0, ss[f] / count - mean * mean));
    n.input_mean.push_back(mean);
    n.input_std.push_back(std::max(1e-3, sd));
    n.input_used.push_back(sd >= kConstantInputStd * std::max(1.0, std::abs(mean)));
  }
  for (int o = 0; o < O; ++o) {
    const double mean = so[o] / m;
    const double floor = o < K ? 0.02 : (o < 2 * K ? 0.1 : 0.1);
    n.output_mean.push_back(mean);
    n.output_std.push_back(std::max(floor, std::sqrt(std::max(0.0, sso[o] / m - mean * mean))));
  }
  return n;
}

// --- plans --------------------------------------------------------------------------------

namespace {

// Monotone piecewise-cubic Hermite interpolation (Fritsch & Carlson, SIAM J. Numer. Anal. 17(2),
// 1980) through (x_i, y_i), with zero slope at both ends (the change starts and ends without
// lateral speed, as the cubic plan and the detected drivers' changes): the value and its first
// three derivatives in t (constant outside the points: the derivatives are 0 there).
std::array<double, 4> Pchip(const std::vector<double>& x, const std::vector<double>& y, double t) {
  const std::size_t n = x.size();
  if (t <= x.front()) return {y.front(), 0.0, 0.0, 0.0};
  if (t >= x.back()) return {y.back(), 0.0, 0.0, 0.0};
  const std::size_t i = static_cast<std::size_t>(std::upper_bound(x.begin(), x.end(), t) - x.begin()) - 1;
  const auto delta = [&](std::size_t k) { return (y[k + 1] - y[k]) / (x[k + 1] - x[k]); };
  const auto slope = [&](std::size_t k) {
    if (k == 0 || k == n - 1) return 0.0;
    const double d0 = delta(k - 1), d1 = delta(k);
    if (d0 * d1 <= 0.0) return 0.0;
    const double h0 = x[k] - x[k - 1], h1 = x[k + 1] - x[k];
    const double w1 = 2.0 * h1 + h0, w2 = h1 + 2.0 * h0;
    return (w1 + w2) / (w1 / d0 + w2 / d1);
  };
  const double h = x[i + 1] - x[i], s = (t - x[i]) / h;
  const double y0 = y[i], y1 = y[i + 1], m0 = h * slope(i), m1 = h * slope(i + 1);
  // The Hermite basis h00, h10, h01, h11 in s and its derivatives in s (d/dt = d/ds / h).
  const double v = (1.0 + 2.0 * s) * (1.0 - s) * (1.0 - s) * y0 + s * (1.0 - s) * (1.0 - s) * m0 +
                   s * s * (3.0 - 2.0 * s) * y1 + s * s * (s - 1.0) * m1;
  const double d1 = (6.0 * s * s - 6.0 * s) * y0 + (3.0 * s * s - 4.0 * s + 1.0) * m0 + (6.0 * s - 6.0 * s * s) * y1 +
                    (3.0 * s * s - 2.0 * s) * m1;
  const double d2 = (12.0 * s - 6.0) * y0 + (6.0 * s - 4.0) * m0 + (6.0 - 12.0 * s) * y1 + (6.0 * s - 2.0) * m1;
  const double d3 = 12.0 * y0 + 6.0 * m0 - 12.0 * y1 + 6.0 * m1;
  return {v, d1 / h, d2 / (h * h), d3 / (h * h * h)};
}

std::array<double, 4> Interpolate(const LearnedLaneChangePlan& p, const std::vector<double>& values, double t_s) {
  const std::size_t K = values.size();
  std::vector<double> x(K + 1), y(K + 1);
  x[0] = 0.0;
  y[0] = 0.0;
  for (std::size_t k = 0; k < K; ++k) {
    x[k + 1] = p.duration_s * static_cast<double>(k + 1) / static_cast<double>(K);
    y[k + 1] = values[k];
  }
  return Pchip(x, y, t_s);
}

}  // namespace

double LearnedLaneChangePlan::LateralFraction(double t_s) const { return Interpolate(*this, lateral_fraction, t_s)[0]; }
double LearnedLaneChangePlan::LongitudinalResidual(double t_s) const {
  return Interpolate(*this, longitudinal_residual_m, t_s)[0];
}
std::array<double, 4> LearnedLaneChangePlan::LateralFractionDerivatives(double t_s) const {
  return Interpolate(*this, lateral_fraction, t_s);
}
std::array<double, 4> LearnedLaneChangePlan::LongitudinalResidualDerivatives(double t_s) const {
  return Interpolate(*this, longitudinal_residual_m, t_s);
}

std::vector<LearnedLaneChangePlan> PlanWithLstm(const LstmLaneChangePlannerModel& model,
                                                const std::vector<const LaneChangeExample*>& situations) {
  std::vector<LearnedLaneChangePlan> out;
  if (situations.empty()) return out;
  const LstmPlannerArchitecture& a = model.architecture;
  const int K = a.profile_points;
  // The profile fields are not read: a situation without a recorded change gets empty ones.
  std::vector<LaneChangeExample> padded;
  padded.reserve(situations.size());
  std::vector<const LaneChangeExample*> ptrs;
  for (const LaneChangeExample* s : situations) {
    LaneChangeExample e = *s;
    e.lateral_fraction.assign(static_cast<std::size_t>(K), 0.0);
    e.longitudinal_residual_m.assign(static_cast<std::size_t>(K), 0.0);
    padded.push_back(std::move(e));
  }
  for (const LaneChangeExample& e : padded) ptrs.push_back(&e);
  const PlannerBatch<float> b = MakePlannerBatch<float>(ptrs, model.normalisation, a);
  const nn::Matrix<float> z = model.network.Predict(b.window);
  const LstmPlannerNormalisation& n = model.normalisation;
  for (Eigen::Index j = 0; j < z.cols(); ++j) {
    LearnedLaneChangePlan p;
    p.duration_s = std::clamp(n.output_mean[2 * K] + n.output_std[2 * K] * z(2 * K, j), model.min_duration_s, model.max_duration_s);
    for (int k = 0; k < K; ++k) {
      p.lateral_fraction.push_back(n.output_mean[k] + n.output_std[k] * z(k, j));
      p.longitudinal_residual_m.push_back(n.output_mean[K + k] + n.output_std[K + k] * z(K + k, j));
    }
    out.push_back(std::move(p));
  }
  return out;
}

LearnedLaneChangePlan PlanWithLstm(const LstmLaneChangePlannerModel& model, const LaneChangeExample& situation) {
  return PlanWithLstm(model, std::vector<const LaneChangeExample*>{&situation}).at(0);
}

// --- training -----------------------------------------------------------------------------

PlannerLoss EvaluatePlannerLoss(const LstmLaneChangePlannerModel& model, const std::vector<const LaneChangeExample*>& examples) {
  PlannerLoss l;
  if (examples.empty()) return l;
  const PlannerBatch<float> b = MakePlannerBatch<float>(examples, model.normalisation, model.architecture);
  const nn::Matrix<float> z = model.network.Predict(b.window);
  l.imitation = MeanSquaredError<float>(z, b.target, nullptr);
  l.safety = SafetyPenalty<float>(z, examples, model.normalisation, model.safety, nullptr);
  l.total = l.imitation + model.safety.weight * l.safety;
  return l;
}

LstmLaneChangePlannerModel TrainLstmLaneChangePlanner(const std::vector<const LaneChangeExample*>& train,
                                                      const std::vector<const LaneChangeExample*>& validation,
                                                      const LstmPlannerTrainOptions& o,
                                                      const std::function<void(const LstmPlannerProgress&)>& progress) {
  o.Validate();
  LstmLaneChangePlannerModel model;
  model.architecture = o.architecture;
  model.safety = o.safety;
  model.normalisation = ComputePlannerNormalisation(train, o.architecture);
  model.network = LstmLaneChangeNetwork<float>(o.architecture);
  std::mt19937_64 rng(o.seed);
  model.network.Initialize(rng);
  LstmLaneChangeNetwork<float> best = model.network;
  nn::ParameterList<float> params = model.network.Parameters();
  nn::Adam<float> adam(params, o.adam);
  const std::vector<const LaneChangeExample*>& val = validation.empty() ? train : validation;
  std::vector<std::size_t> order(train.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  double best_score = std::numeric_limits<double>::infinity();
  int best_epoch = 0, since = 0, epochs = 0;
  for (int epoch = 1; epoch <= o.max_epochs && since < o.patience; ++epoch) {
    // Fisher-Yates on the engine's raw output: the same order on every platform (std::shuffle's
    // algorithm is not specified).
    for (std::size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[rng() % i]);
    LstmPlannerProgress p;
    p.epoch = epochs = epoch;
    double n_seen = 0.0;
    for (std::size_t begin = 0; begin < order.size(); begin += static_cast<std::size_t>(o.batch_size)) {
      const std::size_t end = std::min(order.size(), begin + static_cast<std::size_t>(o.batch_size));
      std::vector<const LaneChangeExample*> ex;
      for (std::size_t i = begin; i < end; ++i) ex.push_back(train[order[i]]);
      const PlannerBatch<float> b = MakePlannerBatch<float>(ex, model.normalisation, o.architecture);
      nn::ZeroGradients(params);
      const PlannerLoss l = model.network.LossAndGradient(b, model.normalisation, o.safety);
      nn::ClipGradientNorm(params, o.clip_norm);
      adam.Step();
      const double w = static_cast<double>(end - begin);
      p.train.imitation += w * l.imitation;
      p.train.safety += w * l.safety;
      p.train.total += w * l.total;
      n_seen += w;
    }
    p.train.imitation /= n_seen;
    p.train.safety /= n_seen;
    p.train.total /= n_seen;
    p.validation = EvaluatePlannerLoss(model, val);
    p.improved = p.validation.total < best_score;
    if (p.improved) {
      best_score = p.validation.total;
      best = model.network;
      best_epoch = epoch;
      since = 0;
    } else {
      ++since;
    }
    if (progress) progress(p);
  }
  model.network = best;
  json training = {{"examples", {{"train", train.size()}, {"validation", validation.size()}}},
                   {"seed", o.seed},
                   {"batch_size", o.batch_size},
                   {"max_epochs", o.max_epochs},
                   {"patience", o.patience},
                   {"epochs", epochs},
                   {"best_epoch", best_epoch},
                   {"learning_rate", o.adam.learning_rate},
                   {"clip_norm", o.clip_norm}};
  model.training_json = training.dump();
  const PlannerLoss tl = EvaluatePlannerLoss(model, train), vl = EvaluatePlannerLoss(model, val);
  model.metrics_json = json{{"train", {{"imitation", tl.imitation}, {"safety", tl.safety}, {"total", tl.total}}},
                            {"validation", {{"imitation", vl.imitation}, {"safety", vl.safety}, {"total", vl.total}}}}
                           .dump();
  return model;
}

// --- model file ---------------------------------------------------------------------------

namespace {

std::vector<double> FiniteVector(const json& j, std::size_t size, const std::string& what, const std::string& path) {
  const std::vector<double> v = j.get<std::vector<double>>();
  if (v.size() != size) throw InputError(path, 0, what + " has " + std::to_string(v.size()) + " values, needs " + std::to_string(size));
  for (double x : v)
    if (!std::isfinite(x)) throw InputError(path, 0, what + " has a value that is not finite");
  return v;
}

}  // namespace

void SaveLstmLaneChangePlanner(const LstmLaneChangePlannerModel& model, const std::string& path) {
  const LstmPlannerArchitecture& a = model.architecture;
  const LaneChangeSafetyPenalty& s = model.safety;
  json content;
  content["name"] = model.name;
  content["kind"] = LstmLaneChangePlannerModel::kKind;
  content["architecture"] = {{"window_steps", a.window_steps}, {"profile_points", a.profile_points}, {"hidden", a.hidden},
                             {"features", kLaneChangeFeatureCount},
                             {"feature_names", std::vector<std::string>(LaneChangeFeatureNames().begin(), LaneChangeFeatureNames().end())}};
  content["normalisation"] = {{"input_mean", model.normalisation.input_mean}, {"input_std", model.normalisation.input_std},
                              {"input_used", model.normalisation.input_used},
                              {"output_mean", model.normalisation.output_mean}, {"output_std", model.normalisation.output_std}};
  content["safety"] = {{"weight", s.weight}, {"smoothing_m", s.smoothing_m}, {"occupancy_width", s.occupancy_width},
                       {"timing", ToString(s.timing)},
                       {"gipps", {{"reaction_time_s", s.gipps.reaction_time_s},
                                  {"follower_max_decel_mps2", s.gipps.follower_max_decel_mps2},
                                  {"leader_max_decel_estimate_mps2", s.gipps.leader_max_decel_estimate_mps2},
                                  {"standstill_margin_m", s.gipps.standstill_margin_m}}}};
  content["duration_s"] = {{"min", model.min_duration_s}, {"max", model.max_duration_s}};
  content["training"] = json::parse(model.training_json);
  content["metrics"] = json::parse(model.metrics_json);
  auto& net = const_cast<LstmLaneChangeNetwork<float>&>(model.network);  // Parameters() is non-const; read only here
  content["parameters"] = detail::WeightBlocksJson(net.Parameters());
  WriteModelFileContent(path, content.dump());
}

LstmLaneChangePlannerModel LoadLstmLaneChangePlanner(const std::string& path) {
  const json content = json::parse(ReadModelFileContent(path));
  try {
    if (content.value("kind", "") != LstmLaneChangePlannerModel::kKind)
      throw InputError(path, 0, "not a lane-change planner model (kind '" + content.value("kind", "") + "', expected '" +
                                    LstmLaneChangePlannerModel::kKind + "')");
    LstmLaneChangePlannerModel m;
    const json& a = content.at("architecture");
    // Integers checked before the cast (a float or a huge value must not reach int unchecked);
    // their ranges by Validate below.
    const auto integer = [&](const char* key) {
      const json& v = a.at(key);
      if (!v.is_number_integer() || v.get<long long>() < -1000000 || v.get<long long>() > 1000000)
        throw InputError(path, 0, std::string("architecture.") + key + " must be an integer, got " + v.dump());
      return static_cast<int>(v.get<long long>());
    };
    if (integer("features") != kLaneChangeFeatureCount)
      throw InputError(path, 0, "architecture.features must be " + std::to_string(kLaneChangeFeatureCount) +
                                    " (a file of 8 predates the target lane's inputs: train it again)");
    m.architecture.window_steps = integer("window_steps");
    m.architecture.profile_points = integer("profile_points");
    m.architecture.hidden = integer("hidden");
    m.architecture.Validate();
    m.name = content.at("name");
    const json& n = content.at("normalisation");
    const std::size_t F = kLaneChangeFeatureCount, O = static_cast<std::size_t>(m.architecture.outputs());
    m.normalisation.input_mean = FiniteVector(n.at("input_mean"), F, "normalisation.input_mean", path);
    m.normalisation.input_std = FiniteVector(n.at("input_std"), F, "normalisation.input_std", path);
    const json& used = n.at("input_used");
    if (!used.is_array() || used.size() != F) throw InputError(path, 0, "normalisation.input_used must be an array of " + std::to_string(F) + " booleans");
    for (const json& u : used) {
      if (!u.is_boolean()) throw InputError(path, 0, "normalisation.input_used must hold booleans, got " + u.dump());
      m.normalisation.input_used.push_back(u.get<bool>());
    }
    m.normalisation.output_mean = FiniteVector(n.at("output_mean"), O, "normalisation.output_mean", path);
    m.normalisation.output_std = FiniteVector(n.at("output_std"), O, "normalisation.output_std", path);
    for (double v : m.normalisation.input_std)
      if (!(v > 0.0)) throw InputError(path, 0, "normalisation.input_std must be positive");
    for (double v : m.normalisation.output_std)
      if (!(v > 0.0)) throw InputError(path, 0, "normalisation.output_std must be positive");
    const json& s = content.at("safety");
    m.safety.weight = s.at("weight");
    m.safety.smoothing_m = s.at("smoothing_m");
    m.safety.occupancy_width = s.at("occupancy_width");
    m.safety.gipps.reaction_time_s = s.at("gipps").at("reaction_time_s");
    m.safety.gipps.follower_max_decel_mps2 = s.at("gipps").at("follower_max_decel_mps2");
    m.safety.gipps.leader_max_decel_estimate_mps2 = s.at("gipps").at("leader_max_decel_estimate_mps2");
    m.safety.gipps.standstill_margin_m = s.at("gipps").at("standstill_margin_m");
    // Files written before the timing was a choice were trained with the plan's own timing.
    m.safety.timing = ParseSafetyPenaltyTiming(s.value("timing", std::string("planned")), path + ": safety.timing");
    m.safety.Validate();
    m.min_duration_s = content.at("duration_s").at("min");
    m.max_duration_s = content.at("duration_s").at("max");
    if (!(m.min_duration_s > 0.0) || !(m.max_duration_s >= m.min_duration_s))
      throw InputError(path, 0, "duration_s: need 0 < min <= max");
    m.training_json = content.at("training").dump();
    m.metrics_json = content.at("metrics").dump();
    m.network = LstmLaneChangeNetwork<float>(m.architecture);
    detail::ReadWeightBlocks(content.at("parameters"), m.network.Parameters(), path);
    return m;
  } catch (const json::exception& e) {
    throw InputError(path, 0, std::string("malformed lane-change planner model: ") + e.what());
  } catch (const InvalidParameter& e) {
    throw InputError(path, 0, std::string("lane-change planner model has invalid settings: ") + e.what());
  }
}

}  // namespace safelane
