#pragma once
// Small neural networks written on Eigen for the motion predictors: dense layers, the LSTM
// layer of the paper's equations (1)-(6), back-propagation (through time), Adam and gradient
// clipping. Templated on the scalar (float for training and inference, double for the
// gradient tests). Data layout: one column per sample of a mini-batch (features x batch).
//
// LSTM (paper eqs. 1-6, Hochreiter & Schmidhuber 1997 with the forget gate of Gers et al. 2000):
//   f_t = sigma(W_f [h_{t-1}, x_t] + b_f)          (1)
//   i_t = sigma(W_i [h_{t-1}, x_t] + b_i)          (3)
//   a_t = tanh (W_c [h_{t-1}, x_t] + b_c)          (4)
//   c_t = f_t * c_{t-1} + i_t * a_t                (5)
//   o_t = sigma(W_o [h_{t-1}, x_t] + b_o)
//   h_t = o_t * tanh(c_t)                          (6)
// The four gate matrices are stacked row-wise in one matrix W = [W_f; W_i; W_c; W_o] of size
// 4H x (H + I), so each step is one matrix product W [h_{t-1}; x_t] for the whole batch.
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>
#include "safelane/core/fields.hpp"

namespace safelane::nn {

template <typename T>
using Matrix = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>;

/// A named block of trainable values and the gradient accumulated for it (same shape).
template <typename T>
struct Parameter {
  std::string name;
  Matrix<T> value;
  Matrix<T> grad;
  void Resize(Eigen::Index rows, Eigen::Index cols) {
    value = Matrix<T>::Zero(rows, cols);
    grad = Matrix<T>::Zero(rows, cols);
  }
};

template <typename T>
using ParameterList = std::vector<Parameter<T>*>;

template <typename T>
void ZeroGradients(const ParameterList<T>& params) {
  for (auto* p : params) p->grad.setZero();
}

template <typename T>
Eigen::Index ParameterCount(const ParameterList<T>& params) {
  Eigen::Index n = 0;
  for (auto* p : params) n += p->value.size();
  return n;
}

/// Scales all gradients so that their joint L2 norm is at most max_norm; returns the norm
/// before clipping. max_norm <= 0 disables clipping.
template <typename T>
double ClipGradientNorm(const ParameterList<T>& params, double max_norm) {
  double sq = 0.0;
  for (auto* p : params) sq += static_cast<double>(p->grad.squaredNorm());
  const double norm = std::sqrt(sq);
  if (max_norm > 0.0 && norm > max_norm) {
    const T scale = static_cast<T>(max_norm / norm);
    for (auto* p : params) p->grad *= scale;
  }
  return norm;
}

enum class Activation { kLinear, kTanh, kSigmoid, kRelu };

inline std::string ToString(Activation a) {
  switch (a) {
    case Activation::kLinear: return "linear";
    case Activation::kTanh: return "tanh";
    case Activation::kSigmoid: return "sigmoid";
    case Activation::kRelu: return "relu";
  }
  return "linear";
}
inline Activation ActivationFromString(const std::string& s) {
  if (s == "linear") return Activation::kLinear;
  if (s == "tanh") return Activation::kTanh;
  if (s == "sigmoid") return Activation::kSigmoid;
  if (s == "relu") return Activation::kRelu;
  throw std::invalid_argument("unknown activation '" + s + "' (linear, tanh, sigmoid, relu)");
}

/// Applies the activation elementwise in place.
template <typename T>
void Activate(Activation a, Matrix<T>& z) {
  switch (a) {
    case Activation::kLinear: break;
    case Activation::kTanh: z = z.array().tanh().matrix(); break;
    case Activation::kSigmoid: z = (T(1) / (T(1) + (-z.array()).exp())).matrix(); break;
    case Activation::kRelu: z = z.cwiseMax(T(0)); break;
  }
}

/// dL/dz from dL/dy and the activated output y (all four derivatives are functions of y).
template <typename T>
Matrix<T> ActivationBackward(Activation a, const Matrix<T>& y, const Matrix<T>& dy) {
  switch (a) {
    case Activation::kLinear: return dy;
    case Activation::kTanh: return (dy.array() * (T(1) - y.array().square())).matrix();
    case Activation::kSigmoid: return (dy.array() * y.array() * (T(1) - y.array())).matrix();
    case Activation::kRelu: return (dy.array() * (y.array() > T(0)).template cast<T>()).matrix();
  }
  return dy;
}

/// Glorot/Xavier uniform initialisation (Glorot & Bengio 2010): U(-r, r), r = sqrt(6/(fan_in+fan_out)).
template <typename T>
void GlorotUniform(Matrix<T>& m, std::mt19937_64& rng, int fan_in, int fan_out) {
  const double r = std::sqrt(6.0 / static_cast<double>(fan_in + fan_out));
  std::uniform_real_distribution<double> u(-r, r);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = static_cast<T>(u(rng));
}

/// y = act(W x + b).
template <typename T>
class Dense {
 public:
  struct Cache {
    Matrix<T> x, y;
  };

