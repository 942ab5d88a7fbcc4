// Simulation of floating robots: the integrators on the group against conservation laws.
#include <gtest/gtest.h>

#include "core/centroidal.hpp"
#include "core/energy.hpp"
#include "core/control.hpp"
#include "core/simulate.hpp"
#include "floating_models.hpp"

namespace chaindyn {
namespace {

// Zero gravity, no torque: a tumbling free robot keeps its momentum h_G and its kinetic energy
// (RK4 on the group, dt = 1e-3, 2 s: 1e-8 relative).
TEST(FloatingSimulate, TumblingRobotConservesMomentumAndEnergy) {
  std::mt19937 rng(1);
  const Model model = test::FloatingTree(6, 4);
  Data data(model);
  const VectorXd q0 = test::RandomConfiguration(model, rng), qd0 = test::RandomVector(model.nv(), rng);
  SimulationOptions opt;
  opt.dt = 1e-3;
  opt.steps = 2000;
  opt.integrator = Integrator::kRK4;
  opt.loads.gravity.setZero();
  opt.record_every = 100;
  opt.joint_friction = false;
  const SimulationResult r = Simulate(model, data, q0, qd0, opt, nullptr);
  ASSERT_TRUE(r.ok) << r.message;
  ASSERT_EQ(r.momentum.rows(), 21);
  ASSERT_EQ(r.q.cols(), model.nq());
  const Vector6d h0 = r.momentum.row(0).transpose();
  const double E0 = r.energy.front();
  for (int k = 0; k < r.momentum.rows(); ++k) {
    EXPECT_LT((r.momentum.row(k).transpose() - h0).norm(), 1e-8 * h0.norm()) << k;
    EXPECT_NEAR(r.energy[k], E0, 1e-8 * std::abs(E0)) << k;
    EXPECT_NEAR(r.q.row(k).segment<4>(3).norm(), 1, 1e-12);
  }
  // the robot moved: the joints and the root's orientation changed
  EXPECT_GT((r.q.row(20) - r.q.row(0)).norm(), 0.1);
}

// With gravity, the CoM falls as p_G0 + v_G0 t + 1/2 g t^2 whatever the joints do (joint
// torques are internal); RK4 on the group, dt = 1e-3, 0.5 s: 1e-9.
TEST(FloatingSimulate, CentreOfMassFallsFreely) {
  std::mt19937 rng(2);
  const Model model = test::FloatingTree(6, 4);
  Data data(model);
  const VectorXd q0 = test::RandomConfiguration(model, rng), qd0 = test::RandomVector(model.nv(), rng, 0.5);
  const Vector3d g(0.5, -0.3, -9.81);
  const CentroidalState c0 = Centroidal(model, data, q0, qd0);
  const Vector3d p0 = c0.com, v0 = c0.com_velocity;
  SimulationOptions opt;
  opt.dt = 1e-3;
  opt.steps = 500;
  opt.integrator = Integrator::kRK4;
  opt.loads.gravity = g;
  opt.record_every = 50;
  // joint torques of n entries: internal forces, the root wrench is zero
  const auto torque = [](double t, const VectorXd&, const VectorXd&, VectorXd& tau) {
    tau = VectorXd::Constant(6, 0.5 * std::sin(3 * t));
  };
  const SimulationResult r = Simulate(model, data, q0, qd0, opt, torque);
  ASSERT_TRUE(r.ok) << r.message;
  for (int k = 0; k < r.q.rows(); ++k) {
    const double t = r.t[k];
    const VectorXd q = r.q.row(k).transpose(), qd = r.qd.row(k).transpose();
    const CentroidalState& c = Centroidal(model, data, q, qd);
    EXPECT_LT((c.com - (p0 + v0 * t + 0.5 * g * t * t)).norm(), 1e-9) << t;
    EXPECT_LT((c.com_velocity - (v0 + g * t)).norm(), 1e-9) << t;
    EXPECT_NEAR(r.tau(k, 0), 0, 0);
  }
}

// The Euler step on the group is the book's: T_{k+1} = T_k exp([V dt + 1/2 Vdot dt^2]).
TEST(FloatingSimulate, EulerAndSemiImplicitStepsOnTheGroup) {
  std::mt19937 rng(3);
  const Model model = test::FloatingTree(3, 8);
  const VectorXd q = test::RandomConfiguration(model, rng), qd = test::RandomVector(model.nv(), rng),
                 qdd = test::RandomVector(model.nv(), rng);
  const double dt = 0.01;
  VectorXd q1 = q, qd1 = qd, expected(model.nq());
  EulerStep(model, q1, qd1, qdd, dt);
  IntegrateConfiguration(model, q, dt * qd + 0.5 * dt * dt * qdd, expected);
  EXPECT_LT((q1 - expected).norm(), 1e-15);
  EXPECT_LT((qd1 - (qd + dt * qdd)).norm(), 1e-15);
  VectorXd q2 = q, qd2 = qd;
  SemiImplicitEulerStep(model, q2, qd2, qdd, dt);
  IntegrateConfiguration(model, q, dt * (qd + dt * qdd), expected);
  EXPECT_LT((q2 - expected).norm(), 1e-15);
  EXPECT_THROW(EulerStep(model, q1.head(model.nv()), qd1, qdd, dt), InvalidArgument);
}

// Torques of nv entries push the root; a wrong size names tau; limits act over the joints.
TEST(FloatingSimulate, RootWrenchAndSizes) {
  const Model model = test::Quadruped();
  Data data(model);
  const VectorXd q0 = NeutralConfiguration(model), qd0 = VectorXd::Zero(model.nv());
  SimulationOptions opt;
  opt.steps = 10;
  opt.loads.gravity.setZero();
  // a pure force along x of the root frame: the CoM accelerates at f / m
  const auto push = [](double, const VectorXd&, const VectorXd&, VectorXd& tau) {
    tau.setZero();
    tau[3] = 2.0;
  };
  const SimulationResult r = Simulate(model, data, q0, qd0, opt, push);
  ASSERT_TRUE(r.ok) << r.message;
  const double t = r.t.back();
  const VectorXd q = r.q.bottomRows(1).transpose(), qd = r.qd.bottomRows(1).transpose();
  EXPECT_NEAR(Centroidal(model, data, q, qd).com_velocity.x(), 2.0 / model.RobotMass() * t, 1e-9);
  const auto bad = [](double, const VectorXd&, const VectorXd&, VectorXd& tau) { tau = VectorXd::Zero(5); };
  EXPECT_THROW(Simulate(model, data, q0, qd0, opt, bad), InvalidArgument);
  EXPECT_THROW(Simulate(model, data, VectorXd::Zero(12), qd0, opt, nullptr), InvalidArgument);
}

}  // namespace
}  // namespace chaindyn

