// The batched Newton-Euler kernel (core/batch_kernel.hpp) for AVX-512F: 8 states per group.
// Compiled with -mavx512f -mfma (core/CMakeLists.txt) and called only when the CPU has AVX-512F
// (core/batch.cpp). sin and cos of the 8 lanes come from glibc's vector math library (libmvec,
// at most 4 ulp from the correctly rounded value).
#if CHAINDYN_BATCH_X86
#include <immintrin.h>

#define CHAINDYN_BATCH_LANES 8
#include "core/batch_kernel.hpp"

extern "C" __m512d _ZGVeN8v_sin(__m512d);
extern "C" __m512d _ZGVeN8v_cos(__m512d);

namespace chaindyn::detail::batch {
namespace {
void LaneSinCos(Lane theta, Lane& s, Lane& c) {
  s = reinterpret_cast<Lane>(_ZGVeN8v_sin(reinterpret_cast<__m512d>(theta)));
  c = reinterpret_cast<Lane>(_ZGVeN8v_cos(reinterpret_cast<__m512d>(theta)));
}
}  // namespace

void InverseDynamicsAvx512(const IdBatch& b) { InverseDynamicsLanes(b); }
void MassMatrixAvx512(const IdBatch& b) { MassMatrixLanes(b); }
void ForwardDynamicsAvx512(IdBatch& b) { ForwardDynamicsLanes(b); }

void SinCos8Avx512(const double* theta, double* s, double* c) {
  const __m512d x = _mm512_loadu_pd(theta);
  _mm512_storeu_pd(s, _ZGVeN8v_sin(x));
  _mm512_storeu_pd(c, _ZGVeN8v_cos(x));
}

}  // namespace chaindyn::detail::batch
#endif
