#pragma once
// The variants of the comparison (docs/extending.md): MPC variants that differ only in their
// predictor. One registry holds them: the built-ins ("lstm", "nio", "cv", "oracle") and the
// predictors a program registers with RegisterVariant; a variant can also be any model file,
// written NAME=MODEL_FILE. The MPC and the decision layer are the same for every variant.
#include <functional>
#include <string>
#include <vector>

#include "safelane/sim/mpc_controller.hpp"

namespace safelane {

struct ComparisonOptions;

enum class VariantKind {
  kNetwork,            ///< a built-in trained network ("lstm", "nio": the model set of ComparisonOptions::models)
  kConstantVelocity,   ///< "cv"
  kOracle,             ///< "oracle": the traffic's own future
  kModelFile,          ///< NAME=MODEL_FILE: any model file the toolkit reads (LSTM, NIO, intention)
  kRegistered,         ///< a predictor registered by code (RegisterVariant)
};
/// "network", "constant-velocity", "oracle", "model-file", "registered" (as recorded in results).
std::string ToString(VariantKind kind);

/// Makes a variant's predictor factory for one episode's options (the factory is asked at every
/// control step; a predictor that needs no world returns the same instance every time).
using VariantFactory = std::function<MpcController::PredictorFactory(const ComparisonOptions&)>;

/// Registers a variant given by code under `name`; after this, NAME is accepted wherever a
/// variant is (`--variant`, MonteCarloOptions::variants). Throws InvalidParameter("variant", ...)
/// for an invalid name (IsValidVariantName), a name already registered, or an empty factory.
/// Register before a sweep starts: its worker processes are forked with the registry.
void RegisterVariant(const std::string& name, VariantFactory factory);

/// A variant's name: 1 to 40 characters of [A-Za-z0-9_.-], starting with a letter or digit, not
/// "all" (it names a folder of `simulate` and a key of the result files).
bool IsValidVariantName(const std::string& name);

/// The built-in variants, in table order: lstm, nio, cv, oracle ("all" on the command line).
const std::vector<std::string>& BuiltinVariantNames();
/// Every registered variant: the built-ins, then those registered by code in registration order.
std::vector<std::string> VariantNames();

/// One variant as resolved from its spec: what it runs and, for a model file, which bytes.
struct VariantSpec {
  std::string name;             ///< the table's, folders' and result files' key
  VariantKind kind = VariantKind::kRegistered;
  std::string spec;             ///< as given: "lstm", "mine=out/my-lstm.json"
  std::string model_file;       ///< the model file loaded (model-file and built-in network variants), else ""
  std::string model_sha256;     ///< SHA-256 of model_file's bytes, else ""
  std::string predictor;        ///< the predictor's name (VariantRun::predictor): "lstm-sim", the file's model name, NAME
};

/// Parses and checks one spec: NAME (a built-in or a registered variant) or NAME=MODEL_FILE
/// (the file is loaded now: a missing, corrupt or mismatched file throws InputError naming it).
/// An unknown name, an invalid name or "NAME=" without a path throw InvalidParameter("variant").
/// A built-in network's file is the one of `options.models` (lstm-sim, nio-ngsim, ...).
VariantSpec ParseVariantSpec(const std::string& spec, const ComparisonOptions& options);
/// Every spec of `specs` (each one spec, or "all": the built-ins; empty: the built-ins), in
/// order; two variants of one name throw InvalidParameter("variant").
std::vector<VariantSpec> ParseVariantSpecs(const std::vector<std::string>& specs, const ComparisonOptions& options);
/// The names of `specs` ("all" expanded; empty: the built-ins), checked without reading any
/// file: an invalid or unknown name, NAME= without a path, a registered name given a file, or
/// two variants of one name throw InvalidParameter("variant") (a command line's check).
std::vector<std::string> CheckVariantSpecNames(const std::vector<std::string>& specs);
/// Splits a comma list ("cv,lstm,mine=out/my.json") into specs (empty items refused).
std::vector<std::string> SplitVariantList(const std::string& comma_list);

/// The predictor factory of a parsed variant (the oracle's is made at the episode's first step;
/// a model file is loaded when this is called).
MpcController::PredictorFactory MakeVariantPredictorFactory(const VariantSpec& spec, const ComparisonOptions& options);

}  // namespace safelane
