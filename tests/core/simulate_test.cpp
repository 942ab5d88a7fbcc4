#include "core/simulate.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "core/energy.hpp"
#include "core/forward_dynamics.hpp"
#include "core/inverse_dynamics.hpp"
#include "core/mass_matrix.hpp"
#include "dyn_robots.hpp"  // includes test_robots.hpp
#include "mimic_models.hpp"

namespace chaindyn {
namespace {

const TorqueFunction kNoTorque;  // empty: tau = 0

// max_k |E_k - E_0| over a run.
double EnergyDrift(const SimulationResult& r) {
  double d = 0;
  for (double e : r.energy) d = std::max(d, std::abs(e - r.energy.front()));
  return d;
}

SimulationResult FreeSwing(const Model& model, Integrator integrator, double dt, double duration) {
  Data data(model);
  SimulationOptions opt;
  opt.dt = dt;
  opt.steps = static_cast<int>(std::lround(duration / dt));
  opt.integrator = integrator;
  opt.loads = Loads::Of(model);
  const Eigen::Vector3d q0(0.3, 0.5, -0.4), qd0(0.0, 0.5, 0.0);
  return Simulate(model, data, q0, qd0, opt, kNoTorque);
}

// Undamped free swing of a 3R arm: E = K + P is conserved by the dynamics, so the drift is the
// integrator's error: first order for Euler (halving dt halves it), fourth order for RK4.
TEST(Simulate, FreeSwingEnergyDriftOrders) {
  const Model model = test::PlanarArm({0.5, 0.4, 0.3}, {1.0, 0.8, 0.5});
  const double T = 1.0;
  const double e1 = EnergyDrift(FreeSwing(model, Integrator::kEuler, 2e-3, T));
  const double e2 = EnergyDrift(FreeSwing(model, Integrator::kEuler, 1e-3, T));
  const double r_euler = e1 / e2;
  EXPECT_GT(r_euler, 1.7);
  EXPECT_LT(r_euler, 2.3);
  const double k1 = EnergyDrift(FreeSwing(model, Integrator::kRK4, 2e-2, T));
  const double k2 = EnergyDrift(FreeSwing(model, Integrator::kRK4, 1e-2, T));
  EXPECT_GT(k1 / k2, 10.0);  // ~16 for a fourth-order method
  const double rk4 = EnergyDrift(FreeSwing(model, Integrator::kRK4, 1e-3, T));
  EXPECT_LT(rk4, 1e-6 * e2);
}

// A 1R pendulum (constant mass matrix, so (q, qd) are canonical up to a constant): semi-implicit
// Euler is symplectic there, its energy error stays bounded, while explicit Euler's grows with
// time. (With a configuration-dependent M(q) semi-implicit Euler on (q, qd) is not symplectic.)
TEST(Simulate, SemiImplicitEulerEnergyStaysBoundedOnAPendulum) {
  const Model model = test::PlanarArm({0.5}, {1.0});
  Data data(model);
  SimulationOptions opt;
  opt.dt = 1e-3;
  opt.loads = Loads::Of(model);
  auto drift = [&](Integrator integ, double duration) {
    opt.integrator = integ;
    opt.steps = static_cast<int>(std::lround(duration / opt.dt));
    return EnergyDrift(Simulate(model, data, Eigen::Matrix<double, 1, 1>(0.3), Eigen::Matrix<double, 1, 1>(0.0), opt,
                                kNoTorque));
  };
  const double se1 = drift(Integrator::kSemiImplicitEuler, 1.0), se10 = drift(Integrator::kSemiImplicitEuler, 10.0);
  const double eu1 = drift(Integrator::kEuler, 1.0), eu10 = drift(Integrator::kEuler, 10.0);
  EXPECT_LT(se10, 1.5 * se1);
  EXPECT_GT(eu10, 5.0 * eu1);
  EXPECT_LT(se10, 0.2 * eu10);
}

// Viscous damping only removes energy: E_k non-increasing (RK4, fine step).
TEST(Simulate, DampingDissipatesEnergyMonotonically) {
  const Model model = test::PandaLike(/*damping=*/0.8, /*friction=*/0.0);
  Data data(model);
  SimulationOptions opt;
  opt.dt = 1e-3;
  opt.steps = 1500;
  opt.integrator = Integrator::kRK4;
  opt.loads = Loads::Of(model);
  std::mt19937 rng(3);
  const VectorXd q0 = test::RandomVector(7, rng, 1.5), qd0 = test::RandomVector(7, rng, 2.0);
  const SimulationResult r = Simulate(model, data, q0, qd0, opt, kNoTorque);
  ASSERT_TRUE(r.ok) << r.message;
  const double scale = std::abs(r.energy.front()) + 1.0;
  for (size_t k = 1; k < r.energy.size(); ++k) ASSERT_LE(r.energy[k], r.energy[k - 1] + 1e-12 * scale) << k;
  EXPECT_LT(r.energy.back(), r.energy.front() - 0.1);
  // the same robot without joint friction conserves energy (to RK4 accuracy)
  opt.joint_friction = false;
  const SimulationResult free = Simulate(model, data, q0, qd0, opt, kNoTorque);
  EXPECT_LT(EnergyDrift(free), 1e-6 * scale);
}

// tau_applied = tau - damping qd - friction sign(qd): one Euler step by hand.
TEST(Simulate, AppliesDampingAndCoulombFriction) {
  const Model model = test::PandaLike(0.7, 0.3);
  Data data(model), ref(model);
  std::mt19937 rng(5);
  VectorXd q0 = test::RandomVector(7, rng, 1.5), qd0 = test::RandomVector(7, rng, 2.0);
  qd0[3] = 0.0;  // sign(0) = 0: no friction torque on this joint
  const VectorXd tau_cmd = test::RandomVector(7, rng, 3.0);
  SimulationOptions opt;
  opt.dt = 1e-3;
  opt.steps = 1;
  opt.loads = Loads::Of(model);
  const SimulationResult r =
      Simulate(model, data, q0, qd0, opt, [&](double, const VectorXd&, const VectorXd&, VectorXd& tau) { tau = tau_cmd; });
  ASSERT_TRUE(r.ok);
  VectorXd tau_applied = tau_cmd;
  for (int i = 0; i < 7; ++i) {
    const double s = qd0[i] > 0 ? 1 : (qd0[i] < 0 ? -1 : 0);
    tau_applied[i] -= 0.7 * qd0[i] + 0.3 * s;
  }
  VectorXd q = q0, qd = qd0;
  const VectorXd qdd = ForwardDynamics(model, ref, q, qd, tau_applied);
  EulerStep(q, qd, qdd, opt.dt);
  EXPECT_LT((r.qdd.row(0).transpose() - qdd).cwiseAbs().maxCoeff(), 1e-13);
  EXPECT_LT((r.q.row(1).transpose() - q).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_LT((r.qd.row(1).transpose() - qd).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_EQ((r.tau.row(0).transpose() - tau_cmd).cwiseAbs().maxCoeff(), 0.0);  // recorded: the command
}

// Records: row k = state after k * record_every steps, t[k] = k * record_every * dt, checked
// against a hand-written loop of ForwardDynamics + EulerStep.
TEST(Simulate, RecordsEveryNthStep) {
  const Model model = test::AxisTree(5, 8, true);
  Data data(model), ref(model);
  std::mt19937 rng(12);
  const VectorXd q0 = test::RandomVector(5, rng, 1.0), qd0 = test::RandomVector(5, rng, 1.0);
  auto torque = [](double t, const VectorXd& q, const VectorXd& qd, VectorXd& tau) {
    tau = -2.0 * q - 0.5 * qd;
    tau[0] += std::sin(3 * t);
  };
  SimulationOptions opt;
  opt.dt = 2e-3;
  opt.steps = 10;
  opt.record_every = 3;
  opt.loads.gravity = Vector3d(0, 0, -9.81);
  const SimulationResult r = Simulate(model, data, q0, qd0, opt, torque);
  ASSERT_TRUE(r.ok);
  ASSERT_EQ(r.t.size(), 4u);  // steps 0, 3, 6, 9
  ASSERT_EQ(r.q.rows(), 4);
  ASSERT_EQ(r.energy.size(), 4u);
  EXPECT_EQ((r.q.row(0).transpose() - q0).cwiseAbs().maxCoeff(), 0.0);
  VectorXd q = q0, qd = qd0, tau(5);
  for (int k = 0; k <= 9; ++k) {
    const double t = k * opt.dt;
    torque(t, q, qd, tau);
    const VectorXd qdd = ForwardDynamics(model, ref, q, qd, tau, opt.loads);
    if (k % 3 == 0) {
      const int row = k / 3;
      EXPECT_DOUBLE_EQ(r.t[row], t);
      EXPECT_LT((r.q.row(row).transpose() - q).cwiseAbs().maxCoeff(), 1e-14) << k;
      EXPECT_LT((r.qd.row(row).transpose() - qd).cwiseAbs().maxCoeff(), 1e-14) << k;
      EXPECT_LT((r.qdd.row(row).transpose() - qdd).cwiseAbs().maxCoeff(), 1e-12) << k;
      EXPECT_LT((r.tau.row(row).transpose() - tau).cwiseAbs().maxCoeff(), 1e-14) << k;
      const double E = KineticEnergy(model, ref, q, qd) + PotentialEnergy(model, ref, q, opt.loads.gravity);
      EXPECT_NEAR(r.energy[row], E, 1e-12 * std::max(1.0, std::abs(E))) << k;
    }
    EulerStep(q, qd, qdd, opt.dt);
  }
}

// The torque function sees each RK4 stage's time: t, t + dt/2, t + dt/2, t + dt.
TEST(Simulate, Rk4CallsTheTorqueAtStageTimes) {
  const Model model = test::PlanarArm({0.5, 0.4}, {1.0, 0.8});
  Data data(model);
  std::vector<double> times;
  SimulationOptions opt;
  opt.dt = 0.01;
  opt.steps = 2;
  opt.integrator = Integrator::kRK4;
  const SimulationResult r = Simulate(model, data, Eigen::Vector2d(0.1, 0.2), Eigen::Vector2d(0, 0), opt,
                                      [&](double t, const VectorXd&, const VectorXd&, VectorXd& tau) {
                                        times.push_back(t);
                                        tau.setConstant(0.1);
                                      });
  ASSERT_TRUE(r.ok);
  const std::vector<double> expected = {0, 0.005, 0.005, 0.01, 0.01, 0.015, 0.015, 0.02, 0.02};
  ASSERT_EQ(times.size(), expected.size());
  for (size_t k = 0; k < times.size(); ++k) EXPECT_NEAR(times[k], expected[k], 1e-15) << k;
}

// 1R rotor without gravity and a constant torque: qdd = tau / I is constant, and the Euler rule
// q += qd dt + 1/2 qdd dt^2 is exact: q(t) = q0 + qd0 t + tau t^2 / (2 I).
TEST(Simulate, ConstantTorqueRotorIsExact) {
  ModelBuilder b("rotor");
  JointSpec j;
  j.name = "spin";
  j.A = JointSpec::RevoluteAxis(Vector3d::UnitZ());
  Matrix3d Ic = Matrix3d::Identity() * 0.05;
  Ic(2, 2) = 0.2;
  b.AddBody(j, SpatialInertia(3.0, Vector3d::Zero(), Ic), "disc");
  const Model model = b.Build();
  Data data(model);
  SimulationOptions opt;
  opt.dt = 0.01;
  opt.steps = 200;
  opt.record_every = 50;
  opt.loads = Loads::NoGravity();
  const double tau0 = 0.6, q0 = 0.2, qd0 = -1.0, I = 0.2;
  for (Integrator integ : {Integrator::kEuler, Integrator::kRK4}) {
    opt.integrator = integ;
    const SimulationResult r =
        Simulate(model, data, Eigen::Matrix<double, 1, 1>(q0), Eigen::Matrix<double, 1, 1>(qd0), opt,
                 [&](double, const VectorXd&, const VectorXd&, VectorXd& tau) { tau[0] = tau0; });
    ASSERT_TRUE(r.ok);
    ASSERT_EQ(r.q.rows(), 5);
    for (int k = 0; k < 5; ++k) {
      const double t = r.t[k];
      EXPECT_NEAR(r.q(k, 0), q0 + qd0 * t + 0.5 * tau0 / I * t * t, 1e-12);
      EXPECT_NEAR(r.qd(k, 0), qd0 + tau0 / I * t, 1e-12);
      EXPECT_NEAR(r.qdd(k, 0), tau0 / I, 1e-12);
    }
  }
}

// A NaN torque stops the run at that step; the records before it are kept.
TEST(Simulate, NonFiniteTorqueStopsWithFailedStep) {
  const Model model = test::PandaLike();
  Data data(model);
  SimulationOptions opt;
  opt.dt = 1e-3;
  opt.steps = 100;
  for (Integrator integ : {Integrator::kEuler, Integrator::kSemiImplicitEuler}) {
    opt.integrator = integ;
    const SimulationResult r = Simulate(model, data, VectorXd::Zero(7), VectorXd::Zero(7), opt,
                                        [](double t, const VectorXd&, const VectorXd&, VectorXd& tau) {
                                          tau.setZero();
                                          if (t > 0.0495) tau[2] = NAN;  // from step 50 on
                                        });
    EXPECT_FALSE(r.ok);
    EXPECT_EQ(r.status, SimulationStatus::kNonFiniteTorque);
    EXPECT_EQ(r.failed_step, 50);
    EXPECT_NE(r.message.find("tau"), std::string::npos) << r.message;
    ASSERT_EQ(r.t.size(), 50u);
    EXPECT_EQ(r.q.rows(), 50);
    EXPECT_EQ(r.qdd.rows(), 50);
    EXPECT_EQ(r.energy.size(), 50u);
    EXPECT_TRUE(r.q.allFinite() && r.qd.allFinite() && r.qdd.allFinite() && r.tau.allFinite());
    EXPECT_DOUBLE_EQ(r.t.back(), 49 * opt.dt);
  }
  // inside an RK4 step (a stage at t + dt/2 sees the NaN): the step that was being taken fails
  opt.integrator = Integrator::kRK4;
  const SimulationResult r = Simulate(model, data, VectorXd::Zero(7), VectorXd::Zero(7), opt,
                                      [](double t, const VectorXd&, const VectorXd&, VectorXd& tau) {
                                        tau.setZero();
                                        if (t > 0.0102 && t < 0.0107) tau[0] = INFINITY;  // t = 10.5 ms
                                      });
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.failed_step, 10);
  EXPECT_EQ(r.t.size(), 11u);  // steps 0..10 recorded (10's record precedes its stages)
}

// A massless moving subtree: a clear failure at step 0, not NaNs.
TEST(Simulate, SingularMassMatrixIsReportedNotOk) {
  ModelBuilder b("massless_leaf");
  JointSpec j1;
  j1.name = "j1";
  j1.A = JointSpec::RevoluteAxis(Vector3d::UnitZ());
  b.AddBody(j1, SpatialInertia(1.0, Vector3d(0.3, 0, 0), Matrix3d::Identity() * 0.01), "heavy");
  JointSpec j2 = j1;
  j2.name = "j2";
  j2.parent = 0;
  b.AddBody(j2, SpatialInertia(0.0, Vector3d::Zero(), Matrix3d::Zero()), "ghost");
  const Model model = b.Build();
  Data data(model);
  SimulationOptions opt;
  opt.steps = 10;
  const SimulationResult r = Simulate(model, data, Eigen::Vector2d(0, 0), Eigen::Vector2d(0, 0), opt, kNoTorque);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.failed_step, 0);
  EXPECT_NE(r.message.find("singular"), std::string::npos) << r.message;
  EXPECT_EQ(r.status, SimulationStatus::kSingular);
  EXPECT_EQ(r.q.rows(), 0);
}

// The singular test is scale-aware: an arm link (I1 about its axis) carrying a light body
// (m = 15 g) that slides tangentially 1e5 m out has M = [[I1 + m r^2, m r], [m r, m]], whose
// pivots about the arm's axis are m and I1 (closed form: the Schur complement of m is exactly
// I1). Against the largest entry of M (1.5e8) the slider's pivot m I1 / (m r^2 + I1) ~ 1e-12 is
// "singular"; against its own subtree it is regular. A massless leaf stays singular.
TEST(Simulate, SingularTestIsScaleAware) {
  const double m = 0.015, I1 = 0.01, r = 1e5;
  ModelBuilder b("far_slider");
  JointSpec j1;
  j1.name = "arm";
  j1.A = JointSpec::RevoluteAxis(Vector3d::UnitZ());
  b.AddBody(j1, SpatialInertia(1.0, Vector3d::Zero(), Matrix3d::Identity() * I1), "arm");  // its mass on the axis
  JointSpec j2;
  j2.name = "slider";
  j2.parent = 0;
  j2.type = JointType::kPrismatic;
  j2.A = JointSpec::PrismaticAxis(Vector3d::UnitY());
  j2.origin = SE3(Matrix3d::Identity(), Vector3d(r, 0, 0));
  b.AddBody(j2, SpatialInertia(m, Vector3d::Zero(), Matrix3d::Zero()), "finger");
  const Model model = b.Build();
  Data data(model);
  const MatrixXd M = MassMatrix(model, data, Eigen::Vector2d(0, 0));
  ASSERT_NEAR(M(0, 0), I1 + m * r * r, 1e-6 * M(0, 0));
  ASSERT_NEAR(std::abs(M(0, 1)), m * r, 1e-9 * m * r);
  ASSERT_NEAR(M(1, 1), m, 1e-12);
  // What a pivot relative to the largest one says: "singular".
  Eigen::LDLT<MatrixXd> ldlt(M);
  EXPECT_LT(ldlt.vectorD().minCoeff(), 1e-12 * ldlt.vectorD().cwiseAbs().maxCoeff());
  EXPECT_TRUE(MassMatrixRegular(M));
  // The massless leaf of SingularMassMatrixIsReportedNotOk: zero inertia about its axis.
  MatrixXd ghost(2, 2);
  ghost << 1.0, 0.0, 0.0, 0.0;
  EXPECT_FALSE(MassMatrixRegular(ghost));
  // A pivot of 1e-13 of its own subtree's inertia is singular, whatever the scale.
  for (double scale : {1e-6, 1.0, 1e6}) {
    MatrixXd near(2, 2);
    near << 1.0, 1.0, 1.0, 1.0 + 1e-13;
    EXPECT_FALSE(MassMatrixRegular(scale * near)) << scale;
    near(1, 1) = 1.0 + 1e-9;
    EXPECT_TRUE(MassMatrixRegular(scale * near)) << scale;
  }
}

TEST(Simulate, RejectsBadArguments) {
  const Model model = test::BookChain();
  Data data(model);
  const VectorXd z = VectorXd::Zero(3);
  auto arg_of = [&](const VectorXd& q, const VectorXd& qd, const SimulationOptions& opt,
                    const TorqueFunction& f = kNoTorque) -> std::string {
    try {
      Simulate(model, data, q, qd, opt, f);
    } catch (const InvalidArgument& e) {
      return e.argument();
    }
    return "";
  };
  SimulationOptions ok;
  ok.steps = 3;
  EXPECT_EQ(arg_of(VectorXd::Zero(2), z, ok), "q");
  EXPECT_EQ(arg_of(z, VectorXd::Constant(3, NAN), ok), "qd");
  SimulationOptions o = ok;
  o.dt = 0;
  EXPECT_EQ(arg_of(z, z, o), "dt");
  o = ok;
  o.dt = INFINITY;
  EXPECT_EQ(arg_of(z, z, o), "dt");
  o = ok;
  o.steps = -1;
  EXPECT_EQ(arg_of(z, z, o), "steps");
  o = ok;
  o.record_every = 0;
  EXPECT_EQ(arg_of(z, z, o), "record_every");
  o = ok;
  o.loads.f_tip[4] = NAN;
  EXPECT_EQ(arg_of(z, z, o), "f_tip");
  EXPECT_EQ(arg_of(z, z, ok, [](double, const VectorXd&, const VectorXd&, VectorXd& tau) { tau.resize(2); }), "tau");
  // steps = 0: only the initial state
  const SimulationResult r0 = Simulate(model, data, z, z, [] {
    SimulationOptions s;
    s.steps = 0;
    return s;
  }(), kNoTorque);
  EXPECT_TRUE(r0.ok);
  EXPECT_EQ(r0.q.rows(), 1);
}

// ignore is the book's equations (8.5) bit for bit: a hand-written loop of ForwardDynamics and the
// integrator formulas (RK4 written out) gives exactly the recorded states, with a tip wrench.
TEST(Simulate, IgnoreIsTheEquationsBitForBit) {
  const Model model = test::AxisTree(6, 21, true);
  Data data(model), ref(model);
  std::mt19937 rng(8);
  const VectorXd q0 = test::RandomVector(6, rng, 1.0), qd0 = test::RandomVector(6, rng, 0.5);
  auto torque = [](double t, const VectorXd& q, const VectorXd& qd, VectorXd& tau) {
    tau = -3.0 * q - 0.2 * qd;
    tau[1] += std::cos(7 * t);
  };
  for (Integrator integ : {Integrator::kEuler, Integrator::kSemiImplicitEuler, Integrator::kRK4}) {
    SimulationOptions opt;
    opt.dt = 2e-3;
    opt.steps = 60;
    opt.integrator = integ;
    opt.joint_limits = JointLimitMode::kIgnore;
    opt.loads = Loads::Of(model);
    opt.loads.f_tip << 0.3, -0.1, 0.2, 2.0, -1.0, 0.5;
    const SimulationResult r = Simulate(model, data, q0, qd0, opt, torque);
    ASSERT_TRUE(r.ok);
    VectorXd q = q0, qd = qd0, tau(6);
    auto f = [&](double t, const VectorXd& x, const VectorXd& v) -> VectorXd {
      torque(t, x, v, tau);
      return ForwardDynamics(model, ref, x, v, tau, opt.loads);
    };
    for (int k = 0; k <= opt.steps; ++k) {
      ASSERT_EQ((r.q.row(k).transpose() - q).cwiseAbs().maxCoeff(), 0.0) << IntegratorName(integ) << " " << k;
      ASSERT_EQ((r.qd.row(k).transpose() - qd).cwiseAbs().maxCoeff(), 0.0) << k;
      const double t = k * opt.dt, dt = opt.dt;
      const VectorXd a = f(t, q, qd);
      ASSERT_EQ((r.qdd.row(k).transpose() - a).cwiseAbs().maxCoeff(), 0.0) << k;
      if (integ == Integrator::kEuler) {
        q += dt * qd + (0.5 * dt * dt) * a;
        qd += dt * a;
      } else if (integ == Integrator::kSemiImplicitEuler) {
        qd += dt * a;
        q += dt * qd;
      } else {
        const VectorXd k1q = qd, k1v = a;
        const VectorXd k2q = qd + (0.5 * dt) * k1v, k2v = f(t + 0.5 * dt, q + (0.5 * dt) * k1q, k2q);
        const VectorXd k3q = qd + (0.5 * dt) * k2v, k3v = f(t + 0.5 * dt, q + (0.5 * dt) * k2q, k3q);
        const VectorXd k4q = qd + dt * k3v, k4v = f(t + dt, q + dt * k3q, k4q);
        q += (dt / 6) * (k1q + 2 * k2q + 2 * k3q + k4q);
        qd += (dt / 6) * (k1v + 2 * k2v + 2 * k3v + k4v);
      }
    }
  }
}

// dynamics: aba and newton_euler (the book's n + 1 ID calls and a Cholesky solve) agree to
// 1e-10 over a run, records and energies.
TEST(Simulate, DynamicsMethodsAgree) {
  const Model model = test::PandaWithLimits(0.1);
  Data data(model);
  VectorXd q0(9);
  q0 << 0.3, 0.5, -0.4, -1.2, 0.2, 1.6, 0.8, 0.02, 0.02;
  SimulationOptions opt;
  opt.dt = 1e-3;
  opt.steps = 1500;
  opt.integrator = Integrator::kRK4;
  opt.loads = Loads::Of(model);
  opt.loads.f_tip << 0.1, 0, 0, 0, 0, 2.0;
  opt.joint_limits = JointLimitMode::kEnforce;  // through the stops too
  const SimulationResult a = Simulate(model, data, q0, VectorXd::Zero(9), opt, {});
  opt.dynamics = DynamicsMethod::kNewtonEuler;
  const SimulationResult b = Simulate(model, data, q0, VectorXd::Zero(9), opt, {});
  ASSERT_TRUE(a.ok && b.ok);
  ASSERT_EQ(a.q.rows(), b.q.rows());
  EXPECT_LT((a.q - b.q).cwiseAbs().maxCoeff(), 1e-10);
  EXPECT_LT((a.qd - b.qd).cwiseAbs().maxCoeff(), 1e-10);
  EXPECT_LT((a.qdd - b.qdd).cwiseAbs().maxCoeff(), 1e-10 * std::max(1.0, a.qdd.cwiseAbs().maxCoeff()));
  for (size_t k = 0; k < a.energy.size(); ++k) EXPECT_NEAR(a.energy[k], b.energy[k], 1e-10) << k;
  EXPECT_EQ(a.events.size(), b.events.size());
  EXPECT_EQ(ParseDynamicsMethod("newton_euler"), DynamicsMethod::kNewtonEuler);
  EXPECT_THROW(ParseDynamicsMethod("crba"), InvalidArgument);
}

// The energy account: mr_example (the book's chain) at dt = 0.05 with Euler gains energy from
// nothing and is flagged; the same 5 s with RK4 at dt = 1e-3 is not, and its mismatch is tiny.
TEST(Simulate, EnergyBalanceFlagsEulerDrift) {
  const Model model = test::BookChain();
  Data data(model);
  SimulationOptions opt;
  opt.loads = Loads::Of(model);
  opt.dt = 0.05;
  opt.steps = 100;
  const SimulationResult euler = Simulate(model, data, VectorXd::Zero(3), VectorXd::Zero(3), opt, {});
  ASSERT_TRUE(euler.ok);
  const EnergyBalance& e = euler.energy_balance;
  EXPECT_GT(e.end - e.start, 10.0);  // gained energy without any work
  EXPECT_EQ(e.work_applied, 0.0);
  EXPECT_NEAR(e.mismatch, e.end - e.start, 1e-12);
  EXPECT_TRUE(e.drift()) << e.mismatch << " of " << e.scale;
  opt.dt = 1e-3;
  opt.steps = 5000;
  opt.integrator = Integrator::kRK4;
  const SimulationResult rk4 = Simulate(model, data, VectorXd::Zero(3), VectorXd::Zero(3), opt, {});
  EXPECT_FALSE(rk4.energy_balance.drift());
  EXPECT_LT(std::abs(rk4.energy_balance.mismatch), 1e-6 * rk4.energy_balance.scale);
  EXPECT_GT(rk4.energy_balance.scale, 1.0);
}

// Work in, losses out: a driven, damped, Coulomb-rubbing Panda with a tip wrench (RK4, fine
// step): E_end - E_start = W_applied - W_tip - losses to 1e-5 of the energy moved; the losses
// are positive and the tip does work.
TEST(Simulate, EnergyBalanceAccountsWorkAndLosses) {
  const Model model = test::PandaLike(0.6, 0.2);
  Data data(model);
  SimulationOptions opt;
  opt.dt = 5e-4;
  opt.steps = 3000;
  opt.integrator = Integrator::kRK4;
  opt.loads = Loads::Of(model);
  opt.loads.f_tip << 0.2, -0.1, 0.3, 3.0, -2.0, 1.0;
  std::mt19937 rng(9);
  const VectorXd q0 = test::RandomVector(7, rng, 1.0), qd0 = test::RandomVector(7, rng, 1.0);
  auto torque = [](double t, const VectorXd&, const VectorXd&, VectorXd& tau) {
    for (int i = 0; i < 7; ++i) tau[i] = 2.0 * std::sin(3 * t + i);
  };
  const SimulationResult r = Simulate(model, data, q0, qd0, opt, torque);
  ASSERT_TRUE(r.ok) << r.message;
  const EnergyBalance& b = r.energy_balance;
  EXPECT_GT(b.loss_friction, 0.1);
  EXPECT_GT(std::abs(b.work_tip), 0.01);
  EXPECT_GT(std::abs(b.work_applied), 0.1);
  EXPECT_EQ(b.loss_impacts, 0.0);
  EXPECT_LT(std::abs(b.mismatch), 1e-5 * b.scale) << b.mismatch << " of " << b.scale;
  // a wrong sign of the tip work would not balance
  EXPECT_GT(std::abs((b.end - b.start) - (b.work_applied + b.work_tip - b.loss_friction)), 100 * std::abs(b.mismatch));
  // a passive damped run: the energy lost is the friction loss
  const SimulationResult p = Simulate(model, data, q0, qd0, opt, {});
  EXPECT_NEAR(p.energy_balance.start - p.energy_balance.end - p.energy_balance.work_tip, p.energy_balance.loss_friction,
              1e-5 * p.energy_balance.scale);
}

// A blow-up is a divergence (with the step and the energy before), not a singular mass matrix.
TEST(Simulate, BlowUpIsReportedAsDivergence) {
  const Model model = test::BookChain();
  Data data(model);
  SimulationOptions opt;
  opt.loads = Loads::Of(model);
  opt.dt = 0.5;
  opt.steps = 40;
  const SimulationResult r = Simulate(model, data, VectorXd::Zero(3), VectorXd::Zero(3), opt, {});
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.status, SimulationStatus::kDiverged);
  EXPECT_STREQ(SimulationStatusName(r.status), "diverged");
  EXPECT_GT(r.failed_step, 0);
  EXPECT_NE(r.message.find("diverged at step " + std::to_string(r.failed_step)), std::string::npos) << r.message;
  EXPECT_EQ(r.message.find("singular"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("rk4"), std::string::npos) << r.message;  // the default integrator is euler
  EXPECT_NE(r.failed_quantity.find("the fastest joint was"), std::string::npos) << r.failed_quantity;
  EXPECT_NE(r.advice.find("smaller dt (e.g. 0.05 s)"), std::string::npos) << r.advice;
  EXPECT_NE(r.message.find(r.advice), std::string::npos) << r.message;
  EXPECT_TRUE(std::isfinite(r.energy_before_failure));
  EXPECT_EQ(r.energy_before_failure, r.energy.back());  // every step is recorded here
}

// The progress callback sees the steps done; returning false cancels and keeps the records.
TEST(Simulate, ProgressAndCancel) {
  const Model model = test::BookChain();
  Data data(model);
  SimulationOptions opt;
  opt.loads = Loads::Of(model);
  opt.steps = 1000;
  opt.progress_every = 100;
  std::vector<int> seen;
  opt.progress = [&](int done) {
    seen.push_back(done);
    return done < 300;
  };
  const SimulationResult r = Simulate(model, data, VectorXd::Zero(3), VectorXd::Zero(3), opt, {});
  EXPECT_EQ(seen, (std::vector<int>{100, 200, 300}));
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.status, SimulationStatus::kCancelled);
  EXPECT_EQ(r.failed_step, 300);
  EXPECT_EQ(r.q.rows(), 301);  // states 0..300
  EXPECT_NE(r.message.find("cancelled"), std::string::npos);
  opt.progress = [](int) { return true; };
  EXPECT_TRUE(Simulate(model, data, VectorXd::Zero(3), VectorXd::Zero(3), opt, {}).ok);
}

// InverseDynamicsTrajectory row k == InverseDynamics(row k).
TEST(Trajectories, InverseDynamicsTrajectoryRowByRow) {
  const Model model = test::BookChain();
  Data data(model);
  std::mt19937 rng(4);
  const int N = 6;
  MatrixXd th(N, 3), dth(N, 3), ddth(N, 3), Ftip(N, 6);
  for (int k = 0; k < N; ++k) {
    th.row(k) = test::RandomVector(3, rng, 2).transpose();
    dth.row(k) = test::RandomVector(3, rng, 1).transpose();
    ddth.row(k) = test::RandomVector(3, rng, 3).transpose();
    Ftip.row(k) = test::RandomVector(6, rng, 2).transpose();
  }
  const Vector3d g(0, 0, -9.8);
  const MatrixXd taumat = InverseDynamicsTrajectory(model, data, th, dth, ddth, g, Ftip);
  ASSERT_EQ(taumat.rows(), N);
  ASSERT_EQ(taumat.cols(), 3);
  for (int k = 0; k < N; ++k) {
    Loads loads;
    loads.gravity = g;
    loads.f_tip = Ftip.row(k).transpose();
    const VectorXd tau = InverseDynamics(model, data, th.row(k).transpose(), dth.row(k).transpose(),
                                         ddth.row(k).transpose(), loads);
    EXPECT_LT((taumat.row(k).transpose() - tau).cwiseAbs().maxCoeff(), 1e-12);
  }
  try {
    InverseDynamicsTrajectory(model, data, th, dth.topRows(N - 1), ddth, g, Ftip);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.argument(), "dthetamat");
  }
  try {
    InverseDynamicsTrajectory(model, data, th, dth, ddth, g, Ftip.leftCols(3));
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.argument(), "Ftipmat");
  }
}

