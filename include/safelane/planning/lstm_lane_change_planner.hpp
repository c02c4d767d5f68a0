#pragma once
// The paper's learned lane-change planner (docs/lane-change-planner.md): an LSTM that learns
// from recorded drivers how a lane change unfolds from the situation before it, trained with a
// safety-sensitive loss.
//
// What it sees: the situation window of a LaneChangeExample (planning/lane_change_example.hpp):
// 10 steps of 0.2 s before the start of the change, 8 features each (own speed and acceleration,
// offset to the target lane centre and lateral speed, the source-lane leader's presence, gap
// and relative speed, the lateral distance W to cover), standardised with the training split's
// means and standard deviations.
//
// What it plans (the output, 2K + 1 values, K = profile_points): the lateral progress
// f_k = (y(t_k) - y_start) / W at the instants t_k = D k / K, k = 1..K (the position profile
// normalised by the lane width of the change's frame: 0 in the source lane's centre, 1 in the
// target's), the longitudinal position residual from constant speed r_k = x(t_k) - v0 t_k, and
// the duration D. Profile plus duration rather than a profile on a fixed horizon: the drivers'
// durations range over 2-16 s, so a fixed horizon would either cut long changes or spend most
// outputs on the still tail of short ones, and the duration is itself a figure the paper
// compares (efficiency); the lateral and longitudinal outputs on normalised time keep the same
// number of points on every change. Each output is standardised (mean, standard deviation over
// the training split, floored) so that one MSE weighs them alike.
//
// Network: the LSTM layer of prediction/nn.hpp over the window, a linear dense layer on its
// last hidden state (the layers, Adam and clipping of nn.hpp, unchanged).
//
// Loss = imitation + lambda * safety:
//   imitation = mean over outputs and examples of (z - z_driver)^2 (standardised outputs);
//   safety    = mean over examples of (1/K) sum_k sum_n w_n(f_k) h(e_nk)^2 / (1 m)^2,
// for each neighbour n of the example (LaneChangeNeighbour: its gap, speed and length at the
// start, extrapolated at constant velocity over the plan, t_k = D k / K, the ego's front at
// v0 t_k + r_k):
//   e_nk = d_n - s_nk: the violation of the bumper-to-bumper Gipps distance with body lengths,
//          d_n = GippsSafeDistance(follower speed, leader speed, lengths) - (L_e + L_n)/2
//          (safety/gipps.hpp, the follower's speed is the ego's v0 for a neighbour ahead and
//          the neighbour's for one behind), s_nk the planned bumper gap at t_k;
//   h(e)  = softplus(beta e) / beta, beta = 1 / smoothing_m: a smooth hinge, ~0 when the gap is
//          safe by more than a few smoothing_m, ~e when violated;
//   w_n   = the ego's occupancy of the neighbour's lane, a logistic function of f_k of width
//          occupancy_width: ~1 while the ego's body is in the source lane (f < 1/2 + w_e/(2W))
//          for a source-lane neighbour, ~1 once it has entered the target lane
//          (f > 1/2 - w_e/(2W)) for a target-lane one.
// The lateral timing of the penalty (LaneChangeSafetyPenalty::timing): by default the
// driver's, f_k and D of the example, so the penalty acts on the longitudinal residual r alone:
// the plan is made safe by keeping back from a leader that is too close, or closing up ahead of
// a follower, while when and how fast it moves over is learned from the drivers alone. That is
// how the Gipps rule resolves a short gap too: with a longitudinal distance.
// With the plan's own timing (kPlanned) the penalty also acts on f and D, and the cheapest way
// to lower it on the congested NGSIM changes is to leave the source lane sooner and change in
// less time: the plans became much shorter than the drivers', with a higher lateral
// acceleration and a larger lateral error against them (docs/lane-change-planner.md).
// The weight lambda = 1 (LaneChangeSafetyPenalty::weight): the drivers' own plans, the
// imitation targets, violate the Gipps distance of the default parameters in many NGSIM changes
// (congested US-101), so the penalty must be able to move r away from the driver's where they
// do, yet it is ~0 where they do not (most changes); the weight sweep is in the docs. Exact
// gradients of the whole loss (tests/planning/test_lstm_planner.cpp checks them against
// central differences).
#include <array>
#include <cmath>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "safelane/core/fields.hpp"
#include "safelane/planning/lane_change_example.hpp"
#include "safelane/prediction/networks.hpp"
#include "safelane/prediction/nn.hpp"
#include "safelane/safety/gipps.hpp"

