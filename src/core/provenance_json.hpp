#pragma once
// The one JSON writer of the provenance block (safelane/core/provenance.hpp). Private to src/:
// nlohmann/json stays out of the public headers; modules that write result files link it.
#include <nlohmann/json.hpp>

#include "safelane/core/provenance.hpp"

namespace safelane {

inline nlohmann::json ToJson(const Provenance& p) {
  nlohmann::json j = nlohmann::json::object();
  VisitFields(p, [&j](const char* key, const std::string& value) { j[key] = value; });
  return j;
}

}  // namespace safelane
