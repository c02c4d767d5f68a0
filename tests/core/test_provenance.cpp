// The provenance block: one list of keys, written the same way by every result file.
#include <catch2/catch.hpp>

#include <string>
#include <vector>

#include "core/provenance_json.hpp"
#include "safelane/core/version.hpp"

using namespace safelane;

TEST_CASE("provenance: the JSON block holds exactly the visited fields, in order, with this build's values", "[core][provenance]") {
  const Provenance p = CurrentProvenance("test kernel");
  std::vector<std::string> visited;
  auto name = [&](const char* key, const std::string&) { visited.emplace_back(key); };
  Provenance::VisitFields(name, p);
  const std::vector<std::string> expected = {"version", "commit", "build_type", "compiler", "ipopt", "sundials",
                                             "nlopt", "eigen", "prediction_kernel", "blas", "machine"};
  CHECK(visited == expected);

  const nlohmann::json j = ToJson(p);
  REQUIRE(j.size() == expected.size());
  for (const std::string& key : expected) CHECK(j.contains(key));
  const BuildInfo& b = GetBuildInfo();
  CHECK(j.at("commit") == b.commit);
  CHECK(j.at("version") == b.version);
  CHECK(j.at("ipopt") == b.ipopt_version);
  CHECK(j.at("build_type") == b.build_type);
  CHECK(j.at("prediction_kernel") == "test kernel");
  CHECK(j.at("machine") == MachineDescription());
  CHECK_FALSE(j.at("commit").get<std::string>().empty());
}
