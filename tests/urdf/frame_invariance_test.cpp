// The same robot written with its frames placed differently gives the same dynamics (tau and
// M to 1e-10): (A) plain joint origins and principal-axis inertias; (B) every moving link's
// frame moved along and rotated about its joint axis, an extra massless fixed link before
// every joint, each body's mass split between the link (rotated <inertial> frame) and an extra
// fixed link (full tensor with products of inertia), the tip frame hung on the extra link.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cstdio>

#include "core/mass_matrix.hpp"
#include "core/rigid_body_motions.hpp"
#include "tests/core/test_robots.hpp"
#include "tests/urdf/urdf_test_util.hpp"

namespace chaindyn::test {
namespace {

struct Body {
  int parent;          // -1: base
  std::string type;    // revolute | continuous | prismatic
  SE3 origin;          // joint origin in the parent link frame (A)
  Vector3d axis;       // unit, in the child frame (A)
  double m;
  Vector3d c;          // COM in the link frame (A)
  Matrix3d Ic;         // about the COM, link axes (A)
};

std::string Num(double x) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", x);
  return b;
}
std::string V3(const Vector3d& v) { return Num(v.x()) + " " + Num(v.y()) + " " + Num(v.z()); }
// URDF rpy of R = Rz(y) Ry(p) Rx(r).
Vector3d Rpy(const Matrix3d& R) {
  return Vector3d(std::atan2(R(2, 1), R(2, 2)), std::atan2(-R(2, 0), std::hypot(R(2, 1), R(2, 2))), std::atan2(R(1, 0), R(0, 0)));
}
std::string Origin(const SE3& X) { return "<origin xyz=\"" + V3(X.p) + "\" rpy=\"" + V3(Rpy(X.R)) + "\"/>"; }
std::string Tensor(const Matrix3d& I) {
  return "<inertia ixx=\"" + Num(I(0, 0)) + "\" ixy=\"" + Num(I(0, 1)) + "\" ixz=\"" + Num(I(0, 2)) + "\" iyy=\"" +
         Num(I(1, 1)) + "\" iyz=\"" + Num(I(1, 2)) + "\" izz=\"" + Num(I(2, 2)) + "\"/>";
}
// <inertial> with the tensor given in its principal frame: origin rpy = principal axes.
std::string PrincipalInertial(double m, const Vector3d& c, const Matrix3d& Ic) {
  Eigen::SelfAdjointEigenSolver<Matrix3d> es(Ic);
  Matrix3d V = es.eigenvectors();
  if (V.determinant() < 0) V.col(0) = -V.col(0);
  return "<inertial>" + Origin(SE3(V, c)) + "<mass value=\"" + Num(m) + "\"/>" +
         Tensor(Matrix3d(es.eigenvalues().asDiagonal())) + "</inertial>";
}
std::string PlainInertial(double m, const Vector3d& c, const Matrix3d& Ic) {
  return "<inertial><origin xyz=\"" + V3(c) + "\" rpy=\"0 0 0\"/><mass value=\"" + Num(m) + "\"/>" + Tensor(Ic) + "</inertial>";
}
std::string JointXml(const std::string& name, const std::string& type, const std::string& parent, const std::string& child,
                     const SE3& origin, const Vector3d& axis) {
  std::string s = "<joint name=\"" + name + "\" type=\"" + type + "\"><parent link=\"" + parent + "\"/><child link=\"" +
                  child + "\"/>" + Origin(origin);
  if (type != "fixed") s += "<axis xyz=\"" + V3(axis) + "\"/>";
  if (type == "revolute") s += "<limit lower=\"-3\" upper=\"3\" effort=\"100\" velocity=\"10\"/>";
  if (type == "prismatic") s += "<limit lower=\"-0.5\" upper=\"0.5\" effort=\"100\" velocity=\"10\"/>";
  return s + "</joint>\n";
}
std::string L(int k) { return "l" + std::to_string(k); }
std::string Parent(int p) { return p < 0 ? "base" : L(p); }

struct TwoWays {
  std::string a, b;
};

TwoWays MakeRobot(unsigned seed, int n) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(-0.4, 0.4), P(0.05, 0.2);
  std::vector<Body> bodies;
  for (int k = 0; k < n; ++k) {
    Body b;
    b.parent = k == 0 ? -1 : std::uniform_int_distribution<int>(-1, k - 1)(rng);
    b.type = k % 3 == 2 ? "prismatic" : (k % 3 == 1 ? "continuous" : "revolute");
    b.origin = SE3(RandomRotation(rng), Vector3d(U(rng), U(rng), U(rng)));
    b.axis = Vector3d(U(rng), U(rng), U(rng)).normalized();
    b.m = 0.5 + P(rng) * 10;
    b.c = Vector3d(U(rng), U(rng), U(rng));
    const double x = P(rng), y = P(rng), z = P(rng);
    const Matrix3d R = RandomRotation(rng);
    b.Ic = R * Vector3d(y + z, x + z, x + y).asDiagonal() * R.transpose();
    bodies.push_back(b);
  }
  const SE3 tip(RandomRotation(rng), Vector3d(U(rng), U(rng), U(rng)));

