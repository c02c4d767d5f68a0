#pragma once
// The three trained predictors' networks (docs/prediction.md), on the layers of nn.hpp:
//  - NioNetwork: MATLAB-style nonlinear input-output (time-delay) network: a feed-forward net
//    on a tapped delay line of the last `delays` history steps (delays 0..d-1, the present
//    included), one tanh hidden layer, linear output of the whole future.
//  - EncoderDecoder: LSTM encoder over the history; its last hidden state (plus an optional
//    condition vector, the intention probabilities) is fed at every step to an LSTM decoder
//    whose hidden states a linear layer maps to the 2-D position of that future step.
//  - IntentionClassifier: LSTM over the history, linear layer, softmax over keep/left/right.
//  - SocialEncoderDecoder: the EncoderDecoder with a neighbour context: one LSTM shared by the
//    neighbour slots encodes each slot's history, the slots are pooled (kept apart side by side,
//    or a masked mean), and the decoder takes [own encoding; pooled neighbours] (below).
// Both trajectory networks decode with TrajectoryDecoder.
// The trajectory networks output the normalised residual of each future position from the
// constant-velocity extrapolation of the present state (x_1, y_1, x_2, y_2, ...).
#include <cmath>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "safelane/prediction/nn.hpp"

namespace safelane {

/// One mini-batch; B samples as columns.
template <typename T>
struct Batch {
  std::vector<nn::Matrix<T>> history;  ///< history_steps matrices of features x B (normalised)
  nn::Matrix<T> target;                ///< 2 future_steps x B normalised residuals
  nn::Matrix<T> condition;             ///< condition_size x B (the intention decoder's input), else empty
  /// The social model's neighbour slots: history_steps matrices of slot features x (slots B),
  /// slot s of sample j in column s B + j; row 0 is the presence mask (neighbour_grid.hpp).
  std::vector<nn::Matrix<T>> neighbours;
  std::vector<int> labels;             ///< 0 keep, 1 left, 2 right (classifier)
  /// The trajectory loss's weight of each sample (TrainOptions::interacting_weight); empty = 1 each.
  std::vector<double> sample_weights;
  std::vector<double> class_weights = {1.0, 1.0, 1.0};
  Eigen::Index size() const { return history.empty() ? 0 : history[0].cols(); }
};

/// The steps of a sequence side by side (step t in columns t B .. t B + B - 1), as nn::Lstm::Infer takes them.
template <typename T>
nn::Matrix<T> StackSteps(const std::vector<nn::Matrix<T>>& steps) {
  if (steps.empty()) throw std::invalid_argument("empty input sequence");
  const Eigen::Index rows = steps[0].rows(), B = steps[0].cols();
  nn::Matrix<T> x(rows, static_cast<Eigen::Index>(steps.size()) * B);
  for (std::size_t t = 0; t < steps.size(); ++t) {
    if (steps[t].rows() != rows || steps[t].cols() != B) throw std::invalid_argument("input steps of different shapes");
    x.middleCols(static_cast<Eigen::Index>(t) * B, B) = steps[t];
  }
  return x;
}

/// Mean squared error over all entries, and its gradient. With `weights` (one per column, not
/// empty): sum_j w_j |e_j|^2 / (rows sum_j w_j), which is the plain mean for equal weights.
template <typename T>
double MeanSquaredError(const nn::Matrix<T>& y, const nn::Matrix<T>& target, nn::Matrix<T>* dy,
                        const std::vector<double>& weights = {}) {
  const nn::Matrix<T> e = y - target;
  if (weights.empty()) {
    const double n = static_cast<double>(e.size());
    if (dy) *dy = e * static_cast<T>(2.0 / n);
    return static_cast<double>(e.squaredNorm()) / n;
  }
  if (static_cast<Eigen::Index>(weights.size()) != e.cols()) throw std::invalid_argument("loss weights: one per sample");
  double wsum = 0.0, loss = 0.0;
  for (double w : weights) wsum += w;
  const double n = wsum * static_cast<double>(e.rows());
  if (dy) dy->resize(e.rows(), e.cols());
  for (Eigen::Index j = 0; j < e.cols(); ++j) {
    loss += weights[j] * static_cast<double>(e.col(j).squaredNorm());
    if (dy) dy->col(j) = e.col(j) * static_cast<T>(2.0 * weights[j] / n);
  }
  return loss / n;
}

/// The mean squared error of a forecasting network's output for `b` and its gradient, accumulated
/// into the network's parameters: Forward with the network's cache, then Backward.
template <typename Net, typename T>
double RegressionLossAndGradient(Net& net, const Batch<T>& b) {
  typename Net::Cache k;
  const nn::Matrix<T> y = net.Forward(b, k);
  nn::Matrix<T> dy;
  const double loss = MeanSquaredError(y, b.target, &dy, b.sample_weights);
  net.Backward(k, dy);
  return loss;
}

template <typename T>
class NioNetwork {
 public:
  NioNetwork(int features, int delays, int hidden, int future_steps)
      : features_(features), delays_(delays), future_(future_steps),
        hidden_(features * delays, hidden, nn::Activation::kTanh, "nio.hidden"),
        out_(hidden, 2 * future_steps, nn::Activation::kLinear, "nio.output") {}
  void Initialize(std::mt19937_64& rng) {
    hidden_.Initialize(rng);
    out_.Initialize(rng);
  }
  int delays() const { return delays_; }
  nn::Matrix<T> TappedDelayLine(const Batch<T>& b) const {
    const int steps = static_cast<int>(b.history.size());
    if (steps < delays_) throw std::invalid_argument("NIO: history shorter than the delay line");
    nn::Matrix<T> x(features_ * delays_, b.size());
    for (int d = 0; d < delays_; ++d) x.middleRows(d * features_, features_) = b.history[steps - 1 - d];
    return x;
  }
  nn::Matrix<T> Predict(const Batch<T>& b) const {
    nn::Matrix<T> h, y;
    hidden_.Forward(TappedDelayLine(b), h);
    out_.Forward(h, y);
    return y;
  }
  double LossAndGradient(const Batch<T>& b) {
    typename nn::Dense<T>::Cache c1, c2;
    hidden_.Forward(TappedDelayLine(b), c1);
    out_.Forward(c1.y, c2);
    nn::Matrix<T> dy;
    const double loss = MeanSquaredError(c2.y, b.target, &dy, b.sample_weights);
    hidden_.Backward(c1, out_.Backward(c2, dy));
    return loss;
  }
  nn::ParameterList<T> Parameters() {
    auto p = hidden_.Parameters();
    for (auto* q : out_.Parameters()) p.push_back(q);
    return p;
  }

