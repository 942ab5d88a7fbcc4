#include "core/time_optimal.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <functional>
#include <random>

#include "core/data.hpp"
#include "core/inverse_dynamics.hpp"
#include "dyn_robots.hpp"
#include "test_robots.hpp"

namespace chaindyn {
namespace {

std::string ArgumentOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InvalidArgument& e) { return e.argument(); }
  return "no throw";
}

// ---- the spline ----

TEST(CubicSplinePath, InterpolatesIsC2AndNatural) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(-2, 2);
  MatrixXd wp(6, 3);
  for (int k = 0; k < 6; ++k)
    for (int j = 0; j < 3; ++j) wp(k, j) = U(rng);
  const CubicSplinePath path(wp);
  EXPECT_EQ(path.dof(), 3);
  VectorXd q(3), d(3), dd(3), qa(3), da(3), dda(3), qb(3), db(3), ddb(3);
  // through every waypoint at s_k = k / 5
  for (int k = 0; k < 6; ++k) {
    path.Evaluate(k / 5.0, q, d, dd);
    EXPECT_LT((q - wp.row(k).transpose()).norm(), 1e-14) << k;
  }
  // natural ends
  path.Evaluate(0, q, d, dd);
  EXPECT_LT(dd.norm(), 1e-13);
  path.Evaluate(1, q, d, dd);
  EXPECT_LT(dd.norm(), 1e-13);
  // C2 at the interior knots: both sides agree in value, slope and curvature
  const double e = 1e-9;
  for (int k = 1; k < 5; ++k) {
    path.Evaluate(k / 5.0 - e, qa, da, dda);
    path.Evaluate(k / 5.0 + e, qb, db, ddb);
    EXPECT_LT((qa - qb).norm(), 1e-7);
    EXPECT_LT((da - db).norm(), 1e-6);
    EXPECT_LT((dda - ddb).norm(), 1e-5);  // theta''' * 2e-9
  }
  // derivatives against central differences
  const double h = 1e-6;
  for (double s = 0.013; s < 1; s += 0.071) {
    path.Evaluate(s, q, d, dd);
    path.Evaluate(s + h, qb, db, ddb);
    path.Evaluate(s - h, qa, da, dda);
    EXPECT_LT((d - (qb - qa) / (2 * h)).norm(), 1e-7) << s;
    EXPECT_LT((dd - (db - da) / (2 * h)).norm(), 1e-6) << s;
  }
  // two waypoints: the straight line
  const CubicSplinePath line(wp.topRows(2));
  const StraightJointPath straight(wp.row(0).transpose(), wp.row(1).transpose());
  for (double s : {0.0, 0.3, 0.77, 1.0}) {
    line.Evaluate(s, q, d, dd);
    straight.Evaluate(s, qa, da, dda);
    EXPECT_LT((q - qa).norm(), 1e-14);
    EXPECT_LT((d - da).norm(), 1e-14);
    EXPECT_EQ(dd.norm(), 0.0);
  }
}

TEST(CubicSplinePath, NonUniformKnotsReproduceACubic) {
  // a natural spline reproduces a straight line exactly, whatever the knots
  const Eigen::Vector4d knots(0, 0.1, 0.55, 1);
  MatrixXd wp(4, 1);
  for (int k = 0; k < 4; ++k) wp(k, 0) = 2 - 3 * knots[k];
  const CubicSplinePath path(wp, knots);
  VectorXd q(1), d(1), dd(1);
  for (double s = 0; s <= 1; s += 0.05) {
    path.Evaluate(s, q, d, dd);
    EXPECT_NEAR(q[0], 2 - 3 * s, 1e-14);
    EXPECT_NEAR(d[0], -3, 1e-13);
    EXPECT_NEAR(dd[0], 0, 1e-12);
  }
  EXPECT_EQ(ArgumentOf([&] { CubicSplinePath(wp, Eigen::Vector4d(0, 0.5, 0.5, 1)); }), "knots");
  EXPECT_EQ(ArgumentOf([&] { CubicSplinePath(wp, Eigen::Vector4d(0.1, 0.2, 0.5, 1)); }), "knots");
  EXPECT_EQ(ArgumentOf([&] { CubicSplinePath(wp.topRows(1)); }), "waypoints");
  MatrixXd bad = wp;
  bad(2, 0) = NAN;
  EXPECT_EQ(ArgumentOf([&] { CubicSplinePath{bad}; }), "waypoints");
}

