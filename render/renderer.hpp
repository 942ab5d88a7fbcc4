// chaindyn/render/renderer.hpp — stage 2 of the renderer (MuJoCo's mjr_ stage): draws a Scene
// into RGBA pixels with OSMesa (Mesa's llvmpipe rasteriser on the CPU; no GPU, no display).
//
// The picture: a flat background, a ground grid on z = min(0, lowest point) sized to the framed
// box, every drawable lit by a key and a fill light fixed to the camera plus ambient (Gouraud
// shading, two-sided lighting so inconsistently wound meshes still shade), depth-tested, and
// anti-aliased by 2x2 supersampling (the frame is drawn at twice the size and box-filtered).
// Optional RGB = xyz coordinate triads at the base and tip frames.
//
// Threads: a Renderer owns one OSMesa context (or one renderer process) and must be used by one
// thread at a time. Contexts on different threads give identical images, but llvmpipe
// rasterizes the pictures of one process one at a time (only the rest of each picture runs in
// parallel); renderer processes rasterize in parallel (docs/render.md). AcquireRenderer() lends
// one of a bounded shared set; ThreadRenderer() gives a thread its own.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "render/camera.hpp"
#include "render/limits.hpp"
#include "render/mesh_cache.hpp"
#include "render/scene.hpp"

namespace chaindyn::render {

struct RenderOptions {
  int width = 640;   // pixels, 1..RenderLimits::max_width
  int height = 480;  // pixels, 1..RenderLimits::max_height
  // Explicit camera; without it, the auto-framed 3/4 view at fov 40 deg of `frame_bounds` if
  // set, else of the scene's hull points (DefaultCamera).
  std::optional<Camera> camera;
  // The box the grid covers (and auto-framing fits when there is no camera), e.g. the union over
  // a whole trajectory so grid and camera stay still while the robot moves (frames.hpp).
  // Default: scene.bounds.
  std::optional<AlignedBox3d> frame_bounds;
  bool grid = true;
  bool triads = false;  // xyz triads (red, green, blue) at the base and tip frames
  urdf::Color background{0.94f, 0.95f, 0.97f, 1.0f};
  int supersample = 2;  // 1 (off) or 2 (2x2); images over 2048 x 2048 are drawn without it
  // Text in the top-left corner (render/caption.hpp), e.g. TimeCaption(t); empty: none.
  std::string caption;
  bool time_caption = true;  // frames.hpp: a frame without a caption shows its time
  // The most triangles one picture may draw (meshes plus primitives; 0: no cap), checked before
  // anything is drawn: over it, Render throws TooManyTriangles.
  std::size_t max_triangles = 0;
  // The picture is given up once this time has passed (checked before each drawable is
  // drawn): Render throws RenderTimeout. Default: no deadline.
  std::chrono::steady_clock::time_point deadline = std::chrono::steady_clock::time_point::max();
};

// A picture not drawn by RenderOptions::deadline. The renderer's context is recreated after
// it (the commands already queued are dropped with the old one).
class RenderTimeout : public std::runtime_error {
 public:
  RenderTimeout() : std::runtime_error("the picture was not drawn by its deadline") {}
};

// A picture over RenderOptions::max_triangles; the message names both numbers.
class TooManyTriangles : public std::runtime_error {
 public:
  TooManyTriangles(std::size_t triangles, std::size_t limit)
      : std::runtime_error("the picture has " + std::to_string(triangles) + " triangles, the limit is " +
                           std::to_string(limit) + " (max_triangles)"),
        triangles_(triangles), limit_(limit) {}
  std::size_t triangles() const noexcept { return triangles_; }
  std::size_t limit() const noexcept { return limit_; }

 private:
  std::size_t triangles_, limit_;
};

// Triangles Render would draw for this scene (mesh parts and primitive shapes).
std::size_t SceneTriangles(const Scene& scene, const RobotMeshes& meshes);

// Throws InvalidArgument naming the field ("width", "height", "supersample", "camera/...").
void CheckRenderOptions(const RenderOptions& options, const RenderLimits& limits = {});

struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgba;  // width * height * 4, rows top to bottom
  const std::uint8_t* at(int x, int y) const { return rgba.data() + 4 * (static_cast<size_t>(y) * width + x); }
};

// The colours the renderer uses, for tests: the default for drawables without one, and the
// placeholder of a mesh that failed to load.
inline constexpr urdf::Color kDefaultColor{0.7f, 0.7f, 0.72f, 1.0f};
inline constexpr urdf::Color kPlaceholderColor{1.0f, 0.0f, 1.0f, 1.0f};

class RenderProcess;  // render/render_process.hpp

