#include "core/control.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "core/bias_forces.hpp"
#include "core/inverse_dynamics.hpp"
#include "core/mass_matrix.hpp"
// GCC 12 reports a false -Wrestrict inside std::string's operator+ as inlined into
// test::RandomTree (GCC bug 105329).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wrestrict"
#include "dyn_robots.hpp"  // includes test_robots.hpp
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

// The same robot with every body's mass and rotational inertia scaled by `k` (a wrong model).
Model ScaledInertia(const Model& model, double k) {
  Model m = model;
  for (size_t i = 0; i < m.inertia.size(); ++i) {
    m.inertia[i].mass *= k;
    m.inertia[i].inertia_com *= k;
    m.G[i] = BodyInertia(m.inertia[i]);
  }
  return m;
}

// Book code library ComputedTorque example (the UR5-like chain of test_robots.hpp).
TEST(ComputedTorque, BookExample) {
  const Model model = test::BookChain();
  Data data(model);
  const Eigen::Vector3d q(0.1, 0.1, 0.1), qd(0.1, 0.2, 0.3), eint(0.2, 0.2, 0.2);
  const Eigen::Vector3d q_d(1, 1, 1), qd_d(2, 1.2, 2), qdd_d(0.1, 0.1, 0.1);
  const VectorXd& tau =
      ComputedTorque(model, data, q, qd, eint, Vector3d(0, 0, -9.8), q_d, qd_d, qdd_d, 1.3, 1.2, 1.1);
  EXPECT_NEAR(tau[0], 133.00525246, 1e-8);
  EXPECT_NEAR(tau[1], -29.94223324, 1e-8);
  EXPECT_NEAR(tau[2], -3.03276856, 1e-8);
}

// One inverse-dynamics call equals M(q) a + c(q, qd) + g(q), a = qdd_d + Kp e + Ki (eint + e) + Kd edot.
TEST(ComputedTorque, EqualsMassMatrixTimesAccelerationPlusBias) {
  std::mt19937 rng(1);
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const Model model = test::RandomTree(6, seed);
    Data data(model);
    const int n = model.dof();
    const Vector3d g(0.3, -1.2, -9.81);
    for (int trial = 0; trial < 5; ++trial) {
      const VectorXd q = test::RandomVector(n, rng, 2), qd = test::RandomVector(n, rng, 2),
                     eint = test::RandomVector(n, rng, 1), q_d = test::RandomVector(n, rng, 2),
                     qd_d = test::RandomVector(n, rng, 2), qdd_d = test::RandomVector(n, rng, 3);
      const double Kp = 30, Ki = 4, Kd = 7;
      const VectorXd tau = ComputedTorque(model, data, q, qd, eint, g, q_d, qd_d, qdd_d, Kp, Ki, Kd);
      const VectorXd a = qdd_d + Kp * (q_d - q) + Ki * (eint + q_d - q) + Kd * (qd_d - qd);
      const MatrixXd M = MassMatrix(model, data, q);
      const VectorXd c = VelQuadraticForces(model, data, q, qd);
      const VectorXd grav = GravityForces(model, data, q, g);
      const VectorXd expected = M * a + c + grav;
      EXPECT_LT((tau - expected).cwiseAbs().maxCoeff(), 1e-10 * std::max(1.0, expected.cwiseAbs().maxCoeff()));
    }
  }
}

TEST(PIDTorque, ClosedFormAndGravityCompensation) {
  std::mt19937 rng(2);
  const Model model = test::RandomTree(5, 3);
  Data data(model);
  const VectorXd q = test::RandomVector(5, rng, 2), qd = test::RandomVector(5, rng, 2), eint = test::RandomVector(5, rng),
                 q_d = test::RandomVector(5, rng, 2), qd_d = test::RandomVector(5, rng, 2);
  const Vector3d g(0, 0, -9.81);
  const VectorXd fb = 12.0 * (q_d - q) + 3.0 * eint + 2.0 * (qd_d - qd);
  const VectorXd tau = PIDTorque(model, data, q, qd, eint, q_d, qd_d, 12, 3, 2, false, g);
  EXPECT_LT((tau - fb).cwiseAbs().maxCoeff(), 1e-14);
  const VectorXd grav = GravityForces(model, data, q, g);
  const VectorXd tau_g = PIDTorque(model, data, q, qd, eint, q_d, qd_d, 12, 3, 2, true, g);
  EXPECT_LT((tau_g - fb - grav).cwiseAbs().maxCoeff(), 1e-12);
  const VectorXd tau_pd = PDTorque(model, data, q, qd, q_d, qd_d, 12, 2, true, g);
  EXPECT_LT((tau_pd - (12.0 * (q_d - q) + 2.0 * (qd_d - qd)) - grav).cwiseAbs().maxCoeff(), 1e-12);
}

