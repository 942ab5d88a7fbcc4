// Picture tests: properties of rendered images (robot in frame, background elsewhere, a moved
// joint changes pixels where the moved links are, determinism, meshes equal primitives).
#include "render/renderer.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <stdexcept>
#include <mutex>
#include <set>
#include <thread>

#include "render/png.hpp"
#include "render_test_robots.hpp"

namespace chaindyn::render {
namespace {
namespace fs = std::filesystem;

int Diff(const std::uint8_t* a, const std::uint8_t* b) {
  return std::max({std::abs(a[0] - b[0]), std::abs(a[1] - b[1]), std::abs(a[2] - b[2])});
}

// Pixels differing from the background colour by more than `tol` in some channel.
std::vector<bool> Foreground(const Image& img, const urdf::Color& bg, int tol = 6) {
  const std::uint8_t ref[3] = {static_cast<std::uint8_t>(std::lround(bg.r * 255)),
                               static_cast<std::uint8_t>(std::lround(bg.g * 255)),
                               static_cast<std::uint8_t>(std::lround(bg.b * 255))};
  std::vector<bool> fg(static_cast<size_t>(img.width) * img.height);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) fg[y * img.width + x] = Diff(img.at(x, y), ref) > tol;
  return fg;
}

struct PixelBox {
  double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
  void Extend(const Eigen::Vector2d& p) {
    x0 = std::min(x0, p.x()), y0 = std::min(y0, p.y()), x1 = std::max(x1, p.x()), y1 = std::max(y1, p.y());
  }
  bool Contains(int x, int y, double pad) const { return x >= x0 - pad && x <= x1 + pad && y >= y0 - pad && y <= y1 + pad; }
};

// Where a world box appears in the image (box of its projected corners).
PixelBox Project(const Camera& cam, int w, int h, const AlignedBox3d& box) {
  PixelBox pb;
  for (int c = 0; c < 8; ++c) pb.Extend(ProjectToPixel(cam, w, h, box.corner(static_cast<AlignedBox3d::CornerType>(c))));
  return pb;
}

AlignedBox3d WorldBox(const Drawable& d) { return TransformBox(d.pose, d.local_bounds); }

RenderOptions NoGrid() {
  RenderOptions o;
  o.grid = false;
  return o;
}

TEST(Renderer, RobotIsInsideTheFrameAtTheDefaultCamera) {
  const urdf::Robot robot = test::Arm3();
  Renderer r;
  const RenderOptions o = NoGrid();
  for (const Eigen::Vector3d& qv : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1.0, -1.2, 0.8), Eigen::Vector3d(-2, 0.9, -1.5)}) {
    const Scene scene = BuildScene(robot, qv);
    const Image img = r.Render(scene, {}, o);
    ASSERT_EQ(img.width, 640);
    ASSERT_EQ(img.height, 480);
    const auto fg = Foreground(img, o.background);
    int x0 = img.width, y0 = img.height, x1 = -1, y1 = -1;
    long count = 0;
    for (int y = 0; y < img.height; ++y)
      for (int x = 0; x < img.width; ++x)
        if (fg[y * img.width + x]) x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y), ++count;
    ASSERT_GT(count, 1000) << "robot not drawn at q = " << qv.transpose();
    // not clipped: a free border all around
    EXPECT_GE(x0, 3);
    EXPECT_GE(y0, 3);
    EXPECT_LE(x1, img.width - 4);
    EXPECT_LE(y1, img.height - 4);
    // and framed, not lost in the distance: it spans most of the width or the height
    EXPECT_TRUE(x1 - x0 > 0.6 * img.width || y1 - y0 > 0.6 * img.height)
        << "spans " << x1 - x0 << " x " << y1 - y0 << " at q = " << qv.transpose();
  }
}