namespace chaindyn {
namespace {

// A PD with gravity compensation on a floating robot in zero gravity holds the joints at the
// goal and leaves the momentum alone (internal torques only).
TEST(FloatingSimulate, ControllersActOnTheJoints) {
  const Model model = test::Quadruped();
  Data data(model);
  std::mt19937 rng(5);
  const VectorXd q0 = test::RandomConfiguration(model, rng);
  VectorXd qd0 = VectorXd::Zero(18);
  qd0.segment<3>(3) = test::RandomVector(3, rng, 0.5);  // the root drifts without turning: no centrifugal load
  const VectorXd goal = q0.tail(12) + 0.1 * test::RandomVector(12, rng);
  ControlOptions opt;
  opt.controller = ControllerKind::kPD;
  opt.Kp = 1;
  opt.Kd = 0.05;
  opt.gravity_compensation = true;
  opt.simulation.loads.gravity.setZero();
  opt.simulation.steps = 3000;
  opt.simulation.integrator = Integrator::kRK4;
  opt.simulation.record_every = 100;
  const ReferenceFunction hold = [&](double, Eigen::Ref<VectorXd> q, Eigen::Ref<VectorXd> qd, Eigen::Ref<VectorXd> qdd) {
    q = goal;
    qd.setZero();
    qdd.setZero();
  };
  const ControlResult r = SimulateControl(model, data, q0, qd0, hold, opt);
  ASSERT_TRUE(r.simulation.ok) << r.simulation.message;
  ASSERT_EQ(r.error.cols(), 12);
  EXPECT_LT(r.error.bottomRows(1).cwiseAbs().maxCoeff(), 1e-3);
  const Vector6d h0 = r.simulation.momentum.row(0).transpose();
  EXPECT_LT((r.simulation.momentum.bottomRows(1).transpose() - h0).norm(), 1e-7 * (1 + h0.norm()));
}

}  // namespace
}  // namespace chaindyn
