#include "safelane/prediction/training.hpp"

#include <malloc.h>

#include <algorithm>
#include <array>
#include <limits>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "safelane/core/error.hpp"
#include "safelane/core/io.hpp"
#include "core/provenance_json.hpp"
#include "safelane/prediction/evaluation.hpp"
#include "safelane/prediction/nn.hpp"

namespace safelane {

using nlohmann::json;

void TrainOptions::Validate(const std::string& prefix) const {
  architecture.Validate(prefix + ".architecture");
  if (batch_size < 1) throw InvalidParameter(prefix + ".batch_size", "must be at least 1");
  if (max_epochs < 1) throw InvalidParameter(prefix + ".max_epochs", "must be at least 1");
  if (patience < 1) throw InvalidParameter(prefix + ".patience", "must be at least 1");
  if (train_stride < 1) throw InvalidParameter(prefix + ".train_stride", "must be at least 1");
  detail::RequirePositive(adam.learning_rate, prefix + ".learning_rate");
  detail::RequireInRange(learning_rate_decay, 0.01, 1.0, prefix + ".learning_rate_decay");
  detail::RequireNonNegative(clip_norm, prefix + ".clip_norm");
  detail::RequireNonNegative(max_minutes, prefix + ".max_minutes");
  detail::RequireInRange(class_weight_power, 0.0, 1.0, prefix + ".class_weight_power");
  detail::RequireInRange(interacting_weight, 1.0, 100.0, prefix + ".interacting_weight");
  if (resume && checkpoint_path.empty()) throw InvalidParameter(prefix + ".resume", "needs a checkpoint path");
}

WindowTensors MakeWindowTensors(const Dataset& data, const std::vector<int>& windows, int H, int N,
                                const NeighbourGridOptions* neighbours) {
  const Highway highway(data.options.highway);
  WindowTensors t;
  const Eigen::Index n = static_cast<Eigen::Index>(windows.size());
  t.history.resize(H * kFeatureCount, n);
  if (neighbours) {
    const FrameIndex index(data);
    t.neighbours.resize(H * kNeighbourSlots * kNeighbourFeatureCount, n);
    for (Eigen::Index j = 0; j < n; ++j) {
      const Window& w = data.windows[windows[j]];
      WindowNeighbourFeatures(data, index, w.track, w.present, H, *neighbours, t.neighbours.col(j).data());
    }
  }
  t.residual.setZero(2 * N, n);
  t.labels.resize(n);
  for (Eigen::Index j = 0; j < n; ++j) {
    const Window& w = data.windows[windows[j]];
    const ProcessedTrack& tr = data.tracks[w.track];
    if (w.present + 1 < H) throw std::logic_error("window without a full history");
    HistoryFeatures(&tr.samples[w.present + 1 - H], H, highway, t.history.col(j).data());
    t.labels[j] = static_cast<int>(w.label);
    if (!w.has_future) continue;
    const TrajectoryPoint& p0 = tr.samples[w.present].state;
    for (int k = 0; k < N; ++k) {
      const TrajectoryPoint& p = tr.samples[w.present + 1 + k].state;
      double dx = 0, dy = 0;
      ConstantVelocityOffset(p0, p.t_s - p0.t_s, dx, dy);
      t.residual(2 * k, j) = static_cast<float>(p.x_m - p0.x_m - dx);
      t.residual(2 * k + 1, j) = static_cast<float>(p.y_m - p0.y_m - dy);
    }
  }
  return t;
}

void AppendMirrorImages(WindowTensors& t, int F) {
  static_assert(kFeatureCount == 9, "AppendMirrorImages: review which features change sign");
  constexpr int kDy = 1, kLaneOffset = 4;  // FeatureNames(): dy_m, lane_offset_m
  if (F != kFeatureCount) throw std::invalid_argument("AppendMirrorImages: unexpected feature count");
  const Eigen::Index n = t.history.cols(), H = t.history.rows() / F;
  t.history.conservativeResize(Eigen::NoChange, 2 * n);
  t.residual.conservativeResize(Eigen::NoChange, 2 * n);
  t.history.rightCols(n) = t.history.leftCols(n);
  t.residual.rightCols(n) = t.residual.leftCols(n);
  for (Eigen::Index k = 0; k < H; ++k) {
    t.history.row(k * F + kDy).tail(n) *= -1.0f;
    t.history.row(k * F + kLaneOffset).tail(n) *= -1.0f;
  }
  if (t.neighbours.size()) {
    constexpr int S = kNeighbourSlots, G = kNeighbourFeatureCount;
    const std::array<int, S> mirror = {0, 1, 4, 5, 2, 3, 7, 6};  // left <-> right slots (NeighbourSlot)
    const Eigen::MatrixXf original = t.neighbours;
    t.neighbours.conservativeResize(Eigen::NoChange, 2 * n);
    for (Eigen::Index k = 0; k < H; ++k)
      for (int s = 0; s < S; ++s)
        for (int g = 0; g < G; ++g)
          t.neighbours.row((k * S + mirror[s]) * G + g).tail(n) = original.row((k * S + s) * G + g) * (kNeighbourFeatureMirrored[g] ? -1.0f : 1.0f);
  }
  for (Eigen::Index r = 1; r < t.residual.rows(); r += 2) t.residual.row(r).tail(n) *= -1.0f;
  if (!t.weights.empty()) t.weights.insert(t.weights.end(), t.weights.begin(), t.weights.end());
  t.labels.resize(2 * n);
  for (Eigen::Index j = 0; j < n; ++j) {
    const auto m = static_cast<Manoeuvre>(t.labels[j]);
    t.labels[n + j] = static_cast<int>(m == Manoeuvre::kLeft ? Manoeuvre::kRight : m == Manoeuvre::kRight ? Manoeuvre::kLeft : m);
  }
}

Normalisation ComputeNormalisation(const WindowTensors& t, int F) {
  Normalisation n;
  n.input_mean.assign(F, 0.0);
  n.input_std.assign(F, 0.0);
  const Eigen::Index H = t.history.rows() / F, N = t.history.cols();
  double count = 0;
  for (Eigen::Index j = 0; j < N; ++j)
    for (Eigen::Index k = 0; k < H; ++k)
      for (int f = 0; f < F; ++f) n.input_mean[f] += t.history(k * F + f, j);
  count = static_cast<double>(N * H);
  for (int f = 0; f < F; ++f) n.input_mean[f] /= std::max(count, 1.0);
  for (Eigen::Index j = 0; j < N; ++j)
    for (Eigen::Index k = 0; k < H; ++k)
      for (int f = 0; f < F; ++f) n.input_std[f] += std::pow(t.history(k * F + f, j) - n.input_mean[f], 2);
  constexpr double kMinStd = 1e-3;  // a constant feature (e.g. no leader anywhere) must not divide by zero
  for (int f = 0; f < F; ++f) n.input_std[f] = std::max(std::sqrt(n.input_std[f] / std::max(count, 1.0)), kMinStd);
  const double rms = t.residual.size() ? std::sqrt(t.residual.cast<double>().squaredNorm() / t.residual.size()) : 1.0;
  n.target_scale_m = std::max(rms, 1e-3);
  return n;
}

Batch<float> MakeBatch(const WindowTensors& t, const std::vector<int>& cols, const Normalisation& norm, int F) {
  const int H = static_cast<int>(t.history.rows() / F);
  const Eigen::Index B = static_cast<Eigen::Index>(cols.size());
  Batch<float> b;
  b.history.assign(H, nn::Matrix<float>(F, B));
  b.target.resize(t.residual.rows(), B);
  b.labels.resize(B);
  const float inv_scale = static_cast<float>(1.0 / norm.target_scale_m);
  for (Eigen::Index j = 0; j < B; ++j) {
    const Eigen::Index c = cols[j];
    for (int k = 0; k < H; ++k)
      for (int f = 0; f < F; ++f)
        b.history[k](f, j) = static_cast<float>((t.history(k * F + f, c) - norm.input_mean[f]) / norm.input_std[f]);
    b.target.col(j) = t.residual.col(c) * inv_scale;
    b.labels[j] = t.labels[c];
    if (!t.weights.empty()) b.sample_weights.push_back(t.weights[c]);
  }
  if (t.neighbours.size()) {
    constexpr int S = kNeighbourSlots, G = kNeighbourFeatureCount;
    b.neighbours.assign(H, nn::Matrix<float>(G, S * B));
    for (Eigen::Index j = 0; j < B; ++j)
      for (int k = 0; k < H; ++k)
        for (int s = 0; s < S; ++s)
          for (int g = 0; g < G; ++g)
            b.neighbours[k](g, s * B + j) = static_cast<float>(t.neighbours((k * S + s) * G + g, cols[j]) / kNeighbourInputScale[g]);
  }
  return b;
}

void KeepHeapMemory() {
  // The per-batch buffers of back-propagation (about 1 MB each) would otherwise be mmap-ed and
  // returned to the kernel on every batch: the page faults cost about a third of a training step.
  ::mallopt(M_MMAP_THRESHOLD, 64 << 20);
  ::mallopt(M_TRIM_THRESHOLD, 256 << 20);
}

namespace {

nn::Matrix<float> OneHot(const std::vector<int>& labels) {
  nn::Matrix<float> m = nn::Matrix<float>::Zero(3, static_cast<Eigen::Index>(labels.size()));
  for (std::size_t j = 0; j < labels.size(); ++j) m(labels[j], static_cast<Eigen::Index>(j)) = 1.0f;
  return m;
}

std::uint64_t NextRandom(std::uint64_t& s) {  // SplitMix64: the same shuffles on every platform
  std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

struct Validation {
  double rmse_m = 0, rmse_5s_m = 0, ce = 0, accuracy = 0, score = 0;
};

Validation Validate(ModelNetworks<float>& nets, const WindowTensors& val, const Normalisation& norm, int F, int N, int batch) {
  Validation v;
  const Eigen::Index n = val.history.cols();
  double se = 0, se5 = 0, ce = 0;
  long correct = 0;
  for (Eigen::Index s = 0; s < n; s += batch) {
    std::vector<int> cols;
    for (Eigen::Index j = s; j < std::min<Eigen::Index>(n, s + batch); ++j) cols.push_back(static_cast<int>(j));
    Batch<float> b = MakeBatch(val, cols, norm, F);
    if (nets.classifier) {
      const nn::Matrix<float> p = nets.classifier->Predict(b);
      for (Eigen::Index j = 0; j < p.cols(); ++j) {
        Eigen::Index arg = 0;
        p.col(j).maxCoeff(&arg);
        correct += arg == b.labels[j];
        ce -= std::log(std::max(static_cast<double>(p(b.labels[j], j)), 1e-30));
      }
      b.condition = p;
    }
    const nn::Matrix<float> y = nets.nio ? nets.nio->Predict(b) : nets.social ? nets.social->Predict(b) : nets.trajectory->Predict(b);
    const Eigen::MatrixXd e = ((y - b.target).cast<double>()) * norm.target_scale_m;
    se += e.squaredNorm();
    se5 += e.bottomRows(2).squaredNorm();
  }
  v.rmse_m = std::sqrt(se / std::max<double>(1, n * N));
  v.rmse_5s_m = std::sqrt(se5 / std::max<double>(1, n));
  if (nets.classifier) {
    v.ce = ce / std::max<double>(1, n);
    v.accuracy = static_cast<double>(correct) / std::max<double>(1, n);
  }
  v.score = v.rmse_m + v.ce;  // intention: trajectory error [m] + cross-entropy [nats], both O(1)
  return v;
}

json ParamsToJson(const nn::ParameterList<float>& p, int which /* 0 value, 1 first moment... */, const std::vector<nn::Matrix<float>>* ext) {
  json a = json::array();
  for (std::size_t k = 0; k < p.size(); ++k) {
    const nn::Matrix<float>& m = which == 0 ? p[k]->value : (*ext)[k];
    a.push_back(std::vector<float>(m.data(), m.data() + m.size()));
  }
  return a;
}

void JsonToMatrices(const json& a, std::vector<nn::Matrix<float>>& out, const nn::ParameterList<float>& shape, const std::string& path) {
  if (a.size() != shape.size()) throw InputError(path, 0, "checkpoint does not match the model's architecture");
  out.resize(shape.size());
  for (std::size_t k = 0; k < shape.size(); ++k) {
    const std::vector<float> v = a[k].get<std::vector<float>>();
    if (static_cast<Eigen::Index>(v.size()) != shape[k]->value.size()) throw InputError(path, 0, "checkpoint block '" + shape[k]->name + "' has the wrong size");
    out[k] = Eigen::Map<const nn::Matrix<float>>(v.data(), shape[k]->value.rows(), shape[k]->value.cols());
  }
}

// The windows of the two splits, and the training windows as tensors (with their mirror images
// when asked).
struct TrainingWindows {
  std::vector<int> train_ids, validation_ids;
  WindowTensors train, validation;
  long interacting_train = 0;  ///< training windows weighted as interacting (counted with interacting_weight != 1 only)
};

TrainingWindows SelectTrainingWindows(const Dataset& data, const TrainOptions& o, bool intention) {
  const ArchitectureOptions& arch = o.architecture;
  TrainingWindows w;
  w.train_ids = data.Select(static_cast<int>(Split::kTrain), true, intention);
  w.validation_ids = data.Select(static_cast<int>(Split::kValidation), true, intention);
  if (o.train_stride > 1) {
    std::vector<int> sub;
    for (std::size_t i = 0; i < w.train_ids.size(); i += o.train_stride) sub.push_back(w.train_ids[i]);
    w.train_ids.swap(sub);
  }
  if (w.train_ids.empty() || w.validation_ids.empty()) throw InputError(data.source, 0, "no training or no validation windows");
  const NeighbourGridOptions* grid = o.kind == ModelKind::kSocial ? &arch.neighbours : nullptr;
  w.train = MakeWindowTensors(data, w.train_ids, arch.history_steps, arch.future_steps, grid);
  if (o.interacting_weight != 1.0) {
    const FrameIndex index(data);
    for (int id : w.train_ids) {
      const bool interacting = InteractingWindow(data, index, id, arch.neighbours.ahead_m);
      w.train.weights.push_back(interacting ? o.interacting_weight : 1.0);
      w.interacting_train += interacting;
    }
  }
  if (o.mirror_augmentation) AppendMirrorImages(w.train, arch.features);
  w.validation = MakeWindowTensors(data, w.validation_ids, arch.history_steps, arch.future_steps, grid);
  return w;
}

// The classifier's class weights (N / (3 N_c))^power; ones for the other models.
std::vector<double> ClassWeights(const std::vector<int>& labels, bool intention, double power) {
  std::vector<double> weights = {1.0, 1.0, 1.0};
  if (!intention) return weights;
  std::array<double, 3> count{0, 0, 0};
  for (int l : labels) count[l] += 1;
  for (int c = 0; c < 3; ++c) weights[c] = std::pow(static_cast<double>(labels.size()) / (3.0 * std::max(1.0, count[c])), power);
  return weights;
}

// What a checkpoint holds beyond the parameters: where training stopped and, for that stage,
// the optimiser and early-stopping state.
struct StageState {
  double learning_rate = 0.0;
  std::vector<nn::Matrix<float>> best;
  double best_score = std::numeric_limits<double>::infinity();
  int best_epoch = 0;
  int bad_epochs = 0;
};

// Runs the stages of TrainModel: the intention model first trains its classifier (early
// stopping on the validation cross-entropy), then its conditioned trajectory network with the
// classifier fixed (early stopping on the validation RMSE); the other models have one stage.
// Every epoch is checkpointed (optional), so --resume continues bit-identically.
class Trainer {
 public:
  Trainer(const TrainOptions& o, PredictionModel& model, const TrainingWindows& windows, const ProgressCallback& progress,
          std::chrono::steady_clock::time_point start)
      : o_(o), model_(model), windows_(windows), progress_(progress), intention_(o.kind == ModelKind::kIntention),
        params_(model.networks.Parameters()),
        class_weights_(ClassWeights(windows.train.labels, intention_, o.class_weight_power)),
        n_train_(static_cast<long>(windows.train.history.cols())),  // windows, twice with the mirror images
        batches_((n_train_ + o.batch_size - 1) / o.batch_size), order_(n_train_), rng_(o.seed ^ 0x5AFE1A9Eull),
        start_(start) {}

  void Run() {
    if (o_.resume) LoadCheckpoint();
    for (; stage_ < stages() && !out_of_time_; ++stage_, first_epoch_ = 1) RunStage();
  }

  const std::vector<double>& class_weights() const { return class_weights_; }
  int epochs_run() const { return epochs_run_; }
  int best_epoch() const { return best_epoch_; }
  bool stopped_early() const { return stopped_early_; }
  const json& history() const { return history_; }
  double elapsed_s() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count(); }

 private:
  int stages() const { return intention_ ? 2 : 1; }
  nn::ParameterList<float> StageParameters() const {
    if (!intention_) return params_;
    return stage_ == 0 ? model_.networks.classifier->Parameters() : model_.networks.trajectory->Parameters();
  }
  // Batches still to run after this one, over all stages and epochs (for the time estimate).
  long BatchesLeft(int epoch, long batch) const {
    return (stages() - stage_ - 1) * o_.max_epochs * batches_ + (o_.max_epochs - epoch) * batches_ + (batches_ - batch - 1);
  }

  void LoadCheckpoint() {
    std::ifstream in(o_.checkpoint_path);
    if (!in) throw InputError(o_.checkpoint_path, 0, "cannot open checkpoint for --resume");
    try {
      resume_state_ = json::parse(in);
      if (resume_state_.value("format", "") != "safelane-training-checkpoint" || resume_state_.at("kind") != ToString(o_.kind))
        throw InputError(o_.checkpoint_path, 0, "not a checkpoint of a '" + ToString(o_.kind) + "' model");
      std::vector<nn::Matrix<float>> cur;
      JsonToMatrices(resume_state_.at("current"), cur, params_, o_.checkpoint_path);
      for (std::size_t k = 0; k < params_.size(); ++k) params_[k]->value = cur[k];
      stage_ = resume_state_.at("stage");
      first_epoch_ = resume_state_.at("epoch").get<int>() + 1;
      rng_ = resume_state_.at("rng").get<std::uint64_t>();
      history_ = resume_state_.at("history");
    } catch (const json::exception& e) {
      throw InputError(o_.checkpoint_path, 0, std::string("corrupt checkpoint: ") + e.what());
    }
  }

  // The optimiser and early-stopping state of the checkpoint's stage, when resuming inside it.
  void ResumeStage(const nn::ParameterList<float>& sp, nn::Adam<float>& adam, StageState& st) {
    try {
      JsonToMatrices(resume_state_.at("best"), st.best, sp, o_.checkpoint_path);
      JsonToMatrices(resume_state_.at("adam_m"), adam.first_moments(), sp, o_.checkpoint_path);
      JsonToMatrices(resume_state_.at("adam_v"), adam.second_moments(), sp, o_.checkpoint_path);
      adam.set_steps(resume_state_.at("adam_steps"));
      st.learning_rate = resume_state_.at("learning_rate");
      st.best_score = resume_state_.at("best_score");
      st.best_epoch = resume_state_.at("best_epoch");
      st.bad_epochs = resume_state_.at("bad_epochs");
    } catch (const json::exception& e) {
      throw InputError(o_.checkpoint_path, 0, std::string("corrupt checkpoint: ") + e.what());
    }
    resume_state_ = json();
  }

  void RunStage() {
    const nn::ParameterList<float> sp = StageParameters();
    nn::Adam<float> adam(sp, o_.adam);
    StageState st;
    st.learning_rate = o_.adam.learning_rate;
    st.best.resize(sp.size());
    for (std::size_t k = 0; k < sp.size(); ++k) st.best[k] = sp[k]->value;
    if (!resume_state_.is_null() && first_epoch_ > 1) ResumeStage(sp, adam, st);
    best_epoch_ = st.best_epoch;
    for (int epoch = first_epoch_; epoch <= o_.max_epochs; ++epoch) {
      if (st.bad_epochs >= o_.patience) {
        stopped_early_ = true;
        break;
      }
      RunEpoch(epoch, sp, adam, st);
      if (o_.max_minutes > 0 && elapsed_s() > 60.0 * o_.max_minutes) {
        out_of_time_ = true;
        break;
      }
    }
    if (st.bad_epochs >= o_.patience) stopped_early_ = true;
    for (std::size_t k = 0; k < sp.size(); ++k) sp[k]->value = st.best[k];
  }

  // One optimiser step on the mini-batch of training windows `cols`; returns its loss.
  double TrainBatch(const std::vector<int>& cols, const nn::ParameterList<float>& sp, nn::Adam<float>& adam) {
    Batch<float> batch = MakeBatch(windows_.train, cols, model_.normalisation, o_.architecture.features);
    batch.class_weights = class_weights_;
    nn::ZeroGradients(params_);
    double loss = 0.0;
    ModelNetworks<float>& nets = model_.networks;
    if (nets.nio) loss = nets.nio->LossAndGradient(batch);
    if (nets.social) loss = nets.social->LossAndGradient(batch);
    if (intention_ && stage_ == 0) loss = nets.classifier->LossAndGradient(batch);
    if (nets.trajectory && (!intention_ || stage_ == 1)) {
      if (intention_) batch.condition = OneHot(batch.labels);  // teacher forcing: the decoder learns from the true manoeuvre
      loss = nets.trajectory->LossAndGradient(batch);
    }
    nn::ClipGradientNorm(sp, o_.clip_norm);
    adam.Step();
    return loss;
  }

  void RunEpoch(int epoch, const nn::ParameterList<float>& sp, nn::Adam<float>& adam, StageState& st) {
    adam.set_learning_rate(st.learning_rate);
    for (long i = 0; i < n_train_; ++i) order_[i] = static_cast<int>(i);
    for (long i = n_train_; i > 1; --i) std::swap(order_[i - 1], order_[NextRandom(rng_) % static_cast<std::uint64_t>(i)]);
    double loss_sum = 0.0;
    TrainProgress pr;
    pr.epoch = epoch;
    pr.max_epochs = o_.max_epochs;
    pr.batches = batches_;
    for (long b = 0; b < batches_; ++b) {
      const std::vector<int> cols(order_.begin() + b * o_.batch_size,
                                  order_.begin() + std::min(n_train_, (b + 1) * o_.batch_size));
      loss_sum += TrainBatch(cols, sp, adam);
      ++batches_done_here_;
      if (progress_ && (b % 20 == 0 || b + 1 == batches_)) {
        pr.batch = b + 1;
        pr.train_loss = loss_sum / (b + 1);
        pr.elapsed_s = elapsed_s();
        pr.remaining_s = pr.elapsed_s / batches_done_here_ * BatchesLeft(epoch, b);
        progress_(pr);
      }
    }
    const Validation v = Validate(model_.networks, windows_.validation, model_.normalisation, o_.architecture.features,
                                  o_.architecture.future_steps, 256);
    const double score = intention_ && stage_ == 0 ? v.ce : v.rmse_m;
    pr.epoch_done = true;
    pr.batch = batches_;
    pr.train_loss = loss_sum / batches_;
    pr.val_rmse_m = v.rmse_m;
    pr.val_rmse_5s_m = v.rmse_5s_m;
    pr.val_cross_entropy = v.ce;
    pr.val_accuracy = v.accuracy;
    pr.score = score;
    pr.improved = score < st.best_score;
    if (pr.improved) {
      st.best_score = score;
      st.best_epoch = epoch;
      st.bad_epochs = 0;
      for (std::size_t k = 0; k < sp.size(); ++k) st.best[k] = sp[k]->value;
    } else {
      ++st.bad_epochs;
    }
    best_epoch_ = st.best_epoch;
    st.learning_rate *= o_.learning_rate_decay;
    ++epochs_run_;
    history_.push_back({{"stage", intention_ ? (stage_ == 0 ? "classifier" : "trajectory") : "trajectory"}, {"epoch", epoch},
                        {"train_loss", pr.train_loss}, {"val_rmse_m", v.rmse_m}, {"val_rmse_5s_m", v.rmse_5s_m},
                        {"val_cross_entropy", v.ce}, {"val_accuracy", v.accuracy}, {"score", score}, {"elapsed_s", elapsed_s()}});
    pr.elapsed_s = elapsed_s();
    pr.remaining_s = pr.elapsed_s / std::max(1L, batches_done_here_) *
                     ((stages() - stage_ - 1) * o_.max_epochs + (o_.max_epochs - epoch)) * batches_;
    if (progress_) progress_(pr);
    if (!o_.checkpoint_path.empty()) WriteCheckpoint(epoch, sp, adam, st);
  }

  void WriteCheckpoint(int epoch, const nn::ParameterList<float>& sp, nn::Adam<float>& adam, const StageState& st) const {
    const json c = {{"format", "safelane-training-checkpoint"}, {"kind", ToString(o_.kind)}, {"stage", stage_}, {"epoch", epoch},
                    {"current", ParamsToJson(params_, 0, nullptr)}, {"best", ParamsToJson(sp, 1, &st.best)},
                    {"adam_m", ParamsToJson(sp, 1, &adam.first_moments())},
                    {"adam_v", ParamsToJson(sp, 1, &adam.second_moments())}, {"adam_steps", adam.steps()},
                    {"learning_rate", st.learning_rate}, {"best_score", st.best_score}, {"best_epoch", st.best_epoch},
                    {"bad_epochs", st.bad_epochs}, {"rng", rng_}, {"history", history_}};
    WriteFileAtomically(o_.checkpoint_path, [&](std::ostream& os) { os << c.dump() << '\n'; });
  }

  const TrainOptions& o_;
  PredictionModel& model_;
  const TrainingWindows& windows_;
  const ProgressCallback& progress_;
  const bool intention_;
  nn::ParameterList<float> params_;
  const std::vector<double> class_weights_;
  const long n_train_;
  const long batches_;
  std::vector<int> order_;
  std::uint64_t rng_;
  const std::chrono::steady_clock::time_point start_;
  int stage_ = 0, first_epoch_ = 1;
  json history_ = json::array();
  json resume_state_;
  long batches_done_here_ = 0;
  bool out_of_time_ = false;
  bool stopped_early_ = false;
  int epochs_run_ = 0, best_epoch_ = 0;
};

// The training record stored in the model file (content.training).
json TrainingRecord(const Dataset& data, const TrainOptions& o, const TrainingWindows& w, const Trainer& t) {
  const bool intention = o.kind == ModelKind::kIntention;
  return {
      {"data", {{"source", data.source}, {"tracks", data.tracks.size()}, {"train_windows", w.train_ids.size()},
                {"validation_windows", w.validation_ids.size()},
                {"interacting_train_windows", w.interacting_train}, {"split", "by vehicle id 70/10/20, seed " + std::to_string(data.options.split_seed)}}},
      {"settings", {{"batch_size", o.batch_size}, {"max_epochs", o.max_epochs}, {"patience", o.patience},
                    {"learning_rate", o.adam.learning_rate}, {"learning_rate_decay", o.learning_rate_decay},
                    {"clip_norm", o.clip_norm}, {"train_stride", o.train_stride}, {"class_weights", t.class_weights()},
                    {"mirror_augmentation", o.mirror_augmentation}, {"interacting_weight", o.interacting_weight},
                    {"optimizer", "adam"}, {"loss", intention ? "mse(residual) + weighted cross-entropy" : "mse(residual)"}}},
      {"seed", o.seed},
      {"epochs_run", t.epochs_run()},
      {"best_epoch", t.best_epoch()},
      {"stopped_early", t.stopped_early()},
      {"history", t.history()},
      {"wall_time_s", t.elapsed_s()},
      {"provenance", ToJson(CurrentProvenance(nn::simd::InferenceKernelDescription()))}};
}

}  // namespace

PredictionModel TrainModel(const Dataset& data, const TrainOptions& o, const ProgressCallback& progress) {
  o.Validate();
  KeepHeapMemory();
  const auto start = std::chrono::steady_clock::now();
  const ArchitectureOptions& arch = o.architecture;
  if (arch.history_steps != data.options.history_steps || arch.future_steps != data.options.future_steps ||
      std::abs(arch.period_s - data.options.sample_period_s()) > 1e-9)
    throw InvalidParameter("train.architecture", "history/future steps and period must match the data protocol");
  const bool intention = o.kind == ModelKind::kIntention;
  const TrainingWindows windows = SelectTrainingWindows(data, o, intention);

  PredictionModel model(o.kind, arch);
  model.protocol = data.options;
  model.normalisation = ComputeNormalisation(windows.train, arch.features);
  std::mt19937_64 init_rng(o.seed);
  if (model.networks.nio) model.networks.nio->Initialize(init_rng);
  if (model.networks.classifier) model.networks.classifier->Initialize(init_rng);
  if (model.networks.trajectory) model.networks.trajectory->Initialize(init_rng);
  if (model.networks.social) model.networks.social->Initialize(init_rng);

  Trainer trainer(o, model, windows, progress, start);
  trainer.Run();

  const Validation v = Validate(model.networks, windows.validation, model.normalisation, arch.features, arch.future_steps, 256);
  model.training_json = TrainingRecord(data, o, windows, trainer).dump();
  json metrics = {{"validation", {{"rmse_m", v.rmse_m}, {"rmse_5s_m", v.rmse_5s_m}}}};
  if (intention) {
    metrics["validation"]["cross_entropy"] = v.ce;
    metrics["validation"]["accuracy"] = v.accuracy;
  }
  model.metrics_json = metrics.dump();
  return model;
}

}  // namespace safelane