TEST(Renderer, BackgroundWhereNothingIs) {
  const urdf::Robot robot = test::Arm3();
  const Scene scene = BuildScene(robot, Eigen::Vector3d(0.4, -0.5, 0.6));
  Renderer r;
  RenderOptions o = NoGrid();
  o.background = {0.2f, 0.3f, 0.4f, 1};
  const Image img = r.Render(scene, {}, o);
  const auto fg = Foreground(img, o.background, 1);  // 1: float -> byte rounding of the clear colour
  // every pixel outside the projected boxes of the drawables is exactly the background
  std::vector<PixelBox> boxes;
  for (const Drawable& d : scene.drawables) boxes.push_back(Project(r.last_camera(), img.width, img.height, WorldBox(d)));
  long outside = 0, inside_fg = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      bool in = false;
      for (const auto& b : boxes) in = in || b.Contains(x, y, 1.5);
      if (!in) {
        ++outside;
        EXPECT_FALSE(fg[y * img.width + x]) << "pixel " << x << "," << y;
        if (fg[y * img.width + x]) return;  // one report is enough
      } else if (fg[y * img.width + x]) {
        ++inside_fg;
      }
    }
  EXPECT_GT(outside, img.width * img.height / 3);
  EXPECT_GT(inside_fg, 2000);
  // with the grid: the sky above the horizon stays background
  o.grid = true;
  const Image g = r.Render(scene, {}, o);
  for (int x : {0, img.width / 2, img.width - 1}) EXPECT_EQ(Diff(g.at(x, 0), img.at(x, 0)), 0);
  const auto with_grid = Foreground(g, o.background), without = Foreground(img, o.background);
  EXPECT_GT(std::count(with_grid.begin(), with_grid.end(), true), std::count(without.begin(), without.end(), true) + 1000);
}

TEST(Renderer, NinetyDegreeJointRotationChangesPixelsWhereTheMovedLinksAre) {
  const urdf::Robot robot = test::Arm3();
  const Eigen::Vector3d q0(0, -0.3, 0.6), q1(M_PI / 2, -0.3, 0.6);  // joint1 (vertical) turned 90 degrees
  const Scene s0 = BuildScene(robot, q0), s1 = BuildScene(robot, q1);
  // one camera for both pictures: the frame of both poses
  RenderOptions o = NoGrid();
  AlignedBox3d both = s0.bounds;
  both.extend(s1.bounds);
  o.camera = DefaultCamera(both, o.width, o.height);
  Renderer r;
  const Image a = r.Render(s0, {}, o), b = r.Render(s1, {}, o);
  // the links after joint1 (link2, link3, sphere: drawables 2..4) before and after; link1's
  // cylinder turns about its own axis and looks the same, the base does not move
  std::vector<PixelBox> moved;
  for (int d = 2; d <= 4; ++d)
    for (const Scene* s : {&s0, &s1}) moved.push_back(Project(*o.camera, a.width, a.height, WorldBox(s->drawables[d])));
  long changed = 0, changed_outside = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) {
      if (Diff(a.at(x, y), b.at(x, y)) <= 4) continue;
      ++changed;
      bool in = false;
      for (const auto& m : moved) in = in || m.Contains(x, y, 2.0);
      changed_outside += !in;
    }
  EXPECT_GT(changed, 3000);
  EXPECT_EQ(changed_outside, 0);
  // the sphere left its old place and arrived at the new one: its centre pixels are red
  for (const Scene* s : {&s0, &s1}) {
    const auto c = ProjectToPixel(*o.camera, a.width, a.height, s->drawables[4].pose.p);
    const Image& img = (s == &s0) ? a : b;
    const Image& other = (s == &s0) ? b : a;
    const std::uint8_t* p = img.at(static_cast<int>(c.x()), static_cast<int>(c.y()));
    EXPECT_GT(p[0], 120);
    EXPECT_LT(p[1], 80);
    EXPECT_GT(Diff(p, other.at(static_cast<int>(c.x()), static_cast<int>(c.y()))), 40);
  }
}

TEST(Renderer, SameSceneSamePixelsAcrossCallsAndThreads) {
  const urdf::Robot robot = test::Arm3();
  const Scene scene = BuildScene(robot, Eigen::Vector3d(0.2, -0.7, 1.1));
  RenderOptions o;
  o.triads = true;
  Renderer r;
  const Image a = r.Render(scene, {}, o);
  const Image b = r.Render(scene, {}, o);
  EXPECT_EQ(a.rgba, b.rgba);
  std::vector<Image> other(2);
  std::thread t1([&] { other[0] = ThreadRenderer().Render(scene, {}, o); });
  std::thread t2([&] { other[1] = ThreadRenderer().Render(scene, {}, o); });
  t1.join();
  t2.join();
  EXPECT_EQ(other[0].rgba, a.rgba);
  EXPECT_EQ(other[1].rgba, a.rgba);
  // the PNG path shows the same pixels
  int w = 0, h = 0;
  const auto decoded = DecodePng(r.RenderPng(scene, {}, o), w, h);
  EXPECT_EQ(w, 640);
  EXPECT_EQ(h, 480);
  EXPECT_EQ(decoded, a.rgba);
}