// ---- models ----

using Vector1d = Eigen::Matrix<double, 1, 1>;

// One revolute joint about z (gravity along -z does no work): inertia I about the axis.
Model Turntable(double I) {
  ModelBuilder b("turntable", "base");
  JointSpec j;
  j.name = "spin";
  j.parent = -1;
  j.A = JointSpec::RevoluteAxis(Vector3d::UnitZ());
  Matrix3d Ic = Matrix3d::Identity() * 0.1;
  Ic(2, 2) = I;
  b.AddBody(j, SpatialInertia(2.0, Vector3d::Zero(), Ic), "disc");
  return b.Build();
}

TimeOptimalOptions Limits(const Model& model) {
  TimeOptimalOptions o;
  o.tau_max.resize(model.dof());
  for (int j = 0; j < model.dof(); ++j) o.tau_max[j] = model.joints[j].limits.effort;
  o.gravity = model.gravity;
  return o;
}

// ---- closed forms ----

// Bang-bang on a straight line with constant inertia: accelerate at tau_max / I for half the
// distance, decelerate for the other half: T = 2 sqrt(d I / tau_max).
TEST(TimeOptimal, PendulumWithoutGravityIsBangBang) {
  const double I = 0.7, tau = 3.0;
  const Model model = Turntable(I);
  for (double d : {0.5, 2.0, -1.3}) {
    const StraightJointPath path(Vector1d(0.2), Vector1d(0.2 + d));
    TimeOptimalOptions o;
    o.tau_max = Vector1d(tau);
    o.gravity.setZero();
    o.grid = 200;
    const TimeOptimalResult r = TimeOptimalScaling(model, path, o);
    const double T = 2 * std::sqrt(std::abs(d) * I / tau);
    EXPECT_NEAR(r.duration, T, 0.005 * T) << d;
    EXPECT_EQ(r.t.size(), 200);
    EXPECT_EQ(r.t[199], r.duration);
    // every sample at a torque bound, +tau while accelerating, -tau while braking, but the one
    // grid interval that holds the switch (its constant u averages the two)
    int off = 0;
    for (int i = 0; i < 200; ++i) off += std::abs(std::abs(r.tau(i, 0)) - tau) > 1e-9 * tau;
    EXPECT_LE(off, 1);
    EXPECT_EQ(r.sdot[0], 0.0);
    EXPECT_EQ(r.sdot[199], 0.0);
    // one switch, in the middle
    ASSERT_EQ(r.switches.size(), 1u);
    EXPECT_NEAR(r.switches[0], 0.5, 0.01);
  }
}

// A velocity limit and huge torques: the joint cruises at qd_max almost all the way: T ~ d / v.
TEST(TimeOptimal, VelocityLimitCruise) {
  const Model model = Turntable(0.7);
  const StraightJointPath path(Vector1d(0), Vector1d(2));
  TimeOptimalOptions o;
  o.tau_max = Vector1d(1e5);
  o.qd_max = Vector1d(1.5);
  o.gravity.setZero();
  const TimeOptimalResult r = TimeOptimalScaling(model, path, o);
  EXPECT_NEAR(r.duration, 2 / 1.5, 0.005 * 2 / 1.5);
  EXPECT_LE(r.qd.cwiseAbs().maxCoeff(), 1.5 * (1 + 1e-12));
}

// ---- the book's form against the inverse dynamics ----

// tau = m sddot + c sdot^2 + g must be ID(q, qd, qdd) of the answer's own samples (m, c, g are
// built from three batched ID calls; this recomputes with the single-state recursion).
void ExpectTorquesAreInverseDynamics(const Model& model, const TimeOptimalResult& r, const Vector3d& gravity) {
  Data data(model);
  Loads loads;
  loads.gravity = gravity;
  for (Eigen::Index i = 0; i < r.t.size(); ++i) {
    const VectorXd q = r.q.row(i).transpose(), qd = r.qd.row(i).transpose(), qdd = r.qdd.row(i).transpose();
    const VectorXd tau = InverseDynamics(model, data, q, qd, qdd, loads);
    ASSERT_LT((tau - r.tau.row(i).transpose()).norm(), 1e-9 * (1 + tau.norm())) << i;
  }
}