  Dense() = default;
  Dense(int in, int out, Activation act, const std::string& name) : in_(in), out_(out), act_(act) {
    if (in < 1 || out < 1) throw std::invalid_argument(name + ": dense layer sizes must be positive");
    W_.name = name + ".W";
    b_.name = name + ".b";
    W_.Resize(out, in);
    b_.Resize(out, 1);
  }
  void Initialize(std::mt19937_64& rng) {
    GlorotUniform(W_.value, rng, in_, out_);
    b_.value.setZero();
  }
  int input_size() const { return in_; }
  int output_size() const { return out_; }
  Activation activation() const { return act_; }

  void Forward(const Matrix<T>& x, Matrix<T>& y) const {
    y.noalias() = W_.value * x;
    y.colwise() += b_.value.col(0);
    Activate(act_, y);
  }
  void Forward(const Matrix<T>& x, Cache& c) const {
    c.x = x;
    Forward(x, c.y);
  }
  /// Accumulates dL/dW, dL/db; returns dL/dx.
  Matrix<T> Backward(const Cache& c, const Matrix<T>& dy) {
    const Matrix<T> dz = ActivationBackward(act_, c.y, dy);
    W_.grad.noalias() += dz * c.x.transpose();
    b_.grad += dz.rowwise().sum();
    return W_.value.transpose() * dz;
  }
  ParameterList<T> Parameters() { return {&W_, &b_}; }