 private:
  int features_, delays_, future_;
  nn::Dense<T> hidden_, out_;
};

/// The trajectory networks' decoder: an LSTM fed the same context vector at every future step
/// (nn::Lstm::ForwardConstantInput) and a linear layer mapping each step's hidden state to that
/// step's 2-D position. EncoderDecoder and SocialEncoderDecoder differ only in the context.
template <typename T>
class TrajectoryDecoder {
 public:
  /// `prefix` names the parameters ("" or "social."): the model files store them by name.
  TrajectoryDecoder(int context_size, int hidden, int future_steps, const std::string& prefix)
      : future_(future_steps), lstm_(context_size, hidden, prefix + "decoder"),
        out_(hidden, 2, nn::Activation::kLinear, prefix + "output") {}
  void Initialize(std::mt19937_64& rng) {
    lstm_.Initialize(rng);
    out_.Initialize(rng);
  }
  int context_size() const { return lstm_.input_size(); }

  struct Cache {
    typename nn::Lstm<T>::Cache lstm;
    typename nn::Dense<T>::Cache out;
  };
  /// The future positions (2 future x B: x_1, y_1, x_2, ...) for a context of context_size x B.
  nn::Matrix<T> Forward(const nn::Matrix<T>& context, Cache& k) const {
    const Eigen::Index B = context.cols();
    lstm_.ForwardConstantInput(context, future_, k.lstm);
    nn::Matrix<T> hs(lstm_.hidden_size(), future_ * B);  // all decoder states side by side: one output product
    for (int t = 0; t < future_; ++t) hs.middleCols(t * B, B) = k.lstm.h[t + 1];
    out_.Forward(hs, k.out);
    return Interleave(k.out.y, B);
  }
  /// The same as Forward, through the layers' inference path (the constant input multiplied once).
  nn::Matrix<T> Predict(const nn::Matrix<T>& context) const {
    nn::Matrix<T> z;
    out_.Forward(lstm_.Infer(context, future_, true), z);
    return Interleave(z, context.cols());
  }
  /// Back-propagates dL/dy (2 future x B); returns dL/dcontext (summed over the steps).
  nn::Matrix<T> Backward(const Cache& k, const nn::Matrix<T>& dy) {
    const Eigen::Index B = dy.cols();
    nn::Matrix<T> dout(2, future_ * B);
    for (int t = 0; t < future_; ++t) dout.middleCols(t * B, B) = dy.middleRows(2 * t, 2);
    const nn::Matrix<T> dhs = out_.Backward(k.out, dout);
    std::vector<nn::Matrix<T>> dh(future_);
    for (int t = 0; t < future_; ++t) dh[t] = dhs.middleCols(t * B, B);
    std::vector<nn::Matrix<T>> dinputs;
    lstm_.Backward(k.lstm, dh, nn::Matrix<T>(), &dinputs, nullptr, nullptr);
    return std::move(dinputs[0]);  // the constant input's gradient, summed over the steps
  }
  void AppendParameters(nn::ParameterList<T>& p) {
    for (auto* q : lstm_.Parameters()) p.push_back(q);
    for (auto* q : out_.Parameters()) p.push_back(q);
  }