// ForwardDynamicsTrajectory with intRes = 1 is q_{k+1} = Euler(q_k, FD(q_k, tau_k)); feeding its
// accelerations (qd_{k+1} - qd_k) / dt back through InverseDynamicsTrajectory returns taumat.
TEST(Trajectories, ForwardThenInverseRoundTrip) {
  const Model model = test::BookChain();
  Data data(model);
  const int N = 8;
  MatrixXd taumat(N, 3), Ftip(N, 6);
  for (int k = 0; k < N; ++k) {
    taumat.row(k) << 3.0 + 0.2 * k, -6.0 + 1.5 * k, -5.0 + 0.6 * k;
    Ftip.row(k) << 1, 1, 1, 1, 1, 1;
  }
  const Vector3d g(0, 0, -9.8);
  const double dt = 0.01;
  MatrixXd thetamat, dthetamat;
  ForwardDynamicsTrajectory(model, data, Eigen::Vector3d(0.1, 0.1, 0.1), Eigen::Vector3d(0.1, 0.2, 0.3), taumat, g,
                            Ftip, dt, 1, thetamat, dthetamat);
  ASSERT_EQ(thetamat.rows(), N);
  EXPECT_EQ((thetamat.row(0) - Eigen::RowVector3d(0.1, 0.1, 0.1)).cwiseAbs().maxCoeff(), 0.0);
  const MatrixXd ddth = (dthetamat.bottomRows(N - 1) - dthetamat.topRows(N - 1)) / dt;
  const MatrixXd tau_back = InverseDynamicsTrajectory(model, data, thetamat.topRows(N - 1), dthetamat.topRows(N - 1),
                                                      ddth, g, Ftip.topRows(N - 1));
  EXPECT_LT((tau_back - taumat.topRows(N - 1)).cwiseAbs().maxCoeff(), 1e-9);

  // intRes substeps: the same as intRes times more rows of a repeated torque
  MatrixXd th8, dth8;
  ForwardDynamicsTrajectory(model, data, Eigen::Vector3d(0.1, 0.1, 0.1), Eigen::Vector3d(0.1, 0.2, 0.3), taumat, g,
                            Ftip, dt, 4, th8, dth8);
  MatrixXd tau_fine(4 * (N - 1) + 1, 3), F_fine(4 * (N - 1) + 1, 6);
  for (int k = 0; k < tau_fine.rows(); ++k) {
    tau_fine.row(k) = taumat.row(std::min(k / 4, N - 1));
    F_fine.row(k) = Ftip.row(std::min(k / 4, N - 1));
  }
  MatrixXd thf, dthf;
  ForwardDynamicsTrajectory(model, data, Eigen::Vector3d(0.1, 0.1, 0.1), Eigen::Vector3d(0.1, 0.2, 0.3), tau_fine, g,
                            F_fine, dt / 4, 1, thf, dthf);
  for (int k = 0; k < N; ++k) EXPECT_LT((th8.row(k) - thf.row(4 * k)).cwiseAbs().maxCoeff(), 1e-13) << k;

  try {
    ForwardDynamicsTrajectory(model, data, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), taumat, g, Ftip, dt, 0,
                              thetamat, dthetamat);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.argument(), "intRes");
  }
  try {
    ForwardDynamicsTrajectory(model, data, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), taumat.leftCols(2), g,
                              Ftip, dt, 1, thetamat, dthetamat);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.argument(), "taumat");
  }
}

