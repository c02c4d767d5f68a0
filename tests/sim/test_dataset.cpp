// The data set generator writes the NGSIM subset format, readable by the prediction module.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "safelane/prediction/ngsim.hpp"
#include "support/provenance.hpp"
#include "safelane/experiment/traffic_dataset.hpp"

using namespace safelane;
namespace fs = std::filesystem;

namespace {
DatasetOptions Small() {
  DatasetOptions o;
  o.episodes = 2;
  o.seed = 9;
  o.duration_s = 8.0;
  o.warmup_s = 2.0;
  o.lane_count = 3;
  o.road_length_m = 300.0;
  o.density_veh_per_km_lane = {25.0, 35.0};
  o.braking_events_per_episode = 1;
  return o;
}
std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}
}  // namespace

TEST_CASE("Generated tracks have the subset's header and read back with the subset reader", "[unit][sim]") {
  const fs::path dir = fs::temp_directory_path() / "safelane_sim_dataset_test";
  fs::remove_all(dir);
  const DatasetStats st = GenerateDataset(dir.string(), Small());
  CHECK(st.episodes == 2);
  CHECK(st.tracks > 20);
  CHECK(st.collisions == 0);
  CHECK(fs::exists(dir / "README.md"));
  REQUIRE(fs::exists(dir / "manifest.json"));
  safelane::test::CheckProvenanceBlock(nlohmann::json::parse(Slurp(dir / "manifest.json")).at("provenance"));
  const std::vector<std::string> files = ListSubsetFiles((dir / "tracks").string());
  CHECK(static_cast<int>(files.size()) == st.tracks);
  std::ifstream first(files.front());
  std::string header;
  std::getline(first, header);
  CHECK(header ==
        "Vehicle_ID,Frame_ID,Total_Frames,Global_Time,local_x(m),local_y(m),v_Vel(m),v_Acc(m),H_v_Vel(m),H_v_Acc(m),"
        "Space_Headway(m),Time_Headway");
  SubsetReaderOptions ro;
  ro.lane_boundaries_local_x_m = {3.66, 7.32};
  const std::vector<NgsimTrack> tracks = ReadSubsetDirectory((dir / "tracks").string(), ro);
  REQUIRE(static_cast<int>(tracks.size()) == st.tracks);
  long rows = 0;
  for (const NgsimTrack& t : tracks) {
    rows += static_cast<long>(t.records.size());
    CHECK(t.records.size() == 81);  // 8 s at 10 Hz, both ends
    for (std::size_t k = 1; k < t.records.size(); ++k) {
      CHECK(t.records[k].frame == t.records[k - 1].frame + 1);
      // longitudinal position advances by the mean speed x 0.1 s
      const double dx = t.records[k].x_m - t.records[k - 1].x_m;
      CHECK(dx == Approx(0.05 * (t.records[k].speed_mps + t.records[k - 1].speed_mps)).margin(0.05));
    }
    for (const NgsimRecord& r : t.records) {
      CHECK(r.lane >= 1);
      CHECK(r.lane <= 3);
      CHECK(-r.y_m > 0.0);  // local_x inside the road
      CHECK(-r.y_m < 3 * 3.66);
    }
  }
  CHECK(rows == st.rows);
  fs::remove_all(dir);
}

TEST_CASE("The same seed writes the same bytes", "[unit][sim]") {
  const fs::path a = fs::temp_directory_path() / "safelane_sim_dataset_a";
  const fs::path b = fs::temp_directory_path() / "safelane_sim_dataset_b";
  fs::remove_all(a);
  fs::remove_all(b);
  GenerateDataset(a.string(), Small());
  GenerateDataset(b.string(), Small());
  for (const auto& e : fs::directory_iterator(a / "tracks"))
    CHECK(Slurp(e.path()) == Slurp(b / "tracks" / e.path().filename()));
  DatasetOptions other = Small();
  other.seed = 10;
  const fs::path c = fs::temp_directory_path() / "safelane_sim_dataset_c";
  fs::remove_all(c);
  GenerateDataset(c.string(), other);
  CHECK(Slurp(a / "tracks" / "1001.csv") != Slurp(c / "tracks" / "1001.csv"));
  fs::remove_all(a);
  fs::remove_all(b);
  fs::remove_all(c);
}

TEST_CASE("Bad generator settings name the field", "[unit][sim]") {
  DatasetOptions o = Small();
  o.lane_count = 0;
  CHECK_THROWS_WITH(GenerateDataset("/tmp/never", o), Catch::Contains("dataset.lane_count"));
}
