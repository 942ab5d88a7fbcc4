#include "render/renderer.hpp"

#include <GL/osmesa.h>
#include <GL/gl.h>
#include <malloc.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <latch>
#include <mutex>
#include <optional>
#include <thread>
#include <stdexcept>

#include "render/caption.hpp"
#include "render/png.hpp"
#include "render/render_process.hpp"

namespace chaindyn::render {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kMaxSupersampledPixels = 2048 * 2048;  // beyond: draw without supersampling
constexpr std::size_t kTrimTriangles = 1'000'000;     // a heavier picture returns its memory (Release)

// A unit shape as indexed triangles (positions, normals), built once.
struct UnitShape {
  std::vector<float> positions, normals;
  std::vector<std::uint32_t> indices;
  void Vertex(const Vector3d& p, const Vector3d& n) {
    for (int k = 0; k < 3; ++k) positions.push_back(static_cast<float>(p[k]));
    for (int k = 0; k < 3; ++k) normals.push_back(static_cast<float>(n[k]));
  }
  std::uint32_t count() const { return static_cast<std::uint32_t>(positions.size() / 3); }
  void Quad(std::uint32_t a, std::uint32_t b, std::uint32_t c, std::uint32_t d) {
    indices.insert(indices.end(), {a, b, c, a, c, d});
  }
};

// [-1/2, 1/2]^3, 4 vertices per face with the face normal.
UnitShape MakeBox() {
  UnitShape s;
  for (int axis = 0; axis < 3; ++axis)
    for (int sign : {-1, 1}) {
      Vector3d n = Vector3d::Zero();
      n[axis] = sign;
      const Vector3d u = Vector3d::Unit((axis + 1) % 3), v = Vector3d::Unit((axis + 2) % 3);
      const std::uint32_t base = s.count();
      const Vector3d c = 0.5 * n;
      s.Vertex(c - 0.5 * u - 0.5 * v, n);
      s.Vertex(c + 0.5 * u - 0.5 * v, n);
      s.Vertex(c + 0.5 * u + 0.5 * v, n);
      s.Vertex(c - 0.5 * u + 0.5 * v, n);
      if (sign > 0) s.Quad(base, base + 1, base + 2, base + 3);
      else s.Quad(base, base + 3, base + 2, base + 1);
    }
  return s;
}

// Radius 1, z in [-1/2, 1/2]; smooth side, flat caps.
UnitShape MakeCylinder(int segments = 40) {
  UnitShape s;
  for (int i = 0; i <= segments; ++i) {
    const double a = 2 * kPi * i / segments;
    const Vector3d n(std::cos(a), std::sin(a), 0);
    s.Vertex(n + Vector3d(0, 0, -0.5), n);
    s.Vertex(n + Vector3d(0, 0, 0.5), n);
  }
  for (int i = 0; i < segments; ++i) s.Quad(2 * i, 2 * i + 2, 2 * i + 3, 2 * i + 1);
  for (int sign : {-1, 1}) {
    const Vector3d n(0, 0, sign);
    const std::uint32_t centre = s.count();
    s.Vertex(0.5 * n, n);
    for (int i = 0; i <= segments; ++i) {
      const double a = 2 * kPi * i / segments;
      s.Vertex(Vector3d(std::cos(a), std::sin(a), 0.5 * sign), n);
    }
    for (int i = 0; i < segments; ++i) {
      const std::uint32_t a = centre + 1 + i, b = centre + 2 + i;
      if (sign > 0) s.indices.insert(s.indices.end(), {centre, a, b});
      else s.indices.insert(s.indices.end(), {centre, b, a});
    }
  }
  return s;
}

// Radius 1, latitude-longitude.
UnitShape MakeSphere(int rings = 20, int segments = 36) {
  UnitShape s;
  for (int r = 0; r <= rings; ++r) {
    const double th = kPi * r / rings;
    for (int i = 0; i <= segments; ++i) {
      const double ph = 2 * kPi * i / segments;
      const Vector3d n(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
      s.Vertex(n, n);
    }
  }
  const std::uint32_t w = segments + 1;
  for (int r = 0; r < rings; ++r)
    for (int i = 0; i < segments; ++i) s.Quad(r * w + i, (r + 1) * w + i, (r + 1) * w + i + 1, r * w + i + 1);
  return s;
}

const UnitShape& Box() {
  static const UnitShape s = MakeBox();
  return s;
}
const UnitShape& Cylinder() {
  static const UnitShape s = MakeCylinder();
  return s;
}
const UnitShape& Sphere() {
  static const UnitShape s = MakeSphere();
  return s;
}

void DrawArrays(const float* positions, const float* normals, const std::uint32_t* indices, size_t n_indices) {
  glVertexPointer(3, GL_FLOAT, 0, positions);
  glNormalPointer(GL_FLOAT, 0, normals);
  glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(n_indices), GL_UNSIGNED_INT, indices);
}
void DrawShape(const UnitShape& s) { DrawArrays(s.positions.data(), s.normals.data(), s.indices.data(), s.indices.size()); }

// Grid spacing from the 1-2-5 series giving about `cells` cells across `extent` metres.
double GridSpacing(double extent, double cells) {
  const double raw = extent / cells;
  const double decade = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * decade >= raw) return m * decade;
  return 10 * decade;
}

