// Frame scheduling (which state frame k shows) and parallel rendering of a trajectory.
#include "render/frames.hpp"

#include <gtest/gtest.h>

#include <map>
#include <mutex>

#include "render/png.hpp"
#include "render_test_robots.hpp"

namespace chaindyn::render {
namespace {

// N samples of a dof-joint trajectory, q_j = a + b t (linear, so interpolation is exact).
FrameSampler Linear(double duration, double dt, double fps, int dof = 3, Sampling s = Sampling::kInterpolate) {
  std::vector<double> t;
  for (int j = 0; j * dt <= duration + 1e-12; ++j) t.push_back(j * dt);
  MatrixXd q(t.size(), dof);
  for (size_t j = 0; j < t.size(); ++j)
    for (int i = 0; i < dof; ++i) q(j, i) = 0.1 * (i + 1) + (i - 1.0) * t[j];
  return FrameSampler(std::move(t), std::move(q), fps, s);
}

TEST(FrameSampler, TwoSecondsAtThirtyFpsIsSixtyFramesWhateverTheTimeStep) {
  for (double dt : {1e-4, 1e-3, 0.01, 0.05, 1.0 / 30, 0.25}) {
    const FrameSampler f = Linear(2.0, dt, 30);
    EXPECT_EQ(f.frame_count(), 60) << "dt " << dt;
    EXPECT_DOUBLE_EQ(f.frame_time(59), 59.0 / 30);
  }
  EXPECT_EQ(Linear(2.0, 1e-3, 25).frame_count(), 50);
  EXPECT_EQ(Linear(0.5, 1e-3, 60).frame_count(), 30);
  EXPECT_EQ(Linear(2.01, 1e-3, 30).frame_count(), 61);
  // a single sample is one frame
  EXPECT_EQ(FrameSampler({0.0}, MatrixXd::Zero(1, 2), 30).frame_count(), 1);
}

TEST(FrameSampler, InterpolationIsExactOnALinearTrajectory) {
  const FrameSampler f = Linear(2.0, 0.007, 30);  // frame times fall between samples
  for (int k = 0; k < f.frame_count(); ++k) {
    const double t = k / 30.0;
    const VectorXd q = f.StateAt(k);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(q[i], 0.1 * (i + 1) + (i - 1.0) * t, 1e-12) << "frame " << k;
  }
}

TEST(FrameSampler, NearestPicksTheClosestSample) {
  const FrameSampler f = Linear(1.0, 0.1, 4, 1, Sampling::kNearest);
  // frame times 0, 0.25, 0.5, 0.75: samples 0, 0.2 or 0.3 (tie -> earlier... 0.25 is 0.05 from both)
  EXPECT_EQ(f.frame_count(), 4);
  EXPECT_NEAR(f.StateAt(0)[0], 0.1, 1e-12);
  const double q1 = f.StateAt(1)[0];  // sample at 0.2 or 0.3 (equidistant up to rounding)
  EXPECT_TRUE(std::abs(q1 - (0.1 - 0.2)) < 1e-12 || std::abs(q1 - (0.1 - 0.3)) < 1e-12) << q1;
  EXPECT_NEAR(f.StateAt(2)[0], 0.1 - 0.5, 1e-12);
  // uneven samples: t = 0, 1, 3; frames at 0 and 1.8 (0.8 from t = 1, 1.2 from t = 3) and 2.2
  const MatrixXd q = (MatrixXd(3, 1) << 0, 10, 20).finished();
  const FrameSampler h({0.0, 1.0, 3.0}, q, 1.0 / 1.8, Sampling::kNearest);
  EXPECT_EQ(h.frame_count(), 2);
  EXPECT_EQ(h.StateAt(1)[0], 10);
  const FrameSampler g({0.0, 1.0, 3.0}, q, 1.0 / 2.2, Sampling::kNearest);
  EXPECT_EQ(g.StateAt(1)[0], 20);
  const FrameSampler i({0.0, 1.0, 3.0}, q, 1.0 / 2.2);
  EXPECT_NEAR(i.StateAt(1)[0], 16, 1e-12);  // 10 + (2.2 - 1) / 2 * 10
}

TEST(FrameSampler, ValidatesItsInputs) {
  auto arg = [](auto make) -> std::string {
    try {
      make();
    } catch (const InvalidArgument& e) {
      return e.argument();
    }
    return "no error";
  };
  EXPECT_EQ(arg([] { FrameSampler({}, MatrixXd(0, 2), 30); }), "times");
  EXPECT_EQ(arg([] { FrameSampler({0, 1}, MatrixXd::Zero(3, 2), 30); }), "q");
  EXPECT_EQ(arg([] { FrameSampler({0, 1, 0.5}, MatrixXd::Zero(3, 2), 30); }), "times");
  EXPECT_EQ(arg([] { FrameSampler({0, std::nan("")}, MatrixXd::Zero(2, 2), 30); }), "times");
  EXPECT_EQ(arg([] { FrameSampler({0, 1}, MatrixXd::Constant(2, 2, INFINITY), 30); }), "q");
  EXPECT_EQ(arg([] { FrameSampler({0, 1}, MatrixXd::Zero(2, 2), 0); }), "fps");
  EXPECT_EQ(arg([] { FrameSampler({0, 1}, MatrixXd::Zero(2, 2), 1000); }), "fps");
  FrameLimits capped;  // the caller's bound (the API passes its --max-frames)
  capped.max_frames = 20000;
  EXPECT_EQ(arg([&] { FrameSampler({0, 1e6}, MatrixXd::Zero(2, 2), 30, Sampling::kInterpolate, capped); }), "fps");  // 3e7 frames
  const FrameSampler f = Linear(1, 0.1, 10);
  EXPECT_EQ(arg([&] { f.frame_time(10); }), "frame");
  EXPECT_EQ(arg([&] { f.StateAt(-1); }), "frame");
}

TEST(RenderFrames, ParallelFramesEqualLoneFramesAndCoverTheRange) {
  const urdf::Robot robot = test::Arm3();
  const FrameSampler f = Linear(0.4, 0.01, 30);  // 12 frames of a swinging arm
  RenderOptions o;
  o.width = 160;
  o.height = 120;
  std::mutex m;
  std::map<int, std::string> got;
  RenderFramesPng(robot, {}, f, o, 0, f.frame_count(), 2, [&](int k, std::string&& png) {
    std::lock_guard<std::mutex> lock(m);
    EXPECT_TRUE(got.emplace(k, std::move(png)).second) << "frame " << k << " twice";
  });
  ASSERT_EQ(static_cast<int>(got.size()), f.frame_count());
  for (int k : {0, 5, 11}) EXPECT_EQ(got[k], RenderFramePng(robot, {}, f, k, o)) << "frame " << k;
  EXPECT_NE(got[0], got[11]);  // the arm moved
  // one camera for the whole trajectory: the auto camera of the union of the frames' bounds
  const Camera c = TrajectoryCamera(robot, {}, f, o);
  const Camera c0 = DefaultCamera(BuildScene(robot, f.StateAt(0)), o.width, o.height);
  EXPECT_GT((c.position - c0.position).norm(), 1e-6);
  for (int k = 0; k < f.frame_count(); ++k)
    for (const Vector3d& p : BuildScene(robot, f.StateAt(k)).hull) {
      const auto px = ProjectToPixel(c, o.width, o.height, p);
      EXPECT_TRUE(px.x() >= 0 && px.x() <= o.width && px.y() >= 0 && px.y() <= o.height) << "frame " << k;
    }
  int w = 0, h = 0;
  EXPECT_EQ(DecodePng(got[3], w, h).size(), 160u * 120u * 4u);
}

TEST(RenderFrames, ErrorsComeBackToTheCaller) {
  const urdf::Robot robot = test::Arm3();
  const FrameSampler wrong_dof = Linear(0.2, 0.01, 30, 2);
  RenderOptions o;
  o.width = 64;
  o.height = 48;
  EXPECT_THROW(RenderFramesPng(robot, {}, wrong_dof, o, 0, 3, 2, [](int, std::string&&) {}), InvalidArgument);
  const FrameSampler f = Linear(0.2, 0.01, 30);
  EXPECT_THROW(RenderFramesPng(robot, {}, f, o, 0, 99, 2, [](int, std::string&&) {}), InvalidArgument);
  EXPECT_THROW(RenderFramesPng(robot, {}, f, o, 0, 6, 2, [](int k, std::string&&) {
                 if (k == 2) throw std::runtime_error("sink failed");
               }),
               std::runtime_error);
  o.width = 100000;
  EXPECT_THROW(RenderFramesPng(robot, {}, f, o, 0, 6, 2, [](int, std::string&&) {}), InvalidArgument);
}

}  // namespace
}  // namespace chaindyn::render

