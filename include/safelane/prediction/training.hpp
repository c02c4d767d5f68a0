#pragma once
// Training of the network predictors on a Dataset (docs/prediction.md, "Training"): mini-batch
// Adam with gradient-norm clipping, early stopping on the validation split, fixed seeds,
// atomic checkpoints after every epoch and resumption from them.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "safelane/prediction/dataset.hpp"
#include "safelane/prediction/model.hpp"
#include "safelane/core/fields.hpp"

namespace safelane {

/// The network inputs and targets of a set of windows (columns).
struct WindowTensors {
  Eigen::MatrixXf history;   ///< history_steps * features x N (raw features, step-major)
  Eigen::MatrixXf residual;  ///< 2 future_steps x N: future position - constant-velocity extrapolation [m]
  std::vector<int> labels;   ///< manoeuvre of each window
  /// social model: history_steps * kNeighbourSlots * kNeighbourFeatureCount x N, the raw slot
  /// features of each window (NeighbourFeatures' layout); empty for the other models.
  Eigen::MatrixXf neighbours;
  /// The loss weight of each window (TrainOptions::interacting_weight); empty = 1 each.
  std::vector<double> weights;
};
/// With `neighbours` given, also the slot features of every window among the other tracks of its
/// frame (WindowNeighbourFeatures).
WindowTensors MakeWindowTensors(const Dataset& data, const std::vector<int>& windows, int history_steps, int future_steps,
                                const NeighbourGridOptions* neighbours = nullptr);

/// Mirror augmentation: appends to `t` the mirror image (y -> -y) of every column: dy, the lane
/// offset and the residuals' y negated, left and right swapped; the other features (speed,
/// acceleration, the leader's) are unchanged by the mirror. Doubles the rarer direction of
/// lane change with its physical counterpart. Feature layout of HistoryFeatures. The slot
/// features, when there are any, are mirrored too: the lateral ones negated
/// (kNeighbourFeatureMirrored), left and right slots swapped; the loss weights are repeated.
void AppendMirrorImages(WindowTensors& t, int features);

/// Per-feature mean and standard deviation (std floored at 1e-3 for constant features) and the
/// RMS of the residuals.
Normalisation ComputeNormalisation(const WindowTensors& train, int features);
/// Columns `cols` of the tensors as a normalised mini-batch (with the neighbour slots, when the
/// tensors have them, divided by kNeighbourInputScale).
Batch<float> MakeBatch(const WindowTensors& t, const std::vector<int>& cols, const Normalisation& norm, int features);

struct TrainOptions {
  ModelKind kind = ModelKind::kLstm;
  ArchitectureOptions architecture;
  nn::AdamOptions adam;
  int batch_size = 64;
  int max_epochs = 30;
  int patience = 4;                 ///< stop after this many epochs without a better validation score
  double clip_norm = 1.0;           ///< joint gradient-norm clip (Pascanu et al. 2013)
  double learning_rate_decay = 0.9; ///< learning rate multiplied by this after each epoch
  int train_stride = 1;             ///< use every n-th training window (they overlap heavily)
  double class_weight_power = 0.5;  ///< classifier class weight (N / (3 N_c))^power: 0 = none, 1 = balanced
  bool mirror_augmentation = false; ///< also train on the mirror image of every training window (AppendMirrorImages)
  /// The trajectory loss's weight of an interacting training window (InteractingWindow, within
  /// architecture.neighbours.ahead_m) relative to the others' 1: the windows in which a neighbour
  /// cuts in are about 4 % of the simulated data set, so the plain mean barely sees them.
  /// 1 = the plain mean (default); at most 100.
  double interacting_weight = 1.0;
  std::uint64_t seed = 1;
  double max_minutes = 0.0;         ///< 0 = no limit; else stop after the epoch that passes it
  std::string checkpoint_path;      ///< empty = no checkpoints
  bool resume = false;              ///< continue from checkpoint_path
  void Validate(const std::string& prefix = "train") const;

  /// Every field by name, once (safelane/core/fields.hpp): configuration files are read and
  /// written from this list.
  template <typename Visitor, typename Self>
  static void VisitFields(Visitor& v, Self& s) {
    v.Enum("kind", s.kind,
           FieldEnumNames<ModelKind>{{"lstm", ModelKind::kLstm}, {"nio", ModelKind::kNio}, {"intention", ModelKind::kIntention},
                                     {"social", ModelKind::kSocial}});
    v("architecture", s.architecture);
    v("adam", s.adam);
    v("batch_size", s.batch_size);
    v("max_epochs", s.max_epochs);
    v("patience", s.patience);
    v("clip_norm", s.clip_norm);
    v("learning_rate_decay", s.learning_rate_decay);
    v("train_stride", s.train_stride);
    v("class_weight_power", s.class_weight_power);
    v("mirror_augmentation", s.mirror_augmentation);
    v("interacting_weight", s.interacting_weight);
    v("seed", s.seed);
    v("max_minutes", s.max_minutes);
    v.Skip("checkpoint_path");  // command line only (train --checkpoint): where, not how, to train
    v.Skip("resume");           // command line only (train --resume)
  }
};

struct TrainProgress {
  int epoch = 0, max_epochs = 0;
  long batch = 0, batches = 0;      ///< within the epoch
  double train_loss = 0.0;          ///< running mean over the epoch
  bool epoch_done = false;
  double val_rmse_m = 0.0;          ///< over all horizons (epoch_done only)
  double val_rmse_5s_m = 0.0;
  double val_cross_entropy = 0.0;   ///< intention model
  double val_accuracy = 0.0;        ///< intention model
  double score = 0.0;               ///< what early stopping minimises
  bool improved = false;
  double elapsed_s = 0.0, remaining_s = 0.0;  ///< remaining: at most, if no early stop
};

using ProgressCallback = std::function<void(const TrainProgress&)>;

/// Tunes glibc's allocator for training (large buffers stay in the heap instead of being
/// mmap-ed and returned on every batch); TrainModel calls it. Process-wide, harmless elsewhere.
void KeepHeapMemory();

/// Trains a model; the returned model holds the best validation weights, the training record
/// (settings, data, epochs) and the validation metrics.
PredictionModel TrainModel(const Dataset& data, const TrainOptions& options, const ProgressCallback& progress = {});

}  // namespace safelane
