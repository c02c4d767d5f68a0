// Gradients of every layer and of the three networks against central differences (double),
// a deliberately wrong gradient that the check must reject, and a task that needs memory
// (impulse -> step) that the LSTM learns and a feed-forward network cannot.
#include <catch2/catch.hpp>
#include <cstdlib>
#include <random>

#include "safelane/prediction/networks.hpp"
#include "safelane/prediction/nn.hpp"
#include "support/finite_difference.hpp"

using namespace safelane;
using nn::Matrix;
using M = Matrix<double>;

namespace {

constexpr std::uint64_t kSeed = 20261214;
// The bound on the relative gradient error in double: ||g - g_fd|| / max(||g||, ||g_fd||).
// Central differences with h = eps^(1/3) err by ~1e-10 relatively here, so 1e-4 still
// rejects any wrong term (a missing term changes the gradient by O(1)).
constexpr double kGradientRelativeTolerance = 1e-4;

M Random(Eigen::Index r, Eigen::Index c, std::mt19937_64& rng, double scale = 1.0) {
  return test::RandomUniformMatrix(r, c, rng, scale);
}

void Randomize(const nn::ParameterList<double>& params, std::mt19937_64& rng, double scale = 0.5) {
  for (auto* p : params) p->value = Random(p->value.rows(), p->value.cols(), rng, scale);
}

// Flattened gradient of `loss` w.r.t. all parameters by central differences.
Eigen::VectorXd NumericGradient(const nn::ParameterList<double>& params, const std::function<double()>& loss) {
  std::vector<double*> slots;
  for (auto* p : params)
    for (Eigen::Index i = 0; i < p->value.size(); ++i) slots.push_back(p->value.data() + i);
  Eigen::VectorXd x(slots.size());
  for (std::size_t i = 0; i < slots.size(); ++i) x(i) = *slots[i];
  const Eigen::MatrixXd J = test::CentralDifferenceJacobian(
      [&](const Eigen::VectorXd& z) {
        for (std::size_t i = 0; i < slots.size(); ++i) *slots[i] = z(i);
        Eigen::VectorXd v(1);
        v(0) = loss();
        return v;
      },
      x);
  for (std::size_t i = 0; i < slots.size(); ++i) *slots[i] = x(i);
  return J.row(0).transpose();
}

Eigen::VectorXd Flatten(const nn::ParameterList<double>& params) {
  Eigen::VectorXd g(nn::ParameterCount(params));
  Eigen::Index k = 0;
  for (auto* p : params)
    for (Eigen::Index i = 0; i < p->grad.size(); ++i) g(k++) = p->grad.data()[i];
  return g;
}

double RelativeError(const Eigen::VectorXd& a, const Eigen::VectorXd& n) {
  const double scale = std::max({a.norm(), n.norm(), 1e-300});
  return (a - n).norm() / scale;
}

// Random linear functional of a layer's outputs: L = sum_t <R_t, h_t> + <Q, c_T>.
struct LstmProbe {
  std::vector<M> xs, R;
  M h0, c0, Q;
};

}  // namespace

TEST_CASE("Dense layer gradients match central differences for every activation", "[unit][prediction]") {
  std::mt19937_64 rng(kSeed);
  for (auto act : {nn::Activation::kLinear, nn::Activation::kTanh, nn::Activation::kSigmoid, nn::Activation::kRelu}) {
    nn::Dense<double> layer(4, 3, act, "d");
    layer.Initialize(rng);
    Randomize(layer.Parameters(), rng);
    const M x = Random(4, 5, rng), R = Random(3, 5, rng);
    auto loss = [&] {
      M y;
      layer.Forward(x, y);
      return (y.array() * R.array()).sum();
    };
    nn::ZeroGradients(layer.Parameters());
    nn::Dense<double>::Cache c;
    layer.Forward(x, c);
    const M dx = layer.Backward(c, R);
    INFO("activation " << nn::ToString(act));
    CHECK(RelativeError(Flatten(layer.Parameters()), NumericGradient(layer.Parameters(), loss)) <= kGradientRelativeTolerance);
    // input gradient
    Eigen::VectorXd xv = Eigen::Map<const Eigen::VectorXd>(x.data(), x.size());
    const Eigen::MatrixXd J = test::CentralDifferenceJacobian(
        [&](const Eigen::VectorXd& z) {
          M xx = Eigen::Map<const M>(z.data(), 4, 5);
          M y;
          layer.Forward(xx, y);
          Eigen::VectorXd v(1);
          v(0) = (y.array() * R.array()).sum();
          return v;
        },
        xv);
    CHECK(RelativeError(Eigen::Map<const Eigen::VectorXd>(dx.data(), dx.size()), J.row(0).transpose()) <= kGradientRelativeTolerance);
  }
}