namespace safelane {

struct LstmPlannerArchitecture {
  int window_steps = 10;   ///< as LaneChangeTrainingDataOptions
  int profile_points = 20; ///< K, as LaneChangeTrainingDataOptions
  int hidden = 8;          ///< LSTM units: 4-32 give the same validation loss within its noise on 160 training changes (docs)
  int outputs() const { return 2 * profile_points + 1; }
  void Validate(const std::string& prefix = "architecture") const;
};

/// Which lateral timing the safety term of the loss is evaluated with (the header says why).
enum class SafetyPenaltyTiming {
  kDriver,   ///< the driver's lateral progress and duration: the penalty acts on r alone
  kPlanned,  ///< the plan's own f and D: the penalty acts on all three outputs
};
const char* ToString(SafetyPenaltyTiming t);
/// "driver" or "planned"; throws InvalidParameter naming `field` otherwise.
SafetyPenaltyTiming ParseSafetyPenaltyTiming(const std::string& s, const std::string& field = "safety.timing");

struct LaneChangeSafetyPenalty {
  double weight = 1.0;             ///< lambda (the header says why)
  double smoothing_m = 0.5;        ///< 1 / beta of the smooth hinge
  double occupancy_width = 0.05;   ///< logistic width of the lane occupancy, in lane widths
  GippsParameters gipps;           ///< the project's defaults (safety/gipps.hpp)
  SafetyPenaltyTiming timing = SafetyPenaltyTiming::kDriver;  ///< of the loss (the header says why)
  void Validate(const std::string& prefix = "safety") const;
  /// The same penalty on a plan as it is planned (its own f and D): how the analysis and the
  /// tests measure a plan's violation, whatever timing the loss was trained with.
  LaneChangeSafetyPenalty AsPlanned() const {
    LaneChangeSafetyPenalty p = *this;
    p.timing = SafetyPenaltyTiming::kPlanned;
    return p;
  }
};

/// Input standardisation per feature and output standardisation per output.
struct LstmPlannerNormalisation {
  std::vector<double> input_mean, input_std;    ///< kLaneChangeFeatureCount each
  /// Per input: false for a feature that was constant over the training set (the target lane's
  /// vehicles in a data set that has none, say): its input is 0 whatever its value, because the
  /// network's weights on it were never trained and would turn an unseen value into noise.
  std::vector<bool> input_used;
  std::vector<double> output_mean, output_std;  ///< 2K + 1 each
  /// The network's input of feature f with value v.
  double Input(int f, double v) const { return input_used[f] ? (v - input_mean[f]) / input_std[f] : 0.0; }
};

/// The normalisation of a training set: std floored at 1e-3 (inputs), 0.02 (lateral progress),
/// 0.1 m (longitudinal residual) and 0.1 s (duration), so a near-constant output does not get
/// an unbounded weight; an input constant over the training set (its std below
/// kConstantInputStd) is not used.
constexpr double kConstantInputStd = 1e-9;
LstmPlannerNormalisation ComputePlannerNormalisation(const std::vector<const LaneChangeExample*>& train,
                                                     const LstmPlannerArchitecture& a);

/// One mini-batch: the standardised windows (window_steps matrices, features x B) and targets.
template <typename T>
struct PlannerBatch {
  std::vector<nn::Matrix<T>> window;
  nn::Matrix<T> target;                          ///< outputs x B (standardised)
  std::vector<const LaneChangeExample*> examples;
  Eigen::Index size() const { return static_cast<Eigen::Index>(examples.size()); }
};

template <typename T>
PlannerBatch<T> MakePlannerBatch(const std::vector<const LaneChangeExample*>& examples, const LstmPlannerNormalisation& norm,
                                 const LstmPlannerArchitecture& a) {
  PlannerBatch<T> b;
  const Eigen::Index B = static_cast<Eigen::Index>(examples.size());
  const int K = a.profile_points, F = kLaneChangeFeatureCount;
  if (norm.input_mean.size() != static_cast<std::size_t>(F) || norm.input_std.size() != static_cast<std::size_t>(F) ||
      norm.input_used.size() != static_cast<std::size_t>(F))
    throw std::invalid_argument("lane-change planner normalisation: input_mean, input_std and input_used need one entry per feature");
  b.examples = examples;
  b.window.assign(static_cast<std::size_t>(a.window_steps), nn::Matrix<T>(F, B));
  b.target.resize(a.outputs(), B);
  for (Eigen::Index j = 0; j < B; ++j) {
    const LaneChangeExample& e = *examples[static_cast<std::size_t>(j)];
    if (e.window_steps() != a.window_steps || e.points() != K)
      throw std::invalid_argument("lane-change example does not fit the architecture (window steps, profile points)");
    for (int s = 0; s < a.window_steps; ++s)
      for (int f = 0; f < F; ++f)
        b.window[static_cast<std::size_t>(s)](f, j) = static_cast<T>(norm.Input(f, e.Feature(s, f)));
    for (int k = 0; k < K; ++k) {
      b.target(k, j) = static_cast<T>((e.lateral_fraction[k] - norm.output_mean[k]) / norm.output_std[k]);
      b.target(K + k, j) = static_cast<T>((e.longitudinal_residual_m[k] - norm.output_mean[K + k]) / norm.output_std[K + k]);
    }
    b.target(2 * K, j) = static_cast<T>((e.duration_s - norm.output_mean[2 * K]) / norm.output_std[2 * K]);
  }
  return b;
}

/// The safety term of the loss (header) for standardised outputs z (outputs x B), averaged over
/// the batch, and its gradient dL/dz when `dz` is set (not scaled by the weight).
template <typename T>
double SafetyPenalty(const nn::Matrix<T>& z, const std::vector<const LaneChangeExample*>& examples,
                     const LstmPlannerNormalisation& norm, const LaneChangeSafetyPenalty& p, nn::Matrix<T>* dz) {
  const Eigen::Index B = z.cols();
  const int K = static_cast<int>((z.rows() - 1) / 2);
  if (dz) *dz = nn::Matrix<T>::Zero(z.rows(), B);
  const T beta = T(1.0 / p.smoothing_m), tau = T(p.occupancy_width);
  const auto sigmoid = [](T x) { return T(1) / (T(1) + std::exp(-x)); };
  double total = 0.0;
  for (Eigen::Index j = 0; j < B; ++j) {
    const LaneChangeExample& e = *examples[static_cast<std::size_t>(j)];
    if (e.neighbours.empty()) continue;
    const T v0 = T(e.start_speed_mps), W = T(e.lane_width_m), half_w = T(0.5 * e.ego_width_m), Le = T(e.ego_length_m);
    // With the driver's timing, f and D are the example's (constants of the loss, no gradient).
    const bool planned = p.timing == SafetyPenaltyTiming::kPlanned;
    const T sD = T(norm.output_std[2 * K]);
    const T D = planned ? T(norm.output_mean[2 * K]) + sD * z(2 * K, j) : T(e.duration_s);
    T dD = T(0), sum = T(0);
    for (int k = 0; k < K; ++k) {
      const T u = T(k + 1) / T(K), t = D * u;
      const T sf = T(norm.output_std[k]), sr = T(norm.output_std[K + k]);
      const T f = planned ? T(norm.output_mean[k]) + sf * z(k, j) : T(e.lateral_fraction[static_cast<std::size_t>(k)]);
      const T r = T(norm.output_mean[K + k]) + sr * z(K + k, j);
      const T xe = v0 * t + r;  // ego front from its start
      T df = T(0), dr = T(0);
      for (const LaneChangeNeighbour& n : e.neighbours) {
        const bool source = n.lane == LaneChangeNeighbour::Lane::kSource;
        // Occupancy of the neighbour's lane and its derivative in f.
        const T arg = source ? (T(0.5) + half_w / W - f) / tau : (f - T(0.5) + half_w / W) / tau;
        const T w = sigmoid(arg), dw_df = (source ? T(-1) : T(1)) * w * (T(1) - w) / tau;
        const T vn = T(n.speed_mps), Ln = T(n.length_m);
        // Bumper gap s, its derivatives in x_e and t (direct), and the required bumper gap.
        T s, ds_dxe, ds_dt, req;
        if (n.ahead) {
          s = T(n.gap_m) + vn * t - Ln - xe;
          ds_dxe = T(-1);
          ds_dt = vn;
          req = T(GippsSafeDistance(e.start_speed_mps, n.speed_mps, e.ego_length_m, n.length_m, p.gipps) -
                  0.5 * (e.ego_length_m + n.length_m));
        } else {
          s = xe - Le - (T(n.gap_m) + vn * t);
          ds_dxe = T(1);
          ds_dt = -vn;
          req = T(GippsSafeDistance(n.speed_mps, e.start_speed_mps, n.length_m, e.ego_length_m, p.gipps) -
                  0.5 * (e.ego_length_m + n.length_m));
        }
        const T viol = req - s;
        const T bx = beta * viol;
        // softplus(bx) / beta, stable for large |bx|; its derivative is sigmoid(bx).
        const T h = (bx > T(0) ? bx + std::log1p(std::exp(-bx)) : std::log1p(std::exp(bx))) / beta;
        const T dh = sigmoid(bx);
        sum += w * h * h;
        df += dw_df * h * h;
        const T dterm_dviol = w * T(2) * h * dh;  // d(w h^2)/d(viol); d(viol) = -ds
        dr += -dterm_dviol * ds_dxe;              // dx_e/dr = 1
        dD += -dterm_dviol * (ds_dxe * v0 + ds_dt) * u;  // dt/dD = u, dx_e/dt = v0
      }
      if (dz) {
        if (planned) (*dz)(k, j) = df * sf / T(K * B);
        (*dz)(K + k, j) = dr * sr / T(K * B);
      }
    }
    if (dz && planned) (*dz)(2 * K, j) = dD * sD / T(K * B);
    total += static_cast<double>(sum) / K;
  }
  return total / static_cast<double>(B);
}

struct PlannerLoss {
  double imitation = 0.0, safety = 0.0, total = 0.0;
};

/// The LSTM over the situation window and the dense output layer.
template <typename T>
class LstmLaneChangeNetwork {
 public:
  LstmLaneChangeNetwork() = default;
  explicit LstmLaneChangeNetwork(const LstmPlannerArchitecture& a)
      : arch_(a), lstm_(kLaneChangeFeatureCount, a.hidden, "planner.lstm"),
        out_(a.hidden, a.outputs(), nn::Activation::kLinear, "planner.output") {}
  void Initialize(std::mt19937_64& rng) {
    lstm_.Initialize(rng);
    out_.Initialize(rng);
  }
  const LstmPlannerArchitecture& architecture() const { return arch_; }