void SetColor(const urdf::Color& c) { glColor4f(c.r, c.g, c.b, c.a); }

}  // namespace

void CheckRenderOptions(const RenderOptions& o, const RenderLimits& limits) {
  if (o.width < 1 || o.width > limits.max_width)
    throw InvalidArgument("width", "width " + std::to_string(o.width) + " is outside [1, " +
                                       std::to_string(limits.max_width) + "] pixels");
  if (o.height < 1 || o.height > limits.max_height)
    throw InvalidArgument("height", "height " + std::to_string(o.height) + " is outside [1, " +
                                        std::to_string(limits.max_height) + "] pixels");
  if (o.supersample != 1 && o.supersample != 2)
    throw InvalidArgument("supersample", "supersample must be 1 or 2");
  if (o.camera) CheckCamera(*o.camera);
  if (o.frame_bounds && !o.frame_bounds->isEmpty() &&
      (!o.frame_bounds->min().allFinite() || !o.frame_bounds->max().allFinite()))
    throw InvalidArgument("frame_bounds", "frame_bounds is not finite");
}

Camera DefaultCamera(const AlignedBox3d& bounds, int width, int height) {
  return AutoCamera(bounds, static_cast<double>(width) / height);
}
Camera DefaultCamera(const std::vector<Vector3d>& points, int width, int height) {
  return AutoCamera(points, static_cast<double>(width) / height);
}
Camera DefaultCamera(const Scene& scene, int width, int height) { return DefaultCamera(scene.hull, width, height); }

struct Renderer::Impl {
  OSMesaContext ctx = nullptr;
  std::vector<std::uint8_t> buffer;  // the OSMesa colour buffer, rows bottom to top
  int buf_w = 0, buf_h = 0;
  Camera camera;
  Image out;

  Impl() {
    const int attribs[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 24, OSMESA_STENCIL_BITS, 0,
                           OSMESA_ACCUM_BITS, 0, OSMESA_PROFILE, OSMESA_COMPAT_PROFILE,
                           OSMESA_CONTEXT_MAJOR_VERSION, 2, OSMESA_CONTEXT_MINOR_VERSION, 1, 0};
    ctx = OSMesaCreateContextAttribs(attribs, nullptr);
    if (!ctx) throw std::runtime_error("OSMesa: cannot create an OpenGL context");
  }
  ~Impl() {
    if (ctx) OSMesaDestroyContext(ctx);
  }

  // Draws into `buffer` at (w, h) = output size * supersample. Returns the supersample used.
  int Draw(const Scene& scene, const RobotMeshes& meshes, const RenderOptions& o);
  // Box-filters the buffer into `dst` (top-down RGBA at the output size).
  void Resolve(int s, int width, int height, std::uint8_t* dst) const;
};