TEST_CASE("LSTM layer: back-propagation through time matches central differences", "[unit][prediction]") {
  std::mt19937_64 rng(kSeed + 1);
  const int I = 3, H = 4, T = 5, B = 2;
  nn::Lstm<double> lstm(I, H, "lstm");
  lstm.Initialize(rng);
  Randomize(lstm.Parameters(), rng, 0.8);
  LstmProbe p;
  for (int t = 0; t < T; ++t) {
    p.xs.push_back(Random(I, B, rng));
    p.R.push_back(Random(H, B, rng));
  }
  p.h0 = Random(H, B, rng, 0.5);
  p.c0 = Random(H, B, rng, 0.5);
  p.Q = Random(H, B, rng);
  auto loss_of = [&](const std::vector<M>& xs, const M& h0, const M& c0) {
    nn::Lstm<double>::Cache k;
    lstm.Forward(xs, h0, c0, k);
    double l = (k.c.back().array() * p.Q.array()).sum();
    for (int t = 0; t < T; ++t) l += (k.h[t + 1].array() * p.R[t].array()).sum();
    return l;
  };
  nn::ZeroGradients(lstm.Parameters());
  nn::Lstm<double>::Cache k;
  lstm.Forward(p.xs, p.h0, p.c0, k);
  std::vector<M> dxs;
  M dh0, dc0;
  lstm.Backward(k, p.R, p.Q, &dxs, &dh0, &dc0);
  const Eigen::VectorXd analytic = Flatten(lstm.Parameters());
  const Eigen::VectorXd numeric = NumericGradient(lstm.Parameters(), [&] { return loss_of(p.xs, p.h0, p.c0); });
  CHECK(RelativeError(analytic, numeric) <= kGradientRelativeTolerance);

  SECTION("inputs and initial state") {
    // Pack x_1..x_T, h0, c0 into one vector.
    const int nx = I * B * T, ns = H * B;
    Eigen::VectorXd z(nx + 2 * ns), g(nx + 2 * ns);
    for (int t = 0; t < T; ++t) {
      z.segment(t * I * B, I * B) = Eigen::Map<const Eigen::VectorXd>(p.xs[t].data(), I * B);
      g.segment(t * I * B, I * B) = Eigen::Map<const Eigen::VectorXd>(dxs[t].data(), I * B);
    }
    z.segment(nx, ns) = Eigen::Map<const Eigen::VectorXd>(p.h0.data(), ns);
    z.segment(nx + ns, ns) = Eigen::Map<const Eigen::VectorXd>(p.c0.data(), ns);
    g.segment(nx, ns) = Eigen::Map<const Eigen::VectorXd>(dh0.data(), ns);
    g.segment(nx + ns, ns) = Eigen::Map<const Eigen::VectorXd>(dc0.data(), ns);
    const Eigen::MatrixXd J = test::CentralDifferenceJacobian(
        [&](const Eigen::VectorXd& v) {
          std::vector<M> xs(T);
          for (int t = 0; t < T; ++t) xs[t] = Eigen::Map<const M>(v.data() + t * I * B, I, B);
          const M h0 = Eigen::Map<const M>(v.data() + nx, H, B), c0 = Eigen::Map<const M>(v.data() + nx + ns, H, B);
          Eigen::VectorXd out(1);
          out(0) = loss_of(xs, h0, c0);
          return out;
        },
        z);
    CHECK(RelativeError(g, J.row(0).transpose()) <= kGradientRelativeTolerance);
  }

  SECTION("a deliberately wrong gradient fails the check") {
    // Drop the forget-gate block of dL/dW (as if eq. (1) had no path to the loss), and
    // separately truncate BPTT to one step: both must be rejected.
    Eigen::VectorXd wrong = analytic;
    const int cols = H + I;
    for (int c = 0; c < cols; ++c) wrong.segment(c * 4 * H, H).setZero();  // column-major: rows 0..H-1 of each column
    CHECK(RelativeError(wrong, numeric) > kGradientRelativeTolerance);

    nn::ZeroGradients(lstm.Parameters());
    nn::Lstm<double>::Cache k1;
    lstm.Forward(p.xs, p.h0, p.c0, k1);
    std::vector<M> only_last(T);
    only_last.back() = p.R.back();  // gradient of the last output only: the others are ignored
    lstm.Backward(k1, only_last, p.Q, nullptr, nullptr, nullptr);
    CHECK(RelativeError(Flatten(lstm.Parameters()), numeric) > kGradientRelativeTolerance);
  }
}

