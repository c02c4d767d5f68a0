#include "safelane/prediction/model.hpp"

#include <unistd.h>

#include <climits>
#include <cmath>
#include <cstdio>
#include <limits>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <sstream>

#include "safelane/core/checksum.hpp"
#include "safelane/core/error.hpp"
#include "safelane/core/io.hpp"
#include "prediction/weight_blocks.hpp"

namespace safelane {

using nlohmann::json;

std::string ToString(ModelKind k) {
  switch (k) {
    case ModelKind::kNio: return "nio";
    case ModelKind::kLstm: return "lstm";
    case ModelKind::kIntention: return "intention";
    case ModelKind::kSocial: return "social";
  }
  return "lstm";
}

ModelKind ModelKindFromString(const std::string& s) {
  if (s == "nio") return ModelKind::kNio;
  if (s == "lstm") return ModelKind::kLstm;
  if (s == "intention") return ModelKind::kIntention;
  if (s == "social") return ModelKind::kSocial;
  throw InvalidParameter("model kind", "unknown '" + s + "' (nio, lstm, intention, social)");
}

void ArchitectureOptions::Validate(const std::string& prefix) const {
  auto pos = [&](int v, const char* f) {
    if (v < 1) throw InvalidParameter(prefix + "." + f, "must be at least 1, got " + std::to_string(v));
  };
  pos(features, "features");
  pos(history_steps, "history_steps");
  pos(future_steps, "future_steps");
  pos(nio_delays, "nio_delays");
  pos(nio_hidden, "nio_hidden");
  pos(encoder_hidden, "encoder_hidden");
  pos(decoder_hidden, "decoder_hidden");
  pos(classifier_hidden, "classifier_hidden");
  pos(neighbour_hidden, "neighbour_hidden");
  // Upper bounds: far above any useful size, low enough that a corrupt file cannot make the
  // loader allocate gigabytes (project choice).
  auto at_most = [&](int v, int hi, const char* f) {
    if (v > hi) throw InvalidParameter(prefix + "." + f, "must be at most " + std::to_string(hi) + ", got " + std::to_string(v));
  };
  at_most(history_steps, 1000, "history_steps");
  at_most(future_steps, 1000, "future_steps");
  at_most(nio_delays, 1000, "nio_delays");
  at_most(nio_hidden, 4096, "nio_hidden");
  at_most(encoder_hidden, 4096, "encoder_hidden");
  at_most(decoder_hidden, 4096, "decoder_hidden");
  at_most(classifier_hidden, 4096, "classifier_hidden");
  at_most(neighbour_hidden, 4096, "neighbour_hidden");
  neighbours.Validate(prefix + ".neighbours");
  detail::RequirePositive(period_s, prefix + ".period_s");
  if (nio_delays > history_steps) throw InvalidParameter(prefix + ".nio_delays", "must not exceed history_steps");
  if (features != kFeatureCount) throw InvalidParameter(prefix + ".features", "must be " + std::to_string(kFeatureCount));
}

namespace {

// An integer field of a model file: a JSON integer within [lo, hi] (a float or a huge value
// would otherwise be cast to int unchecked).
int IntField(const json& j, const char* key, long long lo, long long hi) {
  const json& v = j.at(key);
  if (!v.is_number_integer()) throw InvalidParameter(key, "must be an integer, got " + v.dump());
  const long long x = v.is_number_unsigned() && v.get<unsigned long long>() > static_cast<unsigned long long>(hi)
                          ? hi + 1
                          : v.get<long long>();
  if (x < lo || x > hi)
    throw InvalidParameter(key, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + v.dump());
  return static_cast<int>(x);
}

// checksum_fnv1a64 (docs/models.md, "The checksum").
std::string ModelChecksum(const std::string& bytes) { return Fnv1a64Hex(bytes, kModelFileFnvOffsetBasis); }

// The text of the top-level member `key` of the JSON object `text` exactly as it stands in the
// file (the text is valid JSON: json::parse read it); "" when there is none.
std::string RawMemberText(const std::string& text, const std::string& key) {
  std::size_t i = 0;
  const auto ws = [&] {
    while (i < text.size() && (text[i] == ' ' || text[i] == '\t' || text[i] == '\n' || text[i] == '\r')) ++i;
  };
  const auto skip_string = [&] {  // at the opening quote; ends after the closing one
    for (++i; i < text.size() && text[i] != '"'; ++i)
      if (text[i] == '\\') ++i;
    ++i;
  };
  const auto skip_value = [&] {
    if (text[i] == '"') return skip_string();
    if (text[i] != '{' && text[i] != '[') {
      while (i < text.size() && std::string(",}] \t\r\n").find(text[i]) == std::string::npos) ++i;
      return;
    }
    int depth = 0;
    while (i < text.size()) {
      const char c = text[i];
      if (c == '"') {
        skip_string();
        continue;
      }
      ++i;
      if (c == '{' || c == '[') ++depth;
      if ((c == '}' || c == ']') && --depth == 0) return;
    }
  };
  ws();
  if (i >= text.size() || text[i] != '{') return "";
  ++i;
  while (true) {
    ws();
    if (i >= text.size() || text[i] != '"') return "";
    const std::size_t key_begin = i + 1;
    skip_string();
    const std::string name = text.substr(key_begin, i - 1 - key_begin);
    ws();
    if (i >= text.size() || text[i] != ':') return "";
    ++i;
    ws();
    const std::size_t value_begin = i;
    skip_value();
    if (name == key) return text.substr(value_begin, i - value_begin);
    ws();
    if (i >= text.size() || text[i] != ',') return "";
    ++i;
  }
}

json ProtocolToJson(const ProtocolOptions& p) {
  return {{"frame_period_s", p.frame_period_s}, {"frame_stride", p.frame_stride}, {"history_steps", p.history_steps},
          {"future_steps", p.future_steps}, {"min_lane_dwell_s", p.min_lane_dwell_s},
          {"intention_horizon_s", p.intention_horizon_s}, {"heading_window_s", p.heading_window_s},
          {"max_gap_rate_mps", p.max_gap_rate_mps}, {"train_fraction", p.train_fraction},
          {"validation_fraction", p.validation_fraction}, {"split_seed", p.split_seed},
          {"highway", {{"lane_count", p.highway.lane_count}, {"lane_width_m", p.highway.lane_width_m},
                       {"first_lane_center_y_m", p.highway.first_lane_center_y_m},
                       {"reference_y_m", p.highway.reference_y_m}}}};
}

ProtocolOptions ProtocolFromJson(const json& j) {
  ProtocolOptions p;
  p.frame_period_s = j.at("frame_period_s");
  p.frame_stride = IntField(j, "frame_stride", 1, 100000);
  p.history_steps = IntField(j, "history_steps", 1, 100000);
  p.future_steps = IntField(j, "future_steps", 1, 100000);
  p.min_lane_dwell_s = j.at("min_lane_dwell_s");
  p.intention_horizon_s = j.at("intention_horizon_s");
  p.heading_window_s = j.at("heading_window_s");
  p.max_gap_rate_mps = j.at("max_gap_rate_mps");
  p.train_fraction = j.at("train_fraction");
  p.validation_fraction = j.at("validation_fraction");
  p.split_seed = j.at("split_seed").get<std::uint64_t>();
  const json& h = j.at("highway");
  p.highway.lane_count = IntField(h, "lane_count", 1, 100);
  p.highway.lane_width_m = h.at("lane_width_m");
  p.highway.first_lane_center_y_m = h.at("first_lane_center_y_m");
  p.highway.reference_y_m = h.at("reference_y_m");
  return p;
}

json ArchitectureToJson(const ArchitectureOptions& a, ModelKind kind) {
  json j = {{"features", a.features}, {"feature_names", std::vector<std::string>(FeatureNames().begin(), FeatureNames().end())},
          {"history_steps", a.history_steps}, {"future_steps", a.future_steps}, {"period_s", a.period_s},
          {"nio_delays", a.nio_delays}, {"nio_hidden", a.nio_hidden}, {"encoder_hidden", a.encoder_hidden},
          {"decoder_hidden", a.decoder_hidden}, {"classifier_hidden", a.classifier_hidden}};
  if (kind == ModelKind::kSocial) {
    j["neighbour_hidden"] = a.neighbour_hidden;
    j["neighbour_ahead_m"] = a.neighbours.ahead_m;
    j["neighbour_behind_m"] = a.neighbours.behind_m;
    j["neighbour_slots"] = std::vector<std::string>(NeighbourSlotNames().begin(), NeighbourSlotNames().end());
    j["neighbour_features"] = std::vector<std::string>(NeighbourFeatureNames().begin(), NeighbourFeatureNames().end());
    for (const auto& [name, value] : NeighbourPoolingNames())
      if (value == a.neighbour_pooling) j["neighbour_pooling"] = name;
  }
  return j;
}

ArchitectureOptions ArchitectureFromJson(const json& j) {
  ArchitectureOptions a;
  a.features = IntField(j, "features", INT_MIN, INT_MAX);  // range checked by Validate
  a.history_steps = IntField(j, "history_steps", INT_MIN, INT_MAX);  // range checked by Validate
  a.future_steps = IntField(j, "future_steps", INT_MIN, INT_MAX);  // range checked by Validate
  a.period_s = j.at("period_s");
  a.nio_delays = IntField(j, "nio_delays", INT_MIN, INT_MAX);  // range checked by Validate
  a.nio_hidden = IntField(j, "nio_hidden", INT_MIN, INT_MAX);  // range checked by Validate
  a.encoder_hidden = IntField(j, "encoder_hidden", INT_MIN, INT_MAX);  // range checked by Validate
  a.decoder_hidden = IntField(j, "decoder_hidden", INT_MIN, INT_MAX);  // range checked by Validate
  a.classifier_hidden = IntField(j, "classifier_hidden", INT_MIN, INT_MAX);  // range checked by Validate
  if (j.contains("neighbour_hidden")) {  // kind social only
    a.neighbour_hidden = IntField(j, "neighbour_hidden", INT_MIN, INT_MAX);  // range checked by Validate
    a.neighbours.ahead_m = j.at("neighbour_ahead_m");
    a.neighbours.behind_m = j.at("neighbour_behind_m");
    // The slot layout is this build's (neighbour_grid.hpp): a file of another layout (e.g. one
    // without the lateral speed and lane offset features) cannot be fed correctly.
    const auto names = [&](const char* key, const auto& expected) {
      const std::vector<std::string> got = j.at(key).get<std::vector<std::string>>(), want(expected.begin(), expected.end());
      if (got != want) throw InvalidParameter(std::string("architecture.") + key, "must be " + json(want).dump() + ", got " + json(got).dump());
    };
    names("neighbour_slots", NeighbourSlotNames());
    names("neighbour_features", NeighbourFeatureNames());
    const std::string pooling = j.at("neighbour_pooling");
    bool known = false;
    for (const auto& [name, value] : NeighbourPoolingNames())
      if (pooling == name) a.neighbour_pooling = value, known = true;
    if (!known) throw InvalidParameter("architecture.neighbour_pooling", "must be concat or mean, got '" + pooling + "'");
  }
  return a;
}

}  // namespace

void SaveModel(const PredictionModel& model, const std::string& path) {
  json content;
  content["name"] = model.name;
  content["kind"] = ToString(model.kind);
  content["architecture"] = ArchitectureToJson(model.architecture, model.kind);
  content["protocol"] = ProtocolToJson(model.protocol);
  content["normalisation"] = {{"input_mean", model.normalisation.input_mean},
                              {"input_std", model.normalisation.input_std},
                              {"target_scale_m", model.normalisation.target_scale_m}};
  content["training"] = json::parse(model.training_json);
  content["metrics"] = json::parse(model.metrics_json);
  auto& nets = const_cast<ModelNetworks<float>&>(model.networks);  // Parameters() is non-const; read only here
  content["parameters"] = detail::WeightBlocksJson(nets.Parameters());
  WriteModelFileContent(path, content.dump());
}

void WriteModelFileContent(const std::string& path, const std::string& content_json) {
  const json content = json::parse(content_json);
  const std::string text = content.dump();
  json file = {{"format", PredictionModel::kFormat}, {"format_version", PredictionModel::kFormatVersion},
               {"checksum_fnv1a64", ModelChecksum(text)}, {"content", content}};
  WriteFileAtomically(path, [&](std::ostream& os) { os << file.dump() << '\n'; });
}

std::string ReadModelFileContent(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, 0, "cannot open model file");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  json file;
  try {
    file = json::parse(text);
  } catch (const json::exception& e) {
    throw InputError(path, 0, std::string("corrupt model file (not valid JSON): ") + e.what());
  }
  try {
    if (!file.is_object() || file.value("format", "") != PredictionModel::kFormat)
      throw InputError(path, 0, std::string("not a safelane prediction model (format is not '") + PredictionModel::kFormat + "')");
    const int version = file.at("format_version");
    if (version != PredictionModel::kFormatVersion)
      throw InputError(path, 0, "model format version " + std::to_string(version) + " is not supported (this build reads version " +
                                    std::to_string(PredictionModel::kFormatVersion) + ")");
    const json& content = file.at("content");
    // docs/models.md, "The checksum": FNV-1a 64 (this offset basis) of the bytes of `content`
    // as they stand in the file; SaveModel writes them as nlohmann-json's dump(), which a file
    // re-indented by hand may still match.
    const std::string expected = file.at("checksum_fnv1a64");
    const std::string raw = ModelChecksum(RawMemberText(text, "content"));
    if (raw != expected && ModelChecksum(content.dump()) != expected)
      throw InputError(path, 0, "corrupt model file: checksum mismatch (expected " + expected + ", content gives " + raw + ")");
    return content.dump();
  } catch (const json::exception& e) {
    throw InputError(path, 0, std::string("malformed model file: ") + e.what());
  }
}