namespace chaindyn::render {
namespace {

// A base box and a slider box on a prismatic joint along x: a diverged run throws the slider
// 1000 m away in the last samples.
urdf::Robot Slider() {
  ModelBuilder b("slider", "base");
  JointSpec j;
  j.name = "slide";
  j.parent = -1;
  j.origin = SE3(Matrix3d::Identity(), Vector3d(0, 0, 0.3));
  j.type = JointType::kPrismatic;
  j.A = JointSpec::PrismaticAxis(Vector3d::UnitX());
  b.AddBody(j, SpatialInertia(1.0, Vector3d::Zero(), Matrix3d::Identity() * 0.01), "cart");
  urdf::Robot r;
  r.model = b.Build();
  using G = urdf::GeometryType;
  r.visuals.push_back(test::MakeVisual(r.model, "base", G::kBox, Vector3d(0.4, 0.4, 0.2),
                                       SE3(Matrix3d::Identity(), Vector3d(0, 0, 0.1)), {0.4f, 0.4f, 0.45f, 1}));
  r.visuals.push_back(test::MakeVisual(r.model, "cart", G::kBox, Vector3d(0.2, 0.2, 0.2), SE3::Identity(),
                                       {0.9f, 0.3f, 0.1f, 1}));
  return r;
}

TEST(RenderFrames, APartFlyingAwayDoesNotShrinkTheRobot) {
  const urdf::Robot robot = Slider();
  std::vector<double> t;
  MatrixXd q(11, 1);
  for (int j = 0; j <= 10; ++j) t.push_back(0.1 * j), q(j, 0) = j < 9 ? 0.02 * j : 1000.0 * (j - 8);
  const FrameSampler f(t, q, 10, Sampling::kNearest);
  RenderOptions o;
  o.width = 160;
  o.height = 120;
  const Camera calm = TrajectoryCamera(robot, {}, FrameSampler({0, 0.8}, q.topRows(2), 10), o);
  const Camera c = TrajectoryCamera(robot, {}, f, o);
  // the camera stays as close as for the calm part of the run (not 1000 m away)
  EXPECT_LT((c.position - c.target).norm(), 2 * (calm.position - calm.target).norm());
  // the base box fills a good part of the picture: its corners span over 20% of the width
  const Scene s0 = BuildScene(robot, f.StateAt(0));
  double lo = 1e9, hi = -1e9;
  for (int k = 0; k < 8; ++k) {
    const auto px = ProjectToPixel(c, o.width, o.height, s0.hull[k]);
    lo = std::min(lo, px.x()), hi = std::max(hi, px.x());
  }
  EXPECT_GT(hi - lo, 0.2 * o.width);
  // the grid's box keeps to the robot too
  EXPECT_LT(TrajectoryBounds(robot, {}, f).sizes().maxCoeff(), 10.0);
}

TEST(RenderFrames, EachFrameShowsItsTime) {
  const urdf::Robot robot = test::Arm3();
  const MatrixXd q = MatrixXd::Zero(2, 3);  // the robot stands still: only the caption changes
  const FrameSampler f({0, 1}, q, 10);
  RenderOptions o;
  o.width = 320;
  o.height = 240;
  int w = 0, h = 0;
  const auto a = DecodePng(RenderFramePng(robot, {}, f, 0, o), w, h);
  const auto b = DecodePng(RenderFramePng(robot, {}, f, 7, o), w, h);
  long corner = 0, rest = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const std::size_t i = 4 * (static_cast<std::size_t>(y) * w + x);
      const bool differ = std::abs(a[i] - b[i]) + std::abs(a[i + 1] - b[i + 1]) + std::abs(a[i + 2] - b[i + 2]) > 30;
      (x < w / 2 && y < h / 5 ? corner : rest) += differ;
    }
  EXPECT_GT(corner, 10);  // "t = 0.00 s" vs "t = 0.70 s"
  EXPECT_EQ(rest, 0);
  o.time_caption = false;
  EXPECT_EQ(RenderFramePng(robot, {}, f, 0, o), RenderFramePng(robot, {}, f, 7, o));
}

}  // namespace
}  // namespace chaindyn::render