namespace {
Batch<double> RandomBatch(std::mt19937_64& rng, int F, int steps, int future, int B, int condition) {
  Batch<double> b;
  for (int t = 0; t < steps; ++t) b.history.push_back(Random(F, B, rng));
  b.target = Random(2 * future, B, rng);
  if (condition) b.condition = Random(condition, B, rng).cwiseAbs();
  std::uniform_int_distribution<int> cls(0, 2);
  for (int j = 0; j < B; ++j) b.labels.push_back(cls(rng));
  b.class_weights = {0.5, 2.0, 3.0};
  return b;
}

template <typename Net>
double WholeModelGradientError(Net& net, const Batch<double>& b) {
  nn::ZeroGradients(net.Parameters());
  net.LossAndGradient(b);
  const Eigen::VectorXd analytic = Flatten(net.Parameters());
  const Eigen::VectorXd numeric = NumericGradient(net.Parameters(), [&] {
    Net copy = net;  // LossAndGradient accumulates into grad: use a copy for values only
    return copy.LossAndGradient(b);
  });
  return RelativeError(analytic, numeric);
}
}  // namespace

TEST_CASE("Whole networks: loss gradients match central differences", "[unit][prediction]") {
  std::mt19937_64 rng(kSeed + 2);
  SECTION("LSTM encoder-decoder") {
    EncoderDecoder<double> net(4, 5, 6, 0, 3);
    net.Initialize(rng);
    Randomize(net.Parameters(), rng, 0.6);
    CHECK(WholeModelGradientError(net, RandomBatch(rng, 4, 4, 3, 3, 0)) <= kGradientRelativeTolerance);
  }
  SECTION("intention-conditioned encoder-decoder") {
    EncoderDecoder<double> net(4, 5, 6, 3, 3);
    net.Initialize(rng);
    Randomize(net.Parameters(), rng, 0.6);
    CHECK(WholeModelGradientError(net, RandomBatch(rng, 4, 4, 3, 3, 3)) <= kGradientRelativeTolerance);
  }
  SECTION("NIO time-delay network") {
    NioNetwork<double> net(4, 3, 7, 3);
    net.Initialize(rng);
    Randomize(net.Parameters(), rng, 0.6);
    CHECK(WholeModelGradientError(net, RandomBatch(rng, 4, 5, 3, 3, 0)) <= kGradientRelativeTolerance);
  }
  SECTION("intention classifier with class weights") {
    IntentionClassifier<double> net(4, 5);
    net.Initialize(rng);
    Randomize(net.Parameters(), rng, 0.6);
    CHECK(WholeModelGradientError(net, RandomBatch(rng, 4, 4, 3, 5, 0)) <= kGradientRelativeTolerance);
  }
}

// The inference path (nn::Lstm::Infer: input products hoisted out of the recurrence, the
// decoder's constant input multiplied once) must give what the training forward pass gives.
// Only the summation order differs: in double the two agree to ~1e-15 relatively, so 1e-12
// rejects any wrong term (a missing gate or a shifted step changes the outputs by O(0.1)).
constexpr double kInferenceTolerance = 1e-12;