// The rasterizer threads are llvmpipe's LP_NUM_THREADS: 1 thread = 0 rasterizer threads (the
// drawing thread alone), n = n; fewer than 1 is refused. ctest runs each test in its own
// process, so the setting reaches this process's first context, which then draws.
TEST(Renderer, RasterizerThreadsSetLlvmpipesThreadCount) {
  EXPECT_THROW(SetRasterizerThreads(0), std::invalid_argument);
  SetRasterizerThreads(3);
  EXPECT_STREQ(std::getenv("LP_NUM_THREADS"), "3");
  SetRasterizerThreads(1);
  EXPECT_STREQ(std::getenv("LP_NUM_THREADS"), "0");
  const urdf::Robot robot = test::Arm3();
  RenderOptions o;
  o.width = 160;
  o.height = 120;
  const Image a = Renderer().Render(BuildScene(robot, Eigen::Vector3d(0.2, -0.7, 1.1)), {}, o);
  const Image b = Renderer().Render(BuildScene(robot, Eigen::Vector3d(0.2, -0.7, 1.1)), {}, o);
  ASSERT_EQ(a.rgba.size(), 160u * 120u * 4u);
  EXPECT_EQ(a.rgba, b.rgba);
}

// Warming at start-up: asked for more renderers than the bound, it makes the bound's worth
// (it returns: a count over the bound would wait forever for a lease) and leaves them idle,
// drawing the same pixels as a fresh renderer.
TEST(Renderer, WarmedSharedRenderersAreIdleAndDrawTheSamePixels) {
  const urdf::Robot robot = test::Arm3();
  const Scene scene = BuildScene(robot, Eigen::Vector3d(0.2, -0.7, 1.1));
  RenderOptions o;
  o.width = 160;
  o.height = 120;
  const Image reference = Renderer().Render(scene, {}, o);
  const int saved = SharedRendererCount();
  SetSharedRendererCount(2);
  WarmSharedRenderers(5);
  {
    RendererLease a = AcquireRenderer(), b = AcquireRenderer();  // both idle: no wait
    EXPECT_NE(&*a, &*b);
    EXPECT_EQ(a->Render(scene, {}, o).rgba, reference.rgba);
    EXPECT_EQ(b->Render(scene, {}, o).rgba, reference.rgba);
  }
  SetSharedRendererCount(saved);
}

// The shared renderers: never more contexts than the bound however many threads draw, each
// moved between threads (unbound and rebound) and still drawing the same pixels.
TEST(Renderer, SharedRenderersAreBoundedAndMoveBetweenThreads) {
  const urdf::Robot robot = test::Arm3();
  const Scene scene = BuildScene(robot, Eigen::Vector3d(0.2, -0.7, 1.1));
  RenderOptions o;
  o.width = 160;
  o.height = 120;
  const Image reference = Renderer().Render(scene, {}, o);
  const int saved = SharedRendererCount();
  SetSharedRendererCount(2);
  std::atomic<int> inside{0}, most{0}, mismatches{0};
  std::set<const Renderer*> seen;
  std::mutex seen_mutex;
  std::vector<std::thread> threads;
  for (int t = 0; t < 6; ++t)
    threads.emplace_back([&] {
      for (int i = 0; i < 5; ++i) {
        RendererLease lease = AcquireRenderer();
        const int now = ++inside;
        for (int m = most.load(); now > m && !most.compare_exchange_weak(m, now);) {
        }
        {
          std::lock_guard lock(seen_mutex);
          seen.insert(&*lease);
        }
        if (lease->Render(scene, {}, o).rgba != reference.rgba) ++mismatches;
        --inside;
      }
    });
  for (auto& t : threads) t.join();
  SetSharedRendererCount(saved);
  EXPECT_LE(most.load(), 2);
  EXPECT_LE(seen.size(), 2u);
  EXPECT_EQ(mismatches.load(), 0);
}

TEST(Renderer, ColoursFollowTheUrdfMaterials) {
  const urdf::Robot robot = test::Arm3();
  const Scene scene = BuildScene(robot, Eigen::Vector3d(0, 0, 0));
  Renderer r;
  const Image img = r.Render(scene, {}, NoGrid());
  // centre of link2's box (orange 0.95 0.55 0.1) and of the sphere (red)
  auto at = [&](const Vector3d& p) {
    const auto c = ProjectToPixel(r.last_camera(), img.width, img.height, p);
    return img.at(static_cast<int>(c.x()), static_cast<int>(c.y()));
  };
  const std::uint8_t* orange = at(scene.drawables[2].pose.p);
  EXPECT_GT(orange[0], orange[1]);
  EXPECT_GT(orange[1], orange[2] + 40);
  const std::uint8_t* blue = at(scene.drawables[1].pose.p);
  EXPECT_GT(blue[2], blue[0] + 60);
}