// ---- mimic joints: the coupled run over the independent coordinates ----

// The mimic tree (mimic_models.hpp) with viscous damping on three full joints.
Model DampedMimicTree() {
  Model model = test::RandomTree(7, 11);
  model.joints[0].damping = 0.1;
  model.joints[2].damping = 0.3;  // a mimic of j1 (m = -0.7)
  model.joints[6].damping = 0.2;  // a mimic of j5 (m = 2)
  return model;
}

// qdd of the coupled system written out with the dense G and the full tree's algorithms:
//   qdd = (G^T M_full(q_full) G)^-1 (tau - G^T (b_full(q_full, qd_full) + D qd_full))
VectorXd CoupledQddByHand(const Model& model, Data& full, const MatrixXd& G, const VectorXd& o, const Loads& loads,
                          const VectorXd& q, const VectorXd& qd, const VectorXd& tau) {
  const VectorXd qf = G * q + o, qdf = G * qd;
  VectorXd damping(model.dof());
  for (int k = 0; k < model.dof(); ++k) damping[k] = model.joints[k].damping;
  const VectorXd b = InverseDynamics(model, full, qf, qdf, VectorXd::Zero(model.dof()), loads);
  const MatrixXd M = G.transpose() * MassMatrix(model, full, qf) * G;
  return M.llt().solve(tau - G.transpose() * (b + damping.cwiseProduct(qdf)));
}

