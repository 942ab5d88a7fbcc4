#include "core/joint_limits.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/energy.hpp"
#include "core/mass_matrix.hpp"
#include "core/simulate.hpp"
#include "dyn_robots.hpp"  // includes test_robots.hpp

namespace chaindyn {
namespace {

// max over the records and joints of how far a joint is past its position limits (rad | m)
double WorstViolation(const Model& model, const SimulationResult& r) {
  double worst = 0;
  for (int k = 0; k < r.q.rows(); ++k)
    for (int i = 0; i < model.dof(); ++i) {
      const JointLimits& l = model.joints[i].limits;
      if (HasLowerLimit(l)) worst = std::max(worst, l.lower - r.q(k, i));
      if (HasUpperLimit(l)) worst = std::max(worst, r.q(k, i) - l.upper);
    }
  return worst;
}

// A 1R pendulum (rod along x, axis z, gravity -y) with a stop at `lower`..`upper`.
Model Pendulum(double lower, double upper, double effort = 0, double velocity = 0, double damping = 0) {
  ModelBuilder b("pendulum");
  JointSpec j;
  j.name = "hinge";
  j.A = JointSpec::RevoluteAxis(Vector3d::UnitZ());
  j.limits = {lower, upper, velocity > 0 ? velocity : INFINITY, effort > 0 ? effort : INFINITY};
  j.damping = damping;
  b.AddBody(j, SpatialInertia(2.0, Vector3d(0.5, 0, 0), Matrix3d::Identity() * 0.01), "rod");
  b.SetGravity(Vector3d(0, -9.81, 0));
  return b.Build();
}

SimulationOptions Passive(const Model& model, double dt, double duration, Integrator integ) {
  SimulationOptions opt;
  opt.dt = dt;
  opt.steps = static_cast<int>(std::lround(duration / dt));
  opt.integrator = integ;
  opt.loads = Loads::Of(model);
  opt.joint_limits = JointLimitMode::kEnforce;
  return opt;
}

// The LCP solution against all 2^m complementary bases (the brute-force truth): for a positive
// definite A exactly one basis gives lambda >= 0 and w >= 0.
TEST(JointStops, LcpMatchesEnumeration) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 40; ++trial) {
    const int m = 1 + trial % 6;
    JointStopWorkspace ws(m);
    ws.m = m;
    const MatrixXd R = MatrixXd::Random(m, m);
    const MatrixXd A = R * R.transpose() + 0.1 * MatrixXd::Identity(m, m);
    ws.A = A;
    ws.b = VectorXd::Random(m);
    ASSERT_TRUE(SolveLcp(ws));
    bool found = false;
    for (int mask = 0; mask < (1 << m) && !found; ++mask) {
      std::vector<int> B;
      for (int r = 0; r < m; ++r)
        if (mask >> r & 1) B.push_back(r);
      VectorXd lam = VectorXd::Zero(m);
      if (!B.empty()) {
        MatrixXd ABB(B.size(), B.size());
        VectorXd bB(B.size());
        for (size_t i = 0; i < B.size(); ++i) {
          bB[i] = ws.b[B[i]];
          for (size_t j = 0; j < B.size(); ++j) ABB(i, j) = A(B[i], B[j]);
        }
        const VectorXd x = ABB.ldlt().solve(-bB);
        for (size_t i = 0; i < B.size(); ++i) lam[B[i]] = x[i];
      }
      const VectorXd w = A * lam + ws.b;
      if (lam.minCoeff() >= -1e-12 && w.minCoeff() >= -1e-12) {
        found = true;
        EXPECT_LT((lam - ws.lambda.head(m)).cwiseAbs().maxCoeff(), 1e-9) << trial;
      }
    }
    EXPECT_TRUE(found) << trial;
    const VectorXd w = A * ws.lambda.head(m) + ws.b;
    EXPECT_GE(ws.lambda.head(m).minCoeff(), 0.0);
    EXPECT_GE(w.minCoeff(), -1e-12);
    EXPECT_LT(std::abs(ws.lambda.head(m).dot(w)), 1e-12);
  }
}

