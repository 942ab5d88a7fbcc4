#include "core/inverse_kinematics.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "core/forward_kinematics.hpp"
#include "core/rigid_body_motions.hpp"
// GCC 12 reports a false -Wrestrict inside std::string's operator+ as inlined into
// test::RandomTree (GCC bug 105329).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wrestrict"
#include "mimic_models.hpp"  // includes test_robots.hpp
#pragma GCC diagnostic pop

namespace chaindyn {
namespace {

std::string ArgumentOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InvalidArgument& e) {
    return e.argument();
  }
  return "no throw";
}

// The error twist of T relative to T_target, in the body frame: log(T^-1 T_target).
Vector6d PoseError(const Matrix4d& T, const Matrix4d& Td) { return se3ToVec(MatrixLog6(TransInv(T) * Td)); }

// Book 6.2.2 / code library IKinBody and IKinSpace example (values of its C++ tests): the RRP-like chain of FKinBody's
// example, target T = FK(pi/2, 3, pi), guess (1.5, 2.5, 3), eomg = 0.01, ev = 0.001.
struct BookIKExample {
  Matrix4d M, T;
  Matrix6Xd Blist{6, 3}, Slist{6, 3};
  BookIKExample() {
    M << -1, 0, 0, 0, 0, 1, 0, 6, 0, 0, -1, 2, 0, 0, 0, 1;
    T << 0, 1, 0, -5, 1, 0, 0, 4, 0, 0, -1, 1.6858, 0, 0, 0, 1;
    Blist.col(0) << 0, 0, -1, 2, 0, 0;
    Blist.col(1) << 0, 0, 0, 0, 1, 0;
    Blist.col(2) << 0, 0, 1, 0, 0, 0.1;
    Slist.col(0) << 0, 0, 1, 4, 0, 0;
    Slist.col(1) << 0, 0, 0, 0, 1, 0;
    Slist.col(2) << 0, 0, -1, -6, 0, -0.1;
  }
};

TEST(IKinBody, BookExample) {
  const BookIKExample ex;
  VectorXd theta = Eigen::Vector3d(1.5, 2.5, 3);
  EXPECT_TRUE(IKinBody(ex.Blist, ex.M, ex.T, theta, 0.01, 0.001));
  EXPECT_LT((theta - Eigen::Vector3d(1.57073819, 2.999667, 3.14153913)).cwiseAbs().maxCoeff(), 1e-7);
  const Vector6d V = PoseError(FKinBody(ex.M, ex.Blist, theta), ex.T);
  EXPECT_LE(V.head<3>().norm(), 0.01);
  EXPECT_LE(V.tail<3>().norm(), 0.001);
}

TEST(IKinSpace, BookExample) {
  const BookIKExample ex;
  VectorXd theta = Eigen::Vector3d(1.5, 2.5, 3);
  EXPECT_TRUE(IKinSpace(ex.Slist, ex.M, ex.T, theta, 0.01, 0.001));
  EXPECT_LT((theta - Eigen::Vector3d(1.57073783, 2.99966384, 3.1415342)).cwiseAbs().maxCoeff(), 1e-7);
}

// Tight tolerances from the same guess reach the exact solution (pi/2, 3, pi) up to the 1e-4 the
// book's T is rounded to (1.6858 vs 2 - 0.1 pi = 1.68584073).
TEST(IKinBody, TightToleranceReachesExactSolution) {
  BookIKExample ex;
  ex.T(2, 3) = 2 - 0.1 * M_PI;
  VectorXd theta = Eigen::Vector3d(1.5, 2.5, 3);
  EXPECT_TRUE(IKinBody(ex.Blist, ex.M, ex.T, theta, 1e-12, 1e-12, 50));
  EXPECT_LT((theta - Eigen::Vector3d(M_PI / 2, 3, M_PI)).cwiseAbs().maxCoeff(), 1e-11);
  theta = Eigen::Vector3d(1.5, 2.5, 3);
  EXPECT_TRUE(IKinSpace(ex.Slist, ex.M, ex.T, theta, 1e-12, 1e-12, 50));
  EXPECT_LT((theta - Eigen::Vector3d(M_PI / 2, 3, M_PI)).cwiseAbs().maxCoeff(), 1e-11);
}