 private:
  int in_ = 0, out_ = 0;
  Activation act_ = Activation::kLinear;
  Parameter<T> W_, b_;
};

/// g = the gate pre-activations [f; i; a; o] of one step (4H x B): sigmoid on f, i and o, tanh
/// on the candidate a, equations (1), (3), (4) and o_t.
template <typename T>
void ActivateLstmGates(Matrix<T>& g, Eigen::Index H) {
  g.topRows(2 * H) = (T(1) / (T(1) + (-g.topRows(2 * H).array()).exp())).matrix();
  g.middleRows(2 * H, H) = g.middleRows(2 * H, H).array().tanh().matrix();
  g.bottomRows(H) = (T(1) / (T(1) + (-g.bottomRows(H).array()).exp())).matrix();
}

/// The LSTM recurrence for inference, equations (1)-(6) from h_0 = c_0 = 0, on W = [W_h  W_x]
/// (4H x (H + I)) and b: the input part of the gate product, W_x x_t + b, for all steps in one
/// product before the recurrence, or once when the input is the same at every step (the
/// decoder's); each step then multiplies only the recurrent part W_h h_{t-1}. Shapes are
/// checked by the caller (Lstm::Infer). Also compiled with AVX2/FMA (src/prediction/simd/).
template <typename T, typename MW, typename MB, typename MX>
Matrix<T> LstmInferSteps(const MW& W, const MB& b, const MX& x, int steps, bool constant_input) {
  const Eigen::Index in = x.rows(), H = W.rows() / 4;
  const Eigen::Index B = constant_input ? x.cols() : x.cols() / steps;
  Matrix<T> zx;
  zx.noalias() = W.rightCols(in) * x;
  zx.colwise() += b.col(0);
  Matrix<T> hs(H, steps * B), c = Matrix<T>::Zero(H, B), g(4 * H, B);
  for (int t = 0; t < steps; ++t) {
    const auto zx_t = zx.middleCols(constant_input ? 0 : t * B, B);
    if (t == 0) {
      g = zx_t;
    } else {
      g.noalias() = W.leftCols(H) * hs.middleCols((t - 1) * B, B);
      g += zx_t;
    }
    ActivateLstmGates(g, H);
    c = (g.topRows(H).array() * c.array() + g.middleRows(H, H).array() * g.middleRows(2 * H, H).array()).matrix();
    hs.middleCols(t * B, B) = (g.bottomRows(H).array() * c.array().tanh()).matrix();
  }
  return hs;
}

namespace simd {
/// hs (H x steps B, column-major) = LstmInferSteps<float> of W (rows x cols), b (rows), x (I x x_cols).
using LstmInferFloatFn = void (*)(const float* W, long rows, long cols, const float* b, const float* x, long x_cols,
                                  int steps, int constant_input, float* hs);
/// The AVX2/FMA build of LstmInferSteps<float> (a module loaded at first use when the CPU has
/// AVX2 and FMA), or nullptr: then the portable build runs. The choice is made once per process.
LstmInferFloatFn LstmInferFloatKernel();
/// "avx2+fma (PATH)" or "portable (why)": for benchmark output and result provenance.
const std::string& InferenceKernelDescription();
}  // namespace simd

/// The LSTM layer of equations (1)-(6) above, run over a sequence of mini-batch inputs.
template <typename T>
class Lstm {
 public:
  /// What the forward pass keeps for back-propagation through time; index t = 1..steps for
  /// the step quantities, index 0 of h and c is the initial state.
  struct Cache {
    Matrix<T> hx;                  ///< [h_{t-1}; x_t] of every step side by side: (H+I) x (T B), step t in columns t B .. t B + B - 1
                                   ///< (ForwardConstantInput: h_{t-1} only, H x (T B))
    Matrix<T> x_constant;          ///< ForwardConstantInput: the input of every step, I x B; else empty
    std::vector<Matrix<T>> gates;  ///< activated [f; i; a; o], 4H x B
    std::vector<Matrix<T>> c;      ///< c_0 .. c_T
    std::vector<Matrix<T>> tanh_c; ///< tanh(c_t), t = 1..T (index t-1)
    std::vector<Matrix<T>> h;      ///< h_0 .. h_T
    int steps() const { return static_cast<int>(gates.size()); }
  };

  Lstm() = default;
  Lstm(int input_size, int hidden_size, const std::string& name) : in_(input_size), hidden_(hidden_size) {
    if (input_size < 1 || hidden_size < 1) throw std::invalid_argument(name + ": LSTM sizes must be positive");
    W_.name = name + ".W";
    b_.name = name + ".b";
    W_.Resize(4 * hidden_size, hidden_size + input_size);
    b_.Resize(4 * hidden_size, 1);
  }
  /// Glorot-uniform weights; forget-gate bias 1 (Jozefowicz et al. 2015), other biases 0.
  void Initialize(std::mt19937_64& rng) {
    GlorotUniform(W_.value, rng, hidden_ + in_, 4 * hidden_);
    b_.value.setZero();
    b_.value.topRows(hidden_).setConstant(T(1));
  }
  int input_size() const { return in_; }
  int hidden_size() const { return hidden_; }

