#include "render/worker_wire.hpp"

#include <cstring>
#include <type_traits>

namespace chaindyn::render::wire {
namespace {

constexpr char kMagic[4] = {'C', 'D', 'R', '1'};

// Values as their bytes (x86-64 and every platform the project builds on are little-endian).
class Out {
 public:
  template <typename T>
  void Put(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    s_.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  void Bytes(const void* p, std::size_t n) {
    if (n > 0) s_.append(static_cast<const char*>(p), n);  // an empty vector's data() may be null
  }
  void Str(std::string_view v) {
    Put(static_cast<std::uint32_t>(v.size()));
    s_.append(v);
  }
  template <typename T>
  void Vec(const std::vector<T>& v) {
    Put(static_cast<std::uint32_t>(v.size()));
    Bytes(v.data(), v.size() * sizeof(T));
  }
  void V3(const Vector3d& v) { Bytes(v.data(), 3 * sizeof(double)); }
  void Box(const AlignedBox3d& b) {
    V3(b.min());
    V3(b.max());
  }
  void Pose(const SE3& T) {
    Bytes(T.R.data(), 9 * sizeof(double));
    V3(T.p);
  }
  void Color(const urdf::Color& c) { Bytes(&c, sizeof c); }
  void Cam(const Camera& c) {
    V3(c.position);
    V3(c.target);
    V3(c.up);
    Put(c.fov_deg);
  }
  std::string& str() { return s_; }

 private:
  std::string s_;
};

class In {
 public:
  explicit In(std::string_view s) : s_(s) {}
  const char* Take(std::size_t n) {
    if (n > s_.size() - at_) throw WireError("renderer message ends early (" + std::to_string(s_.size()) + " bytes)");
    const char* p = s_.data() + at_;
    at_ += n;
    return p;
  }
  template <typename T>
  T Get() {
    T v;
    std::memcpy(&v, Take(sizeof v), sizeof v);
    return v;
  }
  std::uint32_t Count(std::size_t element_bytes) {
    const auto n = Get<std::uint32_t>();
    if (static_cast<std::uint64_t>(n) * element_bytes > s_.size() - at_)
      throw WireError("renderer message declares " + std::to_string(n) + " elements past its end");
    return n;
  }
  std::string Str() {
    const std::uint32_t n = Count(1);
    return std::string(Take(n), n);
  }
  template <typename T>
  std::vector<T> Vec() {
    const std::uint32_t n = Count(sizeof(T));
    std::vector<T> v(n);
    if (n > 0) std::memcpy(v.data(), Take(n * sizeof(T)), n * sizeof(T));  // data() of an empty one may be null
    return v;
  }
  Vector3d V3() {
    Vector3d v;
    std::memcpy(v.data(), Take(3 * sizeof(double)), 3 * sizeof(double));
    return v;
  }
  AlignedBox3d Box() {
    const Vector3d lo = V3();
    const Vector3d hi = V3();
    AlignedBox3d b;
    b.min() = lo;
    b.max() = hi;
    return b;
  }
  SE3 Pose() {
    SE3 T;
    std::memcpy(T.R.data(), Take(9 * sizeof(double)), 9 * sizeof(double));
    T.p = V3();
    return T;
  }
  urdf::Color Color() { return Get<urdf::Color>(); }
  Camera Cam() {
    Camera c;
    c.position = V3();
    c.target = V3();
    c.up = V3();
    c.fov_deg = Get<double>();
    return c;
  }
  std::string_view Rest() {
    std::string_view r = s_.substr(at_);
    at_ = s_.size();
    return r;
  }
  void End() const {
    if (at_ != s_.size()) throw WireError("renderer message has " + std::to_string(s_.size() - at_) + " bytes too many");
  }