// The impulse changes K by (e^2 - 1)/2 p^T M p (p = M^-1 J^T lambda) and leaves the stopped
// joints at w = J qd+ >= 0 (inelastic: = 0 where lambda > 0).
TEST(JointStops, ImpulseEnergyIsPoisson) {
  const Model model = test::PandaWithLimits();
  Data data(model);
  std::mt19937 rng(2);
  VectorXd q = VectorXd::Zero(9);
  q << 3.0, -1.9, 0.3, -0.01, 0.2, 1.0, -3.0, 0.05, -0.01;  // joints 0, 1, 3, 6, 7, 8 past a limit
  for (double e : {0.0, 0.4, 1.0}) {
    JointStopWorkspace ws(9);
    VectorXd qc = q;
    ASSERT_EQ(ClampToLimits(model, qc, ws), 6);
    const MatrixXd M = MassMatrix(model, data, qc);
    VectorXd qd = test::RandomVector(9, rng, 2.0);
    qd[0] = 1.5, qd[1] = -1.0, qd[3] = 0.7, qd[6] = -0.4, qd[7] = 0.1, qd[8] = -0.2;  // into the stops
    const VectorXd qd0 = qd;
    StopImpulse(M, qd, e, ws);
    const VectorXd p = (qd - qd0) / (1 + e);
    const double dK = 0.5 * qd.dot(M * qd) - 0.5 * qd0.dot(M * qd0);
    EXPECT_NEAR(dK, 0.5 * (e * e - 1) * p.dot(M * p), 1e-9 * std::max(1.0, qd0.dot(M * qd0))) << e;
    if (e == 0) {
      for (int r = 0; r < ws.m; ++r) {
        const double w = ws.s[r] * qd[ws.joint[r]];
        EXPECT_GE(w, -1e-12) << r;
        if (ws.lambda[r] > 1e-12) {
          EXPECT_NEAR(w, 0.0, 1e-12) << r;
        }
      }
    }
  }
}

// Passive Panda (fingers included) and UR5 for 6 s under enforce: every record within the
// limits; the energy never exceeds its start (no torque, a little damping, RK4).
TEST(JointLimits, PassivePandaAndUr5StayInRange) {
  struct Case {
    Model model;
    VectorXd q0;
  };
  VectorXd qp(9), qu(6);
  qp << 0.3, 0.5, -0.4, -1.2, 0.2, 1.6, 0.8, 0.02, 0.02;
  qu << 0.1, -0.8, 2.5, -1.0, 0.5, 0.0;
  for (Case c : {Case{test::PandaWithLimits(0.05), qp}, Case{test::Ur5WithLimits(), qu}}) {
    Data data(c.model);
    SimulationOptions opt = Passive(c.model, 1e-3, 6.0, Integrator::kRK4);
    const SimulationResult r = Simulate(c.model, data, c.q0, VectorXd::Zero(c.q0.size()), opt, {});
    ASSERT_TRUE(r.ok) << r.message;
    EXPECT_LE(WorstViolation(c.model, r), 1e-3) << c.model.name;
    int stops = 0;
    for (const LimitEvent& e : r.events) stops += e.kind == LimitEventKind::kPosition;
    EXPECT_GT(stops, 0) << c.model.name << ": the run is meant to reach a stop";
    const double scale = r.energy_balance.scale;
    for (double E : r.energy) ASSERT_LE(E, r.energy.front() + 1e-6 * scale) << c.model.name;
    EXPECT_FALSE(r.energy_balance.drift()) << r.energy_balance.mismatch << " of " << scale;
    // the same robot without limits leaves its range (the test is not vacuous)
    opt.joint_limits = JointLimitMode::kIgnore;
    const SimulationResult free = Simulate(c.model, data, c.q0, VectorXd::Zero(c.q0.size()), opt, {});
    EXPECT_GT(WorstViolation(c.model, free), 0.05) << c.model.name;
  }
}

// Energy is never gained at a stop, for every restitution: across each step that hits the stop,
// E after <= E before; inelastic stops lose energy, elastic ones keep it to the integrator's error.
TEST(JointLimits, EnergyNeverGainedAtAStop) {
  const Model model = Pendulum(-0.6, 0.6);
  Data data(model);
  for (double e : {0.0, 0.5, 1.0}) {
    SimulationOptions opt = Passive(model, 1e-3, 4.0, Integrator::kRK4);
    opt.restitution = e;
    const SimulationResult r =
        Simulate(model, data, Eigen::Matrix<double, 1, 1>(0.5), Eigen::Matrix<double, 1, 1>(-3.0), opt, {});
    ASSERT_TRUE(r.ok) << r.message;
    ASSERT_FALSE(r.events.empty());
    const double E0 = r.energy.front();
    for (size_t k = 1; k < r.energy.size(); ++k) ASSERT_LE(r.energy[k], r.energy[k - 1] + 1e-9 * std::abs(E0)) << k;
    ASSERT_LT(r.events.size(), 40u) << "a bouncing joint comes to rest instead of chattering";
    for (const LimitEvent& ev : r.events) {
      ASSERT_EQ(ev.kind, LimitEventKind::kPosition);
      const double before = r.energy[ev.step - 1], after = r.energy[ev.step];
      if (e < 1 && std::abs(r.qd(ev.step - 1, 0)) > 0.1) {
        EXPECT_LT(after, before) << ev.step;  // a real impact loses energy
      }
    }
    EXPECT_LE(WorstViolation(model, r), 1e-3);
    EXPECT_GE(r.energy_balance.loss_impacts, 0.0);
    EXPECT_FALSE(r.energy_balance.drift()) << e << ": " << r.energy_balance.mismatch;
    if (e == 1) {
      EXPECT_NEAR(r.energy.back(), E0, 1e-3 * std::abs(E0));
    }
  }
}

