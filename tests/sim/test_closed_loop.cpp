// Short closed loops of the traffic-only baseline on both paper scenarios, and determinism.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "safelane/sim/episode.hpp"

using namespace safelane;
namespace fs = std::filesystem;

namespace {
std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}
const RecordRow& LastEgo(const EpisodeResult& r) {
  for (auto it = r.rows.rbegin(); it != r.rows.rend(); ++it)
    if (it->id == kEgoId) return *it;
  throw std::logic_error("no ego row");
}
}  // namespace

TEST_CASE("Baseline: the lane change reaches lane 3 without collision", "[integration][sim]") {
  IdmLaneController c;
  const Scenario s = BuiltinScenario("lane-change");
  const EpisodeResult r = RunEpisode(s, c);
  CHECK(r.completed);
  CHECK_FALSE(r.ego_collided);
  CHECK(r.collisions.empty());
  CHECK(LastEgo(r).lane == 3);
  CHECK(LastEgo(r).point.y_m == Approx(Highway(s.road).LaneCenterY(3)).margin(0.05));  // settled on the centre
  CHECK(r.simulated_s == Approx(20.0));
  CHECK(r.rows.size() == 201 * 4);
}

TEST_CASE("Baseline: emergency braking slows the ego and keeps a gap", "[integration][sim]") {
  IdmLaneController c;
  const EpisodeResult r = RunEpisode(BuiltinScenario("emergency-braking"), c);
  CHECK(r.completed);
  CHECK_FALSE(r.ego_collided);
  CHECK(r.min_ego_gap_m > 2.0);
  double min_speed = 1e9;
  for (const RecordRow& row : r.rows)
    if (row.id == kEgoId && row.t_s > 15.0) min_speed = std::min(min_speed, row.point.speed_mps);
  CHECK(min_speed < 10.0);  // it slowed down with the truck
}

TEST_CASE("Sampled family members run too", "[integration][sim]") {
  for (const std::string name : {"lane-change", "emergency-braking"}) {
    for (std::uint64_t seed = 1; seed <= 5; ++seed) {
      INFO(name << " seed " << seed);
      IdmLaneController c;
      const EpisodeResult r = RunEpisode(SampleScenario(BuiltinScenario(name), seed), c);
      CHECK(r.completed);
      CHECK_FALSE(r.ego_collided);
    }
  }
}

TEST_CASE("Same seed gives a bit-identical CSV and another seed another CSV", "[integration][sim]") {
  const fs::path dir = fs::temp_directory_path();
  auto run = [&](std::uint64_t seed, const std::string& file) {
    IdmLaneController c;
    EpisodeOptions o;
    o.observer.position_noise_m = 0.2;
    o.observer.noise_seed = seed;
    const EpisodeResult r = RunEpisode(SampleScenario(BuiltinScenario("lane-change"), seed), c, o);
    WriteEpisodeCsv((dir / file).string(), r);
    return Slurp(dir / file);
  };
  const std::string a = run(4, "safelane_sim_det_a.csv"), b = run(4, "safelane_sim_det_b.csv");
  const std::string c = run(5, "safelane_sim_det_c.csv");
  CHECK(a == b);
  CHECK(a != c);
  CHECK(a.rfind("t_s,id,kind,lane,x_m,y_m,heading_rad,speed_mps,accel_mps2,steering_rad\n", 0) == 0);
  for (const char* f : {"safelane_sim_det_a.csv", "safelane_sim_det_b.csv", "safelane_sim_det_c.csv"}) fs::remove(dir / f);
}

TEST_CASE("The step callback sees every step", "[integration][sim]") {
  IdmLaneController c;
  EpisodeOptions o;
  int calls = 0;
  o.on_step = [&](const EpisodeStepInfo& info) {
    ++calls;
    CHECK(info.world->ego().has_value());
    CHECK(info.plant->time_s() == Approx(info.time_s));
  };
  o.record = false;
  const EpisodeResult r = RunEpisode(BuiltinScenario("emergency-braking"), c, o);
  CHECK(calls == 250);
  CHECK(r.rows.empty());
}
