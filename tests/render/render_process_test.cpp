// Renderer processes: the messages round-trip and refuse damaged bytes; a picture drawn by a
// chaindyn-renderer child is bit-identical to the one drawn in process (PNG bytes, RGBA pixels,
// camera); the child's errors arrive as the same exceptions; a child that dies, hangs or answers
// garbage fails that picture only and is replaced (the speed: bench/render_bench.cpp).
#include "render/render_process.hpp"

#include <signal.h>
#include <sys/wait.h>

#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "render/worker_wire.hpp"
#include "render_test_robots.hpp"

namespace chaindyn::render {
namespace {
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// Arm3 with link2's box as an STL mesh and link3 a missing mesh (a placeholder): primitives,
// a mesh and a placeholder in one scene.
struct MixedScene {
  fs::path dir = test::TempDir("render_process");
  urdf::Robot robot = test::Arm3();
  std::unique_ptr<MeshCache> cache = std::make_unique<MeshCache>();
  RobotMeshes meshes;
  Scene scene;
  MixedScene() {
    test::WriteBinaryStl(dir / "box.stl", test::BoxTriangles(Vector3d(-0.5, -0.5, -0.5), Vector3d(0.5, 0.5, 0.5)));
    urdf::Visual& v = robot.visuals[2];
    v.type = urdf::GeometryType::kMesh;
    v.mesh_path = dir / "box.stl";
    v.scale = v.size;
    robot.visuals[3].type = urdf::GeometryType::kMesh;
    robot.visuals[3].mesh_path = dir / "missing.stl";
    meshes = LoadRobotMeshes(robot, *cache);
    scene = BuildScene(robot, Eigen::Vector3d(0.3, -0.4, 0.9), &meshes.local_bounds);
  }
  ~MixedScene() { fs::remove_all(dir); }
};

RenderOptions Options() {
  RenderOptions o;
  o.width = 160;
  o.height = 120;
  o.triads = true;
  o.caption = "t = 1.25 s";
  return o;
}

Renderer InChild() { return Renderer(std::make_unique<RenderProcess>(RendererPath())); }

TEST(RendererWire, RequestsAndRepliesRoundTripAndDamageIsRefused) {
  MixedScene m;
  wire::Request req;
  req.scene = m.scene;
  req.options = Options();
  req.options.camera = Camera{};
  req.options.frame_bounds = m.scene.bounds;
  req.options.deadline = Clock::now() + std::chrono::seconds(3);
  req.options.max_triangles = 12345;
  req.forget = {7, 9};
  req.add.emplace_back(42, m.meshes.meshes[2]);
  req.visual_meshes = {0, 0, 42, 0};
  const std::string bytes = wire::EncodeRequest(req);
  const wire::Request back = wire::DecodeRequest(bytes);
  EXPECT_EQ(back.forget, req.forget);
  EXPECT_EQ(back.visual_meshes, req.visual_meshes);
  ASSERT_EQ(back.add.size(), 1u);
  EXPECT_EQ(back.add[0].first, 42u);
  ASSERT_EQ(back.add[0].second->parts.size(), req.add[0].second->parts.size());
  EXPECT_EQ(back.add[0].second->parts[0].positions, req.add[0].second->parts[0].positions);
  EXPECT_EQ(back.add[0].second->parts[0].indices, req.add[0].second->parts[0].indices);
  ASSERT_EQ(back.scene.drawables.size(), req.scene.drawables.size());
  for (std::size_t i = 0; i < req.scene.drawables.size(); ++i) {
    EXPECT_EQ(back.scene.drawables[i].pose.matrix(), req.scene.drawables[i].pose.matrix());
    EXPECT_EQ(back.scene.drawables[i].shape, req.scene.drawables[i].shape);
    EXPECT_EQ(back.scene.drawables[i].mesh_path, req.scene.drawables[i].mesh_path);
  }
  EXPECT_EQ(back.scene.hull.size(), req.scene.hull.size());
  EXPECT_EQ(back.options.deadline, req.options.deadline);
  EXPECT_EQ(back.options.caption, req.options.caption);
  EXPECT_EQ(back.options.max_triangles, 12345u);
  EXPECT_TRUE(back.options.camera && back.options.frame_bounds && back.options.triads);
  // Every cut of the message, and a byte too many, is refused with WireError (not a crash).
  for (std::size_t n = 0; n < bytes.size(); n += 1 + n / 16)
    EXPECT_THROW(wire::DecodeRequest(std::string_view(bytes).substr(0, n)), wire::WireError) << n;
  EXPECT_THROW(wire::DecodeRequest(bytes + "x"), wire::WireError);
  // A mesh index past its vertices is refused before anything draws it.
  auto bad = std::make_shared<Mesh>(*m.meshes.meshes[2]);
  bad->parts[0].indices[0] = 1u << 30;
  wire::Request bad_req = req;
  bad_req.add = {{42, bad}};
  EXPECT_THROW(wire::DecodeRequest(wire::EncodeRequest(bad_req)), wire::WireError);

  wire::Reply reply;
  reply.kind = wire::ReplyKind::kInvalidArgument;
  reply.argument = "width";
  reply.message = "width 0 is outside";
  const wire::Reply r = wire::DecodeReply(wire::EncodeReply(reply));
  EXPECT_EQ(r.kind, wire::ReplyKind::kInvalidArgument);
  EXPECT_EQ(r.argument, "width");
  EXPECT_EQ(r.message, reply.message);
  EXPECT_THROW(wire::DecodeReply(std::string(1, '\x09')), wire::WireError);
}

TEST(RenderProcess, DrawsTheSamePixelsAsTheRendererInProcess) {
  ASSERT_FALSE(RendererPath().empty());
  MixedScene m;
  Renderer local;
  Renderer child = InChild();
  ASSERT_TRUE(child.in_child_process());
  const RenderOptions o = Options();
  EXPECT_EQ(child.RenderPng(m.scene, m.meshes, o), local.RenderPng(m.scene, m.meshes, o));
  const Image a = local.Render(m.scene, m.meshes, o), b = child.Render(m.scene, m.meshes, o);
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  EXPECT_TRUE(a.rgba == b.rgba);
  EXPECT_EQ(child.last_camera().position, local.last_camera().position);
  EXPECT_EQ(child.last_camera().target, local.last_camera().target);
  // Another scene without the mesh, then the first again (the child kept the mesh).
  const Scene plain = BuildScene(test::Arm3(), Eigen::Vector3d(-1, 0.5, 0.2));
  EXPECT_EQ(child.RenderPng(plain, {}, o), local.RenderPng(plain, {}, o));
  EXPECT_EQ(child.RenderPng(m.scene, m.meshes, o), local.RenderPng(m.scene, m.meshes, o));
}

// A mesh freed by the parent and a new one made at once: the child forgets the old one and
// draws the new one (whatever address the allocator gives it; an address the child knew a freed
// mesh by is told apart by the mirror's weak_ptr).
TEST(RenderProcess, ANewMeshWhereAFreedOneWasIsDrawnAsItself) {
  MixedScene m;
  Renderer local;
  Renderer child = InChild();
  const RenderOptions o = Options();
  const Mesh copy = *m.meshes.meshes[2];
  m.meshes.meshes[2] = std::make_shared<Mesh>(copy);
  const std::string thin = child.RenderPng(m.scene, m.meshes, o);
  EXPECT_EQ(thin, local.RenderPng(m.scene, m.meshes, o));
  m.meshes.meshes[2].reset();  // the only owner: freed
  auto fatter = std::make_shared<Mesh>(copy);
  for (std::size_t i = 1; i < fatter->parts[0].positions.size(); i += 3) fatter->parts[0].positions[i] *= 3;
  m.meshes.meshes[2] = fatter;
  const std::string fat = child.RenderPng(m.scene, m.meshes, o);
  EXPECT_EQ(fat, local.RenderPng(m.scene, m.meshes, o));
  EXPECT_NE(fat, thin);
}

#ifdef CHAINDYN_HAVE_URDF
TEST(RenderProcess, ABundledRobotWithItsMeshesIsTheSameByteForByte) {
  const fs::path robots = fs::path(CHAINDYN_SOURCE_DIR) / "robots";
  urdf::LoadOptions lo;
  lo.package_paths = {robots};
  const urdf::Robot robot = urdf::LoadUrdfFile(robots / "panda" / "panda.urdf", lo);
  MeshCache cache;
  const RobotMeshes meshes = LoadRobotMeshes(robot, cache, /*strict=*/true);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(robot.model.dof());
  for (int i = 0; i < q.size(); ++i) q[i] = 0.1 * (i + 1);
  const Scene scene = BuildScene(robot, q, &meshes.local_bounds);
  Renderer local;
  Renderer child = InChild();
  RenderOptions o;
  o.width = 320;
  o.height = 240;
  EXPECT_EQ(child.RenderPng(scene, meshes, o), local.RenderPng(scene, meshes, o));
}
#endif

TEST(RenderProcess, TheChildsErrorsArriveAsTheRenderersExceptions) {
  MixedScene m;
  RenderProcess p(RendererPath());
  Camera cam;
  RenderOptions o = Options();
  o.max_triangles = 3;
  EXPECT_THROW(p.Draw(m.scene, m.meshes, o, false, cam), TooManyTriangles);
  o = Options();
  o.width = 0;
  try {
    p.Draw(m.scene, m.meshes, o, false, cam);
    ADD_FAILURE() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.argument(), "width");
  }
  o = Options();
  o.deadline = Clock::now() - std::chrono::seconds(1);
  EXPECT_THROW(p.Draw(m.scene, m.meshes, o, false, cam), RenderTimeout);
  EXPECT_EQ(p.starts(), 1);  // the same child all along
  EXPECT_FALSE(p.Draw(m.scene, m.meshes, Options(), false, cam).empty());
}

TEST(RenderProcess, AChildKilledBetweenPicturesIsReplacedUnseen) {
  MixedScene m;
  RenderProcess p(RendererPath());
  Camera cam;
  const std::string first = p.Draw(m.scene, m.meshes, Options(), false, cam);
  const pid_t pid = p.pid();
  ASSERT_GT(pid, 0);
  ASSERT_EQ(::kill(pid, SIGKILL), 0);
  // wait until it is a zombie (still our child, so its pid is not reused meanwhile)
  for (int i = 0; i < 500; ++i) {
    siginfo_t info{};
    if (::waitid(P_PID, pid, &info, WEXITED | WNOHANG | WNOWAIT) == 0 && info.si_pid == pid) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  EXPECT_EQ(p.Draw(m.scene, m.meshes, Options(), false, cam), first);  // the mesh was sent again
  EXPECT_EQ(p.starts(), 2);
  EXPECT_NE(p.pid(), pid);
}

// Stand-ins for a broken renderer: one that exits at once, one that echoes its input (garbage
// for a reply), one that reads and never answers.
TEST(RenderProcess, AChildThatExitsAnswersGarbageOrHangsFailsThatPictureOnly) {
  MixedScene m;
  Camera cam;
  {
    RenderProcess p("/bin/true");
    EXPECT_THROW(p.Draw(m.scene, m.meshes, Options(), false, cam), RenderProcessError);
    EXPECT_EQ(p.pid(), 0);
  }
  {
    RenderProcess p("/bin/cat");
    EXPECT_THROW(p.Draw(m.scene, m.meshes, Options(), false, cam), RenderProcessError);
    EXPECT_EQ(p.pid(), 0);
  }
  {
    RenderProcess p("/usr/bin/tail");
    RenderOptions o = Options();
    o.deadline = Clock::now() + std::chrono::milliseconds(200);
    const auto t0 = Clock::now();
    EXPECT_THROW(p.Draw(m.scene, m.meshes, o, false, cam), RenderTimeout);
    const double waited = std::chrono::duration<double>(Clock::now() - t0).count();
    EXPECT_GE(waited, 0.2 + RenderProcess::kReplyGrace.count() - 0.05);
    EXPECT_LT(waited, 0.2 + RenderProcess::kReplyGrace.count() + 2);
    EXPECT_EQ(p.pid(), 0);  // killed
  }
  {
    RenderProcess p("/nonexistent/chaindyn-renderer");
    EXPECT_THROW(p.Draw(m.scene, m.meshes, Options(), false, cam), RenderProcessError);
  }
}

}  // namespace
}  // namespace chaindyn::render
