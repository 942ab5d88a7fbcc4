// A tree with mimic joints for the coupling tests: RandomTree(7) with
//   j2 = -0.7 j1 + 0.2,   j4 = 1.5 j2 - 0.1 (a chain: j4 follows j1 through j2),
//   j3 = 0.05 j0 + 0.01 (prismatic following revolute: m/rad),   j6 = 2 j5
// so the independent coordinates are j0, j1, j5 (n = 3, N = 7), and G, o written by hand.
#pragma once

#include "core/joint_coupling.hpp"
#include "test_robots.hpp"

namespace chaindyn::test {

inline std::vector<MimicSpec> TreeMimics() {
  return {{2, 1, -0.7, 0.2}, {4, 2, 1.5, -0.1}, {3, 0, 0.05, 0.01}, {6, 5, 2.0, 0.0}};
}

// G (7 x 3) and o (7) of TreeMimics, resolved by hand.
inline MatrixXd TreeMimicG() {
  MatrixXd G = MatrixXd::Zero(7, 3);
  G(0, 0) = 1;            // j0 independent
  G(1, 1) = 1;            // j1 independent
  G(2, 1) = -0.7;         // j2 = -0.7 j1 + 0.2
  G(3, 0) = 0.05;         // j3 = 0.05 j0 + 0.01
  G(4, 1) = 1.5 * -0.7;   // j4 = 1.5 (-0.7 j1 + 0.2) - 0.1
  G(5, 2) = 1;            // j5 independent
  G(6, 2) = 2;            // j6 = 2 j5
  return G;
}
inline VectorXd TreeMimicOffset() {
  VectorXd o(7);
  o << 0, 0, 0.2, 0.01, 1.5 * 0.2 - 0.1, 0, 0;
  return o;
}

}  // namespace chaindyn::test
