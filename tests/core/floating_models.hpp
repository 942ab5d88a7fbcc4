// Floating-base test models: random trees with a massive root link and a quadruped-like tree of
// coordinate-axis joints (the scalar CRBA path), and random floating states.
#pragma once

#include <random>

#include "core/floating_base.hpp"
#include "test_robots.hpp"

namespace chaindyn::test {

// RandomTree(n, seed) with a random root-link inertia, floating.
inline Model FloatingTree(int n, unsigned seed) {
  Model m = RandomTree(n, seed);
  std::mt19937 rng(seed + 1000);
  m.base_inertia = RandomInertia(rng);
  m.base_inertia.mass += 1.0;
  m.base_G = BodyInertia(m.base_inertia);
  m.floating = true;
  return m;
}

// A trunk with four legs of three joints (hip x, hip y, knee y: coordinate axes), named "solo12",
// floating.
inline Model Quadruped(unsigned seed = 3) {
  std::mt19937 rng(seed);
  ModelBuilder b("solo12", "base_link");
  b.SetBaseInertia(SpatialInertia(1.5, Vector3d(0.01, 0, 0.005), Vector3d(0.003, 0.04, 0.045).asDiagonal()));
  const double sx[4] = {0.2, 0.2, -0.2, -0.2}, sy[4] = {0.08, -0.08, 0.08, -0.08};
  for (int leg = 0; leg < 4; ++leg) {
    const std::string L = std::to_string(leg);
    JointSpec hx;
    hx.name = "haa" + L;
    hx.parent = -1;
    hx.origin = SE3(Matrix3d::Identity(), Vector3d(sx[leg], sy[leg], 0));
    hx.A = JointSpec::RevoluteAxis(Vector3d::UnitX());
    const int b0 = b.AddBody(hx, SpatialInertia(0.15, Vector3d(0, 0.02, 0), Vector3d(1e-4, 1e-4, 1e-4).asDiagonal()),
                             "shoulder" + L);
    JointSpec hy = hx;
    hy.name = "hfe" + L;
    hy.parent = b0;
    hy.origin = SE3(Matrix3d::Identity(), Vector3d(0, 0.05, 0));
    hy.A = JointSpec::RevoluteAxis(Vector3d::UnitY());
    const int b1 = b.AddBody(hy, SpatialInertia(0.15, Vector3d(0, 0, -0.08), Vector3d(4e-4, 4e-4, 2e-5).asDiagonal()),
                             "upper" + L);
    JointSpec kn = hy;
    kn.name = "kfe" + L;
    kn.parent = b1;
    kn.origin = SE3(Matrix3d::Identity(), Vector3d(0, 0, -0.16));
    kn.A = JointSpec::RevoluteAxis(-Vector3d::UnitY());
    const int b2 = b.AddBody(kn, SpatialInertia(0.03, Vector3d(0, 0, -0.08), Vector3d(1e-4, 1e-4, 1e-5).asDiagonal()),
                             "lower" + L);
    b.AddFrame("foot" + L, b2, SE3(Matrix3d::Identity(), Vector3d(0, 0, -0.16)));
  }
  b.AddFrame("imu", -1, SE3(RandomRotation(rng), Vector3d(0.05, 0, 0.02)));
  b.SetFloating(true);
  return b.Build();
}

// A random floating configuration: position, unit quaternion, joints.
inline VectorXd RandomConfiguration(const Model& m, std::mt19937& rng) {
  VectorXd q = RandomVector(m.nq(), rng);
  if (m.floating) {
    std::normal_distribution<double> N(0, 1);
    Eigen::Vector4d quat(N(rng), N(rng), N(rng), N(rng));
    q.segment<4>(3) = quat.normalized();
  }
  return q;
}

}  // namespace chaindyn::test
