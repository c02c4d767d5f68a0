// Speed of safelane's LSTM encoder-decoder against PyTorch on one core: the same architecture
// (that of the shipped lstm-ngsim), batch and precision (float32). Prints the median time of
// (a) a training step (forward, MSE, BPTT, gradient clipping, Adam) at the training batch size,
// (b) batched inference for 8 vehicles, (c) one full prediction of 8 surrounding vehicles on an
// MPC horizon through the Predictor interface (history resampling, features, network,
// trajectory sampling), then runs benchmarks/prediction/torch_lstm.py with /usr/bin/python3
// (OPENBLAS_NUM_THREADS=1) and prints the ratios.
//   bench_lstm_vs_torch [--batch 64] [--json out.json]
// Targets (issue 5): training step >= 1.5x faster than PyTorch, inference for 8 >= 5x
// faster, one prediction of 8 vehicles <= 0.5 ms.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <random>

#include "safelane/core/io.hpp"
#include "safelane/core/version.hpp"
#include "safelane/core/provenance.hpp"
#include "safelane/prediction/predictors.hpp"
#include "safelane/prediction/training.hpp"

using namespace safelane;

namespace {
double MedianMs(const std::function<void()>& fn, int iters) {
  for (int i = 0; i < std::max(5, iters / 10); ++i) fn();
  std::vector<double> t(iters);
  for (int i = 0; i < iters; ++i) {
    const auto a = std::chrono::steady_clock::now();
    fn();
    t[i] = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - a).count();
  }
  std::sort(t.begin(), t.end());
  return t[iters / 2];
}

Batch<float> RandomBatch(int F, int H, int N, int B, std::mt19937_64& rng) {
  std::normal_distribution<float> n(0.0f, 1.0f);
  Batch<float> b;
  for (int k = 0; k < H; ++k) {
    b.history.emplace_back(F, B);
    for (Eigen::Index i = 0; i < b.history.back().size(); ++i) b.history.back().data()[i] = n(rng);
  }
  b.target.resize(2 * N, B);
  for (Eigen::Index i = 0; i < b.target.size(); ++i) b.target.data()[i] = n(rng);
  return b;
}
}  // namespace

