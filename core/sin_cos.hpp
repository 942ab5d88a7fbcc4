// chaindyn/core/sin_cos.hpp — sin and cos of up to eight joint angles at once, for the
// single-state recursions (core/mass_matrix.cpp). Internal (namespace detail).
//
//   s_k = sin(theta_k),  c_k = cos(theta_k)      k = 0 .. 7   (theta in rad)
//
// The eight values go through one vector call of glibc's vector math library (libmvec, at most
// 4 ulp from the correctly rounded value) when the CPU has AVX-512F (one call of 8 lanes) or
// AVX2 (two calls of 4), chosen at run time like the batch kernels (core/batch.hpp); otherwise
// through the C library's sin and cos. No heap allocation.
#pragma once

namespace chaindyn::detail {

// theta, s and c each hold 8 doubles (entries past the caller's joints are computed too).
void SinCos8(const double* theta, double* s, double* c);

}  // namespace chaindyn::detail