  /// Runs the sequence xs (each I x B) from the state (h0, c0) (each H x B; empty = zeros).
  void Forward(const std::vector<Matrix<T>>& xs, const Matrix<T>& h0, const Matrix<T>& c0, Cache& k) const {
    const int steps = static_cast<int>(xs.size());
    if (steps == 0) throw std::invalid_argument("LSTM: empty input sequence");
    const Eigen::Index B = xs[0].cols();
    const int H = hidden_;
    k.x_constant.resize(0, 0);  // not ForwardConstantInput's cache (Backward tells them apart by it)
    k.hx.resize(H + in_, steps * B);
    k.gates.resize(steps);
    k.tanh_c.resize(steps);
    k.c.resize(steps + 1);
    k.h.resize(steps + 1);
    k.h[0] = h0.size() ? h0 : Matrix<T>::Zero(H, B);
    k.c[0] = c0.size() ? c0 : Matrix<T>::Zero(H, B);
    for (int t = 0; t < steps; ++t) {
      if (xs[t].rows() != in_ || xs[t].cols() != B) throw std::invalid_argument("LSTM: input has the wrong shape");
      auto hx = k.hx.middleCols(t * B, B);
      hx.topRows(H) = k.h[t];
      hx.bottomRows(in_) = xs[t];
      Matrix<T>& g = k.gates[t];
      g.noalias() = W_.value * hx;  // one product for all four gates
      g.colwise() += b_.value.col(0);
      ActivateGatesAndStep(g, k, t);
    }
  }

  /// Inference: the same equations as Forward without what back-propagation keeps (see
  /// LstmInferSteps below). `x`: the inputs of all steps side by side, I x (steps B) (step t in
  /// columns t B ..), or I x B when `constant_input`. Returns h_1 .. h_steps side by side,
  /// H x (steps B). In float it runs the AVX2/FMA build of the same code where the CPU has it
  /// (simd::LstmInferFloatKernel; SAFELANE_SIMD=generic keeps the portable build).
  Matrix<T> Infer(const Matrix<T>& x, int steps, bool constant_input) const {
    if (steps < 1) throw std::invalid_argument("LSTM: empty input sequence");
    if (x.rows() != in_ || (!constant_input && x.cols() % steps != 0))
      throw std::invalid_argument("LSTM: input has the wrong shape");
    if constexpr (std::is_same_v<T, float>) {
      if (const simd::LstmInferFloatFn kernel = simd::LstmInferFloatKernel()) {
        const Eigen::Index B = constant_input ? x.cols() : x.cols() / steps;
        Matrix<T> hs(hidden_, steps * B);
        kernel(W_.value.data(), W_.value.rows(), W_.value.cols(), b_.value.data(), x.data(), x.cols(), steps,
               constant_input ? 1 : 0, hs.data());
        return hs;
      }
    }
    return LstmInferSteps<T>(W_.value, b_.value, x, steps, constant_input);
  }

  /// Forward with the same input x (I x B) at every one of `steps` steps from h_0 = c_0 = 0 (the
  /// decoder's): W_x x + b is computed once instead of per step, and Backward then sums the
  /// input's gradient over the steps before one product. The same equations as Forward.
  void ForwardConstantInput(const Matrix<T>& x, int steps, Cache& k) const {
    if (steps < 1) throw std::invalid_argument("LSTM: empty input sequence");
    if (x.rows() != in_) throw std::invalid_argument("LSTM: input has the wrong shape");
    const Eigen::Index B = x.cols();
    const int H = hidden_;
    Matrix<T> zx;
    zx.noalias() = W_.value.rightCols(in_) * x;
    zx.colwise() += b_.value.col(0);
    k.x_constant = x;
    k.hx.resize(H, steps * B);
    k.gates.resize(steps);
    k.tanh_c.resize(steps);
    k.c.resize(steps + 1);
    k.h.resize(steps + 1);
    k.h[0] = Matrix<T>::Zero(H, B);
    k.c[0] = Matrix<T>::Zero(H, B);
    for (int t = 0; t < steps; ++t) {
      k.hx.middleCols(t * B, B) = k.h[t];
      Matrix<T>& g = k.gates[t];
      g.noalias() = W_.value.leftCols(H) * k.h[t];
      g += zx;
      ActivateGatesAndStep(g, k, t);
    }
  }