int main(int argc, char** argv) {
  int batch = 64;
  std::string json_out;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--batch")) batch = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--json")) json_out = argv[i + 1];
  }
  KeepHeapMemory();  // as in training (safelane/prediction/training.hpp)
  std::unique_ptr<NetworkPredictor> shipped;
  try {
    shipped = NetworkPredictor::FromFile(FindModelFile("lstm-ngsim"));
  } catch (const std::exception& e) {
    std::cerr << "note: " << e.what() << " (using the default architecture with random weights)\n";
  }
  const ArchitectureOptions arch = shipped ? shipped->model().architecture : ArchitectureOptions{};
  const int F = arch.features, H = arch.history_steps, N = arch.future_steps;
  std::mt19937_64 rng(1);
  EncoderDecoder<float> net(F, arch.encoder_hidden, arch.decoder_hidden, 0, N);
  net.Initialize(rng);
  auto params = net.Parameters();
  nn::Adam<float> adam(params, nn::AdamOptions{});
  const Batch<float> train_batch = RandomBatch(F, H, N, batch, rng);
  const double train_ms = MedianMs([&] {
    nn::ZeroGradients(params);
    net.LossAndGradient(train_batch);
    nn::ClipGradientNorm(params, 1.0);
    adam.Step();
  }, 200);
  const Batch<float> b8 = RandomBatch(F, H, N, 8, rng);
  volatile float sink = 0;
  const double infer_ms = MedianMs([&] { sink = sink + net.Predict(b8)(0, 0); }, 2000);

  // A full prediction of 8 vehicles through the interface, 0.1 s grid over 5 s.
  PredictionModel m(ModelKind::kLstm, arch);
  m.name = "random";
  m.normalisation.input_mean.assign(F, 0.0);
  m.normalisation.input_std.assign(F, 1.0);
  m.networks.trajectory->Initialize(rng);
  const NetworkPredictor random_net(std::move(m));
  const NetworkPredictor& predictor = shipped ? *shipped : random_net;
  PredictionScene scene;
  scene.highway = Highway(NgsimUs101Highway());
  for (int a = 0; a < 8; ++a) {
    AgentHistory h;
    h.id = a;
    for (int k = 0; k < H; ++k) {
      HistorySample s;
      s.state.t_s = -0.2 * (H - 1 - k);
      s.state.x_m = 20.0 * a + 25.0 * s.state.t_s;
      s.state.y_m = -3.5 * (a % 3) - 5.0;
      s.state.speed_mps = 25.0;
      s.leader_gap_m = 30.0;
      s.leader_speed_mps = 24.0;
      h.samples.push_back(s);
    }
    scene.agents.push_back(h);
  }
  std::vector<double> times;
  for (int k = 1; k <= 50; ++k) times.push_back(0.1 * k);
  const double predict8_ms = MedianMs([&] { sink = sink + static_cast<float>(predictor.PredictAll(scene, times)[0].trajectory[0].x_m); }, 2000);

  std::printf("safelane (Eigen %s, float, 1 thread): encoder %d, decoder %d, history %d, future %d\n",
              GetBuildInfo().eigen_version.c_str(), arch.encoder_hidden, arch.decoder_hidden, H, N);
  std::printf("  LSTM inference kernel: %s\n", nn::simd::InferenceKernelDescription().c_str());
  std::printf("  training step, batch %d        %8.3f ms\n", batch, train_ms);
  std::printf("  inference, batch 8              %8.3f ms\n", infer_ms);
  std::printf("  PredictAll, 8 vehicles, 50 times %7.3f ms  (%s weights; target <= 0.5 ms)\n", predict8_ms,
              shipped ? "lstm-ngsim" : "random");

  nlohmann::json out = {{"benchmark", "lstm_vs_torch"}, {"batch", batch}, {"encoder_hidden", arch.encoder_hidden},
                        {"decoder_hidden", arch.decoder_hidden}, {"safelane_train_step_ms", train_ms},
                        {"safelane_infer8_ms", infer_ms}, {"safelane_predict_all_8_ms", predict8_ms},
                        {"provenance", nlohmann::json::object()}};
  auto record = [&](const char* key, const std::string& value) { out["provenance"][key] = value; };
  const Provenance provenance_now = CurrentProvenance(nn::simd::InferenceKernelDescription());
  Provenance::VisitFields(record, provenance_now);
  // The comparison is against PyTorch on OpenBLAS. Debian selects libblas.so.3 through an
  // alternative that an administrator can pin to the reference BLAS (then PyTorch runs 5x
  // slower and the ratio flatters us); when OpenBLAS is installed, load it for PyTorch directly.
  const char* openblas_dir = "/usr/lib/x86_64-linux-gnu/openblas-pthread";
  const bool have_openblas = std::filesystem::exists(std::string(openblas_dir) + "/libblas.so.3");
  const std::string blas_env = have_openblas ? std::string("LD_LIBRARY_PATH=") + openblas_dir + " " : std::string();
  const std::string cmd = blas_env + "OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 /usr/bin/python3 " + SAFELANE_TORCH_SCRIPT + " " +
                          std::to_string(F) + " " + std::to_string(arch.encoder_hidden) + " " + std::to_string(arch.decoder_hidden) +
                          " " + std::to_string(H) + " " + std::to_string(N) + " " + std::to_string(batch) + " 200 2000 2>&1";
  std::string text;
  if (std::FILE* p = ::popen(cmd.c_str(), "r")) {
    char buf[4096];
    while (std::fgets(buf, sizeof buf, p)) text += buf;
    ::pclose(p);
  }
  try {
    const auto j = nlohmann::json::parse(text.substr(text.rfind('{')));
    const double t_train = j.at("train_step_ms"), t_infer = j.at("infer8_ms");
    std::printf("PyTorch %s (%s, %d thread):\n", j.at("torch").get<std::string>().c_str(), j.at("blas").get<std::string>().c_str(),
                j.at("threads").get<int>());
    std::printf("  training step, batch %d        %8.3f ms   ratio %.2fx (target >= 1.5x)\n", batch, t_train, t_train / train_ms);
    std::printf("  inference, batch 8              %8.3f ms   ratio %.2fx (target >= 5x)\n", t_infer, t_infer / infer_ms);
    if (j.at("blas").get<std::string>() != "openblas")
      std::printf("  warning: PyTorch did not run on OpenBLAS (apt-get install libopenblas0-pthread): these ratios are not the\n"
                  "  comparison of docs/prediction.md\n");
    out["torch"] = j;
    out["train_speedup"] = t_train / train_ms;
    out["infer8_speedup"] = t_infer / infer_ms;
  } catch (const std::exception&) {
    std::printf("PyTorch comparison not run (needs python3-torch for /usr/bin/python3): %s\n", text.c_str());
  }
  if (!json_out.empty()) WriteFileAtomically(json_out, [&](std::ostream& os) { os << out.dump(2) << '\n'; });
  return 0;
}