// ---- a brute-force reference: the same discretised problem on a finer grid, solved by bisection
// on the raw constraints (no elimination), with single-state inverse dynamics ----

struct BruteForce {
  const Model& model;
  VectorXd tau_min, tau_max;
  Vector3d gravity;
  std::vector<VectorXd> m, c, g;

  // the feasible interval of u at stage i and x
  void UInterval(int i, double x, double& lo, double& hi) const {
    lo = -INFINITY;
    hi = INFINITY;
    for (int j = 0; j < model.dof(); ++j) {
      const double a = m[i][j], rest = c[i][j] * x + g[i][j];
      if (a > 0) {
        hi = std::min(hi, (tau_max[j] - rest) / a);
        lo = std::max(lo, (tau_min[j] - rest) / a);
      } else if (a < 0) {
        hi = std::min(hi, (tau_min[j] - rest) / a);
        lo = std::max(lo, (tau_max[j] - rest) / a);
      } else if (rest > tau_max[j] || rest < tau_min[j]) {
        lo = INFINITY;
      }
    }
  }

  double Duration(const JointPath& path, int grid) {
    const int N = grid - 1, n = model.dof();
    const double delta = 1.0 / N;
    Data data(model);
    Loads none = Loads::NoGravity(), grav;
    grav.gravity = gravity;
    VectorXd q(n), d(n), dd(n), zero = VectorXd::Zero(n);
    m.assign(grid, VectorXd());
    c = m;
    g = m;
    for (int i = 0; i < grid; ++i) {
      path.Evaluate(i * delta, q, d, dd);
      m[i] = InverseDynamics(model, data, q, zero, d, none);
      c[i] = InverseDynamics(model, data, q, d, dd, none);
      g[i] = InverseDynamics(model, data, q, zero, zero, grav);
    }
    // backward: beta_i = the largest x at stage i with a feasible u that reaches at most beta_{i+1}
    std::vector<double> beta(grid);
    beta[N] = 0;
    for (int i = N - 1; i >= 0; --i) {
      auto ok = [&](double x) {
        double lo, hi;
        UInterval(i, x, lo, hi);
        return lo <= hi && x + 2 * delta * lo <= beta[i + 1];
      };
      EXPECT_TRUE(ok(0)) << i;
      double a = 0, b = 1;
      while (ok(b) && b < 1e12) b *= 2;
      for (int it = 0; it < 100; ++it) (ok(0.5 * (a + b)) ? a : b) = 0.5 * (a + b);
      beta[i] = a;
    }
    // forward: the largest feasible u, capped by beta_{i+1}
    double x = 0, t = 0;
    for (int i = 0; i < N; ++i) {
      double lo, hi;
      UInterval(i, x, lo, hi);
      const double next = i + 1 == N ? 0.0 : std::max(0.0, std::min(beta[i + 1], x + 2 * delta * hi));
      t += 2 * delta / (std::sqrt(x) + std::sqrt(next));
      x = next;
    }
    return t;
  }
};

// A random spline inside the joint limits (60 % of each range about its middle).
MatrixXd RandomWaypoints(const Model& model, int K, unsigned seed, double cap) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(-1, 1);
  MatrixXd wp(K, model.dof());
  for (int j = 0; j < model.dof(); ++j) {
    const JointLimits& l = model.joints[j].limits;
    const double lo = std::max(l.lower, -cap), hi = std::min(l.upper, cap);
    for (int k = 0; k < K; ++k) wp(k, j) = 0.5 * (lo + hi) + 0.3 * (hi - lo) * U(rng);
  }
  return wp;
}