  /// Standardised outputs, outputs x B (inference path of the LSTM layer).
  nn::Matrix<T> Predict(const std::vector<nn::Matrix<T>>& window) const {
    const Eigen::Index B = window.at(0).cols();
    const nn::Matrix<T> hs = lstm_.Infer(StackSteps(window), static_cast<int>(window.size()), false);
    nn::Matrix<T> z;
    out_.Forward(hs.rightCols(B), z);
    return z;
  }

  /// The loss of the header and its gradient, accumulated into the parameters' gradients.
  PlannerLoss LossAndGradient(const PlannerBatch<T>& b, const LstmPlannerNormalisation& norm, const LaneChangeSafetyPenalty& p) {
    typename nn::Lstm<T>::Cache k;
    lstm_.Forward(b.window, nn::Matrix<T>(), nn::Matrix<T>(), k);
    typename nn::Dense<T>::Cache c;
    out_.Forward(k.h.back(), c);
    PlannerLoss loss;
    nn::Matrix<T> dz, dsafe;
    loss.imitation = MeanSquaredError(c.y, b.target, &dz);
    if (p.weight > 0.0) {
      loss.safety = SafetyPenalty(c.y, b.examples, norm, p, &dsafe);
      dz += static_cast<T>(p.weight) * dsafe;
    }
    loss.total = loss.imitation + p.weight * loss.safety;
    std::vector<nn::Matrix<T>> dh(static_cast<std::size_t>(k.steps()));
    dh.back() = out_.Backward(c, dz);
    lstm_.Backward(k, dh, nn::Matrix<T>(), nullptr, nullptr, nullptr);
    return loss;
  }
  nn::ParameterList<T> Parameters() {
    auto q = lstm_.Parameters();
    for (auto* x : out_.Parameters()) q.push_back(x);
    return q;
  }