// The coupled run is the reduced ODE: RK4 by hand on (q, qd) with CoupledQddByHand, the energy
// the full tree's at (G q + o, G qd); a driven, damped run with a tip wrench balances its energy.
TEST(SimulateCoupled, IsTheReducedOdeByHand) {
  const Model model = DampedMimicTree();
  const JointCoupling coupling(model, test::TreeMimics());
  const MatrixXd G = test::TreeMimicG();
  const VectorXd o = test::TreeMimicOffset();
  CoupledData cd(model, coupling);
  SimulationOptions opt;
  opt.dt = 1e-3;
  opt.steps = 400;
  opt.integrator = Integrator::kRK4;
  opt.loads = Loads::Of(model);
  opt.loads.f_tip << 0.1, -0.2, 0.05, 1.0, 0.5, -0.5;
  const auto tau_of = [](double t) { return Eigen::Vector3d(std::sin(2 * t), 0.5 * std::cos(3 * t), -0.3); };
  const TorqueFunction torque = [&](double t, const VectorXd&, const VectorXd&, VectorXd& tau) { tau = tau_of(t); };
  const Eigen::Vector3d q0(0.3, -0.4, 0.8), qd0(0.5, -0.2, 0.1);
  const SimulationResult r = Simulate(model, coupling, cd, q0, qd0, opt, torque);
  ASSERT_TRUE(r.ok) << r.message;
  ASSERT_EQ(r.q.cols(), 3);
  ASSERT_EQ(r.q.rows(), 401);

  Data full(model);
  Loads loads = opt.loads;
  loads.tip_frame = model.tip_frame;
  const auto f = [&](double t, const VectorXd& q, const VectorXd& qd) {
    return CoupledQddByHand(model, full, G, o, loads, q, qd, tau_of(t));
  };
  VectorXd q = q0, qd = qd0;
  const double h = opt.dt;
  for (int k = 0; k <= opt.steps; ++k) {
    const double scale = std::max(1.0, q.norm());
    EXPECT_LT((r.q.row(k).transpose() - q).norm(), 1e-11 * scale) << "record " << k;
    EXPECT_LT((r.qd.row(k).transpose() - qd).norm(), 1e-10 * std::max(1.0, qd.norm())) << "record " << k;
    const double E = KineticEnergy(model, full, G * q + o, G * qd) + PotentialEnergy(model, full, G * q + o, loads.gravity);
    EXPECT_NEAR(r.energy[k], E, 1e-11 * std::max(1.0, std::abs(E))) << "record " << k;
    const double t = k * h;
    const VectorXd k1v = f(t, q, qd);
    const VectorXd q2 = q + 0.5 * h * qd, v2 = qd + 0.5 * h * k1v, k2v = f(t + 0.5 * h, q2, v2);
    const VectorXd q3 = q + 0.5 * h * v2, v3 = qd + 0.5 * h * k2v, k3v = f(t + 0.5 * h, q3, v3);
    const VectorXd q4 = q + h * v3, v4 = qd + h * k3v, k4v = f(t + h, q4, v4);
    q += h / 6 * (qd + 2 * v2 + 2 * v3 + v4);
    qd += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
  }
  // The balance's trapezoid quadrature of the powers is second order in dt: 1e-7 of the energy
  // moved at this dt, far below the friction loss and the tip's work it accounts for.
  const EnergyBalance& b = r.energy_balance;
  EXPECT_LT(std::abs(b.mismatch), 1e-6 * b.scale) << b.mismatch << " of " << b.scale;
  EXPECT_GT(b.loss_friction, 1000 * std::abs(b.mismatch));
  EXPECT_GT(std::abs(b.work_tip), 100 * std::abs(b.mismatch));
}

