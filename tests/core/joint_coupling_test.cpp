// JointCoupling: G and o of (C.1) against the hand-resolved chains; the error cases.
#include "core/joint_coupling.hpp"

#include <gtest/gtest.h>

#include <limits>

#include "mimic_models.hpp"

namespace chaindyn {
namespace {

TEST(JointCoupling, IdentityWithoutMimics) {
  const Model model = test::RandomTree(5, 3);
  const JointCoupling c(model, {});
  EXPECT_TRUE(c.identity());
  EXPECT_EQ(c.dof(), 5);
  EXPECT_EQ(c.full_dof(), 5);
  EXPECT_TRUE(c.Matrix().isIdentity(0));
  EXPECT_TRUE(c.Offset().isZero(0));
  const JointCoupling empty;
  EXPECT_EQ(empty.dof(), 0);
  EXPECT_TRUE(empty.identity());
}

TEST(JointCoupling, ChainsResolveToIndependentJoints) {
  const Model model = test::RandomTree(7, 11);
  const JointCoupling c(model, test::TreeMimics());
  EXPECT_FALSE(c.identity());
  EXPECT_EQ(c.dof(), 3);
  EXPECT_EQ(c.full_dof(), 7);
  EXPECT_EQ(c.independent_joints(), (std::vector<int>{0, 1, 5}));
  EXPECT_TRUE(c.Matrix().isApprox(test::TreeMimicG(), 1e-15));
  EXPECT_TRUE(c.Offset().isApprox(test::TreeMimicOffset(), 1e-15));
  EXPECT_TRUE(c.is_mimic(4));
  EXPECT_FALSE(c.is_mimic(5));
  EXPECT_EQ(c.independent_of(4), 1);
}

TEST(JointCoupling, MapsAgreeWithTheDenseG) {
  const Model model = test::RandomTree(7, 11);
  const JointCoupling c(model, test::TreeMimics());
  const MatrixXd G = test::TreeMimicG();
  const VectorXd o = test::TreeMimicOffset();
  std::mt19937 rng(5);
  const VectorXd q = test::RandomVector(3, rng, 2), tf = test::RandomVector(7, rng, 3);
  VectorXd q_full(7), v_full(7), tau(3), back(3);
  c.ToFull(q, q_full);
  EXPECT_TRUE(q_full.isApprox(G * q + o, 1e-14));
  c.VelocityToFull(q, v_full);
  EXPECT_TRUE(v_full.isApprox(G * q, 1e-14));
  c.ProjectForces(tf, tau);
  EXPECT_TRUE(tau.isApprox(G.transpose() * tf, 1e-14));
  c.ToIndependent(q_full, back);
  EXPECT_TRUE(back.isApprox(q, 1e-15));
  MatrixXd A = MatrixXd::Random(7, 7), M(3, 3);
  A = (A + A.transpose()).eval();
  c.ProjectMatrix(A, M);
  EXPECT_TRUE(M.isApprox(G.transpose() * A * G, 1e-13));
  Matrix6Xd Jf = Matrix6Xd::Random(6, 7), J(6, 3);
  c.ProjectColumns(Jf, J);
  EXPECT_TRUE(J.isApprox(Jf * G, 1e-13));
}

// The InvalidArgument names the joint at fault.
std::string Fault(const Model& model, const std::vector<MimicSpec>& mimics) {
  try {
    JointCoupling c(model, mimics);
  } catch (const InvalidArgument& e) {
    return e.argument() + " | " + e.what();
  }
  return "";
}

TEST(JointCoupling, RejectsCyclesSelfMimicsAndDuplicates) {
  const Model model = test::RandomTree(5, 2);
  const std::string cycle = Fault(model, {{1, 2, 1.0, 0.0}, {2, 1, 1.0, 0.0}});
  EXPECT_NE(cycle.find("cycle"), std::string::npos) << cycle;
  EXPECT_EQ(cycle.rfind("j1 |", 0), 0u) << cycle;
  const std::string long_cycle = Fault(model, {{0, 3, 1.0, 0.0}, {3, 4, 1.0, 0.0}, {4, 0, 2.0, 0.0}});
  EXPECT_NE(long_cycle.find("cycle"), std::string::npos) << long_cycle;
  // j0 leads into the cycle j1 <-> j2 without being on it: a joint of the cycle is named
  const std::string lead_in = Fault(model, {{0, 1, 1.0, 0.0}, {1, 2, 1.0, 0.0}, {2, 1, 1.0, 0.0}});
  EXPECT_TRUE(lead_in.rfind("j1 |", 0) == 0 || lead_in.rfind("j2 |", 0) == 0) << lead_in;
  EXPECT_NE(Fault(model, {{2, 2, 1.0, 0.0}}).find("mimics itself"), std::string::npos);
  EXPECT_NE(Fault(model, {{2, 1, 1.0, 0.0}, {2, 0, 1.0, 0.0}}).find("two <mimic>"), std::string::npos);
  EXPECT_NE(Fault(model, {{2, 9, 1.0, 0.0}}).find("not a moving joint"), std::string::npos);
  EXPECT_NE(Fault(model, {{2, 1, NAN, 0.0}}).find("finite"), std::string::npos);
}

// The coordinates of TreeMimics (j0, j1, j5 drive {j0, j3}, {j1, j2, j4}, {j5, j6}) as joints:
// each full joint's limits mapped through q_k = m_k q_a + o_k by hand and intersected, the
// velocity limit v_k / |m_k|, damping sum m_k^2 d_k, friction sum |m_k| f_k.
TEST(CoordinateJoints, LimitsDampingAndFrictionThroughTheCoupling) {
  Model model = test::RandomTree(7, 11);
  auto set = [&](int k, double lo, double hi, double vel, double effort, double d, double f) {
    model.joints[k].limits = {lo, hi, vel, effort};
    model.joints[k].damping = d;
    model.joints[k].friction = f;
  };
  set(0, -2.0, 2.0, 3.0, 50, 0.1, 0.2);
  set(3, -0.05, 0.2, 0.5, 10, 4.0, 1.0);    // j3 = 0.05 j0 + 0.01: j0 in [-1.2, 3.8]; |qd_0| <= 10
  set(1, -1.0, 1.0, 2.0, 40, 0.0, 0.0);
  set(2, -0.5, 0.5, 1.0, 20, 1.0, 0.5);     // j2 = -0.7 j1 + 0.2: j1 in [-3/7, 1]; |qd_1| <= 1/0.7
  set(4, 0.0, 0.0, 0.0, 0, 2.0, 0.0);       // j4 = -1.05 j1 + 0.2: lower = upper = 0 limits nothing
  set(5, -std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(), 0.0, 0, 0.0, 0.0);
  set(6, -1.0, 3.0, 4.0, 5, 0.25, 0.1);     // j6 = 2 j5: j5 in [-0.5, 1.5]; |qd_5| <= 2
  const JointCoupling c(model, test::TreeMimics());
  const std::vector<Joint> j = CoordinateJoints(model, c);
  ASSERT_EQ(j.size(), 3u);
  EXPECT_EQ(j[0].name, "j0");
  EXPECT_EQ(j[1].name, "j1");
  EXPECT_EQ(j[2].name, "j5");
  const double tol = 1e-14;
  EXPECT_NEAR(j[0].limits.lower, -1.2, tol);
  EXPECT_NEAR(j[0].limits.upper, 2.0, tol);
  EXPECT_NEAR(j[0].limits.velocity, 3.0, tol);
  EXPECT_EQ(j[0].limits.effort, 50);  // the independent joint's own
  EXPECT_NEAR(j[0].damping, 0.1 + 0.05 * 0.05 * 4.0, tol);
  EXPECT_NEAR(j[0].friction, 0.2 + 0.05 * 1.0, tol);
  EXPECT_NEAR(j[1].limits.lower, -3.0 / 7.0, tol);
  EXPECT_NEAR(j[1].limits.upper, 1.0, tol);
  EXPECT_NEAR(j[1].limits.velocity, 1.0 / 0.7, tol);
  EXPECT_NEAR(j[1].damping, 0.49 * 1.0 + 1.05 * 1.05 * 2.0, tol);
  EXPECT_NEAR(j[1].friction, 0.7 * 0.5, tol);
  EXPECT_NEAR(j[2].limits.lower, -0.5, tol);
  EXPECT_NEAR(j[2].limits.upper, 1.5, tol);
  EXPECT_NEAR(j[2].limits.velocity, 2.0, tol);
  EXPECT_NEAR(j[2].damping, 4 * 0.25, tol);
  EXPECT_NEAR(j[2].friction, 2 * 0.1, tol);
  // Inside the coordinate's range every full joint is inside its own; just outside, one is not.
  for (int a = 0; a < 3; ++a)
    for (double edge : {j[a].limits.lower, j[a].limits.upper})
      for (double step : {-1e-9, 1e-9}) {
        VectorXd q = VectorXd::Zero(3), q_full(7);
        q[a] = edge + step;
        c.ToFull(q, q_full);
        bool inside = true;
        for (int k = 0; k < 7; ++k) {
          const JointLimits& l = model.joints[k].limits;
          if (l.lower < l.upper) inside = inside && q_full[k] >= l.lower && q_full[k] <= l.upper;
        }
        const bool within = q[a] >= j[a].limits.lower && q[a] <= j[a].limits.upper;
        EXPECT_EQ(inside, within) << "coordinate " << a << " at " << q[a];
      }
  // the identity coupling: the model's joints as they are
  const std::vector<Joint> same = CoordinateJoints(model, JointCoupling(model.dof()));
  ASSERT_EQ(same.size(), 7u);
  EXPECT_EQ(same[4].limits.upper, 0.0);
  EXPECT_EQ(same[3].damping, 4.0);
}

TEST(CoordinateJoints, DisjointRangesNameTheIndependentJoint) {
  Model model = test::RandomTree(7, 11);
  model.joints[1].limits = {-1.0, 1.0, 1.0, 1.0};
  model.joints[2].limits = {0.95, 1.0, 1.0, 1.0};  // j2 = -0.7 j1 + 0.2 >= 0.95 needs j1 < -1
  const JointCoupling c(model, test::TreeMimics());
  try {
    CoordinateJoints(model, c);
    FAIL() << "no throw";
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.argument(), "j1");
    EXPECT_NE(std::string(e.what()).find("no range"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace chaindyn
