// Physical invariants of the contact step (core/contact.hpp through Simulate, core/simulate.hpp)
// against closed forms. The cube and the sphere are a body on three prismatic joints (x, y, z):
// translation only, exact for sliding, slopes, pushes and bounces. Numbers are the contract:
// rest height 0.100 +- 0.002 m, stop distance and time v^2 / (2 mu g), v / (mu g) within 2 %,
// slope acceleration g (sin - mu cos) within 2 %, a push (F - mu m g) / m within 2 %, rebound
// e^2 h within 5 %.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "contact/detector.hpp"
#include "contact/geometry.hpp"
#include "core/forward_kinematics.hpp"
#include "core/simulate.hpp"
#include "core/urdf/robot.hpp"

namespace chaindyn::test {
namespace {

using contact::Shape;
using contact::ShapeType;

constexpr double kG = 9.81;

// A body of mass m on prismatic x, y, z joints (two massless carriages), its shape at its origin.
Model TranslatingBody(double m, double inertia) {
  ModelBuilder b("translating", "world");
  JointSpec j;
  j.type = JointType::kPrismatic;
  j.name = "x";
  j.A = JointSpec::PrismaticAxis(Vector3d::UnitX());
  b.AddBody(j, SpatialInertia(), "carriage_x");
  j.name = "y";
  j.parent = 0;
  j.A = JointSpec::PrismaticAxis(Vector3d::UnitY());
  b.AddBody(j, SpatialInertia(), "carriage_y");
  j.name = "z";
  j.parent = 1;
  j.A = JointSpec::PrismaticAxis(Vector3d::UnitZ());
  b.AddBody(j, SpatialInertia(m, Vector3d::Zero(), inertia * Matrix3d::Identity()), "body");
  return b.Build();
}

struct Scene {
  Model model;
  std::unique_ptr<contact::Detector> detector;
  ContactSettings settings;
  SimulationOptions opt;
};

Scene Cube(double friction, double restitution = 0) {
  Scene s{TranslatingBody(1.0, 1.0 / 6 * 0.04), nullptr, {}, {}};
  Shape box;
  box.type = ShapeType::kBox;
  box.size = Vector3d(0.2, 0.2, 0.2);
  box.body = 2;
  s.detector = std::make_unique<contact::Detector>(s.model, std::vector<Shape>{box}, contact::World{});
  s.settings.detector = s.detector.get();
  s.settings.friction = friction;
  s.settings.restitution = restitution;
  s.opt.integrator = Integrator::kSemiImplicitEuler;
  s.opt.contact = &s.settings;
  s.opt.dt = 1e-3;
  return s;
}

Scene Ball(double restitution) {
  Scene s{TranslatingBody(1.0, 0.4 * 0.01), nullptr, {}, {}};
  Shape ball;
  ball.type = ShapeType::kSphere;
  ball.size = Vector3d(0.1, 0, 0);
  ball.body = 2;
  s.detector = std::make_unique<contact::Detector>(s.model, std::vector<Shape>{ball}, contact::World{});
  s.settings.detector = s.detector.get();
  s.settings.restitution = restitution;
  s.opt.integrator = Integrator::kSemiImplicitEuler;
  s.opt.contact = &s.settings;
  s.opt.dt = 1e-3;
  return s;
}

SimulationResult Sim(Scene& s, const Vector3d& q0, const Vector3d& qd0, const TorqueFunction& tau = {}) {
  Data data(s.model);
  return Simulate(s.model, data, q0, qd0, s.opt, tau);
}

TEST(ContactSimulate, CubeDroppedRestsAtHalfItsEdgeAndStaysStill) {
  Scene s = Cube(0.8);
  s.opt.steps = 7000;  // 2 s to land and settle, then 5 s at rest
  const SimulationResult r = Sim(s, {0, 0, 0.5}, Vector3d::Zero());
  ASSERT_TRUE(r.ok) << r.message;
  const int settled = 2000;
  EXPECT_NEAR(r.q(settled, 2), 0.100, 0.002);
  double moved = 0;
  for (int k = settled; k < r.q.rows(); ++k) moved = std::max(moved, (r.q.row(k) - r.q.row(settled)).norm());
  EXPECT_LT(moved, 1e-3);
  EXPECT_EQ(r.contacts_active.back(), 4);  // the four bottom corners
  EXPECT_TRUE(r.warnings.empty()) << r.warnings.front().detail;
  // the impact's loss: E drops by m g (0.5 - 0.1) and the account closes (semi-implicit Euler's
  // own error aside)
  EXPECT_NEAR(r.energy.front() - r.energy.back(), kG * 0.4, 1e-2);
  EXPECT_NEAR(r.energy_balance.loss_contact, kG * 0.4, 0.03);
  EXPECT_FALSE(r.energy_balance.drift()) << r.energy_balance.mismatch << " of " << r.energy_balance.scale;
  // one begin event, no end
  ASSERT_EQ(r.contact_events.size(), 1u);
  EXPECT_TRUE(r.contact_events[0].begin);
  EXPECT_EQ(r.contact_events[0].body, 2);
  EXPECT_EQ(r.contact_events[0].other, kGround);
}

TEST(ContactSimulate, SlidingCubeStopsAfterVSquaredOverTwoMuG) {
  Scene s = Cube(0.5);
  s.opt.steps = 1000;
  const SimulationResult r = Sim(s, {0, 0, 0.1}, {2, 0, 0});
  ASSERT_TRUE(r.ok) << r.message;
  const double d = 4 / (2 * 0.5 * kG), T = 2 / (0.5 * kG);  // 0.408 m, 0.408 s
  int stop = -1;
  for (int k = 0; k < r.qd.rows(); ++k)
    if (r.qd(k, 0) <= 1e-9) {
      stop = k;
      break;
    }
  ASSERT_GE(stop, 0);
  EXPECT_NEAR(r.t[stop], T, 0.02 * T);
  EXPECT_NEAR(r.q(r.q.rows() - 1, 0), d, 0.02 * d);
  EXPECT_NEAR(r.q(r.q.rows() - 1, 2), 0.1, 0.002);
  // the kinetic energy went into friction: loss_contact = 1/2 m v^2
  EXPECT_NEAR(r.energy_balance.loss_contact, 2.0, 0.02 * 2.0);
  EXPECT_FALSE(r.energy_balance.drift()) << r.energy_balance.mismatch << " of " << r.energy_balance.scale;
  ASSERT_TRUE(r.contacts.empty());  // not asked for
}

TEST(ContactSimulate, FrictionForcesAreRecordedWhileSliding) {
  Scene s = Cube(0.5);
  s.settings.record_contacts = true;
  s.opt.steps = 100;
  const SimulationResult r = Sim(s, {0, 0, 0.1}, {2, 0, 0});
  ASSERT_TRUE(r.ok) << r.message;
  ASSERT_EQ(r.contacts.size(), r.t.size());
  Vector3d friction = Vector3d::Zero();
  double normal = 0;
  for (const ContactForce& f : r.contacts[50]) {
    friction += f.friction_force;
    normal += f.normal_force;
    EXPECT_LE(f.friction_force.norm(), 0.5 * f.normal_force * (1 + 1e-9));
  }
  EXPECT_NEAR(normal, kG, 1e-6 * kG);
  EXPECT_NEAR(friction.x(), -0.5 * kG, 1e-6 * kG);
  EXPECT_NEAR(friction.y(), 0, 1e-9);
}

// gravity tilted by theta about y: the slope runs down along +x
SimulationResult OnSlope(double theta_deg, int steps) {
  Scene s = Cube(0.5);
  const double th = theta_deg * M_PI / 180;
  s.opt.loads.gravity = Vector3d(kG * std::sin(th), 0, -kG * std::cos(th));
  s.opt.steps = steps;
  return Sim(s, {0, 0, 0.1}, Vector3d::Zero());
}

TEST(ContactSimulate, SlopeSticksAtTwentyDegreesAndSlidesAtThirtyFive) {
  const SimulationResult stick = OnSlope(20, 2000);
  ASSERT_TRUE(stick.ok) << stick.message;
  double moved = 0;
  for (int k = 0; k < stick.q.rows(); ++k) moved = std::max(moved, stick.q.row(k).head<2>().norm());
  EXPECT_LT(moved, 1e-3);
  const SimulationResult slide = OnSlope(35, 1000);
  ASSERT_TRUE(slide.ok) << slide.message;
  const double th = 35 * M_PI / 180, a = kG * (std::sin(th) - 0.5 * std::cos(th));
  // x = 1/2 a t^2 at t = 1 s
  EXPECT_NEAR(slide.q(slide.q.rows() - 1, 0), 0.5 * a, 0.02 * 0.5 * a);
  EXPECT_NEAR(slide.qd(slide.q.rows() - 1, 0), a, 0.02 * a);
}

SimulationResult Pushed(double F) {
  Scene s = Cube(0.5);
  s.opt.steps = 1000;
  return Sim(s, {0, 0, 0.1}, Vector3d::Zero(),
             [F](double, const VectorXd&, const VectorXd&, VectorXd& tau) { tau[0] = F; });
}

TEST(ContactSimulate, HorizontalPushBelowMuMgStaysAboveAccelerates) {
  const double limit = 0.5 * 1.0 * kG;
  const SimulationResult below = Pushed(0.9 * limit);
  ASSERT_TRUE(below.ok) << below.message;
  double moved = 0;
  for (int k = 0; k < below.q.rows(); ++k) moved = std::max(moved, std::abs(below.q(k, 0)));
  EXPECT_LT(moved, 1e-3);
  const double F = 1.5 * limit, a = (F - limit) / 1.0;
  const SimulationResult above = Pushed(F);
  ASSERT_TRUE(above.ok) << above.message;
  EXPECT_NEAR(above.qd(above.q.rows() - 1, 0), a, 0.02 * a);
  EXPECT_NEAR(above.q(above.q.rows() - 1, 0), 0.5 * a, 0.02 * 0.5 * a);
}

// The highest point the sphere's lowest point reaches after its first impact.
double Rebound(double restitution, SimulationResult* out = nullptr) {
  Scene s = Ball(restitution);
  s.opt.steps = 1500;
  const SimulationResult r = Sim(s, {0, 0, 1.1}, Vector3d::Zero());
  EXPECT_TRUE(r.ok) << r.message;
  int impact = -1;
  for (int k = 0; k < static_cast<int>(r.t.size()); ++k)
    if (r.contacts_active[k] > 0) {
      impact = k;
      break;
    }
  EXPECT_GE(impact, 0);
  double top = -1;
  for (int k = impact; k < r.q.rows(); ++k) top = std::max(top, r.q(k, 2) - 0.1);
  if (out) *out = r;
  return top;
}

TEST(ContactSimulate, SphereReboundsToRestitutionSquaredTimesItsDrop) {
  EXPECT_NEAR(Rebound(0.5), 0.25, 0.05 * 0.25);
  EXPECT_LT(Rebound(0.0), 1e-3);
  // restitution 1 keeps the energy at most: it never rises above its start
  SimulationResult r;
  const double top = Rebound(1.0, &r);
  EXPECT_LT(top, 1.0 + 1e-9);
  EXPECT_GT(top, 0.95);
  for (double E : r.energy) EXPECT_LE(E, r.energy.front() + 1e-9);
}

TEST(ContactSimulate, OffersOnlySemiImplicitEuler) {
  Scene s = Cube(0.5);
  for (Integrator i : {Integrator::kEuler, Integrator::kRK4}) {
    s.opt.integrator = i;
    try {
      Sim(s, {0, 0, 0.5}, Vector3d::Zero());
      ADD_FAILURE() << "accepted " << IntegratorName(i);
    } catch (const InvalidArgument& e) { EXPECT_EQ(e.argument(), "integrator"); }
  }
  s.opt.integrator = Integrator::kSemiImplicitEuler;
  s.settings.restitution = 1.5;
  EXPECT_THROW(Sim(s, {0, 0, 0.5}, Vector3d::Zero()), InvalidArgument);
}

TEST(ContactSimulate, BlowUpStopsWithTheStepAndTheReasonNeverNaN) {
  Scene s = Cube(0.5);
  s.opt.steps = 100;
  const SimulationResult r = Sim(s, {0, 0, -0.1}, Vector3d::Zero());  // 0.2 m into the ground
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.status, SimulationStatus::kContactFailed);
  EXPECT_EQ(r.failed_step, 0);
  EXPECT_NE(r.message.find("penetration"), std::string::npos) << r.message;
  EXPECT_TRUE(r.q.allFinite() && r.qd.allFinite());
  // a shallower start penetration warns and is pushed out without gaining energy
  Scene w = Cube(0.5);
  w.opt.steps = 4000;
  const SimulationResult p = Sim(w, {0, 0, 0.09}, Vector3d::Zero());
  ASSERT_TRUE(p.ok) << p.message;
  ASSERT_FALSE(p.warnings.empty());
  EXPECT_EQ(p.warnings[0].kind, "penetration");
  EXPECT_GT(p.q(p.q.rows() - 1, 2), 0.099);
  for (int k = 1; k < p.qd.rows(); ++k) EXPECT_LT(std::abs(p.qd(k, 2)), kG * 1e-3 * 1.01);
}

}  // namespace
}  // namespace chaindyn::test

