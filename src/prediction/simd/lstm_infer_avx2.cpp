// The AVX2/FMA build of the LSTM inference recurrence (nn::LstmInferSteps<float>), compiled
// into a module of its own with -mavx2 -mfma and hidden visibility (src/prediction/CMakeLists.txt)
// and loaded by simd_dispatch.cpp only on a CPU that has both. Only the entry point is
// exported: the Eigen code instantiated here with AVX packets stays inside the module, so it
// can never stand in for the portable instantiations of the rest of the program (one
// definition rule), and a CPU without AVX2 never executes an instruction of it.
#include "safelane/prediction/nn.hpp"

extern "C" __attribute__((visibility("default"))) void safelane_lstm_infer_f32(const float* W, long rows, long cols,
                                                                                 const float* b, const float* x,
                                                                                 long x_cols, int steps,
                                                                                 int constant_input, float* hs) {
  using Mat = safelane::nn::Matrix<float>;
  const Eigen::Map<const Mat> Wm(W, rows, cols), bm(b, rows, 1);
  const long in = cols - rows / 4;
  const Eigen::Map<const Mat> xm(x, in, x_cols);
  const long B = constant_input ? x_cols : x_cols / steps;
  Eigen::Map<Mat>(hs, rows / 4, steps * B) = safelane::nn::LstmInferSteps<float>(Wm, bm, xm, steps, constant_input != 0);
}
