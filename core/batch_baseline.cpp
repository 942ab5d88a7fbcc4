// The batched Newton-Euler kernel (core/batch_kernel.hpp) with the build's baseline instructions:
// 2 states per group (SSE2 on x86-64), sin and cos per lane from the C library, as the
// single-state recursion computes them.
#include <cmath>

#define CHAINDYN_BATCH_LANES 2
#include "core/batch_kernel.hpp"

namespace chaindyn::detail::batch {
namespace {
void LaneSinCos(Lane theta, Lane& s, Lane& c) {
  for (int l = 0; l < W; ++l) {
    s[l] = std::sin(theta[l]);
    c[l] = std::cos(theta[l]);
  }
}
}  // namespace

void InverseDynamicsBaseline(const IdBatch& b) { InverseDynamicsLanes(b); }
void MassMatrixBaseline(const IdBatch& b) { MassMatrixLanes(b); }
void ForwardDynamicsBaseline(IdBatch& b) { ForwardDynamicsLanes(b); }

}  // namespace chaindyn::detail::batch