// The book functions and the Model function take the same Newton steps on the same chain.
TEST(InverseKinematics, AgreesWithBookFunctionsOnBookChain) {
  const Model model = test::BookChain();
  Data data(model);
  Matrix6Xd Slist(6, 3);
  Slist.col(0) << 1, 0, 1, 0, 1, 0;
  Slist.col(1) << 0, 1, 0, -0.089, 0, 0;
  Slist.col(2) << 0, 1, 0, -0.089, 0, 0.425;
  const Matrix4d M = FramePose(model, data, VectorXd::Zero(3), model.tip_frame);
  Matrix6Xd Blist(6, 3);
  for (int i = 0; i < 3; ++i) Blist.col(i) = Adjoint(TransInv(M)) * Slist.col(i);
  // Slist's first axis (1, 0, 1, ...) is not a unit screw, which the book allows; the target is
  // reachable because it comes from FK.
  const Eigen::Vector3d qstar(0.4, -0.7, 1.1), q0(0.5, -0.6, 1.0);
  const Matrix4d Td = FKinSpace(M, Slist, qstar);
  for (JacobianKind kind : {JacobianKind::kBody, JacobianKind::kSpace}) {
    VectorXd theta = q0;
    const bool ok = kind == JacobianKind::kBody ? IKinBody(Blist, M, Td, theta, 1e-10, 1e-10, 30)
                                                : IKinSpace(Slist, M, Td, theta, 1e-10, 1e-10, 30);
    IKOptions opt;
    opt.kind = kind;
    opt.eomg = opt.ev = 1e-10;
    opt.max_iterations = 30;
    const IKResult r = InverseKinematics(model, data, model.tip_frame, Td, q0, opt);
    EXPECT_TRUE(ok);
    EXPECT_TRUE(r.success);
    EXPECT_LT((r.q - theta).cwiseAbs().maxCoeff(), 1e-9);
  }
}

// Round trip: FK(q*) -> IK from a nearby guess recovers the pose, for both kinds, with and without
// damping, on random 6- and 7-joint chains (revolute about arbitrary axes and prismatic).
TEST(InverseKinematics, RoundTripRandomChains) {
  std::mt19937 rng(21);
  int total = 0, succeeded = 0;
  for (int n : {6, 7}) {
    for (unsigned seed = 1; seed <= 5; ++seed) {
      const Model model = test::RandomTree(n, seed, /*chain=*/true);
      Data data(model);
      for (int trial = 0; trial < 4; ++trial) {
        const VectorXd qstar = test::RandomVector(n, rng, 2.5);
        const VectorXd q0 = qstar + test::RandomVector(n, rng, 0.15);
        const Matrix4d Td = FramePose(model, data, qstar, model.tip_frame);
        for (JacobianKind kind : {JacobianKind::kBody, JacobianKind::kSpace}) {
          for (double damping : {0.0, 1e-3}) {
            IKOptions opt;
            opt.kind = kind;
            opt.damping = damping;
            opt.eomg = 1e-9;
            opt.ev = 1e-9;
            const IKResult r = InverseKinematics(model, data, model.tip_frame, Td, q0, opt);
            ++total;
            if (!r.success) continue;
            ++succeeded;
            EXPECT_LE(r.error_omega, 1e-9);
            EXPECT_LE(r.error_v, 1e-9);
            const Vector6d e = PoseError(FramePose(model, data, r.q, model.tip_frame), Td);
            EXPECT_LT(e.head<3>().norm(), 1e-9);
            // the reported error is in the iteration's frame; the body-frame linear error agrees
            // with it up to the lever arm of a 1e-9 rotation
            EXPECT_LT(e.tail<3>().norm(), 1e-8);
            EXPECT_LT(r.iterations, opt.max_iterations);
          }
        }
      }
    }
  }
  // Newton from within 0.15 rad converges except near a singularity; none is expected here.
  EXPECT_EQ(succeeded, total);
}

