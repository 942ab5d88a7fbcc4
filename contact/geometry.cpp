#include "contact/geometry.hpp"

#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <stdexcept>

extern "C" {
#include <libqhull_r/qhull_ra.h>
}

#include "core/urdf/robot.hpp"
#include "meshconv/client.hpp"
#include "meshconv/format.hpp"

namespace chaindyn::contact {

namespace fs = std::filesystem;

double Shape::BoundingRadius() const {
  switch (type) {
    case ShapeType::kSphere: return size[0];
    case ShapeType::kBox: return 0.5 * size.norm();
    case ShapeType::kCylinder: return std::hypot(size[0], 0.5 * size[1]);
    case ShapeType::kConvex: {
      double r = 0;
      for (const Vector3d& v : hull->vertices) r = std::max(r, v.norm());
      return r;
    }
  }
  return 0;
}

Hull ConvexHull(const std::vector<Vector3d>& points) {
  if (points.size() < 4) throw std::runtime_error("a convex hull needs at least 4 points");
  std::vector<coordT> coords(3 * points.size());
  for (std::size_t i = 0; i < points.size(); ++i)
    for (int k = 0; k < 3; ++k) coords[3 * i + k] = points[i][k];
  qhT qh_qh;
  qhT* qh = &qh_qh;
  FILE* quiet = std::fopen("/dev/null", "w");
  qh_zero(qh, quiet);
  // Qt: triangulated facets; the hull's vertices are input points (no joggle moves them)
  char options[] = "qhull Qt";
  const int exitcode =
      qh_new_qhull(qh, 3, static_cast<int>(points.size()), coords.data(), False, options, nullptr, quiet);
  Hull hull;
  if (exitcode == 0) {
    std::map<int, int> index;  // input point -> hull vertex
    Vector3d centre = Vector3d::Zero();
    vertexT* vertex;
    FORALLvertices {
      const int id = qh_pointid(qh, vertex->point);
      index[id] = static_cast<int>(hull.vertices.size());
      hull.vertices.push_back(points[static_cast<std::size_t>(id)]);
      centre += hull.vertices.back();
    }
    centre /= static_cast<double>(hull.vertices.size());
    facetT* facet;
    FORALLfacets {
      int tri[3], k = 0;
      vertexT** vertexp;
      FOREACHvertex_(facet->vertices) {
        if (k < 3) tri[k] = index[qh_pointid(qh, vertex->point)];
        ++k;
      }
      if (k != 3) continue;
      // outward: (b - a) x (c - a) points away from the centre
      const Vector3d& a = hull.vertices[tri[0]];
      const Vector3d nrm = (hull.vertices[tri[1]] - a).cross(hull.vertices[tri[2]] - a);
      if (nrm.dot(a - centre) < 0) std::swap(tri[1], tri[2]);
      hull.triangles.insert(hull.triangles.end(), tri, tri + 3);
    }
  }
  qh_freeqhull(qh, !qh_ALL);
  int curlong = 0, totlong = 0;
  qh_memfreeshort(qh, &curlong, &totlong);
  if (quiet) std::fclose(quiet);
  if (exitcode != 0 || hull.triangles.empty())
    throw std::runtime_error("the points span no volume (a flat or degenerate mesh has no convex hull)");
  return hull;
}

Hull MeshHull(const std::string& mesh_path, const Vector3d& scale) {
  static std::atomic<unsigned> counter{0};
  const fs::path out = fs::temp_directory_path() /
                       ("chaindyn-hull-" + std::to_string(::getpid()) + "-" + std::to_string(counter++) + ".cdm");
  const meshconv::ConvertResult r = meshconv::ConvertMesh(mesh_path, out);
  if (!r.ok) throw std::runtime_error(r.error);
  std::ifstream in(out, std::ios::binary);
  std::stringstream bytes;
  bytes << in.rdbuf();
  in.close();
  std::error_code ec;
  fs::remove(out, ec);
  const meshconv::TriMesh mesh = meshconv::ReadTriMesh(bytes.str());
  std::vector<Vector3d> points;
  points.reserve(mesh.vertices());
  for (const meshconv::Submesh& s : mesh.submeshes)
    for (std::size_t i = 0; i < s.vertex_count(); ++i)
      points.emplace_back(scale[0] * s.positions[3 * i], scale[1] * s.positions[3 * i + 1],
                          scale[2] * s.positions[3 * i + 2]);
  return ConvexHull(points);
}

namespace {

// Hulls by (file, scale), made once per process: the converter runs in a child process.
std::shared_ptr<const Hull> CachedMeshHull(const fs::path& path, const Vector3d& scale) {
  static std::mutex mutex;
  static std::map<std::string, std::shared_ptr<const Hull>> cache;
  std::ostringstream key;
  key.precision(17);
  key << path.string() << '|' << scale.x() << ',' << scale.y() << ',' << scale.z() << '|'
      << fs::last_write_time(path).time_since_epoch().count();
  {
    std::lock_guard<std::mutex> lock(mutex);
    const auto it = cache.find(key.str());
    if (it != cache.end()) return it->second;
  }
  auto hull = std::make_shared<const Hull>(MeshHull(path.string(), scale));
  std::lock_guard<std::mutex> lock(mutex);
  cache.emplace(key.str(), hull);
  return hull;
}

}  // namespace

std::string NoCollisionGeometryDetail(const RobotShapes& shapes) {
  const auto& bare = shapes.bare_links;
  if (bare.empty()) return "";
  std::string list;
  for (std::size_t i = 0; i < bare.size() && i < 32; ++i) list += (i ? ", '" : "'") + bare[i] + "'";
  if (bare.size() > 32) list += ", ... (" + std::to_string(bare.size()) + " links)";
  return "links without <collision> touch nothing: " + list;
}

RobotShapes ShapesOf(const urdf::Robot& robot) {
  RobotShapes out;
  const Model& model = robot.model;
  std::map<std::string, bool> has;
  for (const urdf::Collision& c : robot.collisions) {
    const Frame& f = model.frames[c.frame];
    Shape s;
    s.body = f.body;
    s.placement = f.placement * c.origin;
    s.link = c.link;
    s.size = c.size;
    switch (c.type) {
      case urdf::GeometryType::kSphere: s.type = ShapeType::kSphere; break;
      case urdf::GeometryType::kBox: s.type = ShapeType::kBox; break;
      case urdf::GeometryType::kCylinder: s.type = ShapeType::kCylinder; break;
      case urdf::GeometryType::kMesh:
        s.type = ShapeType::kConvex;
        try {
          s.hull = CachedMeshHull(c.mesh_path, c.scale);
        } catch (const std::exception& e) {
          out.warnings.push_back("link '" + c.link + "': collision mesh '" + c.mesh_uri + "' has no hull (" + e.what() +
                                 "); it touches nothing");
          continue;
        }
        break;
    }
    has[c.link] = true;
    out.shapes.push_back(std::move(s));
  }
  // every URDF link is a frame of the same name (core/urdf/robot.hpp)
  for (const Frame& f : model.frames)
    if (!has.count(f.name)) {
      has[f.name] = false;
      out.bare_links.push_back(f.name);
    }
  return out;
}

}  // namespace chaindyn::contact
