// Small models built in code for the core tests: the book's 3-link example chain, planar
// 1R/2R arms with closed-form dynamics, random trees.
#pragma once

#include <random>

#include "core/model.hpp"

namespace chaindyn::test {

// Modern Robotics, InverseDynamics example (the UR5's first three links, book code library).
inline Model BookChain() {
  std::vector<Matrix4d> Mlist(4);
  Mlist[0] << 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0.089159, 0, 0, 0, 1;
  Mlist[1] << 0, 0, 1, 0.28, 0, 1, 0, 0.13585, -1, 0, 0, 0, 0, 0, 0, 1;
  Mlist[2] << 1, 0, 0, 0, 0, 1, 0, -0.1197, 0, 0, 1, 0.395, 0, 0, 0, 1;
  Mlist[3] << 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0.14225, 0, 0, 0, 1;
  std::vector<Matrix6d> Glist(3);
  Vector6d d1, d2, d3;
  d1 << 0.010267, 0.010267, 0.00666, 3.7, 3.7, 3.7;
  d2 << 0.22689, 0.22689, 0.0151074, 8.393, 8.393, 8.393;
  d3 << 0.0494433, 0.0494433, 0.004095, 2.275, 2.275, 2.275;
  Glist[0] = d1.asDiagonal();
  Glist[1] = d2.asDiagonal();
  Glist[2] = d3.asDiagonal();
  Matrix6Xd Slist(6, 3);
  Slist.col(0) << 1, 0, 1, 0, 1, 0;
  Slist.col(1) << 0, 1, 0, -0.089, 0, 0;
  Slist.col(2) << 0, 1, 0, -0.089, 0, 0.425;
  return ModelFromBookLists(Mlist, Glist, Slist, "mr_example");
}

// Planar nR arm in the x-y plane, revolute about z, links of length L[i] along x with point
// masses m[i] at their ends (book 8.1.1 for n = 2). Gravity along -y.
inline Model PlanarArm(const std::vector<double>& L, const std::vector<double>& m) {
  ModelBuilder b("planar", "base");
  for (size_t i = 0; i < L.size(); ++i) {
    JointSpec j;
    j.name = "joint" + std::to_string(i + 1);
    j.parent = static_cast<int>(i) - 1;
    j.origin = SE3(Matrix3d::Identity(), Vector3d(i == 0 ? 0.0 : L[i - 1], 0, 0));
    j.A = JointSpec::RevoluteAxis(Vector3d::UnitZ());
    b.AddBody(j, SpatialInertia(m[i], Vector3d(L[i], 0, 0), Matrix3d::Zero()), "link" + std::to_string(i + 1));
  }
  b.AddFrame("tip", static_cast<int>(L.size()) - 1, SE3(Matrix3d::Identity(), Vector3d(L.back(), 0, 0)));
  b.SetTipFrame("tip");
  b.SetGravity(Vector3d(0, -9.81, 0));
  return b.Build();
}

inline Matrix3d RandomRotation(std::mt19937& rng) {
  std::normal_distribution<double> N(0, 1);
  Eigen::Quaterniond qt(N(rng), N(rng), N(rng), N(rng));
  return qt.normalized().toRotationMatrix();
}

inline SpatialInertia RandomInertia(std::mt19937& rng) {
  std::uniform_real_distribution<double> U(0.1, 2.0), C(-0.3, 0.3);
  const Vector3d principal(U(rng), U(rng), U(rng));
  // triangle inequality: each principal moment <= sum of the other two
  Vector3d d(principal.y() + principal.z(), principal.x() + principal.z(), principal.x() + principal.y());
  const Matrix3d R = RandomRotation(rng);
  return SpatialInertia(U(rng), Vector3d(C(rng), C(rng), C(rng)), R * d.asDiagonal() * R.transpose() * 0.1);
}

// A random tree of n bodies: each body's parent drawn among the earlier ones (or the base),
// random joint origins, a mix of revolute (arbitrary axis) and prismatic joints.
inline Model RandomTree(int n, unsigned seed, bool chain = false) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(-0.5, 0.5);
  ModelBuilder b("random_tree", "base");
  for (int i = 0; i < n; ++i) {
    JointSpec j;
    j.name = "j" + std::to_string(i);
    j.parent = chain ? i - 1 : std::uniform_int_distribution<int>(-1, i - 1)(rng);
    j.origin = SE3(RandomRotation(rng), Vector3d(U(rng), U(rng), U(rng)));
    const Vector3d axis = Vector3d(U(rng), U(rng), U(rng)).normalized();
    const bool prismatic = (i % 4 == 3);
    j.type = prismatic ? JointType::kPrismatic : JointType::kRevolute;
    j.A = prismatic ? JointSpec::PrismaticAxis(axis) : JointSpec::RevoluteAxis(axis);
    b.AddBody(j, RandomInertia(rng), "b" + std::to_string(i));
  }
  b.AddFrame("tool", n - 1, SE3(RandomRotation(rng), Vector3d(U(rng), U(rng), U(rng))));
  b.SetTipFrame("tool");
  return b.Build();
}

inline VectorXd RandomVector(int n, std::mt19937& rng, double scale = 1.0) {
  std::uniform_real_distribution<double> U(-scale, scale);
  VectorXd v(n);
  for (int i = 0; i < n; ++i) v[i] = U(rng);
  return v;
}

}  // namespace chaindyn::test