// A perfect model and exact initial conditions: the error obeys e'' + Kd e' + Kp e = 0 with
// e(0) = e'(0) = 0, so it stays at the integrator's error level.
TEST(SimulateControl, ComputedTorqueWithPerfectModelTracksQuintic) {
  const Model model = test::BookChain();
  Data data(model);
  const Eigen::Vector3d qs(0.1, -0.4, 0.3), qe(1.2, 0.6, -0.9);
  const QuinticJointTrajectory ref(qs, qe, 1.5);
  ControlOptions opt;
  opt.Kp = 100;
  opt.Kd = 20;
  opt.simulation.dt = 1e-3;
  opt.simulation.steps = 2000;
  opt.simulation.integrator = Integrator::kRK4;
  const ControlResult rk4 = SimulateControl(model, data, qs, VectorXd::Zero(3), ref, opt);
  ASSERT_TRUE(rk4.simulation.ok) << rk4.simulation.message;
  EXPECT_EQ(rk4.error.rows(), 2001);
  EXPECT_LT(rk4.max_error, 1e-9);
  EXPECT_LT((rk4.simulation.q.bottomRows<1>().transpose() - qe).norm(), 1e-9);
  opt.simulation.integrator = Integrator::kEuler;
  const ControlResult euler = SimulateControl(model, data, qs, VectorXd::Zero(3), ref, opt);
  ASSERT_TRUE(euler.simulation.ok);
  EXPECT_LT(euler.max_error, 1e-4);
  // the recorded torque is the controller's at the recorded state (Ki = 0: no integral state)
  Data d2(model);
  VectorXd q_d(3), qd_d(3), qdd_d(3);
  for (int k = 0; k < 2001; k += 250) {
    ref.Evaluate(euler.simulation.t[k], q_d, qd_d, qdd_d);
    const VectorXd tau = ComputedTorque(model, d2, euler.simulation.q.row(k).transpose(),
                                        euler.simulation.qd.row(k).transpose(), VectorXd::Zero(3), model.gravity,
                                        q_d, qd_d, qdd_d, 100, 0, 20);
    EXPECT_LT((euler.simulation.tau.row(k).transpose() - tau).cwiseAbs().maxCoeff(), 1e-9);
  }
}

// Computed torque cancels the (modelled) joint friction: a damped, rubbing Panda with a perfect
// model tracks as well as a frictionless one; records carry q_ref, qd_ref and error.
TEST(SimulateControl, ComputedTorqueCompensatesJointFriction) {
  const Model rough = test::PandaLike(2.0, 0.5);
  Data data(rough);
  std::mt19937 rng(14);
  const VectorXd qs = test::RandomVector(7, rng, 0.5), qe = test::RandomVector(7, rng, 1.0);
  const QuinticJointTrajectory ref(qs, qe, 1.0);
  ControlOptions opt;
  opt.simulation.dt = 1e-3;
  opt.simulation.steps = 1200;
  opt.simulation.integrator = Integrator::kRK4;
  opt.simulation.loads = Loads::Of(rough);
  const ControlResult r = SimulateControl(rough, data, qs, VectorXd::Zero(7), ref, opt);
  ASSERT_TRUE(r.simulation.ok);
  EXPECT_LT(r.max_error, 1e-6);
  // the controller's model without friction: the plant's friction is felt
  const Model smooth = test::PandaLike(0.0, 0.0);
  opt.controller_model = &smooth;
  const ControlResult blind = SimulateControl(rough, data, qs, VectorXd::Zero(7), ref, opt);
  EXPECT_GT(blind.max_error, 100 * r.max_error);
  ASSERT_EQ(r.qd_ref.rows(), r.simulation.q.rows());
  VectorXd q_d(7), qd_d(7), qdd_d(7);
  for (int k = 0; k < r.qd_ref.rows(); k += 300) {
    ref.Evaluate(r.simulation.t[k], q_d, qd_d, qdd_d);
    EXPECT_EQ(r.q_ref.row(k), q_d.transpose());
    EXPECT_EQ(r.qd_ref.row(k), qd_d.transpose());
    EXPECT_EQ(r.error.row(k), q_d.transpose() - r.simulation.q.row(k));
  }
}