 private:
  // The output layer's steps side by side (2 x future B) as one column per sample.
  nn::Matrix<T> Interleave(const nn::Matrix<T>& z, Eigen::Index B) const {
    nn::Matrix<T> y(2 * future_, B);
    for (int t = 0; t < future_; ++t) y.middleRows(2 * t, 2) = z.middleCols(t * B, B);
    return y;
  }

  int future_;
  nn::Lstm<T> lstm_;
  nn::Dense<T> out_;
};

template <typename T>
class EncoderDecoder {
 public:
  EncoderDecoder(int features, int encoder_hidden, int decoder_hidden, int condition_size, int future_steps)
      : condition_(condition_size), encoder_(features, encoder_hidden, "encoder"),
        decoder_(encoder_hidden + condition_size, decoder_hidden, future_steps, "") {}
  void Initialize(std::mt19937_64& rng) {
    encoder_.Initialize(rng);
    decoder_.Initialize(rng);
  }
  int condition_size() const { return condition_; }

  struct Cache {
    typename nn::Lstm<T>::Cache enc;
    typename TrajectoryDecoder<T>::Cache dec;
  };
  /// Forward pass; returns 2 future x B.
  nn::Matrix<T> Forward(const Batch<T>& b, Cache& k) const {
    const nn::Matrix<T> none;
    encoder_.Forward(b.history, none, none, k.enc);
    return decoder_.Forward(Context(k.enc.h.back(), b), k.dec);
  }
  /// The same as Forward, through the layers' inference path (nn::Lstm::Infer): the encoder's
  /// input products of all steps in one, the decoder's constant input multiplied once.
  nn::Matrix<T> Predict(const Batch<T>& b) const {
    const int steps = static_cast<int>(b.history.size());
    const nn::Matrix<T> enc = encoder_.Infer(StackSteps(b.history), steps, false);
    return decoder_.Predict(Context(enc.rightCols(b.size()), b));
  }
  /// Back-propagates dL/dy (2 future x B); returns dL/dcondition when requested.
  void Backward(const Cache& k, const nn::Matrix<T>& dy, nn::Matrix<T>* dcondition = nullptr) {
    const nn::Matrix<T> dctx = decoder_.Backward(k.dec, dy);
    const int He = encoder_.hidden_size();
    std::vector<nn::Matrix<T>> denc(k.enc.steps());
    denc.back() = dctx.topRows(He);
    encoder_.Backward(k.enc, denc, nn::Matrix<T>(), nullptr, nullptr, nullptr);
    if (dcondition && condition_ > 0) *dcondition = dctx.bottomRows(condition_);
  }
  double LossAndGradient(const Batch<T>& b) { return RegressionLossAndGradient(*this, b); }
  nn::ParameterList<T> Parameters() {
    nn::ParameterList<T> p = encoder_.Parameters();
    decoder_.AppendParameters(p);
    return p;
  }

