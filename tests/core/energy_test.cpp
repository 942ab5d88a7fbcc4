#include "core/energy.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "core/bias_forces.hpp"
#include "core/mass_matrix.hpp"
#include "dyn_robots.hpp"  // includes test_robots.hpp

namespace chaindyn {
namespace {

// K (from the body twists) == 1/2 qd^T M(q) qd (from the CRBA).
TEST(Energy, KineticEnergyIsHalfQdMQd) {
  std::mt19937 rng(31);
  for (unsigned seed = 1; seed <= 10; ++seed) {
    const Model model = seed % 2 ? test::AxisTree(2 + static_cast<int>(seed), seed) : test::RandomTree(7, seed);
    Data data(model);
    const int n = model.dof();
    const VectorXd q = test::RandomVector(n, rng, 3), qd = test::RandomVector(n, rng, 2);
    const double expected = 0.5 * qd.dot(MassMatrix(model, data, q) * qd);
    const double K = KineticEnergy(model, data, q, qd);
    EXPECT_NEAR(K, expected, 1e-12 * std::max(1.0, expected));
    EXPECT_GT(K, 0.0);
  }
}

// 2R arm, point masses (book 8.1.1): K = 1/2 m1 L1^2 qd1^2 + 1/2 m2 |v2|^2,
// P = m1 g L1 s1 + m2 g (L1 s1 + L2 s12) with gravity -y.
TEST(Energy, PlanarTwoLinkClosedForm) {
  const double L1 = 0.6, L2 = 0.4, m1 = 1.1, m2 = 0.5, g = 9.81;
  const Model model = test::PlanarArm({L1, L2}, {m1, m2});
  Data data(model);
  const Eigen::Vector2d q(0.7, -1.3), qd(1.2, -0.4);
  const double s1 = std::sin(q[0]), c1 = std::cos(q[0]), s12 = std::sin(q[0] + q[1]), c12 = std::cos(q[0] + q[1]);
  const double vx = -L1 * s1 * qd[0] - L2 * s12 * (qd[0] + qd[1]);
  const double vy = L1 * c1 * qd[0] + L2 * c12 * (qd[0] + qd[1]);
  const double K = 0.5 * m1 * L1 * L1 * qd[0] * qd[0] + 0.5 * m2 * (vx * vx + vy * vy);
  const double P = m1 * g * L1 * s1 + m2 * g * (L1 * s1 + L2 * s12);
  EXPECT_NEAR(KineticEnergy(model, data, q, qd), K, 1e-13);
  EXPECT_NEAR(PotentialEnergy(model, data, q, model.gravity), P, 1e-13);
}

// The gradient of P is the gravity torque: dP/dq = g(q) (central differences).
TEST(Energy, PotentialGradientIsGravityForces) {
  std::mt19937 rng(6);
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const Model model = test::AxisTree(5 + static_cast<int>(seed), seed + 10);
    Data data(model);
    const int n = model.dof();
    const Vector3d grav(0.4, -2.0, -9.81);
    const VectorXd q = test::RandomVector(n, rng, 3);
    const VectorXd g = GravityForces(model, data, q, grav);
    const double h = 1e-6;
    for (int i = 0; i < n; ++i) {
      VectorXd qp = q, qm = q;
      qp[i] += h;
      qm[i] -= h;
      const double dP = (PotentialEnergy(model, data, qp, grav) - PotentialEnergy(model, data, qm, grav)) / (2 * h);
      EXPECT_NEAR(dP, g[i], 1e-7 * std::max(1.0, g.cwiseAbs().maxCoeff())) << "seed " << seed << " joint " << i;
    }
  }
}

TEST(Energy, RejectsBadArguments) {
  const Model model = test::BookChain();
  Data data(model);
  try {
    KineticEnergy(model, data, Eigen::Vector3d::Zero(), Eigen::Vector2d::Zero());
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.argument(), "qd");
  }
  try {
    PotentialEnergy(model, data, Eigen::Vector2d::Zero(), model.gravity);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.argument(), "q");
  }
  try {
    PotentialEnergy(model, data, Eigen::Vector3d::Zero(), Vector3d(NAN, 0, 0));
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.argument(), "gravity");
  }
}

}  // namespace
}  // namespace chaindyn
