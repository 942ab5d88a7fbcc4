// The contact step (core/contact.cpp: SolveContactStep) on the book's 3-link chain with contacts
// given by a fake detector: the Jacobian rows against finite differences of the contact point's
// motion, the complementarity and cone conditions of the solution, and that the impulses never
// add kinetic energy, whatever the restitution and bias.
#include "core/contact.hpp"

#include <gtest/gtest.h>

#include <random>

#include "core/forward_kinematics.hpp"
#include "core/mass_matrix.hpp"
#include "tests/core/test_robots.hpp"

namespace chaindyn::test {
namespace {

// Contacts at points fixed on bodies (given in the body frame), with fixed normals and depths.
class FixedContacts : public CollisionDetector {
 public:
  struct Spec {
    int body, other_body;
    Vector3d local;  // on `body`, in {body}
    Vector3d normal;
    double depth;
  };
  std::vector<Spec> specs;
  void Detect(const Model&, const Data& data, double, std::vector<ContactPoint>& out) override {
    for (const Spec& s : specs) {
      ContactPoint c;
      c.body = s.body;
      c.other_body = s.other_body;
      c.point = data.oMi[s.body].transformPoint(s.local);
      c.normal = s.normal.normalized();
      c.depth = s.depth;
      out.push_back(c);
    }
  }
};

TEST(ContactStep, JacobianRowsAreThePointVelocityByFiniteDifferences) {
  const Model model = BookChain();
  Data data(model);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-1, 1);
  FixedContacts fake;
  fake.specs = {{2, -1, Vector3d(0.1, -0.05, 0.2), Vector3d(0.3, -0.2, 1), 0.0},
                {1, 0, Vector3d(-0.1, 0.2, 0.05), Vector3d(1, 0.5, -0.2), 0.0}};
  ContactSettings s;
  s.detector = &fake;
  const VectorXd q = VectorXd::NullaryExpr(3, [&](Eigen::Index) { return U(rng); });
  const VectorXd qd = VectorXd::NullaryExpr(3, [&](Eigen::Index) { return U(rng); });
  ForwardKinematics(model, data, q);
  const MatrixXd M = MassMatrix(model, data, q);
  ForwardKinematics(model, data, q);
  ContactStep step;
  ASSERT_TRUE(SolveContactStep(model, data, M, qd, qd, 1e-3, Vector3d(0, 0, -9.81), s, step));
  // the relative velocity of the two body-fixed points along the normal, by central differences
  auto world = [&](const VectorXd& qq, int body, const Vector3d& p_s0) {
    // the point fixed on `body` that is at p_s0 at q
    Data d(model);
    ForwardKinematics(model, d, q);
    const Vector3d local = d.oMi[body].inverse().transformPoint(p_s0);
    ForwardKinematics(model, d, qq);
    return d.oMi[body].transformPoint(local);
  };
  const double h = 1e-6;
  for (int c = 0; c < 2; ++c) {
    const ContactPoint& cp = step.points[c];
    Vector3d v = (world(q + h * qd, cp.body, cp.point) - world(q - h * qd, cp.body, cp.point)) / (2 * h);
    if (cp.other_body >= 0)
      v -= (world(q + h * qd, cp.other_body, cp.point) - world(q - h * qd, cp.other_body, cp.point)) / (2 * h);
    EXPECT_NEAR(step.J.row(3 * c).dot(qd), cp.normal.dot(v), 1e-8);
    // the three rows are an orthonormal frame: |J_c qd| = |v|
    EXPECT_NEAR((step.J.middleRows(3 * c, 3) * qd).norm(), v.norm(), 1e-8);
  }
}

TEST(ContactStep, SolutionIsInTheConesAndComplementary) {
  const Model model = BookChain();
  Data data(model);
  FixedContacts fake;
  fake.specs = {{2, -1, Vector3d(0.1, 0, 0.15), Vector3d(0, 0, 1), 0.0}};
  ContactSettings s;
  s.detector = &fake;
  s.friction = 0.3;
  s.tolerance = 1e-12;
  s.max_iterations = 10000;
  const VectorXd q = (VectorXd(3) << 0.3, -0.4, 0.8).finished();
  const VectorXd v_free = (VectorXd(3) << 0.5, 1.5, -2.0).finished();
  ForwardKinematics(model, data, q);
  const MatrixXd M = MassMatrix(model, data, q);
  ContactStep step;
  ASSERT_TRUE(SolveContactStep(model, data, M, v_free, v_free, 1e-3, Vector3d(0, 0, -9.81), s, step));
  ASSERT_TRUE(step.converged);
  const double un_free = step.u_free[0];
  const Vector3d u = step.J * step.v;
  const double ln = step.lambda[0];
  const Eigen::Vector2d lt = step.lambda.segment<2>(1);
  EXPECT_GE(ln, 0);
  EXPECT_LE(lt.norm(), s.friction * ln * (1 + 1e-9));
  if (un_free < 0) {
    EXPECT_GT(ln, 0);
    EXPECT_NEAR(u[0], 0, 1e-9);  // an inelastic contact: no normal velocity left
    // sliding (the cone's edge) with friction opposing the slip, or sticking
    if (lt.norm() < s.friction * ln * (1 - 1e-6)) EXPECT_LT(u.tail<2>().norm(), 1e-8);
    else EXPECT_LT(lt.normalized().dot(u.tail<2>().normalized()), -1 + 1e-6);
  } else {
    EXPECT_EQ(ln, 0);
  }
}

TEST(ContactStep, ImpulsesNeverAddKineticEnergy) {
  const Model model = BookChain();
  Data data(model);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(-1, 1);
  for (int trial = 0; trial < 200; ++trial) {
    FixedContacts fake;
    const int m = 1 + trial % 5;
    for (int c = 0; c < m; ++c)
      fake.specs.push_back({1 + trial % 2, trial % 3 == 0 ? 0 : -1, Vector3d(U(rng), U(rng), U(rng)) * 0.2,
                            Vector3d(U(rng), U(rng), U(rng)), 0.02 * U(rng)});
    ContactSettings s;
    s.detector = &fake;
    s.friction = 1 + U(rng);
    s.restitution = trial % 4 == 0 ? 1.0 : 0.5 * (1 + U(rng));
    s.baumgarte = 0.5;
    const VectorXd q = VectorXd::NullaryExpr(3, [&](Eigen::Index) { return 3 * U(rng); });
    const VectorXd qd = VectorXd::NullaryExpr(3, [&](Eigen::Index) { return 3 * U(rng); });
    ForwardKinematics(model, data, q);
    const MatrixXd M = MassMatrix(model, data, q);
    ContactStep step;
    ASSERT_TRUE(SolveContactStep(model, data, M, qd, qd, 1e-3, Vector3d(0, 0, -9.81), s, step));
    const double K_free = 0.5 * qd.dot(M * qd), K_after = 0.5 * step.v.dot(M * step.v);
    EXPECT_LE(K_after, K_free * (1 + 1e-10) + 1e-14) << "trial " << trial;
    for (int c = 0; c < m; ++c) EXPECT_GE(step.lambda[3 * c], 0);
  }
}

}  // namespace
}  // namespace chaindyn::test
