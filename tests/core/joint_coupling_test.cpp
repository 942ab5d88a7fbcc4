// JointCoupling: G and o of (C.1) against the hand-resolved chains; the error cases.
#include "core/joint_coupling.hpp"

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace chaindyn