 private:
  std::string_view s_;
  std::size_t at_ = 0;
};

void PutMesh(Out& o, const Mesh& m) {
  o.Str(m.path.string());
  o.Put(static_cast<std::uint32_t>(m.parts.size()));
  for (const MeshPart& p : m.parts) {
    o.Vec(p.positions);
    o.Vec(p.normals);
    o.Vec(p.indices);
    o.Color(p.color);
    o.Put(static_cast<std::uint8_t>(p.has_color));
  }
  o.Box(m.bounds);
  o.Put(static_cast<std::uint64_t>(m.triangles));
  o.Put(static_cast<std::uint64_t>(m.vertices));
}

std::shared_ptr<const Mesh> GetMesh(In& in) {
  auto m = std::make_shared<Mesh>();
  m->path = in.Str();
  const std::uint32_t parts = in.Count(1);
  m->parts.resize(parts);
  for (MeshPart& p : m->parts) {
    p.positions = in.Vec<float>();
    p.normals = in.Vec<float>();
    p.indices = in.Vec<std::uint32_t>();
    if (p.normals.size() != p.positions.size() || p.positions.size() % 3 != 0 || p.indices.size() % 3 != 0)
      throw WireError("renderer message holds a mesh part whose arrays do not match");
    const std::uint32_t vertices = static_cast<std::uint32_t>(p.positions.size() / 3);
    for (std::uint32_t i : p.indices)
      if (i >= vertices) throw WireError("renderer message holds a mesh index past its vertices");
    p.color = in.Color();
    p.has_color = in.Get<std::uint8_t>() != 0;
  }
  m->bounds = in.Box();
  m->triangles = in.Get<std::uint64_t>();
  m->vertices = in.Get<std::uint64_t>();
  return m;
}

void PutScene(Out& o, const Scene& s) {
  o.Put(static_cast<std::uint32_t>(s.drawables.size()));
  for (const Drawable& d : s.drawables) {
    o.Put(static_cast<std::uint8_t>(d.shape));
    o.Put(static_cast<std::int32_t>(d.visual));
    o.Put(static_cast<std::int32_t>(d.body));
    o.Pose(d.pose);
    o.V3(d.scale);
    o.Color(d.color);
    o.Put(static_cast<std::uint8_t>(d.has_color));
    o.Str(d.mesh_path.string());
    o.Box(d.local_bounds);
  }
  o.Pose(s.base);
  o.Pose(s.tip);
  o.Box(s.bounds);
  o.Put(static_cast<std::uint32_t>(s.hull.size()));
  for (const Vector3d& p : s.hull) o.V3(p);
}

Scene GetScene(In& in) {
  Scene s;
  s.drawables.resize(in.Count(1));
  for (Drawable& d : s.drawables) {
    const auto shape = in.Get<std::uint8_t>();
    if (shape > static_cast<std::uint8_t>(Shape::kSphere)) throw WireError("renderer message holds an unknown shape");
    d.shape = static_cast<Shape>(shape);
    d.visual = in.Get<std::int32_t>();
    d.body = in.Get<std::int32_t>();
    d.pose = in.Pose();
    d.scale = in.V3();
    d.color = in.Color();
    d.has_color = in.Get<std::uint8_t>() != 0;
    d.mesh_path = in.Str();
    d.local_bounds = in.Box();
  }
  s.base = in.Pose();
  s.tip = in.Pose();
  s.bounds = in.Box();
  s.hull.resize(in.Count(3 * sizeof(double)));
  for (Vector3d& p : s.hull) p = in.V3();
  return s;
}

void PutOptions(Out& o, const RenderOptions& r) {
  o.Put(static_cast<std::int32_t>(r.width));
  o.Put(static_cast<std::int32_t>(r.height));
  o.Put(static_cast<std::uint8_t>(r.camera.has_value()));
  if (r.camera) o.Cam(*r.camera);
  o.Put(static_cast<std::uint8_t>(r.frame_bounds.has_value()));
  if (r.frame_bounds) o.Box(*r.frame_bounds);
  o.Put(static_cast<std::uint8_t>(r.grid));
  o.Put(static_cast<std::uint8_t>(r.triads));
  o.Color(r.background);
  o.Put(static_cast<std::int32_t>(r.supersample));
  o.Str(r.caption);
  o.Put(static_cast<std::uint8_t>(r.time_caption));
  o.Put(static_cast<std::uint64_t>(r.max_triangles));
  o.Put(static_cast<std::int64_t>(r.deadline.time_since_epoch().count()));
}

RenderOptions GetOptions(In& in) {
  RenderOptions r;
  r.width = in.Get<std::int32_t>();
  r.height = in.Get<std::int32_t>();
  if (in.Get<std::uint8_t>()) r.camera = in.Cam();
  if (in.Get<std::uint8_t>()) r.frame_bounds = in.Box();
  r.grid = in.Get<std::uint8_t>() != 0;
  r.triads = in.Get<std::uint8_t>() != 0;
  r.background = in.Color();
  r.supersample = in.Get<std::int32_t>();
  r.caption = in.Str();
  r.time_caption = in.Get<std::uint8_t>() != 0;
  r.max_triangles = in.Get<std::uint64_t>();
  r.deadline = std::chrono::steady_clock::time_point(std::chrono::steady_clock::duration(in.Get<std::int64_t>()));
  return r;
}

}  // namespace

std::string EncodeRequest(const Request& r) {
  Out o;
  o.Bytes(kMagic, sizeof kMagic);
  o.Vec(r.forget);
  o.Put(static_cast<std::uint32_t>(r.add.size()));
  for (const auto& [id, mesh] : r.add) {
    o.Put(id);
    PutMesh(o, *mesh);
  }
  o.Vec(r.visual_meshes);
  PutScene(o, r.scene);
  PutOptions(o, r.options);
  o.Put(static_cast<std::uint8_t>(r.want_rgba));
  return std::move(o.str());
}

Request DecodeRequest(std::string_view payload) {
  In in(payload);
  if (std::memcmp(in.Take(sizeof kMagic), kMagic, sizeof kMagic) != 0) throw WireError("not a renderer request");
  Request r;
  r.forget = in.Vec<std::uint64_t>();
  r.add.resize(in.Count(sizeof(std::uint64_t)));
  for (auto& [id, mesh] : r.add) {
    id = in.Get<std::uint64_t>();
    mesh = GetMesh(in);
  }
  r.visual_meshes = in.Vec<std::uint64_t>();
  r.scene = GetScene(in);
  r.options = GetOptions(in);
  r.want_rgba = in.Get<std::uint8_t>() != 0;
  in.End();
  return r;
}

std::string EncodeReply(const Reply& r) {
  Out o;
  o.Put(static_cast<std::uint8_t>(r.kind));
  switch (r.kind) {
    case ReplyKind::kOk:
      o.Cam(r.camera);
      o.Bytes(r.bytes.data(), r.bytes.size());
      break;
    case ReplyKind::kTimeout:
      break;
    case ReplyKind::kTooManyTriangles:
      o.Put(r.triangles);
      o.Put(r.limit);
      break;
    case ReplyKind::kInvalidArgument:
      o.Str(r.argument);
      o.Str(r.message);
      break;
    case ReplyKind::kError:
      o.Str(r.message);
      break;
  }
  return std::move(o.str());
}

Reply DecodeReply(std::string_view payload) {
  In in(payload);
  Reply r;
  const auto kind = in.Get<std::uint8_t>();
  if (kind > static_cast<std::uint8_t>(ReplyKind::kError)) throw WireError("renderer reply of unknown kind");
  r.kind = static_cast<ReplyKind>(kind);
  switch (r.kind) {
    case ReplyKind::kOk:
      r.camera = in.Cam();
      r.bytes = std::string(in.Rest());
      break;
    case ReplyKind::kTimeout:
      break;
    case ReplyKind::kTooManyTriangles:
      r.triangles = in.Get<std::uint64_t>();
      r.limit = in.Get<std::uint64_t>();
      break;
    case ReplyKind::kInvalidArgument:
      r.argument = in.Str();
      r.message = in.Str();
      break;
    case ReplyKind::kError:
      r.message = in.Str();
      break;
  }
  in.End();
  return r;
}

}  // namespace chaindyn::render::wire