 private:
  // [own encoding; condition] for the decoder.
  template <typename A>
  nn::Matrix<T> Context(const A& h_own, const Batch<T>& b) const {
    const Eigen::Index B = b.size();
    nn::Matrix<T> ctx(encoder_.hidden_size() + condition_, B);
    ctx.topRows(encoder_.hidden_size()) = h_own;
    if (condition_ > 0) {
      if (b.condition.rows() != condition_ || b.condition.cols() != B) throw std::invalid_argument("decoder condition has the wrong shape");
      ctx.bottomRows(condition_) = b.condition;
    }
    return ctx;
  }

  int condition_;
  nn::Lstm<T> encoder_;
  TrajectoryDecoder<T> decoder_;
};

/// How the social model pools its slots' encodings e_s (masked: m_s, the slot's presence at the
/// present). kConcat: [m_1 e_1; ...; m_S e_S], S Hn rows, the decoder sees which slot holds what;
/// kMean: sum_s m_s e_s / max(1, sum_s m_s), Hn rows, the slots mixed.
enum class NeighbourPooling { kConcat, kMean };

/// The social model: an own-history LSTM encoder (the lstm model's) and a neighbour encoder, one
/// LSTM shared by all slots (the same weights for the leader and, say, the left follower: the
/// slot's relative position is in its features), over each slot's features per step with the
/// masked steps' inputs zeroed (x_t * m_t, m_t the slot's presence at step t). Pooling of the
/// slots' last hidden states (NeighbourPooling) with weights that are zero for a slot empty at
/// the present, so a scene without neighbours pools to exactly zero and an empty slot
/// contributes nothing whatever its other features hold. Project choice over attention: at most
/// eight slots of a fixed meaning and little data in which several neighbours compete. The
/// concatenation keeps the slots apart (a cut-in comes from an adjacent lane's leader, and the
/// mean blurs it with the other slots: docs/prediction.md); the mean needs no more decoder
/// weights than one slot. The decoder (an LSTM with the same input at every step) and the
/// linear output are the lstm model's, with the context [h_own; pooled].
template <typename T>
class SocialEncoderDecoder {
 public:
  SocialEncoderDecoder(int features, int slot_features, int slots, int encoder_hidden, int neighbour_hidden,
                       int decoder_hidden, int future_steps, NeighbourPooling pooling = NeighbourPooling::kConcat)
      : slot_features_(slot_features), slots_(slots), pooling_(pooling),
        encoder_(features, encoder_hidden, "social.encoder"),
        neighbour_(slot_features, neighbour_hidden, "social.neighbour"),
        decoder_(encoder_hidden + neighbour_hidden * (pooling == NeighbourPooling::kConcat ? slots : 1), decoder_hidden,
                 future_steps, "social.") {
    if (slots < 1 || slot_features < 2) throw std::invalid_argument("social network: at least one slot of presence and one feature");
  }
  void Initialize(std::mt19937_64& rng) {
    encoder_.Initialize(rng);
    neighbour_.Initialize(rng);
    decoder_.Initialize(rng);
  }
  int slots() const { return slots_; }
  NeighbourPooling pooling() const { return pooling_; }

  struct Cache {
    typename nn::Lstm<T>::Cache enc, nb;
    typename TrajectoryDecoder<T>::Cache dec;
    nn::Matrix<T> weights;  ///< pooling weights, slots x B
  };