TEST(InverseKinematics, AlreadyAtTargetTakesNoStep) {
  const Model model = test::RandomTree(6, 3, true);
  Data data(model);
  std::mt19937 rng(4);
  const VectorXd q = test::RandomVector(6, rng, 2);
  const IKResult r = InverseKinematics(model, data, model.tip_frame, FramePose(model, data, q, model.tip_frame), q);
  EXPECT_TRUE(r.success);
  EXPECT_EQ(r.iterations, 0);
  EXPECT_EQ((r.q - q).norm(), 0.0);
}

// A planar 2R arm cannot reach a point beyond L1 + L2, nor leave its plane: success = false after
// exactly max_iterations updates, finite q, and the error stays at least the distance gap.
TEST(InverseKinematics, UnreachableTargetStopsAtIterationCap) {
  const double L1 = 0.7, L2 = 0.45;
  const Model model = test::PlanarArm({L1, L2}, {1.0, 1.0});
  Data data(model);
  Matrix4d Td = Matrix4d::Identity();
  Td.topRightCorner<3, 1>() << 2.0, 0.5, 0.0;
  for (JacobianKind kind : {JacobianKind::kBody, JacobianKind::kSpace}) {
    for (double damping : {0.0, 0.05}) {
      IKOptions opt;
      opt.kind = kind;
      opt.damping = damping;
      opt.max_iterations = 60;
      const IKResult r = InverseKinematics(model, data, model.tip_frame, Td, Eigen::Vector2d(0.3, 0.4), opt);
      EXPECT_FALSE(r.success);
      EXPECT_EQ(r.iterations, 60);
      EXPECT_TRUE(r.q.allFinite());
      EXPECT_GT(r.error_omega + r.error_v, 0.05);
    }
  }
  // out of the plane
  Td.topRightCorner<3, 1>() << 0.5, 0.5, 0.3;
  const IKResult r = InverseKinematics(model, data, model.tip_frame, Td, Eigen::Vector2d(0.3, 0.4));
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.iterations, 100);
  // max_iterations = 0 only evaluates the error
  IKOptions opt;
  opt.max_iterations = 0;
  const IKResult r0 = InverseKinematics(model, data, model.tip_frame, Td, Eigen::Vector2d(0.3, 0.4), opt);
  EXPECT_FALSE(r0.success);
  EXPECT_EQ(r0.iterations, 0);
  EXPECT_EQ((r0.q - Eigen::Vector2d(0.3, 0.4)).norm(), 0.0);
}

// With clamp_to_limits every iterate stays within the limits; a target that needs q outside
// them is not reached, the same target without clamping is.
TEST(InverseKinematics, ClampToJointLimits) {
  ModelBuilder b("limited");
  for (int i = 0; i < 2; ++i) {
    JointSpec j;
    j.name = std::string("j").append(std::to_string(i));
    j.parent = i - 1;
    j.origin = SE3(Matrix3d::Identity(), Vector3d(i == 0 ? 0.0 : 1.0, 0, 0));
    j.A = JointSpec::RevoluteAxis(Vector3d::UnitZ());
    j.limits.lower = -0.5;
    j.limits.upper = 0.5;
    b.AddBody(j, SpatialInertia(1.0, Vector3d(0.5, 0, 0), Matrix3d::Identity() * 0.01), std::string("l").append(std::to_string(i)));
  }
  b.AddFrame("tip", 1, SE3(Matrix3d::Identity(), Vector3d(1, 0, 0)));
  b.SetTipFrame("tip");
  const Model model = b.Build();
  Data data(model);
  const Eigen::Vector2d qstar(1.2, -0.3);  // joint 0 beyond its upper limit
  const Matrix4d Td = FramePose(model, data, qstar, model.tip_frame);
  IKOptions opt;
  opt.clamp_to_limits = true;
  const IKResult r = InverseKinematics(model, data, model.tip_frame, Td, Eigen::Vector2d(0.2, 0.1), opt);
  EXPECT_FALSE(r.success);
  EXPECT_LE(r.q.maxCoeff(), 0.5);
  EXPECT_GE(r.q.minCoeff(), -0.5);
  opt.clamp_to_limits = false;
  const IKResult free = InverseKinematics(model, data, model.tip_frame, Td, Eigen::Vector2d(0.9, -0.1), opt);
  EXPECT_TRUE(free.success);
  // a target inside the limits is reached with clamping on
  const Matrix4d Tin = FramePose(model, data, Eigen::Vector2d(0.45, -0.4), model.tip_frame);
  opt.clamp_to_limits = true;
  const IKResult in = InverseKinematics(model, data, model.tip_frame, Tin, Eigen::Vector2d(0.0, 0.0), opt);
  EXPECT_TRUE(in.success);
  EXPECT_LT((in.q - Eigen::Vector2d(0.45, -0.4)).norm(), 1e-9);
}

