#include "core/sin_cos.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

namespace chaindyn {
namespace {

// SinCos8 (libmvec on AVX2 / AVX-512 CPUs, the C library otherwise) against std::sin / std::cos:
// |error| <= 8 eps (|sin|, |cos| <= 1), for joint angles up to
// thousands of radians (a continuous joint that turned many times).
TEST(SinCos8, MatchesTheCLibraryToAFewUlp) {
  std::mt19937 rng(4);
  const double eps = std::numeric_limits<double>::epsilon();
  for (const double range : {0.1, 3.5, 40.0, 4000.0}) {
    std::uniform_real_distribution<double> U(-range, range);
    for (int trial = 0; trial < 200; ++trial) {
      double theta[8], s[8], c[8];
      for (double& t : theta) t = U(rng);
      detail::SinCos8(theta, s, c);
      for (int k = 0; k < 8; ++k) {
        EXPECT_NEAR(s[k], std::sin(theta[k]), 8 * eps) << theta[k];
        EXPECT_NEAR(c[k], std::cos(theta[k]), 8 * eps) << theta[k];
      }
    }
  }
}

TEST(SinCos8, ExactAtZeroAndSignsOfQuadrants) {
  const double theta[8] = {0.0, -0.0, M_PI / 2, -M_PI / 2, M_PI, 1e-300, 2.0, -2.0};
  double s[8], c[8];
  detail::SinCos8(theta, s, c);
  EXPECT_EQ(s[0], 0.0);
  EXPECT_EQ(c[0], 1.0);
  EXPECT_EQ(c[1], 1.0);
  EXPECT_NEAR(s[2], 1.0, 1e-16);
  EXPECT_NEAR(s[3], -1.0, 1e-16);
  EXPECT_NEAR(c[4], -1.0, 1e-16);
  EXPECT_EQ(s[5], 1e-300);
  EXPECT_EQ(s[6], -s[7]);
  EXPECT_EQ(c[6], c[7]);
}

}  // namespace
}  // namespace chaindyn