// A stop is consistent with the dynamics: an inelastic 1R stop leaves qd = 0 on the stop, and a
// joint driven into it rests there (an event once, for the whole run of steps on the stop).
TEST(JointLimits, InelasticStopHoldsTheJoint) {
  const Model model = Pendulum(-0.3, 0.3);
  Data data(model);
  SimulationOptions opt = Passive(model, 1e-3, 2.0, Integrator::kEuler);
  const SimulationResult r =
      Simulate(model, data, Eigen::Matrix<double, 1, 1>(0.0), Eigen::Matrix<double, 1, 1>(0.0), opt, {});
  ASSERT_TRUE(r.ok);
  ASSERT_EQ(r.events.size(), 1u);
  EXPECT_EQ(r.events[0].joint, 0);
  EXPECT_EQ(r.events[0].kind, LimitEventKind::kPosition);
  const int s = r.events[0].step;
  EXPECT_DOUBLE_EQ(r.events[0].t, s * opt.dt);
  // it falls (gravity -y, rod along +x) to the lower stop
  EXPECT_EQ(r.q(s, 0), -0.3);
  EXPECT_NEAR(r.qd(s, 0), 0.0, 1e-12);
  EXPECT_EQ(r.q(r.q.rows() - 1, 0), -0.3);
  EXPECT_LT(r.q(s - 1, 0), 0.0);
  EXPECT_GT(r.q(s - 1, 0), -0.3);
}

// The applied torque is saturated at the effort limit and recorded saturated; one event per run
// of consecutive saturated steps; a limit of 0 means none.
TEST(JointLimits, EffortIsSaturated) {
  const Model model = Pendulum(-INFINITY, INFINITY, /*effort=*/5.0);
  Data data(model);
  SimulationOptions opt = Passive(model, 1e-3, 0.3, Integrator::kSemiImplicitEuler);
  opt.loads.gravity.setZero();
  auto torque = [](double t, const VectorXd&, const VectorXd&, VectorXd& tau) { tau[0] = t < 0.1 || t > 0.2 ? 8.0 : -3.0; };
  const SimulationResult r =
      Simulate(model, data, Eigen::Matrix<double, 1, 1>(0.0), Eigen::Matrix<double, 1, 1>(0.0), opt, torque);
  ASSERT_TRUE(r.ok);
  for (int k = 0; k < r.q.rows(); ++k) {
    const double t = r.t[k];
    EXPECT_EQ(r.tau(k, 0), t < 0.1 || t > 0.2 ? 5.0 : -3.0) << k;
  }
  int resumed = 0;  // the first step back above the limit
  while (!(r.t[resumed] > 0.2)) ++resumed;
  ASSERT_EQ(r.events.size(), 2u);
  EXPECT_EQ(r.events[0].step, 0);
  EXPECT_EQ(r.events[1].step, resumed);
  for (const LimitEvent& e : r.events) EXPECT_EQ(e.kind, LimitEventKind::kEffort);
  // I qdd = 5 during the first 0.1 s: qd(0.1) = 5 * 0.1 / I with I = 0.01 + 2 * 0.5^2
  EXPECT_NEAR(r.qd(100, 0), 5.0 * 0.1 / 0.51, 1e-9);
  // the energy account holds the saturated work (the kinetic energy of a free rotor)
  // (the trapezoid is exact for a constant torque; each switch costs dt/2 |dtau| |qd|)
  const double dE = r.energy.back() - r.energy.front();
  EXPECT_NEAR(r.energy_balance.work_applied, dE, 0.02 * dE);
  // ignore: the torque is applied as given
  opt.joint_limits = JointLimitMode::kIgnore;
  const SimulationResult raw =
      Simulate(model, data, Eigen::Matrix<double, 1, 1>(0.0), Eigen::Matrix<double, 1, 1>(0.0), opt, torque);
  EXPECT_EQ(raw.tau(0, 0), 8.0);
  // effort 0 = no limit
  const Model unlimited = Pendulum(-INFINITY, INFINITY, 0.0);
  EXPECT_EQ(unlimited.joints[0].limits.effort, INFINITY);
  JointLimits zero;
  zero.effort = 0;
  double tau = 100;
  EXPECT_FALSE(SaturateEffort(zero, tau));
  EXPECT_EQ(tau, 100);
}