TEST(Renderer, AnStlBoxLooksLikeTheSameUrdfBox) {
  const fs::path dir = test::TempDir("stlbox");
  test::WriteBinaryStl(dir / "box.stl", test::BoxTriangles(Vector3d(-0.5, -0.5, -0.5), Vector3d(0.5, 0.5, 0.5)));
  urdf::Robot prim = test::Arm3();
  urdf::Robot mesh = prim;
  urdf::Visual& v = mesh.visuals[2];  // link2's 0.5 x 0.08 x 0.08 box as a scaled unit-cube mesh
  v.type = urdf::GeometryType::kMesh;
  v.mesh_path = dir / "box.stl";
  v.scale = v.size;
  MeshCache cache;
  const RobotMeshes rm = LoadRobotMeshes(mesh, cache, true);
  const Eigen::Vector3d q(0.3, -0.4, 0.9);
  Renderer r;
  const RenderOptions o = NoGrid();
  const Image a = r.Render(BuildScene(prim, q), {}, o);
  const Image b = r.Render(BuildScene(mesh, q, &rm.local_bounds), rm, o);
  long differ = 0;
  for (size_t i = 0; i < a.rgba.size(); i += 4) differ += Diff(&a.rgba[i], &b.rgba[i]) > 8;
  EXPECT_LT(differ, static_cast<long>(a.rgba.size() / 4 / 500)) << differ << " pixels differ";
  fs::remove_all(dir);
}

TEST(Renderer, AMissingMeshIsAMagentaPlaceholder) {
  urdf::Robot robot = test::Arm3();
  robot.visuals[3].type = urdf::GeometryType::kMesh;
  robot.visuals[3].mesh_path = "/nonexistent/link3.stl";
  MeshCache cache;
  const RobotMeshes rm = LoadRobotMeshes(robot, cache);
  ASSERT_EQ(rm.warnings.size(), 1u);
  const Scene scene = BuildScene(robot, Eigen::Vector3d(0, 0, 0), &rm.local_bounds);
  Renderer r;
  const Image img = r.Render(scene, rm, NoGrid());
  const auto c = ProjectToPixel(r.last_camera(), img.width, img.height, scene.drawables[3].pose.p);
  const std::uint8_t* p = img.at(static_cast<int>(c.x()), static_cast<int>(c.y()));
  // magenta, shaded: red = blue, no green
  EXPECT_GT(p[0], 100);
  EXPECT_LT(p[1], 40);
  EXPECT_NEAR(p[0], p[2], 3);
}

TEST(Renderer, ExplicitCameraPutsTheTargetInTheCentre) {
  const urdf::Robot robot = test::Arm3();
  const Scene scene = BuildScene(robot, Eigen::Vector3d(0, 0, 0));
  RenderOptions o = NoGrid();
  o.width = 320;
  o.height = 240;
  o.camera = Camera{Vector3d(0.8, -1.5, 0.6), scene.drawables[4].pose.p, Vector3d::UnitZ(), 20};
  Renderer r;
  const Image img = r.Render(scene, {}, o);
  const std::uint8_t* p = img.at(160, 120);  // the red sphere
  EXPECT_GT(p[0], 120);
  EXPECT_LT(p[1], 80);
  EXPECT_LT(p[2], 80);
}

TEST(Renderer, SupersamplingSmoothsEdgesButKeepsTheShape) {
  const urdf::Robot robot = test::Arm3();
  const Scene scene = BuildScene(robot, Eigen::Vector3d(0.5, -0.6, 0.7));
  RenderOptions o = NoGrid();
  Renderer r;
  const Image aa = r.Render(scene, {}, o);
  o.camera = r.last_camera();
  o.supersample = 1;
  const Image plain = r.Render(scene, {}, o);
  const auto fa = Foreground(aa, o.background, 60), fp = Foreground(plain, o.background, 60);
  long both = 0, either = 0;
  for (size_t i = 0; i < fa.size(); ++i) both += fa[i] && fp[i], either += fa[i] || fp[i];
  EXPECT_GT(static_cast<double>(both) / either, 0.95);
  EXPECT_NE(aa.rgba, plain.rgba);
}

