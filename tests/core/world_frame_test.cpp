#include "core/world_frame.hpp"

#include <gtest/gtest.h>

#include "dyn_robots.hpp"  // includes test_robots.hpp

namespace chaindyn {
namespace {

double MaxRelDiff(const MatrixXd& a, const MatrixXd& b) {
  return (a - b).cwiseAbs().maxCoeff() / std::max(1.0, b.cwiseAbs().maxCoeff());
}

// JointPlacement == M exp([A] q) (JointMotion, the general form) for every joint kind,
// ScrewInBase == [Ad_T] A.
TEST(WorldFrame, JointPlacementAndScrewMatchTheGeneralForms) {
  const Model model = test::AxisTree(12, 3);
  std::mt19937 rng(2);
  int kinds[6] = {0, 0, 0, 0, 0, 0};
  for (int i = 0; i < model.dof(); ++i) {
    const Joint& j = model.joints[i];
    ++kinds[static_cast<int>(j.kind)];
    for (double q : {-2.7, -0.3, 0.0, 0.8, 3.1}) {
      const SE3 expected = model.M[i] * JointMotion(j, q);
      const SE3 X = JointPlacement(model.M[i], j, q);
      EXPECT_LT(MaxRelDiff(X.matrix(), expected.matrix()), 1e-15) << i;
    }
    const SE3 T(test::RandomRotation(rng), Vector3d(test::RandomVector(3, rng, 1.0)));
    EXPECT_LT(MaxRelDiff(detail::ScrewInBase(T, j), T.Ad(j.A)), 1e-15) << i;
  }
  for (int k = 0; k < 6; ++k) EXPECT_GT(kinds[k], 0) << "joint kind " << k << " not exercised";
}

// BasePlacement == T_{0,lambda} M exp([A] q) (the general product) for every joint kind.
TEST(WorldFrame, BasePlacementMatchesTheGeneralProduct) {
  const Model model = test::AxisTree(12, 5);
  std::mt19937 rng(7);
  for (int i = 0; i < model.dof(); ++i) {
    const Joint& j = model.joints[i];
    const SE3 oMp(test::RandomRotation(rng), Vector3d(test::RandomVector(3, rng, 1.0)));
    for (double q : {-2.7, -0.3, 0.0, 0.8, 3.1}) {
      const SE3 expected = oMp * (model.M[i] * JointMotion(j, q));
      SE3 X;
      detail::BasePlacement(oMp, model.M[i], j, q, X);
      EXPECT_LT(MaxRelDiff(X.matrix(), expected.matrix()), 1e-15) << i;
    }
  }
}

// Transforming a rigid-body inertia must agree with the 6x6 congruence
// G_a = [Ad_{T_ba}]^T G_b [Ad_{T_ba}]  (book 8.42).
TEST(WorldFrame, TransformInertiaMatchesCongruence) {
  std::mt19937 rng(4);
  for (int trial = 0; trial < 10; ++trial) {
    const BodyInertia Y(test::RandomInertia(rng));
    const SE3 X(test::RandomRotation(rng), Vector3d(test::RandomVector(3, rng, 1.0)));
    const Matrix6d AdInv = X.inverse().AdMatrix();
    const Matrix6d expected = AdInv.transpose() * Y.matrix() * AdInv;
    const BodyInertia Ya = detail::TransformInertia(X, Y);
    EXPECT_LT(MaxRelDiff(Ya.matrix(), expected), 1e-13);
    EXPECT_EQ((Ya.Io - Ya.Io.transpose()).cwiseAbs().maxCoeff(), 0.0);
  }
}

}  // namespace
}  // namespace chaindyn
