#include "core/sin_cos.hpp"

#include <cmath>

#include "core/batch.hpp"
#include "core/batch_kernel.hpp"

namespace chaindyn::detail {

namespace {

void SinCos8Scalar(const double* theta, double* s, double* c) {
  for (int k = 0; k < 8; ++k) {
    s[k] = std::sin(theta[k]);
    c[k] = std::cos(theta[k]);
  }
}

using SinCosFn = void (*)(const double*, double*, double*);

SinCosFn Pick() {
#if CHAINDYN_BATCH_X86
  if (BatchIsaSupported(BatchIsa::kAvx512)) return batch::SinCos8Avx512;
  if (BatchIsaSupported(BatchIsa::kAvx2)) return batch::SinCos8Avx2;
#endif
  return SinCos8Scalar;
}

}  // namespace

void SinCos8(const double* theta, double* s, double* c) {
  static const SinCosFn fn = Pick();
  fn(theta, s, c);
}

}  // namespace chaindyn::detail
