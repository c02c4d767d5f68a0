// The registry of variants (safelane/experiment/variants.hpp): the built-ins are registered in
// it like the variants of a program, so that VariantNames(), the specs the commands accept and
// the predictors the comparison runs come from one list.
#include "safelane/experiment/variants.hpp"

#include <algorithm>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>

#include "safelane/core/checksum.hpp"
#include "safelane/core/error.hpp"
#include "safelane/experiment/comparison.hpp"
#include "safelane/prediction/model.hpp"
#include "safelane/prediction/predictor.hpp"
#include "safelane/sim/oracle_predictor.hpp"

namespace safelane {

namespace {

struct RegisteredVariant {
  std::string name;
  VariantKind kind = VariantKind::kRegistered;
  VariantFactory factory;
};

// A predictor loaded once, when the factory is made: a missing or corrupt model file is
// reported before the episode starts.
MpcController::PredictorFactory Fixed(std::shared_ptr<const Predictor> p) {
  return [p](const EgoObservation&) { return p; };
}

// The model of a built-in network variant: "lstm" with models "sim" -> lstm-sim. The
// interaction-aware "social" is trained on the simulation only (the NGSIM subset holds too few
// neighbours, docs/prediction.md): social-sim whatever the model set.
std::string NetworkModelName(const std::string& variant, const ComparisonOptions& o) {
  return variant == "social" ? "social-sim" : variant + "-" + o.models;
}

struct Registry {
  std::mutex mutex;
  std::vector<RegisteredVariant> variants;