TEST(Renderer, LimitsAndBadOptionsNameTheField) {
  const urdf::Robot robot = test::Arm3();
  const Scene scene = BuildScene(robot, Eigen::Vector3d(0, 0, 0));
  Renderer r(RenderLimits{1024, 768});
  auto field = [&](RenderOptions o) -> std::string {
    try {
      r.Render(scene, {}, o);
    } catch (const InvalidArgument& e) {
      return e.argument();
    }
    return "no error";
  };
  RenderOptions o;
  o.width = 1025;
  EXPECT_EQ(field(o), "width");
  o.width = 0;
  EXPECT_EQ(field(o), "width");
  o = RenderOptions();
  o.height = 769;
  EXPECT_EQ(field(o), "height");
  o = RenderOptions();
  o.supersample = 3;
  EXPECT_EQ(field(o), "supersample");
  o = RenderOptions();
  o.camera = Camera{};
  o.camera->fov_deg = 0;
  EXPECT_EQ(field(o), "camera/fov_deg");
  o.camera = Camera{Vector3d(1, 1, 1), Vector3d(1, 1, 1), Vector3d::UnitZ(), 40};
  EXPECT_EQ(field(o), "camera/target");
  o.camera = Camera{Vector3d(0, 0, 2), Vector3d(0, 0, 0), Vector3d::UnitZ(), 40};
  EXPECT_EQ(field(o), "camera/up");
  o.camera = Camera{Vector3d(0, std::nan(""), 2), Vector3d(0, 0, 0), Vector3d::UnitZ(), 40};
  EXPECT_EQ(field(o), "camera/position");
  // the largest allowed frame renders
  o = RenderOptions();
  o.width = 1024;
  o.height = 768;
  EXPECT_EQ(r.Render(scene, {}, o).width, 1024);
}

TEST(Renderer, EmptySceneIsJustTheBackgroundAndGrid) {
  ModelBuilder b("nothing", "base");
  urdf::Robot robot;
  robot.model = b.Build();
  const Scene scene = BuildScene(robot, VectorXd::Zero(0));
  Renderer r;
  const Image img = r.Render(scene, {}, NoGrid());
  const auto fg = Foreground(img, RenderOptions().background, 1);
  EXPECT_EQ(std::count(fg.begin(), fg.end(), true), 0);
}

}  // namespace
}  // namespace chaindyn::render

