// Extra models for the dynamics tests (mass matrix, forward dynamics, simulation): trees whose
// joints exercise every JointMotionKind (coordinate-axis revolute with sign and scale, general
// revolute, screw-offset revolute, prismatic), and a Panda-like 7-DOF chain.
#pragma once

#include <cmath>
#include <random>
#include <string>

#include "core/model.hpp"
#include "core/rigid_body_motions.hpp"
// GCC 12 reports a false -Wrestrict inside std::string's operator+ as inlined into
// test::RandomTree (GCC bug 105329).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wrestrict"
#include "test_robots.hpp"
#pragma GCC diagnostic pop

namespace chaindyn::test {

// prefix + number, built without operator+ (GCC bug 105329, a false -Wrestrict)
inline std::string Numbered(const char* prefix, int i) {
  std::string s(prefix);
  s += std::to_string(i);
  return s;
}

// A random tree (or chain) of n bodies; joint i cycles through
//   +z, -y (scaled by 1.5), +x, arbitrary axis, axis offset from the origin (kScrew), prismatic.
inline Model AxisTree(int n, unsigned seed, bool chain = false) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(-0.5, 0.5);
  ModelBuilder b("axis_tree", "base");
  for (int i = 0; i < n; ++i) {
    JointSpec j;
    j.name = Numbered("j", i);
    j.parent = chain ? i - 1 : std::uniform_int_distribution<int>(-1, i - 1)(rng);
    j.origin = SE3(RandomRotation(rng), Vector3d(U(rng), U(rng), U(rng)));
    j.type = JointType::kRevolute;
    switch (i % 6) {
      case 0: j.A << 0, 0, 1, 0, 0, 0; break;
      case 1: j.A << 0, -1.5, 0, 0, 0, 0; break;  // |omega| = 1.5: the book allows a scaled axis
      case 2: j.A << 1, 0, 0, 0, 0, 0; break;
      case 3: j.A = JointSpec::RevoluteAxis(Vector3d(U(rng), U(rng), U(rng))); break;
      case 4: {  // revolute about an axis through the point r: A = (w, -w x r)
        const Vector3d w = Vector3d(U(rng), U(rng), U(rng)).normalized(), r(U(rng), U(rng), U(rng));
        j.A << w, -w.cross(r);
        break;
      }
      default:
        j.type = JointType::kPrismatic;
        j.A = JointSpec::PrismaticAxis(Vector3d(U(rng), U(rng), U(rng)));
    }
    b.AddBody(j, RandomInertia(rng), Numbered("b", i));
  }
  b.AddFrame("tool", n - 1, SE3(RandomRotation(rng), Vector3d(U(rng), U(rng), U(rng))));
  b.SetTipFrame("tool");
  return b.Build();
}

// Franka-Panda-like chain: the Panda's joint origins (URDF, all axes z), made-up inertias.
inline Model PandaLike(double damping = 0, double friction = 0) {
  const double pi2 = M_PI / 2;
  const double xyz[7][3] = {{0, 0, 0.333}, {0, 0, 0}, {0, -0.316, 0}, {0.0825, 0, 0},
                            {-0.0825, 0.384, 0}, {0, 0, 0}, {0.088, 0, 0}};
  const double roll[7] = {0, -pi2, pi2, pi2, -pi2, pi2, pi2};
  std::mt19937 rng(42);
  ModelBuilder b("panda_like", "panda_link0");
  for (int i = 0; i < 7; ++i) {
    JointSpec j;
    j.name = Numbered("panda_joint", i + 1);
    j.parent = i - 1;
    j.origin = SE3(RpyToRotation(roll[i], 0, 0), Vector3d(xyz[i][0], xyz[i][1], xyz[i][2]));
    j.A = JointSpec::RevoluteAxis(Vector3d::UnitZ());
    j.damping = damping;
    j.friction = friction;
    b.AddBody(j, RandomInertia(rng), Numbered("panda_link", i + 1));
  }
  b.AddFrame("panda_hand", 6, SE3(Matrix3d::Identity(), Vector3d(0, 0, 0.107)));
  b.SetTipFrame("panda_hand");
  return b.Build();
}

}  // namespace chaindyn::test
