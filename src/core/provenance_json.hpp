#pragma once
// The one JSON writer of the provenance block (safelane/core/provenance.hpp). Private to src/:
// nlohmann/json stays out of the public headers; modules that write result files link it.
#include <nlohmann/json.hpp>

#include "safelane/core/provenance.hpp"

namespace safelane {

inline nlohmann::json ToJson(const Provenance& p) {
  nlohmann::json j = nlohmann::json::object();
  auto write = [&j](const char* key, const std::string& value) { j[key] = value; };
  Provenance::VisitFields(write, p);
  return j;
}

}  // namespace safelane