// Velocity limits are reported, not enforced; the event list is capped and counts the rest.
TEST(JointLimits, VelocityReportedAndEventsCapped) {
  const Model model = Pendulum(-INFINITY, INFINITY, 0.0, /*velocity=*/1.0);
  Data data(model);
  SimulationOptions opt = Passive(model, 1e-3, 4.0, Integrator::kRK4);
  const SimulationResult r =
      Simulate(model, data, Eigen::Matrix<double, 1, 1>(0.0), Eigen::Matrix<double, 1, 1>(0.0), opt, {});
  ASSERT_TRUE(r.ok);
  double vmax = 0;
  for (int k = 0; k < r.qd.rows(); ++k) vmax = std::max(vmax, std::abs(r.qd(k, 0)));
  EXPECT_GT(vmax, 3.0);  // not enforced
  // one event per excursion above 1 rad/s: the pendulum swings through the bottom twice a period
  ASSERT_GE(r.events.size(), 3u);
  for (const LimitEvent& e : r.events) {
    EXPECT_EQ(e.kind, LimitEventKind::kVelocity);
    EXPECT_GT(std::abs(r.qd(e.step, 0)), 1.0);
    EXPECT_LE(std::abs(r.qd(e.step - 1, 0)), 1.0);
  }
  opt.max_events = 1;
  const SimulationResult capped =
      Simulate(model, data, Eigen::Matrix<double, 1, 1>(0.0), Eigen::Matrix<double, 1, 1>(0.0), opt, {});
  ASSERT_EQ(capped.events.size(), 1u);
  EXPECT_EQ(capped.events[0].step, r.events[0].step);
  EXPECT_EQ(capped.events_dropped, static_cast<int>(r.events.size()) - 1);
  EXPECT_EQ((capped.q - r.q).cwiseAbs().maxCoeff(), 0.0);
}

// q0 outside the limits: enforce names the joint; ignore runs and lists it.
TEST(JointLimits, InitialStateOutsideLimits) {
  const Model model = test::PandaWithLimits();
  Data data(model);
  VectorXd q0 = VectorXd::Zero(9);
  q0[3] = -1.0;
  q0[5] = 1.0;
  q0[8] = 0.05;  // panda_finger_joint2 above 0.04 m
  SimulationOptions opt = Passive(model, 1e-3, 0.01, Integrator::kEuler);
  try {
    Simulate(model, data, q0, VectorXd::Zero(9), opt, {});
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.argument(), "q");
    EXPECT_NE(std::string(e.what()).find("panda_finger_joint2"), std::string::npos) << e.what();
  }
  opt.joint_limits = JointLimitMode::kIgnore;
  const SimulationResult r = Simulate(model, data, q0, VectorXd::Zero(9), opt, {});
  ASSERT_EQ(r.initial_violations.size(), 1u);
  EXPECT_EQ(r.initial_violations[0].joint, 8);
  EXPECT_EQ(r.initial_violations[0].value, 0.05);
  EXPECT_EQ(r.initial_violations[0].upper, 0.04);
  EXPECT_EQ(ParseJointLimitMode("ignore"), JointLimitMode::kIgnore);
  EXPECT_THROW(ParseJointLimitMode("soft"), InvalidArgument);
}

// ignore: a limit changes nothing (bit for bit the same run as a robot without limits), and a
// joint past its limit is reported.
TEST(JointLimits, IgnoreLeavesTheDynamicsAlone) {
  const Model limited = Pendulum(-0.3, 0.3, 1.0), free = Pendulum(-INFINITY, INFINITY);
  Data d1(limited), d2(free);
  SimulationOptions opt = Passive(limited, 1e-3, 1.0, Integrator::kRK4);
  opt.joint_limits = JointLimitMode::kIgnore;
  auto torque = [](double t, const VectorXd&, const VectorXd&, VectorXd& tau) { tau[0] = 3 * std::sin(5 * t); };
  const Eigen::Matrix<double, 1, 1> q0(0.0), qd0(0.0);
  const SimulationResult a = Simulate(limited, d1, q0, qd0, opt, torque), b = Simulate(free, d2, q0, qd0, opt, torque);
  EXPECT_EQ((a.q - b.q).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((a.qd - b.qd).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((a.tau - b.tau).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_GT(WorstViolation(limited, a), 0.1);
  bool position = false, effort = false;
  for (const LimitEvent& e : a.events) {
    position |= e.kind == LimitEventKind::kPosition;
    effort |= e.kind == LimitEventKind::kEffort;
  }
  EXPECT_TRUE(position);
  EXPECT_FALSE(effort);  // ignore does not saturate, so it does not report saturation either
}

}  // namespace
}  // namespace chaindyn