  // (A) the direct form
  std::string a = "<robot name=\"inv\"><link name=\"base\"/>\n";
  for (int k = 0; k < n; ++k) {
    const Body& b = bodies[k];
    a += "<link name=\"" + L(k) + "\">" + PlainInertial(b.m, b.c, b.Ic) + "</link>\n";
    a += JointXml("j" + std::to_string(k), b.type, Parent(b.parent), L(k), b.origin, b.axis);
  }
  a += "<link name=\"tip\"/>" + JointXml("jtip", "fixed", L(n - 1), "tip", tip, Vector3d::Zero()) + "</robot>\n";

  // (B) frames moved: new link frame = old * X_k, X_k = (R_k, t_k axis_k) keeps the joint axis
  // through the origin; axis' = R_k^T axis; origin' = X_parent^-1 origin X_k, split by a fixed
  // link "m<k>" at a random pose F_k: origin' = F_k * (F_k^-1 origin').
  std::vector<SE3> X(n);
  for (int k = 0; k < n; ++k) X[k] = SE3(RandomRotation(rng), bodies[k].axis * U(rng));
  std::string bx = "<robot name=\"inv\"><link name=\"base\"/>\n";
  for (int k = 0; k < n; ++k) {
    const Body& b = bodies[k];
    const SE3 Xp = b.parent < 0 ? SE3() : X[b.parent];
    const SE3 origin = Xp.inverse() * b.origin * X[k];
    const SE3 F(RandomRotation(rng), Vector3d(U(rng), U(rng), U(rng)));
    const std::string mid = "m" + std::to_string(k);
    bx += "<link name=\"" + mid + "\"/>\n" + JointXml("f" + std::to_string(k), "fixed", Parent(b.parent), mid, F, Vector3d::Zero());
    bx += JointXml("j" + std::to_string(k), b.type, mid, L(k), F.inverse() * origin, X[k].R.transpose() * b.axis);
    // the body in the new link frame, split into two halves at c' +- d:
    //   I1 = I2 = (Ic' - m (|d|^2 1 - d d^T)) / 2 so that the pair has Ic' about c'.
    const Vector3d c = X[k].inverse().transformPoint(b.c);
    const Matrix3d Ic = X[k].R.transpose() * b.Ic * X[k].R;
    const Vector3d d = 0.02 * Vector3d(U(rng), U(rng), U(rng));
    const Matrix3d Ih = 0.5 * (Ic - b.m * (d.squaredNorm() * Matrix3d::Identity() - d * d.transpose()));
    bx += "<link name=\"" + L(k) + "\">" + PrincipalInertial(0.5 * b.m, c + d, Ih) + "</link>\n";
    const SE3 E(RandomRotation(rng), Vector3d(U(rng), U(rng), U(rng)));  // T_{link,extra}
    const std::string extra = "e" + std::to_string(k);
    bx += "<link name=\"" + extra + "\">" +
          PlainInertial(0.5 * b.m, E.inverse().transformPoint(c - d), E.R.transpose() * Ih * E.R) + "</link>\n";
    bx += JointXml("x" + std::to_string(k), "fixed", L(k), extra, E, Vector3d::Zero());
    if (k == n - 1)
      bx += "<link name=\"tip\"/>" +
            JointXml("jtip", "fixed", extra, "tip", E.inverse() * X[k].inverse() * tip, Vector3d::Zero());
  }
  bx += "</robot>\n";
  return {a, bx};
}

TEST(FrameInvariance, SameTauAndMassMatrixWhateverTheFramePlacement) {
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const TwoWays w = MakeRobot(seed, 7);
    const urdf::Robot ra = urdf::LoadUrdfString(w.a, ""), rb = urdf::LoadUrdfString(w.b, "");
    ASSERT_EQ(ra.model.dof(), 7);
    ASSERT_EQ(rb.model.dof(), 7);
    for (int i = 0; i < 7; ++i) ASSERT_EQ(ra.model.joints[i].name, rb.model.joints[i].name);
    EXPECT_NEAR(ra.model.TotalMass(), rb.model.TotalMass(), 1e-12);
    std::mt19937 rng(seed);
    Data da(ra.model), db(rb.model);
    for (int trial = 0; trial < 5; ++trial) {
      const VectorXd q = RandomQ(ra.model, rng), qd = RandomVector(7, rng, 2), qdd = RandomVector(7, rng, 2);
      Loads la;
      la.gravity = Vector3d(0.5, -1, -9.81);
      la.f_tip = RandomVector(6, rng, 5);
      Loads lb = la;
      la.tip_frame = ra.model.FrameIndex("tip");
      lb.tip_frame = rb.model.FrameIndex("tip");
      const VectorXd ta = Tau(ra.model, q, qd, qdd, la), tb = Tau(rb.model, q, qd, qdd, lb);
      EXPECT_LT(RelErr(tb, ta), 1e-10) << "seed " << seed << "\n" << ta.transpose() << "\n" << tb.transpose();
      const MatrixXd Ma = MassMatrix(ra.model, da, q), Mb = MassMatrix(rb.model, db, q);
      EXPECT_LT(RelErr(Mb, Ma), 1e-10) << "seed " << seed;
      // and the fast M agrees with the column-by-column oracle
      EXPECT_LT(RelErr(Ma, MassMatrixById(ra.model, q)), 1e-12);
    }
  }
}

}  // namespace
}  // namespace chaindyn::test
