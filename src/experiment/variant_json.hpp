#pragma once
// The JSON of a variant spec (safelane/experiment/variants.hpp), as simulate's summary and the
// Monte-Carlo result files record it; private to src/ and the tests.
#include <nlohmann/json.hpp>

#include "safelane/experiment/variants.hpp"

namespace safelane {

/// {"name", "spec", "kind", "predictor", "model_file", "model_sha256"} (null where none).
nlohmann::json VariantSpecJson(const VariantSpec& spec);

}  // namespace safelane
