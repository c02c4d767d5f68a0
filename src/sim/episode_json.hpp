#pragma once
// The JSON summary of an episode (safelane/sim/episode.hpp), private to src/ and the tests:
// nlohmann/json stays out of the public headers.
#include <nlohmann/json.hpp>

#include "safelane/sim/episode.hpp"

namespace safelane {

/// Summary with scenario, controller, status, collisions, events, timings and provenance.
nlohmann::json EpisodeSummaryJson(const Scenario& scenario, const EpisodeResult& result);

}  // namespace safelane
