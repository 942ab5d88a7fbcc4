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

// The Panda with its URDF joint limits (position, velocity, effort) and its two prismatic
// fingers (0..0.04 m, along +-y of the hand), made-up inertias: for the joint-limit tests.
inline Model PandaWithLimits(double damping = 0) {
  const double pi2 = M_PI / 2;
  const double xyz[7][3] = {{0, 0, 0.333}, {0, 0, 0}, {0, -0.316, 0}, {0.0825, 0, 0},
                            {-0.0825, 0.384, 0}, {0, 0, 0}, {0.088, 0, 0}};
  const double roll[7] = {0, -pi2, pi2, pi2, -pi2, pi2, pi2};
  const double lo[7] = {-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973};
  const double hi[7] = {2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973};
  const double vel[7] = {2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61};
  const double eff[7] = {87, 87, 87, 87, 12, 12, 12};
  std::mt19937 rng(42);
  ModelBuilder b("panda_limits", "panda_link0");
  for (int i = 0; i < 7; ++i) {
    JointSpec j;
    j.name = Numbered("panda_joint", i + 1);
    j.parent = i - 1;
    j.origin = SE3(RpyToRotation(roll[i], 0, 0), Vector3d(xyz[i][0], xyz[i][1], xyz[i][2]));
    j.A = JointSpec::RevoluteAxis(Vector3d::UnitZ());
    j.limits = {lo[i], hi[i], vel[i], eff[i]};
    j.damping = damping;
    b.AddBody(j, RandomInertia(rng), Numbered("panda_link", i + 1));
  }
  for (int f = 0; f < 2; ++f) {
    JointSpec j;
    j.name = f == 0 ? "panda_finger_joint1" : "panda_finger_joint2";
    j.type = JointType::kPrismatic;
    j.parent = 6;
    j.origin = SE3(Matrix3d::Identity(), Vector3d(0, 0, 0.1654));
    j.A = JointSpec::PrismaticAxis(Vector3d(0, f == 0 ? 1 : -1, 0));
    j.limits = {0.0, 0.04, 0.2, 20};
    b.AddBody(j, SpatialInertia(0.015, Vector3d(0, 0, 0.02), Matrix3d::Identity() * 2e-6),
              f == 0 ? "panda_leftfinger" : "panda_rightfinger");
  }
  return b.Build();
}

// A UR5-like chain: the UR5 URDF's joint origins, axes, masses and limits (+-2 pi, the elbow
// +-pi; effort 150 / 28 N m; 3.15 rad/s), centres of mass half-way along the links.
inline Model Ur5WithLimits() {
  const double pi2 = M_PI / 2;
  const double xyz[6][3] = {{0, 0, 0.089159}, {0, 0.13585, 0}, {0, -0.1197, 0.425},
                            {0, 0, 0.39225}, {0, 0.093, 0}, {0, 0, 0.09465}};
  const double pitch[6] = {0, pi2, 0, pi2, 0, 0};
  const Vector3d axis[6] = {Vector3d::UnitZ(), Vector3d::UnitY(), Vector3d::UnitY(),
                            Vector3d::UnitY(), Vector3d::UnitZ(), Vector3d::UnitY()};
  const double mass[6] = {3.7, 8.393, 2.275, 1.219, 1.219, 0.1879};
  const double com_z[6] = {0, 0.28, 0.25, 0, 0, 0};
  const double eff[6] = {150, 150, 150, 28, 28, 28};
  ModelBuilder b("ur5_limits", "base_link");
  for (int i = 0; i < 6; ++i) {
    JointSpec j;
    j.name = Numbered("ur5_joint", i + 1);
    j.parent = i - 1;
    j.origin = SE3(RpyToRotation(0, pitch[i], 0), Vector3d(xyz[i][0], xyz[i][1], xyz[i][2]));
    j.A = JointSpec::RevoluteAxis(axis[i]);
    const double range = i == 2 ? M_PI : 2 * M_PI;
    j.limits = {-range, range, 3.15, eff[i]};
    const double r = 0.05;
    b.AddBody(j, SpatialInertia(mass[i], Vector3d(0, 0, com_z[i]), Matrix3d::Identity() * (0.5 * mass[i] * r * r)),
              Numbered("ur5_link", i + 1));
  }
  return b.Build();
}

}  // namespace chaindyn::test