  nn::Matrix<T> Forward(const Batch<T>& b, Cache& k) const {
    const Eigen::Index B = b.size();
    const nn::Matrix<T> none;
    encoder_.Forward(b.history, none, none, k.enc);
    neighbour_.Forward(MaskedSlotInputs(b), none, none, k.nb);
    k.weights = PoolingWeights(b);
    return decoder_.Forward(Context(k.enc.h.back(), k.nb.h.back(), k.weights, B), k.dec);
  }
  /// The same as Forward through the layers' inference path (nn::Lstm::Infer).
  nn::Matrix<T> Predict(const Batch<T>& b) const {
    const Eigen::Index B = b.size();
    const int steps = static_cast<int>(b.history.size());
    const nn::Matrix<T> enc = encoder_.Infer(StackSteps(b.history), steps, false);
    const std::vector<nn::Matrix<T>> xs = MaskedSlotInputs(b);
    const nn::Matrix<T> nb = neighbour_.Infer(StackSteps(xs), static_cast<int>(xs.size()), false);
    return decoder_.Predict(Context(enc.rightCols(B), nb.rightCols(slots_ * B), PoolingWeights(b), B));
  }
  void Backward(const Cache& k, const nn::Matrix<T>& dy) {
    const Eigen::Index B = dy.cols();
    const nn::Matrix<T> dctx = decoder_.Backward(k.dec, dy);
    const int He = encoder_.hidden_size(), Hn = neighbour_.hidden_size();
    std::vector<nn::Matrix<T>> denc(k.enc.steps());
    denc.back() = dctx.topRows(He);
    encoder_.Backward(k.enc, denc, nn::Matrix<T>(), nullptr, nullptr, nullptr);
    // The pooled rows r(s) of slot s hold sum w_sj e_sj: dL/de_sj = w_sj dL/dpooled_{r(s), j}.
    nn::Matrix<T> de(Hn, slots_ * B);
    for (int s = 0; s < slots_; ++s)
      de.middleCols(s * B, B) = (dctx.middleRows(He + PooledRow(s), Hn).array().rowwise() * k.weights.row(s).array()).matrix();
    std::vector<nn::Matrix<T>> dnb(k.nb.steps());
    dnb.back() = de;
    neighbour_.Backward(k.nb, dnb, nn::Matrix<T>(), nullptr, nullptr, nullptr);
  }
  double LossAndGradient(const Batch<T>& b) { return RegressionLossAndGradient(*this, b); }
  nn::ParameterList<T> Parameters() {
    nn::ParameterList<T> p;
    for (auto* q : encoder_.Parameters()) p.push_back(q);
    for (auto* q : neighbour_.Parameters()) p.push_back(q);
    decoder_.AppendParameters(p);
    return p;
  }