TEST_CASE("The inference path equals the training forward pass", "[unit][prediction]") {
  std::mt19937_64 rng(kSeed + 5);
  SECTION("LSTM layer over a sequence and over a constant input") {
    nn::Lstm<double> lstm(4, 6, "probe");
    Randomize(lstm.Parameters(), rng, 0.8);
    const int T = 5, B = 3;
    std::vector<M> xs;
    for (int t = 0; t < T; ++t) xs.push_back(Random(4, B, rng));
    nn::Lstm<double>::Cache k;
    lstm.Forward(xs, M(), M(), k);
    const M hs = lstm.Infer(StackSteps(xs), T, false);
    REQUIRE(hs.rows() == 6);
    REQUIRE(hs.cols() == T * B);
    for (int t = 0; t < T; ++t) CHECK((hs.middleCols(t * B, B) - k.h[t + 1]).cwiseAbs().maxCoeff() <= kInferenceTolerance);
    const std::vector<M> same(T, xs[0]);
    lstm.Forward(same, M(), M(), k);
    const M hc = lstm.Infer(xs[0], T, true);
    for (int t = 0; t < T; ++t) CHECK((hc.middleCols(t * B, B) - k.h[t + 1]).cwiseAbs().maxCoeff() <= kInferenceTolerance);
    CHECK_THROWS_AS(lstm.Infer(Random(3, B, rng), T, true), std::invalid_argument);
    CHECK_THROWS_AS(lstm.Infer(Random(4, 7, rng), T, false), std::invalid_argument);
  }
  SECTION("encoder-decoder with and without the intention condition") {
    for (int condition : {0, 3}) {
      EncoderDecoder<double> net(4, 5, 6, condition, 7);
      net.Initialize(rng);
      Randomize(net.Parameters(), rng, 0.8);
      const Batch<double> b = RandomBatch(rng, 4, 6, 7, 5, condition);
      EncoderDecoder<double>::Cache k;
      const M y_train = net.Forward(b, k);
      const M y_infer = net.Predict(b);
      REQUIRE(y_infer.rows() == y_train.rows());
      REQUIRE(y_infer.cols() == y_train.cols());
      CHECK((y_infer - y_train).cwiseAbs().maxCoeff() <= kInferenceTolerance);
      CHECK(y_train.cwiseAbs().maxCoeff() > 0.01);  // a non-trivial output
    }
  }
  SECTION("intention classifier: its probabilities give the training loss") {
    IntentionClassifier<double> net(4, 5);
    net.Initialize(rng);
    Randomize(net.Parameters(), rng, 0.8);
    const Batch<double> b = RandomBatch(rng, 4, 6, 3, 9, 0);
    const M p = net.Predict(b);
    double wsum = 0.0, loss = 0.0;
    for (int j = 0; j < 9; ++j) wsum += b.class_weights[b.labels[j]];
    for (int j = 0; j < 9; ++j) loss -= b.class_weights[b.labels[j]] / wsum * std::log(p(b.labels[j], j));
    IntentionClassifier<double> copy = net;
    CHECK(std::abs(copy.LossAndGradient(b) - loss) <= kInferenceTolerance * std::abs(loss));
  }
}

// The float inference runs the AVX2/FMA module where the CPU has it. FMA and the wider
// blocking change only the rounding: the gates' inputs are O(1) sums of ~60 products, so the
// two builds agree to a few float ulps (~1e-6); 1e-4 still rejects a wrong gate or step (O(0.1)).
constexpr double kSimdFloatTolerance = 1e-4;

TEST_CASE("Float LSTM inference: the dispatched build equals the portable one", "[unit][prediction]") {
  INFO("kernel: " << nn::simd::InferenceKernelDescription());
  CHECK_FALSE(nn::simd::InferenceKernelDescription().empty());
#if defined(SAFELANE_TEST_EXPECT_SIMD_MODULE) && defined(__x86_64__)
  const char* env = std::getenv("SAFELANE_SIMD");
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") && !(env && std::string(env) == "generic"))
    CHECK(nn::simd::LstmInferFloatKernel() != nullptr);  // a broken module lookup fails here
#endif
  std::mt19937_64 rng(kSeed + 6);
  nn::Lstm<float> lstm(9, 48, "probe");
  lstm.Initialize(rng);
  for (bool constant : {false, true}) {
    const int T = 16, B = 8;
    const Matrix<float> x = Random(9, constant ? B : T * B, rng).cast<float>();
    std::vector<Matrix<float>> xs;
    for (int t = 0; t < T; ++t) xs.push_back(x.middleCols(constant ? 0 : t * B, B));
    nn::Lstm<float>::Cache k;
    lstm.Forward(xs, Matrix<float>(), Matrix<float>(), k);  // the portable training pass
    const Matrix<float> hs = lstm.Infer(x, T, constant);
    for (int t = 0; t < T; ++t) CHECK((hs.middleCols(t * B, B) - k.h[t + 1]).cwiseAbs().maxCoeff() <= kSimdFloatTolerance);
  }
}

TEST_CASE("Gradient clipping scales to the requested norm", "[unit][prediction]") {
  nn::Parameter<double> a, b;
  a.Resize(1, 1);
  b.Resize(1, 1);
  a.grad(0, 0) = 3.0;
  b.grad(0, 0) = 4.0;
  const double before = nn::ClipGradientNorm<double>({&a, &b}, 1.0);
  CHECK(before == Approx(5.0));
  CHECK(std::hypot(a.grad(0, 0), b.grad(0, 0)) == Approx(1.0));
}