PredictionModel LoadModel(const std::string& path) {
  const json content = json::parse(ReadModelFileContent(path));
  try {
    if (content.value("kind", "") == "lc-planner")
      throw InputError(path, 0, "a lane-change planner model (kind 'lc-planner'), not a prediction model");
    // Validated before the networks are allocated: a negative or huge size must not reach Eigen.
    const ArchitectureOptions architecture = ArchitectureFromJson(content.at("architecture"));
    architecture.Validate();
    PredictionModel m(ModelKindFromString(content.at("kind")), architecture);
    m.name = content.at("name");
    m.protocol = ProtocolFromJson(content.at("protocol"));
    m.protocol.Validate("protocol");
    m.normalisation.input_mean = content.at("normalisation").at("input_mean").get<std::vector<double>>();
    m.normalisation.input_std = content.at("normalisation").at("input_std").get<std::vector<double>>();
    m.normalisation.target_scale_m = content.at("normalisation").at("target_scale_m");
    if (static_cast<int>(m.normalisation.input_mean.size()) != m.architecture.features ||
        static_cast<int>(m.normalisation.input_std.size()) != m.architecture.features)
      throw InputError(path, 0, "normalisation does not match the architecture's feature count");
    for (std::size_t i = 0; i < m.normalisation.input_std.size(); ++i)
      if (!(m.normalisation.input_std[i] > 0.0) || !std::isfinite(m.normalisation.input_std[i]) ||
          !std::isfinite(m.normalisation.input_mean[i]))
        throw InputError(path, 0, "normalisation.input_std[" + std::to_string(i) + "] must be positive and finite (mean finite)");
    if (!(m.normalisation.target_scale_m > 0.0) || !std::isfinite(m.normalisation.target_scale_m))
      throw InputError(path, 0, "normalisation.target_scale_m must be positive and finite");
    m.training_json = content.at("training").dump();
    m.metrics_json = content.at("metrics").dump();
    detail::ReadWeightBlocks(content.at("parameters"), m.networks.Parameters(), path);
    return m;
  } catch (const json::exception& e) {
    throw InputError(path, 0, std::string("malformed model file: ") + e.what());
  } catch (const InvalidParameter& e) {
    throw InputError(path, 0, std::string("model file has an invalid architecture: ") + e.what());
  }
}

std::vector<std::string> ModelSearchPaths() {
  std::vector<std::string> dirs;
  if (const char* env = std::getenv("SAFELANE_MODELS_DIR"); env && *env) dirs.push_back(env);
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const auto bin = exe.parent_path();
    dirs.push_back((bin / ".." / ".." / "models").lexically_normal().string());
    dirs.push_back((bin / ".." / "share" / "safelane" / "models").lexically_normal().string());
  }
#ifdef SAFELANE_SOURCE_MODELS_DIR
  dirs.push_back(SAFELANE_SOURCE_MODELS_DIR);
#endif
  return dirs;
}

std::string FindModelFile(const std::string& name_or_path) {
  std::error_code ec;
  if (std::filesystem::is_regular_file(name_or_path, ec)) return name_or_path;
  std::string searched;
  for (const auto& dir : ModelSearchPaths()) {
    const auto p = std::filesystem::path(dir) / (name_or_path + ".json");
    if (std::filesystem::is_regular_file(p, ec)) return p.string();
    searched += (searched.empty() ? "" : ", ") + dir;
  }
  throw InputError(name_or_path, 0, "no such model file, and no model of that name in " + searched);
}

}  // namespace safelane