 private:
  // Each step's slot features with the masked entries zeroed: x_t * m_t (row 0 is m_t).
  std::vector<nn::Matrix<T>> MaskedSlotInputs(const Batch<T>& b) const {
    const Eigen::Index B = b.size();
    if (b.neighbours.size() != b.history.size()) throw std::invalid_argument("social network: neighbour steps differ from the history's");
    std::vector<nn::Matrix<T>> xs(b.neighbours.size());
    for (std::size_t t = 0; t < xs.size(); ++t) {
      const nn::Matrix<T>& x = b.neighbours[t];
      if (x.rows() != slot_features_ || x.cols() != slots_ * B) throw std::invalid_argument("social network: neighbour input has the wrong shape");
      xs[t] = (x.array().rowwise() * (x.row(0).array() > T(0)).template cast<T>()).matrix();
    }
    return xs;
  }
  // w_sj = m_sj (concatenation) or m_sj / max(1, sum_s m_sj) (mean), m_sj the presence of slot s
  // of sample j at the present.
  nn::Matrix<T> PoolingWeights(const Batch<T>& b) const {
    const Eigen::Index B = b.size();
    const nn::Matrix<T>& last = b.neighbours.back();
    nn::Matrix<T> w(slots_, B);
    for (int s = 0; s < slots_; ++s) w.row(s) = (last.row(0).segment(s * B, B).array() > T(0)).template cast<T>().matrix();
    if (pooling_ == NeighbourPooling::kMean)
      for (Eigen::Index j = 0; j < B; ++j) w.col(j) /= std::max(T(1), w.col(j).sum());
    return w;
  }
  // The first row of slot s's block within the pooled rows (all slots share one block in the mean).
  int PooledRow(int s) const { return pooling_ == NeighbourPooling::kConcat ? s * neighbour_.hidden_size() : 0; }
  template <typename A, typename C>
  nn::Matrix<T> Context(const A& h_own, const C& h_slots, const nn::Matrix<T>& w, Eigen::Index B) const {
    const int He = encoder_.hidden_size(), Hn = neighbour_.hidden_size();
    nn::Matrix<T> ctx(decoder_.context_size(), B);
    ctx.topRows(He) = h_own;
    ctx.bottomRows(ctx.rows() - He).setZero();
    for (int s = 0; s < slots_; ++s)
      ctx.middleRows(He + PooledRow(s), Hn) += (h_slots.middleCols(s * B, B).array().rowwise() * w.row(s).array()).matrix();
    return ctx;
  }

  int slot_features_, slots_;
  NeighbourPooling pooling_;
  nn::Lstm<T> encoder_, neighbour_;
  TrajectoryDecoder<T> decoder_;
};

template <typename T>
class IntentionClassifier {
 public:
  static constexpr int kClasses = 3;
  IntentionClassifier(int features, int hidden)
      : lstm_(features, hidden, "classifier.lstm"), out_(hidden, kClasses, nn::Activation::kLinear, "classifier.output") {}
  void Initialize(std::mt19937_64& rng) {
    lstm_.Initialize(rng);
    out_.Initialize(rng);
  }
  /// Class probabilities, 3 x B (rows keep, left, right).
  nn::Matrix<T> Predict(const Batch<T>& b) const {
    const nn::Matrix<T> hs = lstm_.Infer(StackSteps(b.history), static_cast<int>(b.history.size()), false);
    nn::Matrix<T> z;
    out_.Forward(hs.rightCols(b.size()), z);
    return nn::SoftmaxColumns(z);
  }
  /// Class-weighted cross-entropy: sum_j w_{l_j} (-log p_{l_j}) / sum_j w_{l_j}.
  double LossAndGradient(const Batch<T>& b) {
    typename nn::Lstm<T>::Cache k;
    lstm_.Forward(b.history, nn::Matrix<T>(), nn::Matrix<T>(), k);
    typename nn::Dense<T>::Cache c;
    out_.Forward(k.h.back(), c);
    const nn::Matrix<T> p = nn::SoftmaxColumns(c.y);
    const Eigen::Index B = b.size();
    double wsum = 0.0, loss = 0.0;
    for (Eigen::Index j = 0; j < B; ++j) wsum += b.class_weights[b.labels[j]];
    nn::Matrix<T> dz = p;
    for (Eigen::Index j = 0; j < B; ++j) {
      const int l = b.labels[j];
      const double w = b.class_weights[l] / wsum;
      loss -= w * std::log(std::max(static_cast<double>(p(l, j)), 1e-30));
      dz(l, j) -= T(1);
      dz.col(j) *= static_cast<T>(w);
    }
    std::vector<nn::Matrix<T>> dh(k.steps());
    dh.back() = out_.Backward(c, dz);
    lstm_.Backward(k, dh, nn::Matrix<T>(), nullptr, nullptr, nullptr);
    return loss;
  }
  nn::ParameterList<T> Parameters() {
    auto p = lstm_.Parameters();
    for (auto* q : out_.Parameters()) p.push_back(q);
    return p;
  }

 private:
  nn::Lstm<T> lstm_;
  nn::Dense<T> out_;
};

}  // namespace safelane