class Renderer {
 public:
  explicit Renderer(RenderLimits limits = {});
  // A renderer whose pictures are drawn by a chaindyn-renderer child process (its own OSMesa
  // screen, so pictures drawn at once are rasterized at once): the same pixels, the same
  // exceptions, plus RenderProcessError when the child fails (render/render_process.hpp).
  explicit Renderer(std::unique_ptr<RenderProcess> process, RenderLimits limits = {});
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Draws `scene`; meshes.meshes[d.visual] is drawn for a mesh drawable (null: placeholder
  // cube). `meshes` may be empty for a robot of primitives only.
  Image Render(const Scene& scene, const RobotMeshes& meshes, const RenderOptions& options);
  // Render + EncodePng (level 1, SUB filter) without an extra copy of the pixels.
  std::string RenderPng(const Scene& scene, const RobotMeshes& meshes, const RenderOptions& options);
  // The camera Render used for the last frame (auto-framed or explicit).
  const Camera& last_camera() const;
  const RenderLimits& limits() const { return limits_; }
  bool in_child_process() const { return process_ != nullptr; }

 private:
  struct Impl;
  int DrawWithin(const Scene& scene, const RobotMeshes& meshes, const RenderOptions& options);
  void Release();  // after a heavy picture: a fresh context, free heap returned
  RenderLimits limits_;
  bool heavy_ = false;
  std::unique_ptr<Impl> impl_;  // in process: the OSMesa context
  std::unique_ptr<RenderProcess> process_;  // or the child drawing the pictures
  Camera process_camera_;
};

// This thread's renderer (created on first use, destroyed at thread exit). For threads that
// do nothing but render (benchmarks, tests, RenderFramesPng's workers): each one costs an
// OSMesa context and its buffers (~14 MB at 640x480 with supersampling).
Renderer& ThreadRenderer();

// The process's shared renderers: a bounded set borrowed for one picture at a time, so a
// server with hundreds of connection threads holds a few contexts, not one per thread
// (measured: 64 threads that each rendered once held 950 MB; docs/render.md). Rendering is
// CPU-bound, so more contexts than cores only add memory.
class RendererLease {
 public:
  RendererLease(RendererLease&& other) noexcept : renderer_(other.renderer_) { other.renderer_ = nullptr; }
  RendererLease& operator=(RendererLease&&) = delete;
  ~RendererLease();
  Renderer& operator*() const { return *renderer_; }
  Renderer* operator->() const { return renderer_; }

 private:
  friend RendererLease AcquireRenderer();
  explicit RendererLease(Renderer* r) : renderer_(r) {}
  Renderer* renderer_;
};
// How many threads llvmpipe rasterizes each picture with: 1 = the calling thread alone (no
// rasterizer threads), n > 1 = n rasterizer threads per context. llvmpipe reads it once, when
// its screen is made with the process's first OSMesa context, so call it before any renderer
// exists and before other threads start (it sets the environment variable LP_NUM_THREADS).
// Per picture a single thread costs least: with two pictures drawn at once on two cores, a
// frame took 13.2 ms of CPU alone against 17.6 ms with llvmpipe's default of one thread per
// core, whose rasterizer threads then contend with the other request (docs/render.md).
void SetRasterizerThreads(int threads);
// Sets how many shared renderers may exist (>= 1; default 2 x hardware threads). Call before
// the first AcquireRenderer; later calls only raise or lower the bound for new ones.
void SetSharedRendererCount(int count);
int SharedRendererCount();
// Borrows a shared renderer, waiting while all are in use; created on demand up to the bound.
RendererLease AcquireRenderer();
// n > 0: the shared renderers made from now on draw in chaindyn-renderer child processes
// (RendererPath()), at most n of them (the bound becomes n); 0: in this process. Idle shared
// renderers of the other kind are dropped. Call before the first AcquireRenderer (or with
// none leased). Throws std::runtime_error if n > 0 and no renderer executable is
// found. One process rasterizes one picture at a time however many contexts it holds, so a
// process per core lets every core rasterize (docs/render.md, "Renderer processes").
void SetRendererProcesses(int n);
int RendererProcesses();
// Creates min(count, bound) shared renderers and draws one small picture (a box over the grid,
// with a caption) on each, in parallel, then returns them to the idle set. A new OSMesa context
// costs ~35-80 ms and its first picture another ~30-100 ms of llvmpipe code generation for the
// pipeline's state (measured on the 2-core llvmpipe machine, docs/render.md): done at start-up,
// the first requests do not pay it. Blocks until all are drawn; throws what the renderer throws.
void WarmSharedRenderers(int count);

// The camera a frame is drawn with when RenderOptions::camera and frame_bounds are not set:
// AutoCamera of scene.hull at the image's aspect.
Camera DefaultCamera(const Scene& scene, int width, int height);
// AutoCamera of a box (or of points) at the image's aspect.
Camera DefaultCamera(const AlignedBox3d& bounds, int width, int height);
Camera DefaultCamera(const std::vector<Vector3d>& points, int width, int height);

}  // namespace chaindyn::render