  Registry() {
    for (const char* network : {"lstm", "nio"}) {
      const std::string name = network;
      variants.push_back({name, VariantKind::kNetwork, [name](const ComparisonOptions& o) {
                            return Fixed(MakePredictor(NetworkModelName(name, o)));
                          }});
    }
    variants.push_back({"cv", VariantKind::kConstantVelocity,
                        [](const ComparisonOptions&) { return Fixed(MakePredictor("cv")); }});
    variants.push_back({"oracle", VariantKind::kOracle, [](const ComparisonOptions& options) -> MpcController::PredictorFactory {
                          const OracleOptions oracle = options.oracle;
                          return [oracle](const EgoObservation& obs) -> std::shared_ptr<const Predictor> {
                            if (!obs.world) throw std::invalid_argument("the oracle variant needs the episode's world");
                            return std::make_shared<OraclePredictor>(obs.world, oracle);
                          };
                        }});
    // After the built-ins, not one of BuiltinVariantNames ("all"): the comparisons' default set is unchanged.
    variants.push_back({"social", VariantKind::kNetwork, [](const ComparisonOptions& o) {
                          return Fixed(MakePredictor(NetworkModelName("social", o)));
                        }});
  }
};

Registry& TheRegistry() {
  static Registry registry;
  return registry;
}

std::string Quoted(const std::string& s) { return "\"" + s + "\""; }

RegisteredVariant Find(const std::string& name) {
  Registry& r = TheRegistry();
  std::lock_guard<std::mutex> lock(r.mutex);
  for (const RegisteredVariant& v : r.variants)
    if (v.name == name) return v;
  throw InvalidParameter("variant", "unknown variant " + Quoted(name) + " (expected one of " + [&] {
    std::string out;
    for (const RegisteredVariant& v : r.variants) out += (out.empty() ? "" : ", ") + v.name;
    return out;
  }() + ", or NAME=MODEL_FILE)");
}

}  // namespace

std::string ToString(VariantKind kind) {
  switch (kind) {
    case VariantKind::kNetwork: return "network";
    case VariantKind::kConstantVelocity: return "constant-velocity";
    case VariantKind::kOracle: return "oracle";
    case VariantKind::kModelFile: return "model-file";
    case VariantKind::kRegistered: return "registered";
  }
  return "?";
}

bool IsValidVariantName(const std::string& name) {
  if (name.empty() || name.size() > 40 || name == "all") return false;
  const auto ok = [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '.' || c == '-';
  };
  if (!std::all_of(name.begin(), name.end(), ok)) return false;
  return name[0] != '_' && name[0] != '.' && name[0] != '-';
}

void RegisterVariant(const std::string& name, VariantFactory factory) {
  if (!IsValidVariantName(name))
    throw InvalidParameter("variant", "invalid variant name " + Quoted(name) +
                                          ": 1 to 40 characters of letters, digits, '_', '.', '-', starting with a letter "
                                          "or digit, and not \"all\"");
  if (!factory) throw InvalidParameter("variant", "variant " + Quoted(name) + " registered without a factory");
  Registry& r = TheRegistry();
  std::lock_guard<std::mutex> lock(r.mutex);
  for (const RegisteredVariant& v : r.variants)
    if (v.name == name) throw InvalidParameter("variant", "variant " + Quoted(name) + " is already registered");
  r.variants.push_back({name, VariantKind::kRegistered, std::move(factory)});
}

const std::vector<std::string>& BuiltinVariantNames() {
  static const std::vector<std::string> names = {"lstm", "nio", "cv", "oracle"};
  return names;
}

std::vector<std::string> VariantNames() {
  Registry& r = TheRegistry();
  std::lock_guard<std::mutex> lock(r.mutex);
  std::vector<std::string> out;
  for (const RegisteredVariant& v : r.variants) out.push_back(v.name);
  return out;
}

namespace {

// The name and model file of a spec, checked without reading any file: a valid name, a path
// after '=', a registered name for NAME and not for NAME=MODEL_FILE.
struct SpecText {
  std::string name, model_file;
  bool is_file = false;
};

SpecText CheckSpecText(const std::string& text) {
  SpecText t;
  const std::size_t eq = text.find('=');
  t.name = text.substr(0, eq);
  t.is_file = eq != std::string::npos;
  if (!IsValidVariantName(t.name))
    throw InvalidParameter("variant", "spec " + Quoted(text) + ": invalid variant name " + Quoted(t.name) +
                                          " (letters, digits, '_', '.', '-'; not \"all\")");
  if (!t.is_file) {
    Find(t.name);  // unknown: InvalidParameter listing the registered names
    return t;
  }
  t.model_file = text.substr(eq + 1);
  if (t.model_file.empty()) throw InvalidParameter("variant", "spec " + Quoted(text) + ": NAME=MODEL_FILE without a model file");
  for (const std::string& b : VariantNames())
    if (b == t.name)
      throw InvalidParameter("variant", "spec " + Quoted(text) + ": " + Quoted(t.name) +
                                            " is a registered variant; give the model file another name");
  return t;
}

std::vector<std::string> Expand(const std::vector<std::string>& specs) {
  if (specs.empty()) return BuiltinVariantNames();
  std::vector<std::string> expanded;
  for (const std::string& s : specs) {
    if (s == "all") expanded.insert(expanded.end(), BuiltinVariantNames().begin(), BuiltinVariantNames().end());
    else expanded.push_back(s);
  }
  return expanded;
}

}  // namespace

VariantSpec ParseVariantSpec(const std::string& text, const ComparisonOptions& options) {
  const SpecText t = CheckSpecText(text);
  VariantSpec s;
  s.spec = text;
  s.name = t.name;
  if (t.is_file) {
    s.kind = VariantKind::kModelFile;
    s.model_file = t.model_file;
    // Loaded and checked now (format, checksum, architecture): InputError naming the file.
    s.predictor = LoadModel(s.model_file).name;
    s.model_sha256 = FileSha256Hex(s.model_file);
    return s;
  }
  s.kind = Find(s.name).kind;
  s.predictor = s.name;
  if (s.kind == VariantKind::kNetwork) {
    options.Validate();
    s.predictor = NetworkModelName(s.name, options);
    s.model_file = FindModelFile(s.predictor);
    LoadModel(s.model_file);
    s.model_sha256 = FileSha256Hex(s.model_file);
  }
  return s;
}

std::vector<std::string> CheckVariantSpecNames(const std::vector<std::string>& specs) {
  std::vector<std::string> names;
  std::map<std::string, std::string> seen;  // name -> its spec
  for (const std::string& s : Expand(specs)) {
    const SpecText t = CheckSpecText(s);
    const auto [it, inserted] = seen.emplace(t.name, s);
    if (!inserted)
      throw InvalidParameter("variant", "two variants named " + Quoted(t.name) + " (" + Quoted(it->second) + " and " +
                                            Quoted(s) + ")");
    names.push_back(t.name);
  }
  return names;
}

std::vector<std::string> SplitVariantList(const std::string& list) {
  std::vector<std::string> out;
  std::size_t begin = 0;
  while (true) {
    const std::size_t comma = list.find(',', begin);
    const std::string item = list.substr(begin, comma == std::string::npos ? std::string::npos : comma - begin);
    if (item.empty()) throw InvalidParameter("variant", "empty item in the variant list " + Quoted(list));
    out.push_back(item);
    if (comma == std::string::npos) break;
    begin = comma + 1;
  }
  return out;
}

std::vector<VariantSpec> ParseVariantSpecs(const std::vector<std::string>& specs, const ComparisonOptions& options) {
  CheckVariantSpecNames(specs);  // every name first, before any file is read
  std::vector<VariantSpec> out;
  for (const std::string& s : Expand(specs)) out.push_back(ParseVariantSpec(s, options));
  return out;
}

MpcController::PredictorFactory MakeVariantPredictorFactory(const VariantSpec& spec, const ComparisonOptions& options) {
  if (spec.kind == VariantKind::kModelFile) return Fixed(MakePredictor(spec.model_file));
  return Find(spec.name).factory(options);
}

}  // namespace safelane