TEST(InverseKinematics, BadArguments) {
  const Model model = test::BookChain();
  Data data(model);
  const Matrix4d T = FramePose(model, data, VectorXd::Zero(3), model.tip_frame);
  const VectorXd q0 = VectorXd::Zero(3);
  const int tip = model.tip_frame;
  EXPECT_EQ(ArgumentOf([&] { InverseKinematics(model, data, tip, T, VectorXd::Zero(2)); }), "q0");
  EXPECT_EQ(ArgumentOf([&] { InverseKinematics(model, data, tip, T, Eigen::Vector3d(0, NAN, 0)); }), "q0");
  EXPECT_EQ(ArgumentOf([&] { InverseKinematics(model, data, 17, T, q0); }), "frame");
  Matrix4d bad = T;
  bad(0, 0) = NAN;
  EXPECT_EQ(ArgumentOf([&] { InverseKinematics(model, data, tip, bad, q0); }), "T_target");
  bad = T;
  bad(0, 1) += 0.1;  // not a rotation
  EXPECT_EQ(ArgumentOf([&] { InverseKinematics(model, data, tip, bad, q0); }), "T_target");
  bad = T;
  bad(3, 3) = 2;
  EXPECT_EQ(ArgumentOf([&] { InverseKinematics(model, data, tip, bad, q0); }), "T_target");
  IKOptions opt;
  opt.eomg = -1;
  EXPECT_EQ(ArgumentOf([&] { InverseKinematics(model, data, tip, T, q0, opt); }), "eomg");
  opt = {};
  opt.ev = NAN;
  EXPECT_EQ(ArgumentOf([&] { InverseKinematics(model, data, tip, T, q0, opt); }), "ev");
  opt = {};
  opt.max_iterations = -3;
  EXPECT_EQ(ArgumentOf([&] { InverseKinematics(model, data, tip, T, q0, opt); }), "max_iterations");
  opt = {};
  opt.damping = -0.1;
  EXPECT_EQ(ArgumentOf([&] { InverseKinematics(model, data, tip, T, q0, opt); }), "damping");

  const BookIKExample ex;
  VectorXd theta = Eigen::Vector2d(1, 2);
  EXPECT_EQ(ArgumentOf([&] { IKinBody(ex.Blist, ex.M, ex.T, theta, 0.01, 0.001); }), "thetalist");
  EXPECT_EQ(ArgumentOf([&] { IKinSpace(ex.Slist, ex.M, ex.T, theta, 0.01, 0.001); }), "thetalist");
  theta = Eigen::Vector3d(1, 2, 3);
  EXPECT_EQ(ArgumentOf([&] { IKinBody(ex.Blist, ex.M, bad, theta, 0.01, 0.001); }), "T");
  EXPECT_EQ(ArgumentOf([&] { IKinSpace(ex.Slist, ex.M, ex.T, theta, 0.01, 0.001, -1); }), "max_iterations");
}

