#pragma once
// The JSON of a variant spec (safelane/experiment/variants.hpp), as simulate's summary and the
// Monte-Carlo result files record it; private to src/ and the tests.
#include <nlohmann/json.hpp>

#include "safelane/experiment/comparison.hpp"
#include "safelane/experiment/variants.hpp"

namespace safelane {

/// {"name", "spec", "kind", "predictor", "model_file", "model_sha256"} (null where none).
nlohmann::json VariantSpecJson(const VariantSpec& spec);

/// The learned lane-change planner's model file every variant of `options` runs with
/// ({"name", "file", "sha256"}: the file's name in the model search path and its SHA-256), null
/// with the cubic planner. Recorded in each variant's spec, so that a journal or shard made with
/// another planner model is not resumed or merged. Throws InputError for a missing file.
nlohmann::json LcPlannerModelJson(const ComparisonOptions& options);

}  // namespace safelane
