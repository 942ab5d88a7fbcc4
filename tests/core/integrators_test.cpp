#include "core/integrators.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace chaindyn {
namespace {

// q <- q + qd dt + 1/2 qdd dt^2;  qd <- qd + qdd dt, entry by entry.
TEST(Integrators, EulerStepIsTheFormula) {
  VectorXd q(3), qd(3), qdd(3);
  q << 0.1, -2.0, 3.5;
  qd << 1.5, 0.25, -4.0;
  qdd << -9.81, 3.0, 0.5;
  const double dt = 0.013;
  const VectorXd q0 = q, qd0 = qd;
  EulerStep(q, qd, qdd, dt);
  for (int i = 0; i < 3; ++i) {
    EXPECT_DOUBLE_EQ(q[i], q0[i] + qd0[i] * dt + 0.5 * qdd[i] * dt * dt);
    EXPECT_DOUBLE_EQ(qd[i], qd0[i] + qdd[i] * dt);
  }
}

// Constant acceleration: the Euler rule with the 1/2 qdd dt^2 term is exact,
// q(t) = q0 + qd0 t + 1/2 a t^2 after any number of steps.
TEST(Integrators, EulerStepIsExactForConstantAcceleration) {
  VectorXd q(2), qd(2), a(2);
  q << 1.0, -0.5;
  qd << 0.3, 2.0;
  a << -9.81, 1.25;
  const VectorXd q0 = q, qd0 = qd;
  const double dt = 0.01;
  for (int k = 0; k < 100; ++k) EulerStep(q, qd, a, dt);
  const double t = 1.0;
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(q[i], q0[i] + qd0[i] * t + 0.5 * a[i] * t * t, 1e-12);
    EXPECT_NEAR(qd[i], qd0[i] + a[i] * t, 1e-12);
  }
}

// qd <- qd + qdd dt;  q <- q + qd_new dt.
TEST(Integrators, SemiImplicitEulerStepIsTheFormula) {
  VectorXd q(2), qd(2), qdd(2);
  q << 0.4, 1.0;
  qd << -1.0, 2.0;
  qdd << 3.0, -0.5;
  const double dt = 0.02;
  const VectorXd q0 = q, qd0 = qd;
  SemiImplicitEulerStep(q, qd, qdd, dt);
  for (int i = 0; i < 2; ++i) {
    EXPECT_DOUBLE_EQ(qd[i], qd0[i] + qdd[i] * dt);
    EXPECT_DOUBLE_EQ(q[i], q0[i] + (qd0[i] + qdd[i] * dt) * dt);
  }
}

TEST(Integrators, ParseAndName) {
  for (Integrator i : {Integrator::kEuler, Integrator::kSemiImplicitEuler, Integrator::kRK4})
    EXPECT_EQ(ParseIntegrator(IntegratorName(i)), i);
  EXPECT_STREQ(IntegratorName(Integrator::kRK4), "rk4");
  EXPECT_EQ(ParseIntegrator("semi_implicit_euler"), Integrator::kSemiImplicitEuler);
  for (const char* bad : {"", "RK4", "euler ", "verlet"}) {
    try {
      ParseIntegrator(bad);
      ADD_FAILURE() << bad;
    } catch (const InvalidArgument& e) {
      EXPECT_EQ(e.argument(), "integrator");
    }
  }
}

TEST(Integrators, RejectBadArguments) {
  VectorXd q(3), qd(2), qdd(3), qd3(3), qdd2(2);
  q.setZero(), qd.setZero(), qdd.setZero(), qd3.setZero(), qdd2.setZero();
  auto arg_of = [](auto&& f) -> std::string {
    try {
      f();
    } catch (const InvalidArgument& e) {
      return e.argument();
    }
    return "";
  };
  EXPECT_EQ(arg_of([&] { EulerStep(q, qd, qdd, 0.1); }), "qd");
  EXPECT_EQ(arg_of([&] { EulerStep(q, qd3, qdd2, 0.1); }), "qdd");
  EXPECT_EQ(arg_of([&] { EulerStep(q, qd3, qdd, 0.0); }), "dt");
  EXPECT_EQ(arg_of([&] { EulerStep(q, qd3, qdd, NAN); }), "dt");
  EXPECT_EQ(arg_of([&] { SemiImplicitEulerStep(q, qd3, qdd, -1.0); }), "dt");
}