// Mimic joints: IK over the independent coordinates of the mimic tree (mimic_models.hpp) reaches
// a pose the coupled robot can take (the FK of frame "tool" at q* = some coordinates), and the
// full tree at q_full = G q + o of the answer has that pose; with clamp_to_limits the answer
// keeps every full joint (mimics too) inside its own limits. The identity coupling is the plain
// solver bit for bit.
TEST(InverseKinematicsCoupled, ReachesAPoseOfTheCoupledRobotOverItsCoordinates) {
  Model model = test::RandomTree(7, 11);
  const JointCoupling coupling(model, test::TreeMimics());
  const MatrixXd G = test::TreeMimicG();
  const VectorXd o = test::TreeMimicOffset();
  CoupledData cd(model, coupling);
  Data full(model);
  const int tool = model.FindFrame("tool"), b4 = model.FindFrame("b4");  // b4 moves with j4 = f(coordinate 1)
  const Eigen::Vector3d q_star(0.4, -0.3, 0.6);
  FramesForwardKinematics(model, full, G * q_star + o);
  Matrix4d target;
  for (int frame : {tool, b4})
    for (JacobianKind kind : {JacobianKind::kBody, JacobianKind::kSpace}) {
      IKOptions opt;
      opt.kind = kind;
      opt.eomg = opt.ev = 1e-10;
      FramesForwardKinematics(model, full, G * q_star + o);
      target = full.oMf[frame].matrix();
      const IKResult r = InverseKinematics(model, coupling, cd, frame, target, Eigen::Vector3d(0.3, -0.2, 0.5), opt);
      ASSERT_TRUE(r.success) << r.error_omega << " " << r.error_v;
      ASSERT_EQ(r.q.size(), 3);
      FramesForwardKinematics(model, full, G * r.q + o);
      EXPECT_LT(PoseError(full.oMf[frame].matrix(), target).norm(), 1e-9);
      EXPECT_LT(r.iterations, 20);
    }
  // clamp_to_limits clamps to the range every driven joint allows: j2 = -0.7 j1 + 0.2 in
  // [-0.4, 0.4] keeps j1 in [-2/7, 6/7]; a target at j1 = 0.8 inside, from a guess past the range
  for (Joint& j : model.joints) j.limits = {-3.0, 3.0, 1.0, 1.0};
  model.joints[2].limits = {-0.4, 0.4, 1.0, 1.0};
  FramesForwardKinematics(model, full, G * Eigen::Vector3d(0.4, 0.8, 0.6) + o);
  IKOptions clamp;
  clamp.clamp_to_limits = true;
  clamp.eomg = clamp.ev = 1e-10;
  const IKResult c = InverseKinematics(model, coupling, cd, b4, full.oMf[b4].matrix(), Eigen::Vector3d(0.4, 1.5, 0.6), clamp);
  EXPECT_TRUE(c.success);
  EXPECT_LE(c.q[1], 6.0 / 7.0 + 1e-12);
  EXPECT_NEAR(c.q[1], 0.8, 1e-8);
  EXPECT_EQ(ArgumentOf([&] { InverseKinematics(model, coupling, cd, tool, target, VectorXd::Zero(7), clamp); }), "q0");
}

TEST(InverseKinematicsCoupled, IdentityCouplingIsThePlainSolver) {
  const Model model = test::RandomTree(6, 2, true);
  const JointCoupling identity(model.dof());
  CoupledData cd(model, identity);
  Data data(model);
  FramesForwardKinematics(model, data, VectorXd::Constant(6, 0.3));
  const Matrix4d target = data.oMf[model.tip_frame].matrix();
  const IKResult a = InverseKinematics(model, identity, cd, model.tip_frame, target, VectorXd::Constant(6, 0.2));
  const IKResult b = InverseKinematics(model, data, model.tip_frame, target, VectorXd::Constant(6, 0.2));
  EXPECT_TRUE(a.q == b.q);
  EXPECT_EQ(a.iterations, b.iterations);
}

}  // namespace
}  // namespace chaindyn