namespace {

// What a frame spans: the ground grid (a square about the base covering the framed box, at
// z = min(0, lowest point)) and the near and far planes around everything drawn.
struct Framing {
  double spacing = 1, G = 1, zg = 0;  // grid cell, half extent, height (metres)
  int half_cells = 1;
  double near_plane = 0.1, far_plane = 10;
  AlignedBox3d box;                   // the framed box
};

Framing FrameExtents(const Scene& scene, const AlignedBox3d& frame, const Camera& camera, bool grid) {
  Framing f;
  f.box = frame.isEmpty() ? AlignedBox3d(Vector3d::Zero(), Vector3d::Zero()) : frame;
  const AlignedBox3d& fb = f.box;
  const double reach = std::max({std::abs(fb.min().x()), std::abs(fb.max().x()), std::abs(fb.min().y()),
                                 std::abs(fb.max().y()), 0.5 * fb.sizes().z(), 0.05});
  f.spacing = GridSpacing(2.4 * reach, 12);
  f.half_cells = static_cast<int>(std::ceil(1.2 * reach / f.spacing));
  f.G = f.half_cells * f.spacing;
  f.zg = std::min(0.0, fb.min().z());
  // near and far planes from the distance to everything drawn
  AlignedBox3d all = fb;
  if (grid) all.extend(Vector3d(-f.G, -f.G, f.zg)).extend(Vector3d(f.G, f.G, f.zg));
  all.extend(scene.bounds);
  const double R = 0.5 * all.diagonal().norm() + 1e-3;
  const double L = (all.center() - camera.position).norm();
  f.far_plane = L + R;
  f.near_plane = std::max(L - R, 1e-3 * f.far_plane);
  return f;
}

// Lights in eye space (fixed to the camera): key upper left, fill right, ambient; materials
// from glColor (ambient and diffuse) with a fixed specular.
void SetUpLights() {
  glLoadIdentity();
  glEnable(GL_LIGHTING);
  const GLfloat key_dir[] = {-0.45f, 0.75f, 0.55f, 0.0f}, fill_dir[] = {0.7f, -0.15f, 0.45f, 0.0f};
  const GLfloat key_diffuse[] = {0.72f, 0.72f, 0.70f, 1}, key_specular[] = {0.35f, 0.35f, 0.35f, 1};
  const GLfloat fill_diffuse[] = {0.30f, 0.31f, 0.34f, 1}, none[] = {0, 0, 0, 1};
  const GLfloat ambient[] = {0.26f, 0.26f, 0.27f, 1};
  glLightfv(GL_LIGHT0, GL_POSITION, key_dir);
  glLightfv(GL_LIGHT0, GL_DIFFUSE, key_diffuse);
  glLightfv(GL_LIGHT0, GL_SPECULAR, key_specular);
  glLightfv(GL_LIGHT0, GL_AMBIENT, none);
  glLightfv(GL_LIGHT1, GL_POSITION, fill_dir);
  glLightfv(GL_LIGHT1, GL_DIFFUSE, fill_diffuse);
  glLightfv(GL_LIGHT1, GL_SPECULAR, none);
  glLightfv(GL_LIGHT1, GL_AMBIENT, none);
  glEnable(GL_LIGHT0);
  glEnable(GL_LIGHT1);
  glLightModelfv(GL_LIGHT_MODEL_AMBIENT, ambient);
  glLightModeli(GL_LIGHT_MODEL_TWO_SIDE, GL_TRUE);
  const GLfloat mat_specular[] = {0.25f, 0.25f, 0.25f, 1};
  glMaterialfv(GL_FRONT_AND_BACK, GL_SPECULAR, mat_specular);
  glMaterialf(GL_FRONT_AND_BACK, GL_SHININESS, 40.0f);
  glColorMaterial(GL_FRONT_AND_BACK, GL_AMBIENT_AND_DIFFUSE);
  glEnable(GL_COLOR_MATERIAL);
  glEnable(GL_NORMALIZE);  // scaled unit shapes and <mesh scale>
  glShadeModel(GL_SMOOTH);
}

void DrawGrid(const Framing& f, const urdf::Color& background, int s) {
  glDisable(GL_LIGHTING);
  glLineWidth(static_cast<float>(s));
  const urdf::Color line{background.r * 0.80f, background.g * 0.80f, background.b * 0.82f, 1};
  const urdf::Color axis{background.r * 0.62f, background.g * 0.62f, background.b * 0.66f, 1};
  glBegin(GL_LINES);
  for (int i = -f.half_cells; i <= f.half_cells; ++i) {
    SetColor(i == 0 ? axis : line);
    const double c = i * f.spacing;
    glVertex3d(c, -f.G, f.zg), glVertex3d(c, f.G, f.zg);
    glVertex3d(-f.G, c, f.zg), glVertex3d(f.G, c, f.zg);
  }
  glEnd();
  glEnable(GL_LIGHTING);
}

const Mesh* MeshOf(const Drawable& d, const RobotMeshes& meshes) {
  if (d.shape == Shape::kMesh && d.visual >= 0 && static_cast<size_t>(d.visual) < meshes.meshes.size())
    return meshes.meshes[d.visual].get();
  return nullptr;
}

// One drawable's parts whose opacity belongs to this pass (0: opaque, 1: translucent). Colour:
// the mesh part's own material if it has one, else the URDF <material> of the visual, else grey
// (rviz's rule: the URDF material only colours submeshes without a material of their own).
void DrawDrawable(const Drawable& d, const Mesh* mesh, int pass) {
  // T_{0,geom} diag(scale): the unit shape or the mesh's vertices to the world
  Eigen::Matrix4d M = d.pose.matrix();
  Vector3d scale = d.scale;
  if (d.shape == Shape::kMesh && !mesh) scale = Vector3d::Constant(kPlaceholderEdge);  // placeholder cube
  M.topLeftCorner<3, 3>() = M.topLeftCorner<3, 3>() * scale.asDiagonal();
  if (!M.allFinite()) return;
  glPushMatrix();
  glMultMatrixd(M.data());
  if (mesh) {
    for (const MeshPart& part : mesh->parts) {
      const urdf::Color c = part.has_color ? part.color : d.has_color ? d.color : kDefaultColor;
      if ((c.a < 1.0f) != (pass == 1)) continue;
      SetColor(c);
      DrawArrays(part.positions.data(), part.normals.data(), part.indices.data(), part.indices.size());
    }
  } else {
    const urdf::Color c = d.shape == Shape::kMesh ? kPlaceholderColor : d.has_color ? d.color : kDefaultColor;
    if ((c.a < 1.0f) == (pass == 1)) {
      SetColor(c);
      DrawShape(d.shape == Shape::kSphere ? Sphere() : d.shape == Shape::kCylinder ? Cylinder() : Box());
    }
  }
  glPopMatrix();
}

// Opaque first, then translucent (blended, no depth writes). Throws RenderTimeout before a
// drawable once `deadline` has passed (the caller then drops the context and its queue).
void DrawDrawables(const Scene& scene, const RobotMeshes& meshes, std::chrono::steady_clock::time_point deadline) {
  glEnableClientState(GL_VERTEX_ARRAY);
  glEnableClientState(GL_NORMAL_ARRAY);
  for (int pass = 0; pass < 2; ++pass) {
    if (pass == 1) {
      glEnable(GL_BLEND);
      glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
      glDepthMask(GL_FALSE);
    }
    for (const Drawable& d : scene.drawables) {
      if (std::chrono::steady_clock::now() > deadline) throw RenderTimeout();
      DrawDrawable(d, MeshOf(d, meshes), pass);
    }
  }
  glDepthMask(GL_TRUE);
  glDisable(GL_BLEND);
  glDisableClientState(GL_NORMAL_ARRAY);
  glDisableClientState(GL_VERTEX_ARRAY);
}

// On top of everything: x red, y green, z blue at the base and tip frames.
void DrawTriads(const Scene& scene, const AlignedBox3d& fb, int s) {
  const double len = 0.12 * std::max(fb.diagonal().norm(), 0.1);
  glDisable(GL_LIGHTING);
  glDisable(GL_DEPTH_TEST);
  glLineWidth(3.0f * s);
  glBegin(GL_LINES);
  for (const SE3* T : {&scene.base, &scene.tip})
    for (int k = 0; k < 3; ++k) {
      glColor3f(k == 0 ? 0.85f : 0.1f, k == 1 ? 0.7f : 0.1f, k == 2 ? 0.9f : 0.1f);
      const Vector3d a = T->p, b = T->p + len * T->R.col(k);
      glVertex3d(a.x(), a.y(), a.z()), glVertex3d(b.x(), b.y(), b.z());
    }
  glEnd();
  glEnable(GL_DEPTH_TEST);
  glEnable(GL_LIGHTING);
}

// The caption at the top-left corner, scaled with the image (2 font pixels per 480 rows).
void DrawCaptionInto(std::vector<std::uint8_t>& buffer, int W, int H, int s, const RenderOptions& o) {
  if (o.caption.empty()) return;
  const int scale = s * std::max(1, (o.height + 240) / 480 * 2);
  const std::uint8_t ink[3] = {40, 42, 48};
  const std::uint8_t plate[3] = {static_cast<std::uint8_t>(255 * o.background.r), static_cast<std::uint8_t>(255 * o.background.g),
                                 static_cast<std::uint8_t>(255 * o.background.b)};
  DrawCaption(buffer.data(), W, H, /*bottom_up=*/true, 4 * scale, 4 * scale, scale, o.caption, ink, plate);
}

}  // namespace