// Under enforce the recorded controller torque is the saturated one (|tau| <= effort).
TEST(SimulateControl, TorqueSaturatedAtEffortLimits) {
  const Model model = test::PandaWithLimits();
  Data data(model);
  VectorXd qs(9), qe(9);
  qs << 0, 0, 0, -1.5, 0, 1.5, 0, 0.02, 0.02;
  qe << 1.5, 1.0, -1.0, -0.5, 1.0, 2.5, 1.0, 0.03, 0.03;
  const QuinticJointTrajectory ref(qs, qe, 0.3);  // fast: asks more than the motors give
  ControlOptions opt;
  opt.Kp = 400;
  opt.Kd = 40;
  opt.simulation.dt = 1e-3;
  opt.simulation.steps = 500;
  opt.simulation.loads = Loads::Of(model);
  opt.simulation.joint_limits = JointLimitMode::kEnforce;
  const ControlResult r = SimulateControl(model, data, qs, VectorXd::Zero(9), ref, opt);
  ASSERT_TRUE(r.simulation.ok) << r.simulation.message;
  int saturated = 0;
  for (int i = 0; i < 9; ++i) {
    const double effort = model.joints[i].limits.effort;
    const double peak = r.simulation.tau.col(i).cwiseAbs().maxCoeff();
    EXPECT_LE(peak, effort) << i;
    saturated += peak == effort;
  }
  EXPECT_GT(saturated, 0);
  int effort_events = 0;
  for (const LimitEvent& e : r.simulation.events) effort_events += e.kind == LimitEventKind::kEffort;
  EXPECT_GT(effort_events, 0);
}