namespace chaindyn::test {
namespace {

// The Panda, fixed base, falling from q = 0 with no torques under its stops, self collision on:
// no collision vertex goes below -5 mm, and no two non-adjacent links interpenetrate more than
// 5 mm (both checked on the shapes' own geometry at every 10th record).
TEST(ContactSimulate, PandaFallsOntoTheFloorWithoutPassingThroughItOrItself) {
  urdf::LoadOptions lo;
  lo.package_paths = {CHAINDYN_ROBOTS_DIR};
  lo.require_meshes = true;
  const urdf::Robot robot = urdf::LoadUrdfFile(std::filesystem::path(CHAINDYN_ROBOTS_DIR) / "panda" / "panda.urdf", lo);
  const contact::RobotShapes shapes = contact::ShapesOf(robot);
  ASSERT_TRUE(shapes.warnings.empty()) << shapes.warnings.front();
  ASSERT_GE(shapes.shapes.size(), 10u);
  contact::World world;
  world.self = true;
  contact::Detector detector(robot.model, shapes.shapes, world);
  const Model& model = robot.model;
  VectorXd q0 = VectorXd::Zero(model.dof());
  // inside the limits: the Panda's joint 4 range excludes 0
  for (int i = 0; i < model.dof(); ++i)
    q0[i] = std::clamp(0.0, model.joints[i].limits.lower + 1e-3, model.joints[i].limits.upper - 1e-3);
  // the pairs that overlap at the reference pose: link 5's wrist housing and link 7 (7 mm, the
  // bundled meshes' own overlap), and the hulls of link 5 and the hand
  const auto excluded = detector.ExcludePairsTouchingAt(model, q0);
  ASSERT_EQ(excluded.size(), 1u);
  EXPECT_EQ(model.body_names[excluded[0].first], "panda_link5");
  EXPECT_EQ(model.body_names[excluded[0].second], "panda_link7");
  ContactSettings settings;
  settings.detector = &detector;
  SimulationOptions opt;
  opt.integrator = Integrator::kSemiImplicitEuler;
  opt.contact = &settings;
  opt.dt = 1e-3;
  opt.steps = 2500;
  opt.joint_limits = JointLimitMode::kEnforce;
  Data data(model);
  const SimulationResult r = Simulate(model, data, q0, VectorXd::Zero(model.dof()), opt, {});
  ASSERT_TRUE(r.ok) << r.message;
  // every non-adjacent pair, the excluded one too: at most 5 mm deeper than at the start
  contact::Detector all(model, shapes.shapes, world);
  auto depth_of = [&](const std::vector<SE3>& T, int i, int j) {
    std::vector<ContactPoint> c;
    contact::ShapePairContacts(shapes.shapes[i], T[i], shapes.shapes[j], T[j], c);
    double d = 0;
    for (const ContactPoint& p : c) d = std::max(d, p.depth);
    return d;
  };
  std::vector<double> start_depth;
  int touching = 0;
  double lowest = 1, deepest = 0, deepest_excluded = 0;
  for (int k = 0; k < r.q.rows(); k += 10) {
    const VectorXd q = r.q.row(k).transpose();
    ForwardKinematics(model, data, q);
    std::vector<SE3> T(shapes.shapes.size());
    for (std::size_t i = 0; i < T.size(); ++i) {
      const Shape& s = shapes.shapes[i];
      T[i] = s.body >= 0 ? data.oMi[s.body] * s.placement : s.placement;
      if (s.body < 0) continue;
      for (const Vector3d& v : s.hull->vertices) lowest = std::min(lowest, T[i].transformPoint(v).z());
    }
    for (std::size_t p = 0; p < all.self_pairs().size(); ++p) {
      const auto [i, j] = all.self_pairs()[p];
      const double d = depth_of(T, i, j);
      if (k == 0) start_depth.push_back(d);
      const bool tested = std::find(detector.self_pairs().begin(), detector.self_pairs().end(), all.self_pairs()[p]) !=
                          detector.self_pairs().end();
      if (tested) deepest = std::max(deepest, d);
      else deepest_excluded = std::max(deepest_excluded, d - start_depth[p]);
    }
    touching = std::max(touching, r.contacts_active[k]);
  }
  EXPECT_GT(touching, 0);  // it does reach the floor or itself
  EXPECT_GT(lowest, -5e-3);
  EXPECT_LT(lowest, 5e-3);  // ... and lies on it
  EXPECT_LT(deepest, 5e-3);
  EXPECT_LT(deepest_excluded, 5e-3);
  EXPECT_TRUE(r.energy.back() < r.energy.front());
}

}  // namespace
}  // namespace chaindyn::test

