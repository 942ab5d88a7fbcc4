#include "core/integrators.hpp"

#include <gtest/gtest.h>

#include <cmath>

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

}  // namespace
}  // namespace chaindyn
