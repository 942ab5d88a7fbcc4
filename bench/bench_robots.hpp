// chaindyn/bench/bench_robots.hpp — the two benchmark robots, built in code with ModelBuilder
// from published parameters (the fallback when robots/<name>/<name>.urdf cannot be loaded).
//
// UR5 (6 DOF): Universal Robots' standard DH table ("DH parameters for calculations of
//   kinematics and dynamics", universal-robots.com) with UR's published link masses and
//   centres of mass (in the DH link frames). UR does not publish inertia tensors: each link is
//   a solid cylinder of radius 0.06 m (0.0375 m for the wrist-3 flange), the approximation
//   ur_description uses, about its centre of mass.
// Panda (7 DOF, arm only, no hand): Franka's published kinematics (modified DH, the joint
//   origins of franka_description) and franka_description's inertial parameters (the
//   identification of Gaz et al., RA-L 2019): per link mass, COM and inertia about the COM
//   in the link frame. The tip frame is the flange (107 mm along z7).
//
// chainN (generated): an n-joint serial chain for the large-n rows (ChainModel below).
//
// Joint frames are put on the joint axes (A_i = (0, 0, 1, 0, 0, 0), as a URDF gives them), so
// the benchmark exercises the same code paths as a loaded URDF.
#pragma once

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "core/model.hpp"