namespace chaindyn::test {
namespace {

// A sphere dropped on a fixed box obstacle (FCL's sphere-box contact) rests on its top face; the
// ground is not reached.
TEST(ContactSimulate, BallRestsOnABoxObstacle) {
  Scene s{TranslatingBody(1.0, 0.004), nullptr, {}, {}};
  Shape ball;
  ball.type = ShapeType::kSphere;
  ball.size = Vector3d(0.1, 0, 0);
  ball.body = 2;
  contact::World world;
  Shape box;
  box.type = ShapeType::kBox;
  box.size = Vector3d(0.4, 0.4, 0.2);
  box.body = -1;
  box.placement = SE3(Matrix3d::Identity(), Vector3d(0.05, 0, 0.3));  // top face at z = 0.4
  world.obstacles.push_back(box);
  s.detector = std::make_unique<contact::Detector>(s.model, std::vector<Shape>{ball}, world);
  s.settings.detector = s.detector.get();
  s.settings.record_contacts = true;
  s.opt.integrator = Integrator::kSemiImplicitEuler;
  s.opt.contact = &s.settings;
  s.opt.steps = 2000;
  const SimulationResult r = Sim(s, {0, 0, 0.8}, Vector3d::Zero());
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_NEAR(r.q(r.q.rows() - 1, 2), 0.5, 0.002);  // centre one radius above the top face
  EXPECT_LT(std::abs(r.q(r.q.rows() - 1, 0)), 1e-3);
  ASSERT_FALSE(r.contacts.back().empty());
  const ContactForce& f = r.contacts.back()[0];
  EXPECT_EQ(f.other_body, -1);
  EXPECT_EQ(f.other, 0);  // obstacle 0
  EXPECT_NEAR(f.normal_force, kG, 0.01 * kG);
  EXPECT_LT((f.normal - Vector3d::UnitZ()).norm(), 1e-6);
}

// A bouncing ball (e = 0.5): contact_begin at each impact, contact_end when it leaves.
TEST(ContactSimulate, BouncesGiveBeginAndEndEvents) {
  Scene s = Ball(0.5);
  s.opt.steps = 1200;
  const SimulationResult r = Sim(s, {0, 0, 1.1}, Vector3d::Zero());
  ASSERT_TRUE(r.ok) << r.message;
  ASSERT_GE(r.contact_events.size(), 4u);
  for (std::size_t i = 0; i < r.contact_events.size(); ++i) {
    EXPECT_EQ(r.contact_events[i].begin, i % 2 == 0);
    EXPECT_EQ(r.contact_events[i].body, 2);
  }
  // the first impact at t = sqrt(2 h / g) (the drop of 1 m), to a step
  EXPECT_NEAR(r.contact_events[0].t, std::sqrt(2 / kG), 2e-3);
  // the second after the flight up and down to 0.25 m: 2 sqrt(2 * 0.25 / g)
  EXPECT_NEAR(r.contact_events[2].t - r.contact_events[1].t, 2 * std::sqrt(0.5 / kG), 0.02);
}

}  // namespace
}  // namespace chaindyn::test
