#pragma once
// A trained prediction model and its file (docs/prediction.md, "Model files"): versioned,
// self-describing JSON (architecture, normalisation, training data and settings, metrics,
// weights) with an FNV-1a 64-bit checksum of the content. Loading a corrupt file (bad JSON,
// checksum mismatch) or a mismatched one (other format or version, weights that do not fit
// the architecture) throws InputError naming the file.
#include <memory>
#include <string>
#include <vector>

#include "safelane/prediction/dataset.hpp"
#include "safelane/prediction/neighbour_grid.hpp"
#include "safelane/prediction/networks.hpp"
#include "safelane/core/fields.hpp"

namespace safelane {

enum class ModelKind { kNio, kLstm, kIntention, kSocial };
std::string ToString(ModelKind k);
ModelKind ModelKindFromString(const std::string& s);  ///< "nio", "lstm", "intention", "social"

/// The names of NeighbourPooling in configuration and model files.
inline FieldEnumNames<NeighbourPooling> NeighbourPoolingNames() {
  return {{"concat", NeighbourPooling::kConcat}, {"mean", NeighbourPooling::kMean}};
}

struct ArchitectureOptions {
  int features = kFeatureCount;
  int history_steps = 16;       ///< 3 s at 5 Hz
  int future_steps = 25;        ///< 5 s at 5 Hz
  double period_s = 0.2;        ///< 5 Hz
  int nio_delays = 5;           ///< tapped delay line: the last 1 s (MATLAB's default is 1:2; project choice)
  int nio_hidden = 32;          ///< MATLAB's default is 10 tanh units; project choice for a 50-output net
  int encoder_hidden = 48;      ///< project choice (CS-LSTM: 64), sized to train in minutes on 2 cores
  int decoder_hidden = 48;      ///< project choice (CS-LSTM: 128)
  int classifier_hidden = 32;   ///< project choice
  /// social: units of the LSTM shared by the neighbour slots (project choice: 6 inputs per step,
  /// a third of the own encoder), how the slots are pooled (concat: kept apart, the default;
  /// mean) and the slots' ranges (NeighbourGridOptions). Written to and read from the file for
  /// kind social only.
  int neighbour_hidden = 16;
  NeighbourPooling neighbour_pooling = NeighbourPooling::kConcat;
  NeighbourGridOptions neighbours;
  void Validate(const std::string& prefix = "architecture") const;

  /// Every field by name, once (safelane/core/fields.hpp): configuration files are read and
  /// written from this list.
  template <typename Visitor, typename Self>
  static void VisitFields(Visitor& v, Self& s) {
    v("features", s.features);
    v("history_steps", s.history_steps);
    v("future_steps", s.future_steps);
    v("period_s", s.period_s);
    v("nio_delays", s.nio_delays);
    v("nio_hidden", s.nio_hidden);
    v("encoder_hidden", s.encoder_hidden);
    v("decoder_hidden", s.decoder_hidden);
    v("classifier_hidden", s.classifier_hidden);
    v("neighbour_hidden", s.neighbour_hidden);
    v.Enum("neighbour_pooling", s.neighbour_pooling, NeighbourPoolingNames());
    v("neighbours", s.neighbours);
  }
};

/// Input standardisation (x - mean) / std per feature, and the residual scale (metres per
/// network output unit), computed on the training split and stored in the model.
struct Normalisation {
  std::vector<double> input_mean, input_std;
  double target_scale_m = 1.0;
};

/// Network weights of one model, in scalar type T.
template <typename T>
struct ModelNetworks {
  std::unique_ptr<NioNetwork<T>> nio;
  std::unique_ptr<EncoderDecoder<T>> trajectory;     ///< lstm and intention models
  std::unique_ptr<IntentionClassifier<T>> classifier;  ///< intention model
  std::unique_ptr<SocialEncoderDecoder<T>> social;     ///< social model