// The harmonic oscillator qdd = -w^2 q (exact: q = cos(w t), qd = -w sin(w t)): one RK4 step has
// a local error O(dt^5), so over a fixed time the error falls ~16x when dt halves.
class Oscillator : public StateDerivative {
 public:
  explicit Oscillator(double w) : w2(w * w) {}
  bool Acceleration(double t, const VectorXd& q, const VectorXd&, VectorXd& qdd) override {
    times.push_back(t);
    qdd = -w2 * q;
    return true;
  }
  double w2;
  std::vector<double> times;
};

double Rk4Error(double dt, double T, double w) {
  Oscillator f(w);
  Rk4Workspace ws(1);
  VectorXd q(1), qd(1), qdd(1);
  q << 1.0;
  qd << 0.0;
  const int steps = static_cast<int>(std::lround(T / dt));
  for (int k = 0; k < steps; ++k) {
    f.Acceleration(k * dt, q, qd, qdd);
    EXPECT_TRUE(Rk4Step(q, qd, qdd, k * dt, dt, f, ws));
  }
  return std::abs(q[0] - std::cos(w * T)) + std::abs(qd[0] + w * std::sin(w * T));
}

TEST(Integrators, Rk4IsFourthOrder) {
  const double e1 = Rk4Error(0.02, 2.0, 3.0), e2 = Rk4Error(0.01, 2.0, 3.0);
  EXPECT_GT(e1 / e2, 14.0);
  EXPECT_LT(e1 / e2, 18.0);
  EXPECT_LT(e2, 1e-6);
}

// The stages are asked at t, t + dt/2 (twice) and t + dt; a failing stage leaves the state alone.
TEST(Integrators, Rk4StagesAndFailure) {
  Oscillator f(1.0);
  Rk4Workspace ws(1);
  VectorXd q(1), qd(1), qdd(1);
  q << 0.4;
  qd << -0.2;
  qdd << -0.4;
  ASSERT_TRUE(Rk4Step(q, qd, qdd, 1.0, 0.1, f, ws));
  EXPECT_EQ(f.times, (std::vector<double>{1.05, 1.05, 1.1}));
  struct Failing : StateDerivative {
    bool Acceleration(double, const VectorXd&, const VectorXd&, VectorXd&) override { return false; }
  } failing;
  const VectorXd q0 = q, qd0 = qd;
  EXPECT_FALSE(Rk4Step(q, qd, qdd, 0.0, 0.1, failing, ws));
  EXPECT_EQ(q, q0);
  EXPECT_EQ(qd, qd0);
  Rk4Workspace small(2);
  EXPECT_THROW(Rk4Step(q, qd, qdd, 0.0, 0.1, f, small), InvalidArgument);
}

// Step() is the named step functions, bit for bit.
TEST(Integrators, StepDispatches) {
  Oscillator f(2.0);
  Rk4Workspace ws(2);
  VectorXd q(2), qd(2), qdd(2);
  q << 0.3, -1.0;
  qd << 0.5, 0.25;
  qdd << -1.2, 4.0;
  VectorXd qa = q, qda = qd, qb = q, qdb = qd;
  Step(Integrator::kEuler, qa, qda, qdd, 0.0, 0.01, f, ws);
  EulerStep(qb, qdb, qdd, 0.01);
  EXPECT_EQ(qa, qb);
  EXPECT_EQ(qda, qdb);
  qa = q, qda = qd, qb = q, qdb = qd;
  Step(Integrator::kSemiImplicitEuler, qa, qda, qdd, 0.0, 0.01, f, ws);
  SemiImplicitEulerStep(qb, qdb, qdd, 0.01);
  EXPECT_EQ(qa, qb);
  EXPECT_EQ(qda, qdb);
  qa = q, qda = qd, qb = q, qdb = qd;
  Step(Integrator::kRK4, qa, qda, qdd, 0.0, 0.01, f, ws);
  Rk4Step(qb, qdb, qdd, 0.0, 0.01, f, ws);
  EXPECT_EQ(qa, qb);
  EXPECT_EQ(qda, qdb);
}

}  // namespace
}  // namespace chaindyn