namespace chaindyn::render {
namespace {

// RenderOptions::deadline: past it nothing is drawn (RenderTimeout); one that passes while the
// drawables are drawn stops the picture; either way the renderer draws the next picture exactly
// as a fresh one does (a timeout mid-picture replaces its context).
TEST(Renderer, ADeadlineStopsThePictureAndTheRendererStaysUsable) {
  urdf::Robot robot = test::Arm3();
  for (int i = 0; i < 1000; ++i)  // 1000 spheres of 1440 triangles on link3: ~0.1-1 s at 1920 x 1080
    robot.visuals.push_back(test::MakeVisual(robot.model, "link3", urdf::GeometryType::kSphere,
                                             Vector3d::Constant(0.02), SE3(Matrix3d::Identity(), Vector3d(0.01 * (i % 30), 0.01 * (i / 30), 0)),
                                             {0.2f, 0.6f, 0.3f, 1.0f}));
  const Scene heavy = BuildScene(robot, Eigen::Vector3d(0.2, -0.7, 1.1));
  const Scene light = BuildScene(test::Arm3(), Eigen::Vector3d(0.2, -0.7, 1.1));
  Renderer r;
  RenderOptions o;
  o.deadline = std::chrono::steady_clock::now() - std::chrono::seconds(1);
  EXPECT_THROW(r.Render(light, {}, o), RenderTimeout);
  RenderOptions big;
  big.width = 1920;
  big.height = 1080;
  big.deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(5);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_THROW(r.RenderPng(heavy, {}, big), RenderTimeout);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.0);
  const Image after = r.Render(light, {}, RenderOptions{});
  Renderer fresh;
  EXPECT_EQ(after.rgba, fresh.Render(light, {}, RenderOptions{}).rgba);
}

TEST(Renderer, TriangleCapIsCheckedBeforeDrawing) {
  const urdf::Robot robot = test::Arm3();
  const Scene scene = BuildScene(robot, Eigen::Vector3d(0, 0, 0));
  const std::size_t n = SceneTriangles(scene, {});
  EXPECT_GT(n, 12u * 3);  // boxes, a cylinder and a sphere
  RenderOptions o = NoGrid();
  o.max_triangles = n;
  Renderer r;
  EXPECT_NO_THROW(r.Render(scene, {}, o));
  o.max_triangles = n - 1;
  try {
    r.RenderPng(scene, {}, o);
    ADD_FAILURE() << "no TooManyTriangles";
  } catch (const TooManyTriangles& e) {
    EXPECT_EQ(e.triangles(), n);
    EXPECT_NE(std::string(e.what()).find("triangles, the limit is " + std::to_string(n - 1)), std::string::npos);
  }
}

// The mesh's own materials beat the URDF <material>, as rviz draws them (rviz applies the URDF
// material only to submeshes without one of their own): a URDF that says black over a green
// mesh draws green, not a silhouette; a mesh without materials takes the URDF colour.
TEST(Renderer, MeshMaterialsBeatTheUrdfMaterial) {
  const fs::path dir = test::TempDir("meshcolour");
  test::WriteText(dir / "c.mtl", "newmtl green\nKd 0.1 0.9 0.2\n");
  std::string cube;
  for (int i = 0; i < 8; ++i)
    cube += "v " + std::to_string((i & 1) - 0.5) + " " + std::to_string(((i >> 1) & 1) - 0.5) + " " +
            std::to_string(((i >> 2) & 1) - 0.5) + "\n";
  cube += "f 1 3 4 2\nf 5 6 8 7\nf 1 2 6 5\nf 3 7 8 4\nf 1 5 7 3\nf 2 4 8 6\n";
  test::WriteText(dir / "c.obj", "mtllib c.mtl\nusemtl green\n" + cube);
  test::WriteText(dir / "plain.obj", cube);  // no material: assimp's default, no colour
  const auto centre_of_link2 = [&](const char* file, bool urdf_colour, urdf::Color colour) {
    urdf::Robot robot = test::Arm3();
    urdf::Visual& v = robot.visuals[2];  // link2's box as a mesh
    v.type = urdf::GeometryType::kMesh;
    v.mesh_path = dir / file;
    v.scale = v.size;
    v.has_color = urdf_colour;
    v.color = colour;
    MeshCache cache;
    const RobotMeshes rm = LoadRobotMeshes(robot, cache, true);
    Renderer r;
    const Scene scene = BuildScene(robot, Eigen::Vector3d(0, 0, 0), &rm.local_bounds);
    const Image img = r.Render(scene, rm, NoGrid());
    const auto c = ProjectToPixel(r.last_camera(), img.width, img.height, scene.drawables[2].pose.p);
    const std::uint8_t* p = img.at(static_cast<int>(c.x()), static_cast<int>(c.y()));
    return std::array<int, 3>{p[0], p[1], p[2]};
  };
  const urdf::Color black{0, 0, 0, 1}, orange{1.0f, 0.55f, 0.1f, 1};
  for (const auto& [has, colour] : {std::pair{true, black}, std::pair{true, orange}, std::pair{false, black}}) {
    const auto green = centre_of_link2("c.obj", has, colour);  // the mesh's green whatever the URDF says
    EXPECT_GT(green[1], green[0] + 60) << has;
    EXPECT_GT(green[1], green[2] + 40) << has;
  }
  const auto urdf_orange = centre_of_link2("plain.obj", true, orange);  // no mesh material: the URDF's
  EXPECT_GT(urdf_orange[0], urdf_orange[1]);
  EXPECT_GT(urdf_orange[1], urdf_orange[2] + 40);
  const auto grey = centre_of_link2("plain.obj", false, orange);  // neither: the default grey
  EXPECT_LT(std::abs(grey[0] - grey[1]), 12);
  fs::remove_all(dir);
}

TEST(Renderer, CaptionIsDrawnInTheTopLeftCornerOnly) {
  const urdf::Robot robot = test::Arm3();
  const Scene scene = BuildScene(robot, Eigen::Vector3d(0, 0, 0));
  Renderer r;
  RenderOptions o = NoGrid();
  const Image plain = r.Render(scene, {}, o);
  o.caption = "t = 1.20 s";
  const Image captioned = r.Render(scene, {}, o);
  long inside = 0, outside = 0;
  for (int y = 0; y < plain.height; ++y)
    for (int x = 0; x < plain.width; ++x) {
      const bool differ = Diff(plain.at(x, y), captioned.at(x, y)) > 30;
      (x < 160 && y < 40 ? inside : outside) += differ;
    }
  EXPECT_GT(inside, 100);
  EXPECT_EQ(outside, 0);
}

}  // namespace
}  // namespace chaindyn::render
