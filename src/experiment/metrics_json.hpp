#pragma once
// The JSON of a variant's episode metrics (safelane/experiment/comparison.hpp), as simulate's
// summary and the Monte-Carlo records write them; private to src/ and the tests.
#include <nlohmann/json.hpp>

#include "safelane/experiment/comparison.hpp"

namespace safelane {

nlohmann::json MetricsJson(const EpisodeMetrics& m);

}  // namespace safelane