int Renderer::Impl::Draw(const Scene& scene, const RobotMeshes& meshes, const RenderOptions& o) {
  const int s = (o.supersample == 2 && static_cast<long>(o.width) * o.height <= kMaxSupersampledPixels) ? 2 : 1;
  const int W = o.width * s, H = o.height * s;
  if (W != buf_w || H != buf_h) {
    buffer.assign(static_cast<size_t>(W) * H * 4, 0);
    buf_w = W, buf_h = H;
  }
  // Bind every call: the renderer may move between threads of a pool (one at a time).
  if (!OSMesaMakeCurrent(ctx, buffer.data(), GL_UNSIGNED_BYTE, W, H))
    throw std::runtime_error("OSMesa: cannot bind the context to a " + std::to_string(W) + "x" + std::to_string(H) + " buffer");

  const bool framed = o.frame_bounds && !o.frame_bounds->isEmpty();
  camera = o.camera ? *o.camera : framed ? DefaultCamera(*o.frame_bounds, o.width, o.height) : DefaultCamera(scene, o.width, o.height);
  const Framing f = FrameExtents(scene, framed ? *o.frame_bounds : scene.bounds, camera, o.grid);

  glViewport(0, 0, W, H);
  glClearColor(o.background.r, o.background.g, o.background.b, 1.0f);
  glClearDepth(1.0);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LEQUAL);
  glDisable(GL_CULL_FACE);
  glDisable(GL_DITHER);
  glMatrixMode(GL_PROJECTION);
  const Eigen::Matrix4d P = ProjectionMatrix(camera.fov_deg, static_cast<double>(o.width) / o.height, f.near_plane, f.far_plane);
  glLoadMatrixd(P.data());  // Eigen is column-major, as OpenGL
  glMatrixMode(GL_MODELVIEW);
  SetUpLights();
  const Eigen::Matrix4d V = ViewMatrix(camera);
  glLoadMatrixd(V.data());

  if (o.grid) DrawGrid(f, o.background, s);
  DrawDrawables(scene, meshes, o.deadline);
  if (o.triads) DrawTriads(scene, f.box, s);
  glFinish();  // the colour buffer now holds the frame (OSMesa: the same bytes as glReadPixels)
  DrawCaptionInto(buffer, W, H, s, o);
  return s;
}

