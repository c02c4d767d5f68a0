// Inference speed of one model file on the windows of an NGSIM split, in the C++ (one thread):
// the network alone (normalisation and the float32 network, batches of 512 and of 8) and the
// whole Predictor interface (PredictAll: resampling, features, network, trajectory; scenes of
// 512 vehicles as `safelane evaluate` makes them, and of 8 as in the closed loop). The windows are
// those of `safelane evaluate --forecasts` for the same split, in the same order, so that
// examples/python/torch_lstm.py times PyTorch on exactly these batches (docs/pytorch.md).
// Prints one JSON line of windows per second.
//
//   bench_model_windows --data DIR --model NAME|FILE [--split test] [--repeats 5]
#include <algorithm>
#include <chrono>
#include <cstring>
#include <functional>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "safelane/prediction/dataset.hpp"
#include "safelane/prediction/predictors.hpp"
#include "safelane/prediction/training.hpp"

using namespace safelane;

namespace {

// The best of `repeats` runs of fn: windows per second.
double WindowsPerSecond(const std::function<void()>& fn, std::size_t windows, int repeats) {
  double best = 1e300;
  for (int r = 0; r < repeats; ++r) {
    const auto t = std::chrono::steady_clock::now();
    fn();
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count());
  }
  return static_cast<double>(windows) / best;
}

// The history of window (track, present) as a vehicle history whose present is at t = 0 (as Evaluate does).
AgentHistory WindowAgent(const ProcessedTrack& t, int present, int steps) {
  AgentHistory a;
  a.id = t.vehicle_id;
  a.geometry = t.geometry;
  const double t0 = t.samples[present].state.t_s;
  for (int k = std::max(0, present + 1 - steps); k <= present; ++k) {
    HistorySample s = t.samples[k];
    s.state.t_s -= t0;
    a.samples.push_back(s);
  }
  return a;
}

}  // namespace

int main(int argc, char** argv) {
  std::string data, model, split = "test";
  int repeats = 5;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--data")) data = argv[i + 1];
    else if (!std::strcmp(argv[i], "--model")) model = argv[i + 1];
    else if (!std::strcmp(argv[i], "--split")) split = argv[i + 1];
    else if (!std::strcmp(argv[i], "--repeats")) repeats = std::max(1, std::atoi(argv[i + 1]));
  }
  if (data.empty() || model.empty()) {
    std::cerr << "usage: bench_model_windows --data DIR --model NAME|FILE [--split test|validation|train|all] [--repeats 5]\n";
    return 2;
  }
  try {
    KeepHeapMemory();
    const int split_index = split == "train" ? 0 : split == "validation" ? 1 : split == "test" ? 2 : -1;
    const NetworkPredictor predictor(LoadModel(FindModelFile(model)));
    const PredictionModel& m = predictor.model();
    const Dataset d = LoadDataset(data, m.protocol);
    const std::vector<int> windows = d.Select(split_index, true, false);
    const int H = m.architecture.history_steps, N = m.architecture.future_steps, F = m.architecture.features;
    const WindowTensors t = MakeWindowTensors(d, windows, H, N);
    auto& nets = const_cast<ModelNetworks<float>&>(m.networks);
    volatile float sink = 0;
    const auto network = [&](std::size_t batch) {
      return [&, batch] {
        for (std::size_t s = 0; s < windows.size(); s += batch) {
          std::vector<int> cols;
          for (std::size_t j = s; j < std::min(windows.size(), s + batch); ++j) cols.push_back(static_cast<int>(j));
          Batch<float> b = MakeBatch(t, cols, m.normalisation, F);
          if (nets.classifier) b.condition = nets.classifier->Predict(b);
          const nn::Matrix<float> y = nets.nio ? nets.nio->Predict(b) : nets.trajectory->Predict(b);
          sink = sink + y(0, 0);
        }
      };
    };
    std::vector<double> times(N);
    for (int k = 0; k < N; ++k) times[k] = (k + 1) * d.options.sample_period_s();
    const Highway highway(d.options.highway);
    const auto scenes = [&](std::size_t batch) {
      std::vector<PredictionScene> out;
      for (std::size_t s = 0; s < windows.size(); s += batch) {
        PredictionScene scene;
        scene.highway = highway;
        for (std::size_t j = s; j < std::min(windows.size(), s + batch); ++j) {
          const Window& w = d.windows[windows[j]];
          scene.agents.push_back(WindowAgent(d.tracks[w.track], w.present, H));
        }
        out.push_back(std::move(scene));
      }
      return out;
    };
    const std::vector<PredictionScene> scenes512 = scenes(512), scenes8 = scenes(8);
    const auto interface = [&](const std::vector<PredictionScene>& ss) {
      return [&] {
        for (const PredictionScene& s : ss) sink = sink + static_cast<float>(predictor.PredictAll(s, times)[0].trajectory[0].x_m);
      };
    };
    const nlohmann::json out = {
        {"benchmark", "model_windows"}, {"model", m.name}, {"kind", ToString(m.kind)}, {"split", split},
        {"windows", windows.size()}, {"repeats", repeats}, {"kernel", nn::simd::InferenceKernelDescription()},
        {"network_batch512_windows_per_s", WindowsPerSecond(network(512), windows.size(), repeats)},
        {"network_batch8_windows_per_s", WindowsPerSecond(network(8), windows.size(), repeats)},
        {"predict_all_512_windows_per_s", WindowsPerSecond(interface(scenes512), windows.size(), repeats)},
        {"predict_all_8_windows_per_s", WindowsPerSecond(interface(scenes8), windows.size(), repeats)}};
    std::cout << out.dump() << "\n";
  } catch (const std::exception& e) {
    std::cerr << "bench_model_windows: " << e.what() << "\n";
    return 3;
  }
  return 0;
}
