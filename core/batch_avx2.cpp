// The batched Newton-Euler kernel (core/batch_kernel.hpp) for AVX2 + FMA: 4 states per group.
// Compiled with -mavx2 -mfma (core/CMakeLists.txt) and called only when the CPU has both
// (core/batch.cpp). sin and cos of the 4 lanes come from glibc's vector math library (libmvec,
// at most 4 ulp from the correctly rounded value).
#if CHAINDYN_BATCH_X86
#include <immintrin.h>

#define CHAINDYN_BATCH_LANES 4
#include "core/batch_kernel.hpp"

extern "C" __m256d _ZGVdN4v_sin(__m256d);
extern "C" __m256d _ZGVdN4v_cos(__m256d);

namespace chaindyn::detail::batch {
namespace {
void LaneSinCos(Lane theta, Lane& s, Lane& c) {
  s = reinterpret_cast<Lane>(_ZGVdN4v_sin(reinterpret_cast<__m256d>(theta)));
  c = reinterpret_cast<Lane>(_ZGVdN4v_cos(reinterpret_cast<__m256d>(theta)));
}
}  // namespace

void InverseDynamicsAvx2(const IdBatch& b) { InverseDynamicsLanes(b); }
void MassMatrixAvx2(const IdBatch& b) { MassMatrixLanes(b); }
void ForwardDynamicsAvx2(IdBatch& b) { ForwardDynamicsLanes(b); }

void SinCos8Avx2(const double* theta, double* s, double* c) {
  for (int k = 0; k < 8; k += 4) {
    const __m256d x = _mm256_loadu_pd(theta + k);
    _mm256_storeu_pd(s + k, _ZGVdN4v_sin(x));
    _mm256_storeu_pd(c + k, _ZGVdN4v_cos(x));
  }
}

}  // namespace chaindyn::detail::batch
#endif