void Renderer::Impl::Resolve(int s, int width, int height, std::uint8_t* dst) const {
  const size_t src_stride = static_cast<size_t>(buf_w) * 4;
  if (s == 1) {
    for (int y = 0; y < height; ++y)
      std::copy_n(buffer.data() + src_stride * (height - 1 - y), 4 * static_cast<size_t>(width), dst + 4 * static_cast<size_t>(width) * y);
    return;
  }
  // output row y (top-down) = mean of buffer rows 2(H-1-y) and 2(H-1-y)+1 (bottom-up), 2x2 box
  for (int y = 0; y < height; ++y) {
    const std::uint8_t* r0 = buffer.data() + src_stride * (2 * static_cast<size_t>(height - 1 - y));
    const std::uint8_t* r1 = r0 + src_stride;
    std::uint8_t* out = dst + 4 * static_cast<size_t>(width) * y;
    for (int x = 0; x < width; ++x) {
      const std::uint8_t* a = r0 + 8 * x;
      const std::uint8_t* b = r1 + 8 * x;
      for (int c = 0; c < 3; ++c) out[4 * x + c] = static_cast<std::uint8_t>((a[c] + a[c + 4] + b[c] + b[c + 4] + 2) >> 2);
      out[4 * x + 3] = 255;
    }
  }
}

Renderer::Renderer(RenderLimits limits) : limits_(limits), impl_(std::make_unique<Impl>()) {}
Renderer::Renderer(std::unique_ptr<RenderProcess> process, RenderLimits limits)
    : limits_(limits), process_(std::move(process)) {}
Renderer::~Renderer() = default;

