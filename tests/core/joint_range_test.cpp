#include "core/joint_range.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/joint.hpp"
#include "test_robots.hpp"

namespace chaindyn {
namespace {

constexpr double kPi = 3.141592653589793;

Joint MakeJoint(JointType type, double lower, double upper, const Vector6d& A) {
  Joint j;
  j.name = "j";
  j.type = type;
  j.A = A;
  ClassifyJoint(j);
  j.limits.lower = lower;
  j.limits.upper = upper;
  return j;
}
Joint Revolute(double lower, double upper, double scale = 1) {
  Vector6d A;
  A << 0, 0, scale, 0, 0, 0;
  return MakeJoint(JointType::kRevolute, lower, upper, A);
}
Joint Continuous(double scale = 1) {
  Vector6d A;
  A << 0, 0, scale, 0, 0, 0;
  return MakeJoint(JointType::kContinuous, -INFINITY, INFINITY, A);
}

// The naive rule, as an oracle: every representative q + k P (|k| <= 200) inside the range
// (within the tolerance), the one nearest the seed.
bool NearestInside(const Joint& j, double q, double q0, double& best) {
  const double P = 2 * kPi / j.scale;
  bool found = false;
  for (int k = -200; k <= 200; ++k) {
    const double r = q + k * P;
    if (r < j.limits.lower - kJointRangeTolerance || r > j.limits.upper + kJointRangeTolerance) continue;
    if (!found || std::abs(r - q0) < std::abs(best - q0)) best = r;
    found = true;
  }
  return found;
}

// The pose of the joint's motion exp([A] q) is unchanged by the wrap.
void ExpectSamePose(const Joint& j, double q, double r) {
  const SE3 a = JointMotion(j, q), b = JointMotion(j, r);
  EXPECT_LT((a.R - b.R).cwiseAbs().maxCoeff(), 1e-12 * (1 + std::abs(q))) << q << " -> " << r;
  EXPECT_LT((a.p - b.p).cwiseAbs().maxCoeff(), 1e-12 * (1 + std::abs(q))) << q << " -> " << r;
}

TEST(JointRange, ContinuousJointsWrapIntoMinusPiPi) {
  const Joint j = Continuous();
  bool inside = false;
  EXPECT_NEAR(WrapJointValue(j, 7.0, 0, inside), 7.0 - 2 * kPi, 1e-15);
  EXPECT_TRUE(inside);
  EXPECT_DOUBLE_EQ(WrapJointValue(j, kPi, 0, inside), kPi);     // pi is in (-pi, pi]
  EXPECT_DOUBLE_EQ(WrapJointValue(j, -kPi, 0, inside), kPi);    // -pi is not: it is pi
  EXPECT_NEAR(WrapJointValue(j, 3 * kPi + 0.1, 0, inside), -kPi + 0.1, 1e-14);
  EXPECT_NEAR(WrapJointValue(j, 0.3, 100, inside), 0.3, 0);     // the seed plays no part
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(-60, 60);
  for (int s = 0; s < 1000; ++s) {
    const double q = U(rng), r = WrapJointValue(j, q, U(rng), inside);
    EXPECT_TRUE(inside);
    EXPECT_GT(r, -kPi);
    EXPECT_LE(r, kPi);
    const double turns = (q - r) / (2 * kPi);
    EXPECT_NEAR(turns, std::round(turns), 1e-12);
    ExpectSamePose(j, q, r);
  }
}

// |omega| = 2 (a book-style screw axis): the period is pi, the range (-pi/2, pi/2].
TEST(JointRange, ThePeriodIsTwoPiOverTheAxisScale) {
  const Joint j = Continuous(2.0);
  bool inside = false;
  const double r = WrapJointValue(j, 2.0, 0, inside);
  EXPECT_NEAR(r, 2.0 - kPi, 1e-15);
  ExpectSamePose(j, 2.0, r);
  const Joint k = Revolute(0.5, 1.0, 2.0);
  EXPECT_NEAR(WrapJointValue(k, 0.7 + 3 * kPi, 0, inside), 0.7, 1e-14);
  EXPECT_TRUE(inside);
}

// A revolute joint without a position limit (lower == upper) wraps like a continuous one.
TEST(JointRange, RevoluteWithoutARangeWrapsLikeContinuous) {
  const Joint j = Revolute(0, 0);
  bool inside = false;
  EXPECT_NEAR(WrapJointValue(j, -4.0, 3, inside), -4.0 + 2 * kPi, 1e-15);
  EXPECT_TRUE(inside);
}

TEST(JointRange, NarrowRangeTakesTheOneRepresentativeInside) {
  const Joint j = Revolute(-2, 2);
  bool inside = false;
  EXPECT_NEAR(WrapJointValue(j, 1 + 2 * kPi, 0, inside), 1, 1e-14);
  EXPECT_TRUE(inside);
  EXPECT_NEAR(WrapJointValue(j, 1 - 6 * kPi, 1.9, inside), 1, 1e-14);
  EXPECT_TRUE(inside);
  // 4 rad: 4 - 2 pi = -2.283 and 4 are both outside [-2, 2]; -2.283 is nearer the range.
  EXPECT_NEAR(WrapJointValue(j, 4 + 4 * kPi, 0, inside), 4 - 2 * kPi, 1e-13);
  EXPECT_FALSE(inside);
  // 3.5 rad: 3.5 - 2 pi = -2.78 is 0.78 below, 3.5 is 1.5 above: the lower one is returned.
  EXPECT_NEAR(WrapJointValue(j, 3.5, 0, inside), 3.5 - 2 * kPi, 1e-14);
  EXPECT_FALSE(inside);
  // 2.2 rad: 0.2 above the upper limit, 2.2 - 2 pi = -4.08 is 2.08 below.
  EXPECT_NEAR(WrapJointValue(j, 2.2, 0, inside), 2.2, 0);
  EXPECT_FALSE(inside);
}

// UR5-like ranges of +-2 pi hold two representatives of most angles: the one nearest the seed.
TEST(JointRange, WideRangeTakesTheRepresentativeNearestTheSeed) {
  const Joint j = Revolute(-2 * kPi, 2 * kPi);
  bool inside = false;
  EXPECT_NEAR(WrapJointValue(j, 5, -1, inside), 5 - 2 * kPi, 1e-15);
  EXPECT_NEAR(WrapJointValue(j, 5, 4, inside), 5, 0);
  EXPECT_NEAR(WrapJointValue(j, 5 + 10 * kPi, 4, inside), 5, 1e-13);
  EXPECT_NEAR(WrapJointValue(j, 5 + 10 * kPi, -20, inside), 5 - 2 * kPi, 1e-13);  // seed outside: nearest end
  EXPECT_TRUE(inside);
}

// Random ranges (narrow, wide, one-sided), angles and seeds against the naive enumeration.
TEST(JointRange, AgreesWithTheNaiveEnumeration) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(-1, 1);
  for (int s = 0; s < 4000; ++s) {
    const double c = 4 * U(rng), width = 8 * std::abs(U(rng)) + 1e-3;
    double lower = c - width / 2, upper = c + width / 2;
    if (s % 10 == 0) lower = -INFINITY;
    if (s % 10 == 1) upper = INFINITY;
    const Joint j = Revolute(lower, upper, s % 7 == 0 ? 1.5 : 1.0);
    const double q = 40 * U(rng), q0 = 5 * U(rng);
    bool inside = false;
    const double r = WrapJointValue(j, q, q0, inside);
    double expect = 0;
    const bool found = NearestInside(j, q, q0, expect);
    ASSERT_EQ(inside, found) << "q " << q << " q0 " << q0 << " [" << lower << ", " << upper << "]";
    ExpectSamePose(j, q, r);
    if (found) {
      EXPECT_GE(r, lower);
      EXPECT_LE(r, upper);
      // equal, or a tie between two representatives equally near the seed, or put on a limit
      EXPECT_NEAR(std::abs(r - q0), std::abs(expect - q0), 1e-9) << "q " << q << " q0 " << q0;
    } else {
      // the nearest representative to the range: no other is nearer
      const double P = 2 * kPi / j.scale;
      const auto gap = [&](double x) { return std::max(lower - x, x - upper); };
      EXPECT_LE(gap(r), gap(r + P) + 1e-12);
      EXPECT_LE(gap(r), gap(r - P) + 1e-12);
      EXPECT_GT(gap(r), kJointRangeTolerance);
    }
  }
}

TEST(JointRange, PrismaticJointsAreNeverWrapped) {
  const Joint j = MakeJoint(JointType::kPrismatic, 0, 0.04, JointSpec::PrismaticAxis(Vector3d::UnitX()));
  bool inside = false;
  EXPECT_EQ(WrapJointValue(j, 0.02, 10, inside), 0.02);
  EXPECT_TRUE(inside);
  EXPECT_EQ(WrapJointValue(j, 2 * kPi + 0.02, 0, inside), 2 * kPi + 0.02);
  EXPECT_FALSE(inside);
  EXPECT_EQ(WrapJointValue(j, -0.5, 0, inside), -0.5);
  EXPECT_FALSE(inside);
}

// Within kJointRangeTolerance of a limit: on it (rounding of the iterates); beyond: outside.
TEST(JointRange, ValuesWithinTheToleranceArePutOnTheLimit) {
  const Joint j = Revolute(-1, 1);
  bool inside = false;
  EXPECT_EQ(WrapJointValue(j, 1 + 1e-12, 0, inside), 1.0);
  EXPECT_TRUE(inside);
  EXPECT_EQ(WrapJointValue(j, -1 - 1e-12 + 2 * kPi, 0, inside), -1.0);
  EXPECT_TRUE(inside);
  EXPECT_EQ(WrapJointValue(j, 1 + 1e-6, 0, inside), 1 + 1e-6);
  EXPECT_FALSE(inside);
}

Model ThreeJoints() {
  ModelBuilder b("three");
  const SpatialInertia I(1.0, Vector3d(0.3, 0, 0), Matrix3d::Identity() * 0.01);
  JointSpec a;
  a.name = "shoulder";
  a.A = JointSpec::RevoluteAxis(Vector3d::UnitZ());
  a.limits = {-2, 2, INFINITY, INFINITY};
  JointSpec c = a;
  c.name = "wrist";
  c.type = JointType::kContinuous;
  c.parent = 0;
  c.limits = {};
  JointSpec p;
  p.name = "slide";
  p.type = JointType::kPrismatic;
  p.parent = 1;
  p.A = JointSpec::PrismaticAxis(Vector3d::UnitX());
  p.limits = {0, 0.1, INFINITY, INFINITY};
  b.AddBody(a, I, "l1");
  b.AddBody(c, I, "l2");
  b.AddBody(p, I, "l3");
  return b.Build();
}

TEST(JointRange, WrapsAJointVectorAndNamesTheJointsOutside) {
  const Model model = ThreeJoints();
  VectorXd q(3), q0 = VectorXd::Zero(3);
  q << 1 + 2 * kPi, 7.0, 0.05;
  EXPECT_TRUE(WrapIntoJointRanges(model, q0, q).empty());
  EXPECT_NEAR(q[0], 1, 1e-14);
  EXPECT_NEAR(q[1], 7 - 2 * kPi, 1e-15);
  EXPECT_EQ(q[2], 0.05);
  q << 3.0, 7.0, 0.2;
  const std::vector<LimitViolation> out = WrapIntoJointRanges(model, q0, q);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].joint, 0);
  EXPECT_EQ(out[0].value, 3.0);  // 1 above 2 is nearer than 3 - 2 pi, 1.28 below -2
  EXPECT_EQ(out[0].lower, -2);
  EXPECT_EQ(out[0].upper, 2);
  EXPECT_EQ(out[1].joint, 2);
  EXPECT_EQ(out[1].value, 0.2);
  EXPECT_NE(DescribeViolation(model, out[0]).find("'shoulder'"), std::string::npos);
}