  ModelNetworks() = default;
  ModelNetworks(ModelNetworks&&) noexcept = default;
  ModelNetworks& operator=(ModelNetworks&&) noexcept = default;
  ModelNetworks(const ModelNetworks& o) { *this = o; }
  ModelNetworks& operator=(const ModelNetworks& o) {  // deep copy
    if (this == &o) return *this;
    nio = o.nio ? std::make_unique<NioNetwork<T>>(*o.nio) : nullptr;
    trajectory = o.trajectory ? std::make_unique<EncoderDecoder<T>>(*o.trajectory) : nullptr;
    classifier = o.classifier ? std::make_unique<IntentionClassifier<T>>(*o.classifier) : nullptr;
    social = o.social ? std::make_unique<SocialEncoderDecoder<T>>(*o.social) : nullptr;
    return *this;
  }
  nn::ParameterList<T> Parameters() {
    nn::ParameterList<T> p;
    if (nio) p = nio->Parameters();
    if (classifier)
      for (auto* q : classifier->Parameters()) p.push_back(q);
    if (trajectory)
      for (auto* q : trajectory->Parameters()) p.push_back(q);
    if (social)
      for (auto* q : social->Parameters()) p.push_back(q);
    return p;
  }
};

template <typename T>
ModelNetworks<T> MakeNetworks(ModelKind kind, const ArchitectureOptions& a) {
  ModelNetworks<T> n;
  switch (kind) {
    case ModelKind::kNio:
      n.nio = std::make_unique<NioNetwork<T>>(a.features, a.nio_delays, a.nio_hidden, a.future_steps);
      break;
    case ModelKind::kLstm:
      n.trajectory = std::make_unique<EncoderDecoder<T>>(a.features, a.encoder_hidden, a.decoder_hidden, 0, a.future_steps);
      break;
    case ModelKind::kIntention:
      n.classifier = std::make_unique<IntentionClassifier<T>>(a.features, a.classifier_hidden);
      n.trajectory = std::make_unique<EncoderDecoder<T>>(a.features, a.encoder_hidden, a.decoder_hidden,
                                                        IntentionClassifier<T>::kClasses, a.future_steps);
      break;
    case ModelKind::kSocial:
      n.social = std::make_unique<SocialEncoderDecoder<T>>(a.features, kNeighbourFeatureCount, kNeighbourSlots, a.encoder_hidden,
                                                          a.neighbour_hidden, a.decoder_hidden, a.future_steps, a.neighbour_pooling);
      break;
  }
  return n;
}

struct PredictionModel {
  static constexpr const char* kFormat = "safelane-prediction-model";
  static constexpr int kFormatVersion = 1;

  std::string name;                 ///< e.g. "lstm-ngsim"
  ModelKind kind = ModelKind::kLstm;
  ArchitectureOptions architecture;
  ProtocolOptions protocol;         ///< the data protocol it was trained with (rate, lengths, highway)
  Normalisation normalisation;
  std::string training_json = "{}";  ///< data, settings, seed, command, commit, machine, time
  std::string metrics_json = "{}";   ///< evaluation metrics (validation/test)
  ModelNetworks<float> networks;

  PredictionModel() = default;
  PredictionModel(ModelKind k, const ArchitectureOptions& a) : kind(k), architecture(a), networks(MakeNetworks<float>(k, a)) {}
};

/// The envelope every model file of the toolkit shares, {"format": kFormat, "format_version",
/// "checksum_fnv1a64", "content"} (docs/models.md, "The checksum"), for other kinds of model
/// than the predictors' (the learned lane-change planner, planning/lstm_lane_change_planner.hpp):
/// writes `content_json` (a JSON object's text) atomically with its checksum...
void WriteModelFileContent(const std::string& path, const std::string& content_json);
/// ... and reads it back: the content's JSON text after the format, version and checksum checks
/// (InputError naming the file otherwise).
std::string ReadModelFileContent(const std::string& path);

/// Writes the model atomically (temporary file + rename).
void SaveModel(const PredictionModel& model, const std::string& path);
PredictionModel LoadModel(const std::string& path);

/// The folders searched for a model name, in order: $SAFELANE_MODELS_DIR, <exe>/../../models
/// (a build tree inside the source tree), <exe>/../share/safelane/models (installed), and the
/// source tree's models/ folder recorded at build time.
std::vector<std::string> ModelSearchPaths();
/// "lstm-ngsim" -> the path of lstm-ngsim.json in the first search folder that has it; a path
/// to an existing file is returned unchanged. Throws InputError listing the folders searched.
std::string FindModelFile(const std::string& name_or_path);

}  // namespace safelane