namespace {
// Impulse -> step: x_t = 1 only at the impulse time tau, y_t = 1 for t >= tau. After the
// impulse the input is 0 again, as before it: only a memory can tell the two apart.
void MemoryBatch(std::mt19937_64& rng, int T, int B, std::vector<Matrix<float>>& xs, Matrix<float>& y) {
  xs.assign(T, Matrix<float>::Zero(1, B));
  y = Matrix<float>::Zero(1, T * B);  // column t*B + j
  std::uniform_int_distribution<int> when(1, T - 2);
  for (int j = 0; j < B; ++j) {
    const int tau = when(rng);
    xs[tau](0, j) = 1.0f;
    for (int t = tau; t < T; ++t) y(0, t * B + j) = 1.0f;
  }
}
}  // namespace

TEST_CASE("An LSTM learns a task that needs memory and a feed-forward net cannot", "[unit][prediction]") {
  constexpr int kSteps = 10, kBatch = 32, kIterations = 400, kHidden = 8;
  // A memoryless predictor sees x = 0 both before and after the impulse; its best answer is
  // the conditional mean, whose MSE is about 0.2 here. The LSTM can be exact.
  constexpr double kLearnedMse = 0.02, kMemorylessMinMse = 0.1;
  std::mt19937_64 rng(kSeed + 3);
  nn::Lstm<float> lstm(1, kHidden, "lstm");
  nn::Dense<float> head(kHidden, 1, nn::Activation::kLinear, "head");
  lstm.Initialize(rng);
  head.Initialize(rng);
  nn::ParameterList<float> lp = lstm.Parameters();
  for (auto* q : head.Parameters()) lp.push_back(q);
  nn::AdamOptions ao;
  ao.learning_rate = 0.02;
  nn::Adam<float> adam(lp, ao);

  nn::Dense<float> ff1(1, kHidden, nn::Activation::kTanh, "ff1"), ff2(kHidden, 1, nn::Activation::kLinear, "ff2");
  ff1.Initialize(rng);
  ff2.Initialize(rng);
  nn::ParameterList<float> fp = ff1.Parameters();
  for (auto* q : ff2.Parameters()) fp.push_back(q);
  nn::Adam<float> adam_ff(fp, ao);

  double lstm_mse = 1, ff_mse = 1;
  for (int it = 0; it < kIterations; ++it) {
    std::vector<Matrix<float>> xs;
    Matrix<float> y;
    MemoryBatch(rng, kSteps, kBatch, xs, y);
    // LSTM
    nn::ZeroGradients(lp);
    nn::Lstm<float>::Cache k;
    lstm.Forward(xs, Matrix<float>(), Matrix<float>(), k);
    Matrix<float> hs(kHidden, kSteps * kBatch), x_all(1, kSteps * kBatch);
    for (int t = 0; t < kSteps; ++t) {
      hs.middleCols(t * kBatch, kBatch) = k.h[t + 1];
      x_all.middleCols(t * kBatch, kBatch) = xs[t];
    }
    nn::Dense<float>::Cache hc;
    head.Forward(hs, hc);
    Matrix<float> dy;
    lstm_mse = MeanSquaredError(hc.y, y, &dy);
    const Matrix<float> dhs = head.Backward(hc, dy);
    std::vector<Matrix<float>> dh(kSteps);
    for (int t = 0; t < kSteps; ++t) dh[t] = dhs.middleCols(t * kBatch, kBatch);
    lstm.Backward(k, dh, Matrix<float>(), nullptr, nullptr, nullptr);
    nn::ClipGradientNorm(lp, 1.0);
    adam.Step();
    // feed-forward on the current input only
    nn::ZeroGradients(fp);
    nn::Dense<float>::Cache c1, c2;
    ff1.Forward(x_all, c1);
    ff2.Forward(c1.y, c2);
    ff_mse = MeanSquaredError(c2.y, y, &dy);
    ff1.Backward(c1, ff2.Backward(c2, dy));
    nn::ClipGradientNorm(fp, 1.0);
    adam_ff.Step();
  }
  INFO("LSTM MSE " << lstm_mse << ", feed-forward MSE " << ff_mse);
  CHECK(lstm_mse < kLearnedMse);
  CHECK(ff_mse > kMemorylessMinMse);
}