  /// Back-propagation through time. dh[t] (t = 0..T-1) is dL/dh_{t+1} from outside the layer
  /// (an empty vector or empty matrices mean zero); dc_last is dL/dc_T from outside (empty = 0).
  /// Accumulates dL/dW and dL/db; writes dL/dx_t, dL/dh_0, dL/dc_0 where the pointers are set
  /// (after ForwardConstantInput, dxs holds one matrix: dL/dx of the shared input).
  void Backward(const Cache& k, const std::vector<Matrix<T>>& dh, const Matrix<T>& dc_last,
                std::vector<Matrix<T>>* dxs, Matrix<T>* dh0, Matrix<T>* dc0) {
    const int steps = k.steps();
    const int H = hidden_;
    const Eigen::Index B = k.h[0].cols();
    Matrix<T> dh_next = Matrix<T>::Zero(H, B);
    Matrix<T> dc_next = dc_last.size() ? dc_last : Matrix<T>::Zero(H, B);
    const bool constant = k.x_constant.size() > 0;  // from ForwardConstantInput
    Matrix<T> dz_all(4 * H, steps * B), dhx(H + in_, B), dc(H, B);
    if (dxs) dxs->resize(constant ? 1 : steps);
    for (int t = steps - 1; t >= 0; --t) {
      if (t < static_cast<int>(dh.size()) && dh[t].size()) dh_next += dh[t];
      const Matrix<T>& g = k.gates[t];
      const auto f = g.topRows(H).array();
      const auto i = g.middleRows(H, H).array();
      const auto a = g.middleRows(2 * H, H).array();
      const auto o = g.bottomRows(H).array();
      const auto tc = k.tanh_c[t].array();
      dc = (dc_next.array() + dh_next.array() * o * (T(1) - tc.square())).matrix();
      auto dz = dz_all.middleCols(t * B, B);
      dz.topRows(H) = (dc.array() * k.c[t].array() * f * (T(1) - f)).matrix();          // forget gate
      dz.middleRows(H, H) = (dc.array() * a * i * (T(1) - i)).matrix();                  // input gate
      dz.middleRows(2 * H, H) = (dc.array() * i * (T(1) - a.square())).matrix();         // candidate
      dz.bottomRows(H) = (dh_next.array() * tc * o * (T(1) - o)).matrix();               // output gate
      if (constant || !dxs) {  // the input's gradient per step is not needed
        dh_next.noalias() = W_.value.leftCols(H).transpose() * dz;
      } else {
        dhx.noalias() = W_.value.transpose() * dz;
        dh_next = dhx.topRows(H);
        (*dxs)[t] = dhx.bottomRows(in_);
      }
      dc_next = (dc.array() * f).matrix();
    }
    if (constant) {
      // The input is the same at every step: dW_x += (sum_t dz_t) x^T and dL/dx = W_x^T sum_t dz_t.
      Matrix<T> dz_sum = dz_all.leftCols(B);
      for (int t = 1; t < steps; ++t) dz_sum += dz_all.middleCols(t * B, B);
      W_.grad.leftCols(H).noalias() += dz_all * k.hx.transpose();
      W_.grad.rightCols(in_).noalias() += dz_sum * k.x_constant.transpose();
      b_.grad += dz_sum.rowwise().sum();
      if (dxs) (*dxs)[0].noalias() = W_.value.rightCols(in_).transpose() * dz_sum;
    } else {
      // Weight gradients of all steps in one product: dW += sum_t dz_t [h_{t-1}; x_t]^T.
      W_.grad.noalias() += dz_all * k.hx.transpose();
      b_.grad += dz_all.rowwise().sum();
    }
    if (dh0) *dh0 = dh_next;
    if (dc0) *dc0 = dc_next;
  }
  ParameterList<T> Parameters() { return {&W_, &b_}; }

