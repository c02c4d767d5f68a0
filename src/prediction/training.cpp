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
  if (resume && checkpoint_path.empty()) throw InvalidParameter(prefix + ".resume", "needs a checkpoint path");
}

WindowTensors MakeWindowTensors(const Dataset& data, const std::vector<int>& windows, int H, int N) {
  const Highway highway(data.options.highway);
  WindowTensors t;
  const Eigen::Index n = static_cast<Eigen::Index>(windows.size());
  t.history.resize(H * kFeatureCount, n);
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
  for (Eigen::Index r = 1; r < t.residual.rows(); r += 2) t.residual.row(r).tail(n) *= -1.0f;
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
    const nn::Matrix<float> y = nets.nio ? nets.nio->Predict(b) : nets.trajectory->Predict(b);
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

}  // namespace

PredictionModel TrainModel(const Dataset& data, const TrainOptions& o, const ProgressCallback& progress) {
  o.Validate();
  KeepHeapMemory();
  const auto start = std::chrono::steady_clock::now();
  const ArchitectureOptions& arch = o.architecture;
  const int F = arch.features, H = arch.history_steps, N = arch.future_steps;
  if (H != data.options.history_steps || N != data.options.future_steps ||
      std::abs(arch.period_s - data.options.sample_period_s()) > 1e-9)
    throw InvalidParameter("train.architecture", "history/future steps and period must match the data protocol");
  const bool intention = o.kind == ModelKind::kIntention;
  std::vector<int> train_w = data.Select(static_cast<int>(Split::kTrain), true, intention);
  const std::vector<int> val_w = data.Select(static_cast<int>(Split::kValidation), true, intention);
  if (o.train_stride > 1) {
    std::vector<int> sub;
    for (std::size_t i = 0; i < train_w.size(); i += o.train_stride) sub.push_back(train_w[i]);
    train_w.swap(sub);
  }
  if (train_w.empty() || val_w.empty()) throw InputError(data.source, 0, "no training or no validation windows");
  WindowTensors train = MakeWindowTensors(data, train_w, H, N);
  if (o.mirror_augmentation) AppendMirrorImages(train, F);
  const WindowTensors val = MakeWindowTensors(data, val_w, H, N);

  PredictionModel model(o.kind, arch);
  model.protocol = data.options;
  model.normalisation = ComputeNormalisation(train, F);
  std::mt19937_64 init_rng(o.seed);
  if (model.networks.nio) model.networks.nio->Initialize(init_rng);
  if (model.networks.classifier) model.networks.classifier->Initialize(init_rng);
  if (model.networks.trajectory) model.networks.trajectory->Initialize(init_rng);
  nn::ParameterList<float> params = model.networks.Parameters();

  std::vector<double> class_weights = {1.0, 1.0, 1.0};
  if (intention) {
    std::array<double, 3> count{0, 0, 0};
    for (int l : train.labels) count[l] += 1;
    for (int c = 0; c < 3; ++c)
      class_weights[c] = std::pow(static_cast<double>(train.labels.size()) / (3.0 * std::max(1.0, count[c])), o.class_weight_power);
  }

  // Stages: the intention model first trains its classifier (early stopping on the validation
  // cross-entropy), then its conditioned trajectory network with the classifier fixed (early
  // stopping on the validation RMSE); the other models have one stage.
  const int n_stages = intention ? 2 : 1;
  auto stage_params = [&](int stage) {
    if (!intention) return params;
    return stage == 0 ? model.networks.classifier->Parameters() : model.networks.trajectory->Parameters();
  };
  int stage = 0, first_epoch = 1;
  std::uint64_t rng = o.seed ^ 0x5AFE1A9Eull;
  json history = json::array();
  json resume_state;
  if (o.resume) {
    std::ifstream in(o.checkpoint_path);
    if (!in) throw InputError(o.checkpoint_path, 0, "cannot open checkpoint for --resume");
    try {
      resume_state = json::parse(in);
      if (resume_state.value("format", "") != "safelane-training-checkpoint" || resume_state.at("kind") != ToString(o.kind))
        throw InputError(o.checkpoint_path, 0, "not a checkpoint of a '" + ToString(o.kind) + "' model");
      std::vector<nn::Matrix<float>> cur;
      JsonToMatrices(resume_state.at("current"), cur, params, o.checkpoint_path);
      for (std::size_t k = 0; k < params.size(); ++k) params[k]->value = cur[k];
      stage = resume_state.at("stage");
      first_epoch = resume_state.at("epoch").get<int>() + 1;
      rng = resume_state.at("rng").get<std::uint64_t>();
      history = resume_state.at("history");
    } catch (const json::exception& e) {
      throw InputError(o.checkpoint_path, 0, std::string("corrupt checkpoint: ") + e.what());
    }
  }

  const long n_train = static_cast<long>(train.history.cols());  // windows, twice with the mirror images
  const long batches = (n_train + o.batch_size - 1) / o.batch_size;
  std::vector<int> order(n_train);
  bool stopped_early = false;
  int epochs_run = 0, best_epoch = 0;
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  long batches_done_here = 0;
  bool out_of_time = false;
  for (; stage < n_stages && !out_of_time; ++stage, first_epoch = 1) {
    nn::ParameterList<float> sp = stage_params(stage);
    nn::Adam<float> adam(sp, o.adam);
    double lr = o.adam.learning_rate;
    std::vector<nn::Matrix<float>> best(sp.size());
    for (std::size_t k = 0; k < sp.size(); ++k) best[k] = sp[k]->value;
    double best_score = std::numeric_limits<double>::infinity();
    int bad_epochs = 0;
    best_epoch = 0;
    if (!resume_state.is_null() && first_epoch > 1) {
      try {
        JsonToMatrices(resume_state.at("best"), best, sp, o.checkpoint_path);
        JsonToMatrices(resume_state.at("adam_m"), adam.first_moments(), sp, o.checkpoint_path);
        JsonToMatrices(resume_state.at("adam_v"), adam.second_moments(), sp, o.checkpoint_path);
        adam.set_steps(resume_state.at("adam_steps"));
        lr = resume_state.at("learning_rate");
        best_score = resume_state.at("best_score");
        best_epoch = resume_state.at("best_epoch");
        bad_epochs = resume_state.at("bad_epochs");
      } catch (const json::exception& e) {
        throw InputError(o.checkpoint_path, 0, std::string("corrupt checkpoint: ") + e.what());
      }
      resume_state = json();
    }
    int epoch = first_epoch;
    for (; epoch <= o.max_epochs; ++epoch) {
      if (bad_epochs >= o.patience) {
        stopped_early = true;
        break;
      }
      adam.set_learning_rate(lr);
      for (long i = 0; i < n_train; ++i) order[i] = static_cast<int>(i);
      for (long i = n_train; i > 1; --i) std::swap(order[i - 1], order[NextRandom(rng) % static_cast<std::uint64_t>(i)]);
      double loss_sum = 0.0;
      TrainProgress pr;
      pr.epoch = epoch;
      pr.max_epochs = o.max_epochs;
      pr.batches = batches;
      for (long b = 0; b < batches; ++b) {
        std::vector<int> cols(order.begin() + b * o.batch_size, order.begin() + std::min(n_train, (b + 1) * o.batch_size));
        Batch<float> batch = MakeBatch(train, cols, model.normalisation, F);
        batch.class_weights = class_weights;
        nn::ZeroGradients(params);
        double loss = 0.0;
        if (model.networks.nio) loss = model.networks.nio->LossAndGradient(batch);
        if (intention && stage == 0) loss = model.networks.classifier->LossAndGradient(batch);
        if (model.networks.trajectory && (!intention || stage == 1)) {
          if (intention) batch.condition = OneHot(batch.labels);  // teacher forcing: the decoder learns from the true manoeuvre
          loss = model.networks.trajectory->LossAndGradient(batch);
        }
        nn::ClipGradientNorm(sp, o.clip_norm);
        adam.Step();
        loss_sum += loss;
        ++batches_done_here;
        if (progress && (b % 20 == 0 || b + 1 == batches)) {
          pr.batch = b + 1;
          pr.train_loss = loss_sum / (b + 1);
          pr.elapsed_s = elapsed();
          const long left = (n_stages - stage - 1) * o.max_epochs * batches + (o.max_epochs - epoch) * batches + (batches - b - 1);
          pr.remaining_s = pr.elapsed_s / batches_done_here * left;
          progress(pr);
        }
      }
      const Validation v = Validate(model.networks, val, model.normalisation, F, N, 256);
      const double score = intention && stage == 0 ? v.ce : v.rmse_m;
      pr.epoch_done = true;
      pr.batch = batches;
      pr.train_loss = loss_sum / batches;
      pr.val_rmse_m = v.rmse_m;
      pr.val_rmse_5s_m = v.rmse_5s_m;
      pr.val_cross_entropy = v.ce;
      pr.val_accuracy = v.accuracy;
      pr.score = score;
      pr.improved = score < best_score;
      if (pr.improved) {
        best_score = score;
        best_epoch = epoch;
        bad_epochs = 0;
        for (std::size_t k = 0; k < sp.size(); ++k) best[k] = sp[k]->value;
      } else {
        ++bad_epochs;
      }
      lr *= o.learning_rate_decay;
      ++epochs_run;
      history.push_back({{"stage", intention ? (stage == 0 ? "classifier" : "trajectory") : "trajectory"}, {"epoch", epoch},
                         {"train_loss", pr.train_loss}, {"val_rmse_m", v.rmse_m}, {"val_rmse_5s_m", v.rmse_5s_m},
                         {"val_cross_entropy", v.ce}, {"val_accuracy", v.accuracy}, {"score", score}, {"elapsed_s", elapsed()}});
      pr.elapsed_s = elapsed();
      pr.remaining_s = pr.elapsed_s / std::max(1L, batches_done_here) *
                       ((n_stages - stage - 1) * o.max_epochs + (o.max_epochs - epoch)) * batches;
      if (progress) progress(pr);
      if (!o.checkpoint_path.empty()) {
        json c = {{"format", "safelane-training-checkpoint"}, {"kind", ToString(o.kind)}, {"stage", stage}, {"epoch", epoch},
                  {"current", ParamsToJson(params, 0, nullptr)}, {"best", ParamsToJson(sp, 1, &best)},
                  {"adam_m", ParamsToJson(sp, 1, &adam.first_moments())},
                  {"adam_v", ParamsToJson(sp, 1, &adam.second_moments())}, {"adam_steps", adam.steps()},
                  {"learning_rate", lr}, {"best_score", best_score}, {"best_epoch", best_epoch}, {"bad_epochs", bad_epochs},
                  {"rng", rng}, {"history", history}};
        WriteFileAtomically(o.checkpoint_path, [&](std::ostream& os) { os << c.dump() << '\n'; });
      }
      if (o.max_minutes > 0 && elapsed() > 60.0 * o.max_minutes) {
        out_of_time = true;
        break;
      }
    }
    if (bad_epochs >= o.patience) stopped_early = true;
    for (std::size_t k = 0; k < sp.size(); ++k) sp[k]->value = best[k];
  }
  const Validation v = Validate(model.networks, val, model.normalisation, F, N, 256);

  json training = {
      {"data", {{"source", data.source}, {"tracks", data.tracks.size()}, {"train_windows", train_w.size()},
                {"validation_windows", val_w.size()}, {"split", "by vehicle id 70/10/20, seed " + std::to_string(data.options.split_seed)}}},
      {"settings", {{"batch_size", o.batch_size}, {"max_epochs", o.max_epochs}, {"patience", o.patience},
                    {"learning_rate", o.adam.learning_rate}, {"learning_rate_decay", o.learning_rate_decay},
                    {"clip_norm", o.clip_norm}, {"train_stride", o.train_stride}, {"class_weights", class_weights},
                    {"mirror_augmentation", o.mirror_augmentation},
                    {"optimizer", "adam"}, {"loss", intention ? "mse(residual) + weighted cross-entropy" : "mse(residual)"}}},
      {"seed", o.seed},
      {"epochs_run", epochs_run},
      {"best_epoch", best_epoch},
      {"stopped_early", stopped_early},
      {"history", history},
      {"wall_time_s", elapsed()},
      {"provenance", ToJson(CurrentProvenance(nn::simd::InferenceKernelDescription()))}};
  model.training_json = training.dump();
  json metrics = {{"validation", {{"rmse_m", v.rmse_m}, {"rmse_5s_m", v.rmse_5s_m}}}};
  if (intention) {
    metrics["validation"]["cross_entropy"] = v.ce;
    metrics["validation"]["accuracy"] = v.accuracy;
  }
  model.metrics_json = metrics.dump();
  return model;
}

}  // namespace safelane