void CheckRobot(const Model& model, unsigned seed) {
  const MatrixXd wp = RandomWaypoints(model, 5, seed, 2.0);
  const CubicSplinePath path(wp);
  TimeOptimalOptions o = Limits(model);
  o.grid = 400;
  const TimeOptimalResult r = TimeOptimalScaling(model, path, o);
  ASSERT_GT(r.duration, 0);
  ExpectTorquesAreInverseDynamics(model, r, o.gravity);
  // every sample inside its limit + 0.5 %, recomputed by the inverse dynamics; at least one joint
  // at a limit (within 0.5 %) at almost every sample
  Data data(model);
  Loads loads;
  loads.gravity = o.gravity;
  int saturated = 0;
  const int G = static_cast<int>(r.t.size());
  for (int i = 0; i < G; ++i) {
    const VectorXd tau =
        InverseDynamics(model, data, r.q.row(i).transpose(), r.qd.row(i).transpose(), r.qdd.row(i).transpose(), loads);
    double worst = 0;
    for (int j = 0; j < model.dof(); ++j) {
      EXPECT_LE(std::abs(tau[j]), o.tau_max[j] * 1.005) << "sample " << i << " joint " << j;
      worst = std::max(worst, std::abs(tau[j]) / o.tau_max[j]);
    }
    if (worst >= 0.995) ++saturated;
  }
  EXPECT_GE(saturated, 0.95 * G) << saturated << " of " << G;
  // monotone time, s from 0 to 1, rest to rest
  for (int i = 1; i < G; ++i) EXPECT_GT(r.t[i], r.t[i - 1]);
  EXPECT_EQ(r.s[0], 0.0);
  EXPECT_EQ(r.s[G - 1], 1.0);
  EXPECT_EQ(r.qd.row(0).norm() + r.qd.row(G - 1).norm(), 0.0);
  EXPECT_FALSE(r.switches.empty());
  // the fine-grid reference (10x finer, another solver)
  BruteForce bf{model, -o.tau_max, o.tau_max, o.gravity, {}, {}, {}};
  const double reference = bf.Duration(path, 10 * (o.grid - 1) + 1);
  EXPECT_NEAR(r.duration, reference, 0.01 * reference);
}

TEST(TimeOptimal, Ur5RandomSpline) {
  const Model model = test::Ur5WithLimits();
  for (unsigned seed : {1u, 2u}) CheckRobot(model, seed);
}

TEST(TimeOptimal, PandaRandomSpline) {
  const Model model = test::PandaWithLimits();
  for (unsigned seed : {5u, 6u}) CheckRobot(model, seed);
}

// A finer grid converges (first order in Delta): against 10000 points, the error of 1000 points
// is several times smaller than that of 100, and below 0.5 %.
TEST(TimeOptimal, GridConvergence) {
  const Model model = test::Ur5WithLimits();
  const CubicSplinePath path(RandomWaypoints(model, 4, 9, 2.0));
  TimeOptimalOptions o = Limits(model);
  auto duration = [&](int grid) {
    o.grid = grid;
    return TimeOptimalScaling(model, path, o).duration;
  };
  const double T100 = duration(100), T1000 = duration(1000), T10000 = duration(10000);
  EXPECT_LT(std::abs(T1000 - T10000), std::abs(T100 - T10000) / 4);
  EXPECT_LT(std::abs(T1000 - T10000), 0.005 * T10000);
}

// ---- infeasible and bad input ----

// A horizontal arm whose gravity torque m g L cos(q) exceeds the limit near q = 0: the error names
// the first grid s where gravity alone is beyond the limit, and the joint.
TEST(TimeOptimal, GravityBeyondTheLimitNamesSAndJoint) {
  const Model model = test::PlanarArm({1.0}, {2.0});  // gravity -y: g(q) = 2 * 9.81 * cos(q)
  const StraightJointPath path(Vector1d(-1.4), Vector1d(0.4));
  TimeOptimalOptions o;
  o.tau_max = Vector1d(10);
  o.gravity = model.gravity;
  o.grid = 101;
  // closed form: the first s_i with 2 g cos(q(s_i)) > 10
  double first = -1;
  for (int i = 0; i <= 100 && first < 0; ++i)
    if (2 * 9.81 * std::cos(-1.4 + 1.8 * i / 100.0) > 10) first = i / 100.0;
  ASSERT_GT(first, 0);
  try {
    TimeOptimalScaling(model, path, o);
    FAIL() << "no throw";
  } catch (const PathInfeasible& e) {
    EXPECT_NEAR(e.s(), first, 1e-12);
    EXPECT_EQ(e.joint(), 0);
    EXPECT_FALSE(e.position());
    EXPECT_NE(std::string(e.what()).find("joint1"), std::string::npos) << e.what();
  }
}