 private:
  /// g = the gate pre-activations of step t: activates them and writes c_{t+1}, tanh(c_{t+1})
  /// and h_{t+1}, equations (5) and (6).
  void ActivateGatesAndStep(Matrix<T>& g, Cache& k, int t) const {
    const int H = hidden_;
    ActivateLstmGates(g, H);
    k.c[t + 1] = (g.topRows(H).array() * k.c[t].array() + g.middleRows(H, H).array() * g.middleRows(2 * H, H).array()).matrix();
    k.tanh_c[t] = k.c[t + 1].array().tanh().matrix();
    k.h[t + 1] = (g.bottomRows(H).array() * k.tanh_c[t].array()).matrix();
  }

  int in_ = 0, hidden_ = 0;
  Parameter<T> W_, b_;
};

/// Adam (Kingma & Ba 2015) with bias correction.
struct AdamOptions {
  double learning_rate = 1e-3;  ///< Kingma & Ba's default
  double beta1 = 0.9;           ///< Kingma & Ba's default
  double beta2 = 0.999;         ///< Kingma & Ba's default
  double epsilon = 1e-8;        ///< Kingma & Ba's default

  /// Every field by name, once (safelane/core/fields.hpp): configuration files are read and
  /// written from this list.
  template <typename Visitor, typename Self>
  static void VisitFields(Visitor& v, Self& s) {
    v("learning_rate", s.learning_rate);
    v("beta1", s.beta1);
    v("beta2", s.beta2);
    v("epsilon", s.epsilon);
  }
};

template <typename T>
class Adam {
 public:
  Adam() = default;
  Adam(const ParameterList<T>& params, const AdamOptions& options) : params_(params), options_(options) {
    for (auto* p : params_) {
      m_.push_back(Matrix<T>::Zero(p->value.rows(), p->value.cols()));
      v_.push_back(Matrix<T>::Zero(p->value.rows(), p->value.cols()));
    }
  }
  void Step() {
    ++t_;
    const double c1 = 1.0 - std::pow(options_.beta1, static_cast<double>(t_));
    const double c2 = 1.0 - std::pow(options_.beta2, static_cast<double>(t_));
    const T lr = static_cast<T>(options_.learning_rate * std::sqrt(c2) / c1);
    const T b1 = static_cast<T>(options_.beta1), b2 = static_cast<T>(options_.beta2);
    const T eps = static_cast<T>(options_.epsilon * std::sqrt(c2));
    for (std::size_t k = 0; k < params_.size(); ++k) {
      auto& p = *params_[k];
      m_[k] = b1 * m_[k] + (T(1) - b1) * p.grad;
      v_[k] = b2 * v_[k] + (T(1) - b2) * p.grad.cwiseAbs2();
      p.value.array() -= lr * m_[k].array() / (v_[k].array().sqrt() + eps);
    }
  }
  long steps() const { return t_; }
  void set_steps(long t) { t_ = t; }
  std::vector<Matrix<T>>& first_moments() { return m_; }
  std::vector<Matrix<T>>& second_moments() { return v_; }
  void set_learning_rate(double lr) { options_.learning_rate = lr; }

 private:
  ParameterList<T> params_;
  AdamOptions options_;
  std::vector<Matrix<T>> m_, v_;
  long t_ = 0;
};

/// Numerically stable softmax of each column.
template <typename T>
Matrix<T> SoftmaxColumns(const Matrix<T>& z) {
  Matrix<T> p = z;
  for (Eigen::Index j = 0; j < z.cols(); ++j) {
    p.col(j).array() -= z.col(j).maxCoeff();
    p.col(j) = p.col(j).array().exp().matrix();
    p.col(j) /= p.col(j).sum();
  }
  return p;
}

}  // namespace safelane::nn