TEST(JointRange, RefusesWrongSizesAndNonFiniteValues) {
  const Model model = ThreeJoints();
  VectorXd q = VectorXd::Zero(3), q0 = VectorXd::Zero(2);
  try {
    WrapIntoJointRanges(model, q0, q);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.argument(), "q0");
  }
  q0 = VectorXd::Zero(3);
  q[1] = NAN;
  try {
    WrapIntoJointRanges(model, q0, q);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.argument(), "q");
  }
}

// Mimic robots: a coordinate is wrapped by whole turns only when a turn of it is a whole number
// of turns of every joint it drives (m = 2 here), so the full joint vector G q + o moves by whole
// turns; with m = 0.5 a turn of the leader is half a turn of its follower: not wrapped, checked.
TEST(JointRange, CoupledCoordinatesWrapOnlyWhenEveryFollowerTurnsWhole) {
  Model model = test::RandomTree(3, 4, true);  // three revolute joints, |omega| = 1
  model.joints[0].limits.lower = -1, model.joints[0].limits.upper = 1;
  model.joints[1].limits.lower = -3, model.joints[1].limits.upper = 3;
  model.joints[2].limits.lower = model.joints[2].limits.upper = 0;  // no limit
  const VectorXd seed = VectorXd::Zero(2);
  {
    const JointCoupling coupling(model, {{1, 0, 2.0, 0.1}});
    const std::vector<Joint> coordinates = CoordinateJoints(model, coupling);
    VectorXd q(2);
    q << 0.5 + 2 * kPi, 7.0;
    const VectorXd before = q;
    EXPECT_TRUE(WrapIntoJointRanges(coordinates, model, coupling, seed, q).empty());
    EXPECT_NEAR(q[0], 0.5, 1e-12);
    EXPECT_NEAR(q[1], 7.0 - 2 * kPi, 1e-12);
    VectorXd full_before(3), full_after(3);
    coupling.ToFull(before, full_before);
    coupling.ToFull(q, full_after);
    for (int k = 0; k < 3; ++k) {
      const double turns = (full_before[k] - full_after[k]) / (2 * kPi);
      EXPECT_NEAR(turns, std::round(turns), 1e-12) << "joint " << k;
    }
  }
  {
    const JointCoupling coupling(model, {{1, 0, 0.5, 0.1}});
    const std::vector<Joint> coordinates = CoordinateJoints(model, coupling);
    VectorXd q(2);
    q << 0.5 + 2 * kPi, 7.0;
    const std::vector<LimitViolation> outside = WrapIntoJointRanges(coordinates, model, coupling, seed, q);
    ASSERT_EQ(outside.size(), 1u);
    EXPECT_EQ(outside[0].joint, 0);
    EXPECT_EQ(q[0], 0.5 + 2 * kPi);  // not wrapped: half a turn of j1 would change the pose
    EXPECT_NEAR(q[1], 7.0 - 2 * kPi, 1e-12);
    q << 1 + 1e-10, 0;  // within the tolerance of the limit: put on it
    EXPECT_TRUE(WrapIntoJointRanges(coordinates, model, coupling, seed, q).empty());
    EXPECT_EQ(q[0], 1.0);
  }
}

}  // namespace
}  // namespace chaindyn