// Under enforce every full joint's own position limits hold through q_full = G q + o: j2 =
// -0.7 j1 + 0.2 in [-0.5, 0.5] stops j1 at 1 (its own limit is 2); the stop is an event of
// coordinate 1; q0 outside a mimic's range is refused naming the independent joint.
TEST(SimulateCoupled, EveryJointsLimitsHoldThroughTheCoupling) {
  Model model = test::RandomTree(7, 11);
  for (Joint& j : model.joints) j.limits = {-2.0, 2.0, 100.0, 1e6};
  model.joints[2].limits = {-0.5, 0.5, 100.0, 1e6};
  const JointCoupling coupling(model, test::TreeMimics());
  const MatrixXd G = test::TreeMimicG();
  const VectorXd o = test::TreeMimicOffset();
  CoupledData cd(model, coupling);
  SimulationOptions opt;
  opt.dt = 1e-3;
  opt.steps = 1500;
  opt.integrator = Integrator::kRK4;
  opt.loads = Loads::Of(model);
  opt.loads.gravity.setZero();
  opt.joint_limits = JointLimitMode::kEnforce;
  const TorqueFunction push = [](double, const VectorXd&, const VectorXd&, VectorXd& tau) { tau << 0, 20, 0; };
  const SimulationResult r = Simulate(model, coupling, cd, VectorXd::Zero(3), VectorXd::Zero(3), opt, push);
  ASSERT_TRUE(r.ok) << r.message;
  for (Eigen::Index k = 0; k < r.q.rows(); ++k) {
    const VectorXd qf = G * r.q.row(k).transpose() + o;
    for (int j = 0; j < 7; ++j) {
      EXPECT_GE(qf[j], model.joints[j].limits.lower - 1e-12) << "record " << k << " joint " << j;
      EXPECT_LE(qf[j], model.joints[j].limits.upper + 1e-12) << "record " << k << " joint " << j;
    }
  }
  EXPECT_NEAR(r.q(r.q.rows() - 1, 1), 1.0, 1e-9);  // at j2's stop, not j1's own (2)
  bool stop_of_1 = false;
  for (const LimitEvent& e : r.events) stop_of_1 = stop_of_1 || (e.joint == 1 && e.kind == LimitEventKind::kPosition);
  EXPECT_TRUE(stop_of_1);
  try {
    Simulate(model, coupling, cd, Eigen::Vector3d(0, 1.2, 0), VectorXd::Zero(3), opt, push);
    FAIL() << "no throw";
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.argument(), "q");
    EXPECT_NE(std::string(e.what()).find("'j1'"), std::string::npos) << e.what();
  }
}

// The identity coupling is the plain run, bit for bit (ABA, not the coupled Cholesky).
TEST(SimulateCoupled, IdentityCouplingIsThePlainRun) {
  const Model model = test::RandomTree(5, 4);
  const JointCoupling identity(model.dof());
  CoupledData cd(model, identity);
  Data data(model);
  SimulationOptions opt;
  opt.steps = 200;
  opt.integrator = Integrator::kRK4;
  opt.loads = Loads::Of(model);
  std::mt19937 rng(5);
  const VectorXd q0 = test::RandomVector(5, rng), qd0 = test::RandomVector(5, rng);
  const SimulationResult a = Simulate(model, identity, cd, q0, qd0, opt, kNoTorque);
  const SimulationResult b = Simulate(model, data, q0, qd0, opt, kNoTorque);
  EXPECT_TRUE(a.q == b.q);
  EXPECT_TRUE(a.qd == b.qd);
  EXPECT_EQ(a.energy, b.energy);
  try {
    Simulate(model, identity, cd, VectorXd::Zero(4), qd0, opt, kNoTorque);
    FAIL() << "no throw";
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.argument(), "q");
  }
}

}  // namespace
}  // namespace chaindyn