const Camera& Renderer::last_camera() const { return process_ ? process_camera_ : impl_->camera; }

std::size_t SceneTriangles(const Scene& scene, const RobotMeshes& meshes) {
  std::size_t n = 0;
  for (const Drawable& d : scene.drawables) {
    const Mesh* mesh = MeshOf(d, meshes);
    if (mesh) n += mesh->triangles;
    else n += (d.shape == Shape::kSphere ? Sphere() : d.shape == Shape::kCylinder ? Cylinder() : Box()).indices.size() / 3;
  }
  return n;
}

// Impl::Draw within options.deadline. A timeout mid-picture leaves commands queued in the
// context: it is destroyed with them and a fresh one made for the next picture.
int Renderer::DrawWithin(const Scene& scene, const RobotMeshes& meshes, const RenderOptions& options) {
  CheckRenderOptions(options, limits_);
  const std::size_t triangles = SceneTriangles(scene, meshes);
  if (options.max_triangles != 0 && triangles > options.max_triangles)
    throw TooManyTriangles(triangles, options.max_triangles);
  if (std::chrono::steady_clock::now() > options.deadline) throw RenderTimeout();
  if (process_) return 0;  // drawn by the child (it trims its own memory after a heavy picture)
  heavy_ = triangles > kTrimTriangles;
  try {
    return impl_->Draw(scene, meshes, options);
  } catch (const RenderTimeout&) {
    heavy_ = true;
    Release();
    throw;
  }
}

// After a picture of more than kTrimTriangles (or one given up mid-way) the context is replaced
// and the C heap's free memory returned (malloc_trim): llvmpipe keeps the storage of its
// largest draw in the context, and glibc keeps what it frees in the drawing thread's arena, so
// a burst of heavy pictures would hold gigabytes for good (docs/load.md, "Memory after a burst
// of pictures"). A new context costs ~1 ms, a heavy picture seconds.
void Renderer::Release() {
  if (!heavy_) return;
  heavy_ = false;
  impl_.reset();
  impl_ = std::make_unique<Impl>();
  malloc_trim(0);
}

Image Renderer::Render(const Scene& scene, const RobotMeshes& meshes, const RenderOptions& options) {
  const int s = DrawWithin(scene, meshes, options);
  Image img;
  img.width = options.width;
  img.height = options.height;
  if (process_) {
    const std::string rgba = process_->Draw(scene, meshes, options, /*rgba=*/true, process_camera_);
    if (rgba.size() != static_cast<size_t>(img.width) * img.height * 4)
      throw RenderProcessError("renderer process sent " + std::to_string(rgba.size()) + " bytes of pixels");
    img.rgba.assign(rgba.begin(), rgba.end());
    return img;
  }
  img.rgba.resize(static_cast<size_t>(img.width) * img.height * 4);
  impl_->Resolve(s, img.width, img.height, img.rgba.data());
  Release();
  return img;
}

std::string Renderer::RenderPng(const Scene& scene, const RobotMeshes& meshes, const RenderOptions& options) {
  const int s = DrawWithin(scene, meshes, options);
  if (process_) return process_->Draw(scene, meshes, options, /*rgba=*/false, process_camera_);
  std::string png;
  if (s == 1) {
    png = EncodePng(impl_->buffer.data(), options.width, options.height, /*bottom_up=*/true);
  } else {
    Image& img = impl_->out;
    img.width = options.width;
    img.height = options.height;
    img.rgba.resize(static_cast<size_t>(img.width) * img.height * 4);
    impl_->Resolve(s, img.width, img.height, img.rgba.data());
    png = EncodePng(img.rgba.data(), img.width, img.height);
  }
  Release();
  return png;
}

Renderer& ThreadRenderer() {
  thread_local Renderer renderer;
  return renderer;
}

namespace {
struct SharedRenderers {
  std::mutex mutex;
  std::condition_variable cv;
  std::vector<std::unique_ptr<Renderer>> idle;
  int created = 0;
  int bound = static_cast<int>(std::max(1u, 2 * std::thread::hardware_concurrency()));
  int processes = 0;  // > 0: new shared renderers draw in child processes
  std::filesystem::path exe;
};
SharedRenderers& Shared() {
  static SharedRenderers* s = new SharedRenderers;  // never destroyed: leases may outlive main
  return *s;
}
}  // namespace

