// Every member of every configuration struct is in its VisitFields (safelane/core/fields.hpp),
// visited or deliberately skipped, so a field added to a struct without its name in the list
// fails here instead of silently missing from configuration files and `config --defaults`.
#include <catch2/catch.hpp>

#include <set>
#include <string>

#include "safelane/core/provenance.hpp"
#include "safelane/experiment/config.hpp"
#include "support/field_count.hpp"

using namespace safelane;

namespace {

// Counts the names VisitFields gives, visited and skipped, and checks they are unique.
struct NameCounter {
  std::set<std::string> names;
  int duplicates = 0;
  void Add(const char* name) { duplicates += !names.insert(name).second; }
  template <typename T>
  void operator()(const char* name, const T&) { Add(name); }
  template <typename E, typename Names>
  void Enum(const char* name, const E&, const Names&) { Add(name); }
  void Skip(const char* name) { Add(name); }
};

// `flattened`: members whose fields VisitFields lists in the struct's own section (one member,
// its fields' names) add their field count less one.
template <typename T>
void CheckEveryFieldNamed(const char* type_name, std::size_t flattened = 0) {
  INFO(type_name);
  NameCounter counter;
  const T value{};
  T::VisitFields(counter, value);
  CHECK(counter.duplicates == 0);
  CHECK(counter.names.size() == test::AggregateFieldCount<T>() + flattened);
}

}  // namespace

TEST_CASE("config fields: the member counter counts the members of a known aggregate", "[unit][sim][config]") {
  struct Three {
    double a = 1.0;
    std::string b;
    GippsParameters c;
  };
  STATIC_REQUIRE(test::AggregateFieldCount<Three>() == 3);
  STATIC_REQUIRE(test::AggregateFieldCount<VehicleGeometry>() == 2);
}

TEST_CASE("config fields: every member of every configuration struct is visited or skipped", "[unit][sim][config]") {
#define SAFELANE_CHECK_FIELDS(T) CheckEveryFieldNamed<T>(#T)
  SAFELANE_CHECK_FIELDS(VehicleGeometry);
  SAFELANE_CHECK_FIELDS(TyreParameters);
  SAFELANE_CHECK_FIELDS(VehicleParameters);
  SAFELANE_CHECK_FIELDS(GippsParameters);
  SAFELANE_CHECK_FIELDS(RssParameters);
  SAFELANE_CHECK_FIELDS(RaiParameters);
  SAFELANE_CHECK_FIELDS(LaneChangeCostWeights);
  SAFELANE_CHECK_FIELDS(LaneChangePlannerParameters);
  SAFELANE_CHECK_FIELDS(MpcWeights);
  SAFELANE_CHECK_FIELDS(MpcSafetyOptions);
  SAFELANE_CHECK_FIELDS(MpcRealTimeOptions);
  SAFELANE_CHECK_FIELDS(IpoptSettings);
  SAFELANE_CHECK_FIELDS(MpcSettings);
  SAFELANE_CHECK_FIELDS(LaneChangeDecisionOptions);
  CheckEveryFieldNamed<MpcControllerOptions>("MpcControllerOptions",
                                             test::AggregateFieldCount<LaneChangeDecisionOptions>() - 1);
  SAFELANE_CHECK_FIELDS(ObserverOptions);
  SAFELANE_CHECK_FIELDS(DynamicBicycleOptions);
  SAFELANE_CHECK_FIELDS(CvodeOptions);
  SAFELANE_CHECK_FIELDS(EgoPlantOptions);
  SAFELANE_CHECK_FIELDS(EpisodeOptions);
  SAFELANE_CHECK_FIELDS(OracleOptions);
  SAFELANE_CHECK_FIELDS(ComparisonOptions);
  SAFELANE_CHECK_FIELDS(ArchitectureOptions);
  SAFELANE_CHECK_FIELDS(nn::AdamOptions);
  SAFELANE_CHECK_FIELDS(TrainOptions);
  SAFELANE_CHECK_FIELDS(HighwayParameters);
  SAFELANE_CHECK_FIELDS(ProtocolOptions);
  SAFELANE_CHECK_FIELDS(Provenance);
#undef SAFELANE_CHECK_FIELDS
}