 private:
  LstmPlannerArchitecture arch_;
  nn::Lstm<T> lstm_;
  nn::Dense<T> out_;
};

/// A trained planner and its file (the model-file envelope of prediction/model.hpp, content
/// kind "lc-planner").
struct LstmLaneChangePlannerModel {
  static constexpr const char* kKind = "lc-planner";
  std::string name;
  LstmPlannerArchitecture architecture;
  LstmPlannerNormalisation normalisation;
  LaneChangeSafetyPenalty safety;
  double min_duration_s = 1.0, max_duration_s = 16.0;  ///< planned durations are clamped to these
  std::string training_json = "{}";
  std::string metrics_json = "{}";
  LstmLaneChangeNetwork<float> network;
};

void SaveLstmLaneChangePlanner(const LstmLaneChangePlannerModel& model, const std::string& path);
/// Throws InputError naming the file when it is corrupt or not an lc-planner model.
LstmLaneChangePlannerModel LoadLstmLaneChangePlanner(const std::string& path);

/// A learned plan in the example's frame: the progress f (0 at t = 0), the longitudinal residual
/// and the duration; between the K instants f and r are interpolated by a monotone cubic
/// (Fritsch-Carlson) through (0, 0) and the K points, held after D.
struct LearnedLaneChangePlan {
  double duration_s = 0.0;
  std::vector<double> lateral_fraction;          ///< K values at t_k = D k / K
  std::vector<double> longitudinal_residual_m;   ///< K values
  double LateralFraction(double t_s) const;
  double LongitudinalResidual(double t_s) const;
  /// The value and its first three time derivatives (units per s^k), 0 outside (0, D).
  std::array<double, 4> LateralFractionDerivatives(double t_s) const;
  std::array<double, 4> LongitudinalResidualDerivatives(double t_s) const;
};

/// Plans the change of a situation (its window; the profile fields are not read).
LearnedLaneChangePlan PlanWithLstm(const LstmLaneChangePlannerModel& model, const LaneChangeExample& situation);
std::vector<LearnedLaneChangePlan> PlanWithLstm(const LstmLaneChangePlannerModel& model,
                                                const std::vector<const LaneChangeExample*>& situations);

struct LstmPlannerTrainOptions {
  LstmPlannerArchitecture architecture;
  LaneChangeSafetyPenalty safety;
  nn::AdamOptions adam;
  int batch_size = 16;
  int max_epochs = 300;
  int patience = 40;              ///< epochs without a better validation loss
  double clip_norm = 1.0;
  std::uint64_t seed = 1;
  void Validate(const std::string& prefix = "lc_planner_train") const;
};

struct LstmPlannerProgress {
  int epoch = 0;
  PlannerLoss train, validation;
  bool improved = false;
};

/// Trains on `train`, early-stops on `validation` (its total loss; `train` when it is empty).
/// Deterministic for a seed (one thread, fixed batch order).
LstmLaneChangePlannerModel TrainLstmLaneChangePlanner(const std::vector<const LaneChangeExample*>& train,
                                                      const std::vector<const LaneChangeExample*>& validation,
                                                      const LstmPlannerTrainOptions& options,
                                                      const std::function<void(const LstmPlannerProgress&)>& progress = {});

/// The loss of a set of examples under a model (no gradient).
PlannerLoss EvaluatePlannerLoss(const LstmLaneChangePlannerModel& model, const std::vector<const LaneChangeExample*>& examples);

}  // namespace safelane