void SetRasterizerThreads(int threads) {
  if (threads < 1) throw std::invalid_argument("rasterizer threads must be >= 1");
  // LP_NUM_THREADS=0: llvmpipe rasterizes in the thread that draws.
  ::setenv("LP_NUM_THREADS", std::to_string(threads == 1 ? 0 : threads).c_str(), 1);
}

void SetSharedRendererCount(int count) {
  SharedRenderers& s = Shared();
  std::lock_guard lock(s.mutex);
  s.bound = std::max(1, count);
}

void SetRendererProcesses(int n) {
  SharedRenderers& s = Shared();
  const std::filesystem::path exe = n > 0 ? RendererPath() : std::filesystem::path();
  if (n > 0 && exe.empty())
    throw std::runtime_error("the renderer executable chaindyn-renderer was not found (beside this program, or $CHAINDYN_RENDERER)");
  std::lock_guard lock(s.mutex);
  if (s.processes != std::max(0, n)) {  // the idle renderers of the other kind go
    s.created -= static_cast<int>(s.idle.size());
    s.idle.clear();
  }
  s.processes = std::max(0, n);
  s.exe = exe;
  if (n > 0) s.bound = n;
}

int RendererProcesses() {
  SharedRenderers& s = Shared();
  std::lock_guard lock(s.mutex);
  return s.processes;
}

int SharedRendererCount() {
  SharedRenderers& s = Shared();
  std::lock_guard lock(s.mutex);
  return s.bound;
}

RendererLease AcquireRenderer() {
  SharedRenderers& s = Shared();
  std::unique_lock lock(s.mutex);
  s.cv.wait(lock, [&] { return !s.idle.empty() || s.created < s.bound; });
  if (!s.idle.empty()) {
    Renderer* r = s.idle.back().release();
    s.idle.pop_back();
    return RendererLease(r);
  }
  ++s.created;
  const std::filesystem::path exe = s.processes > 0 ? s.exe : std::filesystem::path();
  lock.unlock();
  try {
    if (!exe.empty()) return RendererLease(new Renderer(std::make_unique<RenderProcess>(exe)));
    return RendererLease(new Renderer());
  } catch (...) {
    lock.lock();
    --s.created;
    s.cv.notify_one();
    throw;
  }
}

RendererLease::~RendererLease() {
  if (!renderer_) return;
  // Unbind from this thread: the next borrower binds it on its own thread.
  if (!renderer_->in_child_process()) OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0);
  SharedRenderers& s = Shared();
  {
    std::lock_guard lock(s.mutex);
    if (s.created > s.bound) {  // the bound was lowered: retire it
      --s.created;
      delete renderer_;
    } else {
      s.idle.emplace_back(renderer_);
    }
  }
  s.cv.notify_one();
}

void WarmSharedRenderers(int count) {
  count = std::min(count, SharedRendererCount());
  if (count <= 0) return;
  Scene scene;
  Drawable box;
  box.shape = Shape::kBox;
  box.scale = Vector3d(0.2, 0.2, 0.2);
  box.local_bounds = PrimitiveBounds(box.shape, box.scale);
  box.has_color = true;
  scene.drawables.push_back(box);
  scene.bounds = box.local_bounds;
  for (int c = 0; c < 8; ++c) scene.hull.push_back(box.local_bounds.corner(static_cast<AlignedBox3d::CornerType>(c)));
  RenderOptions options;
  options.caption = "t = 0.00 s";
  const RobotMeshes no_meshes;
  // Each thread holds its lease until every thread has one, so the `count` pictures are drawn
  // on `count` different renderers (a lease returned early would be borrowed again).
  std::latch all_leased(count);
  std::exception_ptr error;
  std::mutex error_mutex;
  std::vector<std::thread> threads;
  for (int i = 0; i < count; ++i)
    threads.emplace_back([&] {
      auto keep = [&] {
        std::lock_guard lock(error_mutex);
        if (!error) error = std::current_exception();
      };
      std::optional<RendererLease> lease;
      try {
        lease.emplace(AcquireRenderer());
      } catch (...) {
        keep();
      }
      all_leased.arrive_and_wait();  // reached by every thread, leased or not
      try {
        if (lease) (*lease)->RenderPng(scene, no_meshes, options);
      } catch (...) {
        keep();
      }
    });
  for (auto& t : threads) t.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace chaindyn::render