namespace chaindyn::bench {

inline SE3 RotX(double a) {
  SE3 X;
  X.R = Eigen::AngleAxisd(a, Vector3d::UnitX()).toRotationMatrix();
  return X;
}
inline SE3 Trans(double x, double y, double z) { return SE3(Matrix3d::Identity(), Vector3d(x, y, z)); }

// Solid cylinder of mass m, radius r, length L, axis along `axis` (unit), about its COM.
inline Matrix3d CylinderInertia(double m, double r, double L, const Vector3d& axis) {
  const double Ia = 0.5 * m * r * r;                      // about the axis
  const double Ip = m * (3 * r * r + L * L) / 12.0;       // about a diameter
  return Ip * Matrix3d::Identity() + (Ia - Ip) * axis * axis.transpose();
}

// Symmetric inertia from (ixx, ixy, ixz, iyy, iyz, izz), URDF order.
inline Matrix3d InertiaFromUrdf(double ixx, double ixy, double ixz, double iyy, double iyz, double izz) {
  Matrix3d I;
  I << ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz;
  return I;
}

// UR5 from its standard DH table: T_{i-1,i} = RotZ(theta_i) TransZ(d_i) TransX(a_i) RotX(alpha_i).
// Body i's frame is DH frame i-1 turned by theta_i, so joint i is about its z axis and
//   M_{i-1,i} = D_{i-1},  D_i = TransZ(d_i) TransX(a_i) RotX(alpha_i)  (D_0 = identity);
// quantities given in DH frame i (COM, inertia) are mapped into body i by D_i.
inline Model Ur5Model() {
  const double pi = 3.14159265358979323846;
  const double d[6] = {0.089159, 0, 0, 0.10915, 0.09465, 0.0823};
  const double a[6] = {0, -0.425, -0.39225, 0, 0, 0};
  const double alpha[6] = {pi / 2, 0, 0, pi / 2, -pi / 2, 0};
  const double mass[6] = {3.7, 8.393, 2.33, 1.219, 1.219, 0.1879};
  const Vector3d com[6] = {{0, -0.02561, 0.00193}, {0.2125, 0, 0.11336}, {0.15, 0, 0.0265},
                           {0, -0.0018, 0.01634},  {0, 0.0018, 0.01634}, {0, 0, -0.001159}};
  // Cylinder per link (radius, length, axis in DH frame i): the upper arm and forearm lie
  // along x_i, the shoulder and wrists along the next joint's axis.
  const double radius[6] = {0.06, 0.06, 0.06, 0.06, 0.06, 0.0375};
  const double length[6] = {0.15, 0.425, 0.39225, 0.12, 0.12, 0.0345};
  const Vector3d axis[6] = {Vector3d::UnitY(), Vector3d::UnitX(), Vector3d::UnitX(),
                            Vector3d::UnitY(), Vector3d::UnitY(), Vector3d::UnitZ()};
  const char* names[6] = {"shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
                          "wrist_1_joint",      "wrist_2_joint",       "wrist_3_joint"};
  const char* links[6] = {"shoulder_link", "upper_arm_link", "forearm_link",
                          "wrist_1_link",  "wrist_2_link",   "wrist_3_link"};

  ModelBuilder b("ur5", "base_link");
  SE3 D_prev;  // D_{i-1}
  for (int i = 0; i < 6; ++i) {
    const SE3 Di = Trans(0, 0, d[i]) * Trans(a[i], 0, 0) * RotX(alpha[i]);
    JointSpec j;
    j.name = names[i];
    j.parent = i - 1;
    j.origin = D_prev;
    j.A = JointSpec::RevoluteAxis(Vector3d::UnitZ());
    const SpatialInertia in_dh(mass[i], com[i], CylinderInertia(mass[i], radius[i], length[i], axis[i]));
    b.AddBody(j, in_dh.Transformed(Di), links[i]);
    D_prev = Di;
  }
  b.AddFrame("tool0", 5, D_prev);
  b.SetTipFrame("tool0");
  return b.Build();
}

// Panda arm: M_{i-1,i} = RotX(alpha_{i-1}) TransX(a_{i-1}) TransZ(d_i) (Craig's modified DH, as
// Franka publishes it), joint i about z_i; link parameters in the link frames.
inline Model PandaModel() {
  const double pi = 3.14159265358979323846;
  // (a_{i-1}, d_i, alpha_{i-1}) per joint
  const double a[7] = {0, 0, 0, 0.0825, -0.0825, 0, 0.088};
  const double d[7] = {0.333, 0, 0.316, 0, 0.384, 0, 0};
  const double alpha[7] = {0, -pi / 2, pi / 2, pi / 2, -pi / 2, pi / 2, pi / 2};
  const double mass[7] = {4.970684, 0.646926, 3.228604, 3.587895, 1.225946, 1.666555, 0.735522};
  const Vector3d com[7] = {{3.875e-3, 2.081e-3, -4.762e-2},   {-3.141e-3, -2.872e-2, 3.495e-3},
                           {2.7518e-2, 3.9252e-2, -6.6502e-2}, {-5.317e-2, 1.04419e-1, 2.7454e-2},
                           {-1.1953e-2, 4.1065e-2, -3.8437e-2}, {6.0149e-2, -1.4117e-2, -1.0517e-2},
                           {1.0517e-2, -4.252e-3, 6.1597e-2}};
  const Matrix3d Ic[7] = {
      InertiaFromUrdf(0.70337, -0.000139, 0.006772, 0.70661, 0.019169, 0.009117),
      InertiaFromUrdf(0.007962, -0.003925, 0.010254, 0.02811, 0.000704, 0.025995),
      InertiaFromUrdf(0.037242, -0.004761, -0.011396, 0.036155, -0.012805, 0.01083),
      InertiaFromUrdf(0.025853, 0.007796, -0.001332, 0.019552, 0.008641, 0.028323),
      InertiaFromUrdf(0.035549, -0.002117, -0.004037, 0.029474, 0.000229, 0.008627),
      InertiaFromUrdf(0.001964, 0.000109, -0.001158, 0.004354, 0.000341, 0.005433),
      InertiaFromUrdf(0.012516, -0.000428, -0.001196, 0.010027, -0.000741, 0.004815)};

  ModelBuilder b("panda", "panda_link0");
  for (int i = 0; i < 7; ++i) {
    JointSpec j;
    j.name = "panda_joint" + std::to_string(i + 1);
    j.parent = i - 1;
    j.origin = RotX(alpha[i]) * Trans(a[i], 0, 0) * Trans(0, 0, d[i]);
    j.A = JointSpec::RevoluteAxis(Vector3d::UnitZ());
    b.AddBody(j, SpatialInertia(mass[i], com[i], Ic[i]), "panda_link" + std::to_string(i + 1));
  }
  b.AddFrame("panda_link8", 6, Trans(0, 0, 0.107));
  b.SetTipFrame("panda_link8");
  return b.Build();
}

// An n-joint serial chain (a snake arm): joint i about z_i, M_{i-1,i} = RotX(+-pi/2)
// TransZ(0.1 m) (the sign alternates, so consecutive axes are perpendicular and M(q) is full);
// link i a solid cylinder along z_i, 0.1 m long, radius 0.03 m, its mass tapering linearly from
// 2 kg at the base to 0.2 kg at the tip, its COM 5 cm out along z_i. The tip frame is 0.1 m
// along z_n.
inline Model ChainModel(int n) {
  const double pi = 3.14159265358979323846;
  ModelBuilder b("chain" + std::to_string(n), "base_link");
  for (int i = 0; i < n; ++i) {
    JointSpec j;
    j.name = "joint" + std::to_string(i + 1);
    j.parent = i - 1;
    j.origin = RotX(i % 2 == 0 ? pi / 2 : -pi / 2) * Trans(0, 0, i == 0 ? 0 : 0.1);
    j.A = JointSpec::RevoluteAxis(Vector3d::UnitZ());
    const double m = 2.0 - 1.8 * i / std::max(1, n - 1);
    b.AddBody(j, SpatialInertia(m, Vector3d(0, 0, 0.05), CylinderInertia(m, 0.03, 0.1, Vector3d::UnitZ())),
              "link" + std::to_string(i + 1));
  }
  b.AddFrame("tip", n - 1, Trans(0, 0, 0.1));
  b.SetTipFrame("tip");
  return b.Build();
}

}  // namespace chaindyn::bench
