// Preprocessing throughput of the NGSIM protocol on one core: generates a file of at least
// --size-gb GB in the official export's layout (19 columns, feet, all of it "us-101"; kept
// for reuse), then measures (1) parsing only and (2) the whole protocol: parse, group into
// tracks, downsample to 5 Hz, lane changes, every window's 16x9 input features and 25x2
// target. Prints MB/s and writes a JSON line with the settings and the machine.
//   bench_ngsim_throughput [--size-gb 1.0] [--file /tmp/safelane-ngsim-official.csv] [--json out.json]
// Target (issue 5): at least 100 MB/s for (2). The published MATLAB preprocessing of this
// protocol takes hours on the full data set.
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <iostream>
#include <random>
#include <string>

#include "safelane/core/io.hpp"
#include "safelane/core/provenance.hpp"
#include "safelane/prediction/dataset.hpp"
#include "safelane/prediction/training.hpp"

using namespace safelane;

namespace {

// One vehicle after another (as in the export), 10 Hz, lane changes now and then.
void Generate(const std::string& path, double size_gb) {
  const std::uintmax_t target = static_cast<std::uintmax_t>(size_gb * 1e9);
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) throw std::runtime_error("cannot write " + path);
  std::fputs("Vehicle_ID,Frame_ID,Total_Frames,Global_Time,Local_X,Local_Y,Global_X,Global_Y,v_length,v_Width,v_Class,"
             "v_Vel,v_Acc,Lane_ID,Preceding,Following,Space_Headway,Time_Headway,Location\n", f);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::uintmax_t written = 0;
  char line[512];
  for (int id = 1; written < target; ++id) {
    const int frames = 300 + static_cast<int>(u(rng) * 700);
    const long f0 = static_cast<long>(u(rng) * 20000);
    double y = 0.0, v = 30.0 + 20.0 * u(rng), lane_x = 6.0 + 12.0 * static_cast<int>(u(rng) * 5);
    const double change_at = u(rng) < 0.3 ? 10.0 + 20.0 * u(rng) : 1e9, dir = u(rng) < 0.5 ? -12.0 : 12.0;
    for (int k = 0; k < frames; ++k) {
      const double t = 0.1 * k;
      const double a = 3.0 * std::sin(0.2 * t);
      v = std::max(0.0, v + 0.1 * a);
      y += 0.1 * v;
      const double x = lane_x + (t > change_at ? dir * std::min(1.0, (t - change_at) / 4.0) : 0.0);
      const int lane = 1 + static_cast<int>(x / 12.0);
      const int n = std::snprintf(line, sizeof line,
                                  "%d,%ld,%d,%lld,%.3f,%.3f,%.3f,%.3f,%.1f,%.1f,2,%.2f,%.2f,%d,%d,%d,%.2f,%.2f,us-101\n", id,
                                  f0 + k, frames, 1118846980200LL + 100LL * (f0 + k), x, y, 6451000.0 + x, 1873000.0 + y,
                                  15.0, 6.0, v, a, lane, id > 1 ? id - 1 : 0, id + 1, 60.0 + 10 * std::sin(t), 2.0);
      std::fwrite(line, 1, n, f);
      written += n;
    }
  }
  std::fclose(f);
}

double Seconds(std::chrono::steady_clock::time_point a) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count();
}

}  // namespace

int main(int argc, char** argv) {
  double size_gb = 1.0;
  std::string file = "/tmp/safelane-ngsim-official.csv", json;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--size-gb")) size_gb = std::atof(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--file")) file = argv[i + 1];
    else if (!std::strcmp(argv[i], "--json")) json = argv[i + 1];
  }
  std::error_code ec;
  if (!std::filesystem::exists(file, ec) || std::filesystem::file_size(file) < static_cast<std::uintmax_t>(size_gb * 1e9)) {
    std::cout << "generating " << size_gb << " GB in the official layout: " << file << "\n";
    const auto g = std::chrono::steady_clock::now();
    Generate(file, size_gb);
    std::cout << "  generated in " << Seconds(g) << " s\n";
  }
  const double mb = static_cast<double>(std::filesystem::file_size(file)) / 1e6;

  // (1) parsing only
  auto t0 = std::chrono::steady_clock::now();
  long records = 0;
  ReadOfficialNgsim(file, {}, [&](const NgsimRecord&) { ++records; });
  const double parse_s = Seconds(t0);

  // (2) the whole protocol, streaming track by track (memory: one track)
  const ProtocolOptions protocol;
  const Highway highway(protocol.highway);
  long tracks = 0, windows = 0, changes = 0;
  double checksum = 0.0;
  std::vector<float> features(protocol.history_steps * kFeatureCount);
  t0 = std::chrono::steady_clock::now();
  TrackAssembler assembler([&](NgsimTrack&& t) {
    const ProcessedTrack p = ProcessTrack(t, protocol);
    std::vector<Window> w;
    AppendWindows(p, 0, protocol, w);
    for (const Window& x : w) {
      HistoryFeatures(&p.samples[x.present + 1 - protocol.history_steps], protocol.history_steps, highway, features.data());
      checksum += features[0];
      if (x.has_future) {
        const TrajectoryPoint& p0 = p.samples[x.present].state;
        for (int k = 1; k <= protocol.future_steps; ++k) checksum += p.samples[x.present + k].state.x_m - p0.x_m;
      }
    }
    ++tracks;
    windows += static_cast<long>(w.size());
    changes += static_cast<long>(p.changes.size());
  });
  ReadOfficialNgsim(file, {}, [&](const NgsimRecord& r) { assembler.Add(r); });
  assembler.Finish();
  const double full_s = Seconds(t0);

  std::printf("file %.0f MB, %ld records, %ld tracks, %ld windows, %ld lane changes (checksum %.3g)\n", mb, records, tracks,
              windows, changes, checksum);
  std::printf("parse only            %7.2f s  %7.1f MB/s  %6.2f M records/s\n", parse_s, mb / parse_s, records / parse_s / 1e6);
  std::printf("protocol (windows)    %7.2f s  %7.1f MB/s  (target >= 100 MB/s on one core)\n", full_s, mb / full_s);
  if (!json.empty()) {
    nlohmann::json out = {{"benchmark", "ngsim_throughput"}, {"file_mb", mb}, {"records", records},
                          {"tracks", tracks}, {"windows", windows}, {"parse_s", parse_s},
                          {"parse_mb_per_s", mb / parse_s}, {"protocol_s", full_s}, {"protocol_mb_per_s", mb / full_s}};
    out["provenance"] = nlohmann::json::object();
    auto record = [&](const char* key, const std::string& value) { out["provenance"][key] = value; };
  const Provenance provenance_now = CurrentProvenance("");
  Provenance::VisitFields(record, provenance_now);
    WriteFileAtomically(json, [&](std::ostream& os) { os << out.dump() << '\n'; });
  }
  return 0;
}