TEST(TimeOptimal, PathOutsideJointLimits) {
  const Model model = test::PandaWithLimits();
  MatrixXd wp = RandomWaypoints(model, 3, 1, 2.0);
  wp(1, 3) = 0.5;  // panda joint 4 must stay below -0.0698
  try {
    TimeOptimalScaling(model, CubicSplinePath(wp), Limits(model));
    FAIL() << "no throw";
  } catch (const PathInfeasible& e) {
    EXPECT_TRUE(e.position());
    EXPECT_EQ(e.joint(), 3);
    EXPECT_GT(e.s(), 0.0);
    EXPECT_LT(e.s(), 1.0);
  }
  TimeOptimalOptions o = Limits(model);
  o.joint_limits = false;
  EXPECT_GT(TimeOptimalScaling(model, CubicSplinePath(wp), o).duration, 0);
}

TEST(TimeOptimal, BadArguments) {
  const Model model = test::Ur5WithLimits();
  const CubicSplinePath path(RandomWaypoints(model, 3, 4, 2.0));
  const TimeOptimalOptions good = Limits(model);
  auto with = [&](const std::function<void(TimeOptimalOptions&)>& change) {
    return ArgumentOf([&] {
      TimeOptimalOptions o = good;
      change(o);
      TimeOptimalScaling(model, path, o);
    });
  };
  EXPECT_EQ(with([](TimeOptimalOptions&) {}), "no throw");
  EXPECT_EQ(with([](TimeOptimalOptions& o) { o.grid = 1; }), "grid");
  EXPECT_EQ(with([](TimeOptimalOptions& o) { o.grid = 2000000; }), "grid");
  EXPECT_EQ(with([](TimeOptimalOptions& o) { o.tau_max = VectorXd::Ones(5); }), "tau_max");
  EXPECT_EQ(with([](TimeOptimalOptions& o) { o.tau_max[2] = 0; }), "tau_max");
  EXPECT_EQ(with([](TimeOptimalOptions& o) { o.tau_max[2] = NAN; }), "tau_max");
  EXPECT_EQ(with([](TimeOptimalOptions& o) { o.tau_min = VectorXd::Ones(6); }), "tau_min");
  EXPECT_EQ(with([](TimeOptimalOptions& o) { o.qd_max = -VectorXd::Ones(6); }), "qd_max");
  EXPECT_EQ(with([](TimeOptimalOptions& o) { o.gravity[0] = INFINITY; }), "gravity");
  EXPECT_EQ(ArgumentOf([&] { TimeOptimalScaling(model, CubicSplinePath(MatrixXd::Zero(3, 5)), good); }), "path");
  EXPECT_EQ(ArgumentOf([&] { TimeOptimalScaling(model, CubicSplinePath(MatrixXd::Zero(3, 6)), good); }), "path");
  EXPECT_EQ(ArgumentOf([] { StraightJointPath(Eigen::Vector2d(0, 0), Eigen::Vector3d(0, 0, 0)); }), "end");
  // rest to rest needs a moving grid point between the ends: 3 points at least
  EXPECT_EQ(with([](TimeOptimalOptions& o) { o.grid = 2; }), "grid");
  TimeOptimalOptions three = good;
  three.grid = 3;
  EXPECT_GT(TimeOptimalScaling(model, path, three).duration, 0);
}

// Tiny limits on a long path never hang: the answer is slow, not late.
TEST(TimeOptimal, TinyLimitsAnswerQuickly) {
  const Model model = Turntable(0.7);
  const StraightJointPath path(Vector1d(0), Vector1d(100));
  TimeOptimalOptions o;
  o.tau_max = Vector1d(1e-9);
  o.gravity.setZero();
  const auto start = std::chrono::steady_clock::now();
  const TimeOptimalResult r = TimeOptimalScaling(model, path, o);
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(2));
  const double T = 2 * std::sqrt(100 * 0.7 / 1e-9);
  EXPECT_NEAR(r.duration, T, 0.005 * T);
}

}  // namespace
}  // namespace chaindyn