// PD + gravity compensation drives a set-point error to zero (book 11.3.1.4); without the
// compensation a steady error Kp e = g(q) remains.
TEST(SimulateControl, PDWithGravityCompensationConvergesToSetPoint) {
  const Model model = test::PlanarArm({0.6, 0.4}, {2.0, 1.0});
  Data data(model);
  const Eigen::Vector2d target(0.8, -0.5);
  const ReferenceFunction hold = [&](double, Eigen::Ref<VectorXd> q, Eigen::Ref<VectorXd> qd,
                                     Eigen::Ref<VectorXd> qdd) {
    q = target;
    qd.setZero();
    qdd.setZero();
  };
  ControlOptions opt;
  opt.controller = ControllerKind::kPD;
  opt.Kp = 60;
  opt.Kd = 12;
  opt.simulation.loads = Loads::Of(model);  // the arm's gravity (-y, in its plane)
  opt.simulation.dt = 1e-3;
  opt.simulation.steps = 8000;
  opt.simulation.integrator = Integrator::kRK4;
  const ControlResult r = SimulateControl(model, data, VectorXd::Zero(2), VectorXd::Zero(2), hold, opt);
  ASSERT_TRUE(r.simulation.ok);
  EXPECT_LT(r.error.bottomRows<1>().cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT(r.simulation.qd.bottomRows<1>().cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_GT(r.max_error, 0.7);  // it started 0.8 rad away

  opt.gravity_compensation = false;
  const ControlResult nog = SimulateControl(model, data, VectorXd::Zero(2), VectorXd::Zero(2), hold, opt);
  ASSERT_TRUE(nog.simulation.ok);
  // steady state: Kp e = g(q) at the final q
  const VectorXd qf = nog.simulation.q.bottomRows<1>().transpose();
  const VectorXd grav = GravityForces(model, data, qf, model.gravity);
  EXPECT_GT(nog.error.bottomRows<1>().cwiseAbs().maxCoeff(), 0.05);
  EXPECT_LT((opt.Kp * (target - qf) - grav).cwiseAbs().maxCoeff(), 1e-4);
}

// With Euler steps the torque is requested once per step at t_k = k dt with the accepted state,
// so eint = sum_k e_k dt over the steps exactly.
TEST(SimulateControl, ErrorIntegralAccumulates) {
  const Model model = test::PlanarArm({0.6, 0.4}, {2.0, 1.0});
  Data data(model);
  const QuinticJointTrajectory ref(Eigen::Vector2d(0, 0), Eigen::Vector2d(1.0, -0.7), 1.0);
  ControlOptions opt;
  opt.controller = ControllerKind::kPID;
  opt.Kp = 40;
  opt.Ki = 10;
  opt.Kd = 8;
  opt.simulation.loads = Loads::Of(model);
  opt.simulation.dt = 2e-3;
  opt.simulation.steps = 750;
  const ControlResult r = SimulateControl(model, data, VectorXd::Zero(2), VectorXd::Zero(2), ref, opt);
  ASSERT_TRUE(r.simulation.ok);
  VectorXd sum = VectorXd::Zero(2);
  for (int k = 0; k < opt.simulation.steps; ++k) sum += opt.simulation.dt * r.error.row(k).transpose();
  EXPECT_LT((r.eint - sum).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_GT(r.eint.cwiseAbs().maxCoeff(), 1e-3);  // the PD part lags, so the integral is not empty
}

// A wrong gravity estimate g~ = 0.7 g: PD + (wrong) compensation keeps a steady error, the
// integral term of PID removes it.
TEST(SimulateControl, IntegralTermRemovesSteadyError) {
  const Model model = test::PlanarArm({0.6, 0.4}, {2.0, 1.0});
  Data data(model);
  const Eigen::Vector2d target(0.5, 0.4);
  const ReferenceFunction hold = [&](double, Eigen::Ref<VectorXd> q, Eigen::Ref<VectorXd> qd,
                                     Eigen::Ref<VectorXd> qdd) {
    q = target;
    qd.setZero();
    qdd.setZero();
  };
  ControlOptions opt;
  opt.controller = ControllerKind::kPD;
  opt.Kp = 60;
  opt.Ki = 40;
  opt.Kd = 15;
  opt.simulation.loads = Loads::Of(model);  // the arm's gravity (-y, in its plane)
  opt.controller_gravity = 0.7 * model.gravity;
  opt.simulation.dt = 2e-3;
  opt.simulation.steps = 10000;
  opt.simulation.record_every = 50;
  opt.simulation.integrator = Integrator::kRK4;
  const ControlResult pd = SimulateControl(model, data, target, VectorXd::Zero(2), hold, opt);
  opt.controller = ControllerKind::kPID;
  const ControlResult pid = SimulateControl(model, data, target, VectorXd::Zero(2), hold, opt);
  ASSERT_TRUE(pd.simulation.ok && pid.simulation.ok);
  const double e_pd = pd.error.bottomRows<1>().cwiseAbs().maxCoeff();
  const double e_pid = pid.error.bottomRows<1>().cwiseAbs().maxCoeff();
  EXPECT_GT(e_pd, 0.01);
  EXPECT_LT(e_pid, 1e-4);
  // at rest the integral supplies the missing 0.3 g(q): Ki eint = 0.3 g(q)
  const VectorXd grav = GravityForces(model, data, target, model.gravity);
  EXPECT_LT((opt.Ki * pid.eint - 0.3 * grav).cwiseAbs().maxCoeff(), 1e-2 * grav.cwiseAbs().maxCoeff());
}

// A wrong model (inertias 1.3x): the tracking error falls as the gains rise.
TEST(SimulateControl, ErrorFallsWithHigherGains) {
  const Model model = test::BookChain();
  const Model wrong = ScaledInertia(model, 1.3);
  Data data(model);
  const Eigen::Vector3d qs(0, 0, 0), qe(1.0, -0.8, 1.2);
  const QuinticJointTrajectory ref(qs, qe, 1.0);
  double previous = INFINITY;
  for (ControllerKind kind : {ControllerKind::kComputedTorque, ControllerKind::kPD}) {
    previous = INFINITY;
    for (double scale : {1.0, 4.0, 16.0}) {
      ControlOptions opt;
      opt.controller = kind;
      opt.controller_model = &wrong;
      opt.Kp = (kind == ControllerKind::kPD ? 100.0 : 25.0) * scale;
      opt.Kd = (kind == ControllerKind::kPD ? 20.0 : 10.0) * std::sqrt(scale);
      opt.simulation.dt = 5e-4;
      opt.simulation.steps = 3000;
      opt.simulation.integrator = Integrator::kRK4;
      const ControlResult r = SimulateControl(model, data, qs, VectorXd::Zero(3), ref, opt);
      ASSERT_TRUE(r.simulation.ok) << r.simulation.message;
      EXPECT_LT(r.max_error, 0.8 * previous) << ControllerKindName(kind) << " scale " << scale;
      previous = r.max_error;
    }
  }
}

TEST(Control, BadArguments) {
  const Model model = test::BookChain();
  Data data(model);
  const VectorXd z = VectorXd::Zero(3), z2 = VectorXd::Zero(2);
  const Vector3d g(0, 0, -9.81);
  EXPECT_EQ(ArgumentOf([&] { ComputedTorque(model, data, z2, z, z, g, z, z, z, 1, 1, 1); }), "q");
  EXPECT_EQ(ArgumentOf([&] { ComputedTorque(model, data, z, z, z2, g, z, z, z, 1, 1, 1); }), "eint");
  EXPECT_EQ(ArgumentOf([&] { ComputedTorque(model, data, z, z, z, g, z, z, z2, 1, 1, 1); }), "qdd_d");
  EXPECT_EQ(ArgumentOf([&] { ComputedTorque(model, data, z, z, z, Vector3d(0, NAN, 0), z, z, z, 1, 1, 1); }),
            "gravity");
  EXPECT_EQ(ArgumentOf([&] { ComputedTorque(model, data, z, z, z, g, z, z, z, -1, 1, 1); }), "Kp");
  EXPECT_EQ(ArgumentOf([&] { PIDTorque(model, data, z, z, z, z, z2, 1, 1, 1, true, g); }), "qd_d");
  EXPECT_EQ(ArgumentOf([&] { PIDTorque(model, data, z, z, z, z, z, 1, NAN, 1, true, g); }), "Ki");
  EXPECT_EQ(ArgumentOf([&] { PDTorque(model, data, z, z, z, z, 1, -2, true, g); }), "Kd");

  EXPECT_EQ(ParseControllerKind("pid"), ControllerKind::kPID);
  EXPECT_EQ(ParseControllerKind("computed_torque"), ControllerKind::kComputedTorque);
  EXPECT_EQ(ParseControllerKind("pd"), ControllerKind::kPD);
  EXPECT_EQ(ArgumentOf([] { ParseControllerKind("lqr"); }), "controller");

  const QuinticJointTrajectory ref(z, VectorXd::Ones(3), 1.0);
  ControlOptions opt;
  opt.simulation.steps = 10;
  EXPECT_EQ(ArgumentOf([&] { SimulateControl(model, data, z2, z, ref, opt); }), "q");
  EXPECT_EQ(ArgumentOf([&] { SimulateControl(model, data, z, z2, ref, opt); }), "qd");
  const QuinticJointTrajectory ref2(z2, VectorXd::Ones(2), 1.0);
  EXPECT_EQ(ArgumentOf([&] { SimulateControl(model, data, z, z, ref2, opt); }), "reference");
  EXPECT_EQ(ArgumentOf([&] { SimulateControl(model, data, z, z, ReferenceFunction(), opt); }), "reference");
  const Model other = test::PlanarArm({1.0, 1.0}, {1.0, 1.0});
  opt.controller_model = &other;
  EXPECT_EQ(ArgumentOf([&] { SimulateControl(model, data, z, z, ref, opt); }), "controller_model");
  opt.controller_model = nullptr;
  opt.simulation.dt = 0;
  EXPECT_EQ(ArgumentOf([&] { SimulateControl(model, data, z, z, ref, opt); }), "dt");
  opt.simulation.dt = 1e-3;
  opt.Kd = -1;
  EXPECT_EQ(ArgumentOf([&] { SimulateControl(model, data, z, z, ref, opt); }), "Kd");
}

}  // namespace
}  // namespace chaindyn
