// chaindyn/core/urdf/robot.cpp — URDF -> chaindyn::Model (see robot.hpp and docs/urdf.md).
//
// Pipeline: text checks (size, depth, no DTD) -> TinyXML scan (numbers finite, document order)
// -> tree check from the joint lists (cycles, roots, missing links) -> urdfdom under a mutex
// in the C locale -> physical checks (mass, inertia) -> depth-first model build through
// ModelBuilder -> visuals and mesh paths -> warnings (massless links, singular M).
#include "core/urdf/robot.hpp"

#include <clocale>
#include <locale.h>

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <fstream>
#include <map>
#include <mutex>
#include <random>
#include <set>
#include <sstream>

#include "core/data.hpp"
#include "core/mass_matrix.hpp"
#include "core/urdf/xml_checks.hpp"

namespace chaindyn::urdf {

namespace fs = std::filesystem;

namespace {

// ---- urdfdom under a mutex, in the C numeric locale, its log captured ----------------------
class CaptureLog : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) messages.push_back(text);
  }
  std::vector<std::string> messages;
};

std::mutex& UrdfdomMutex() {
  static std::mutex m;
  return m;
}

// urdfdom 3.0.1 parses numbers through a classic-imbued stringstream, but older versions used
// std::stod (strtod: the C locale of the thread). We switch this thread to the "C" locale with
// uselocale (per thread, unlike setlocale) for the duration of the call, so "1.57" parses as
// 1.57 whatever the process locale is (tests/urdf/locale_test.cpp runs it under de_DE).
class CNumericLocale {
 public:
  CNumericLocale() {
    c_ = newlocale(LC_ALL_MASK, "C", static_cast<locale_t>(0));
    if (c_) old_ = uselocale(c_);
  }
  ~CNumericLocale() {
    if (c_) {
      uselocale(old_);
      freelocale(c_);
    }
  }
  CNumericLocale(const CNumericLocale&) = delete;
  CNumericLocale& operator=(const CNumericLocale&) = delete;

 private:
  locale_t c_ = static_cast<locale_t>(0);
  locale_t old_ = static_cast<locale_t>(0);
};

::urdf::ModelInterfaceSharedPtr ParseWithUrdfdom(const std::string& xml) {
  std::lock_guard<std::mutex> lock(UrdfdomMutex());
  CaptureLog capture;
  console_bridge::useOutputHandler(&capture);
  ::urdf::ModelInterfaceSharedPtr model;
  try {
    CNumericLocale c_locale;
    model = ::urdf::parseURDF(xml);
  } catch (const std::exception& e) {
    capture.messages.push_back(e.what());
    model.reset();
  }
  console_bridge::restorePreviousOutputHandler();
  if (!model) {
    std::string why;
    for (const auto& m : capture.messages) why += (why.empty() ? "" : "; ") + m;
    throw UrdfError("", "urdfdom rejected the URDF" + (why.empty() ? std::string() : ": " + why));
  }
  return model;
}

// ---- conversions ------------------------------------------------------------------------------
// urdfdom stores <origin rpy> as the quaternion of R = Rz(yaw) Ry(pitch) Rx(roll) (the URDF
// convention, = core's RpyToRotation); its rotation matrix is that R exactly up to rounding.
SE3 ToSE3(const ::urdf::Pose& pose) {
  const Eigen::Quaterniond q(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z);
  return SE3(q.normalized().toRotationMatrix(), Vector3d(pose.position.x, pose.position.y, pose.position.z));
}

Vector3d ToVec(const ::urdf::Vector3& v) { return Vector3d(v.x, v.y, v.z); }

// <inertial>: mass m, COM c = origin.xyz, I_c = R I R^T with R from origin.rpy and I the
// <inertia> tensor in the inertial frame; all expressed in the link frame. Validated here.
SpatialInertia ToInertia(const ::urdf::Inertial& in, const std::string& link) {
  const std::string owner = "link '" + link + "'";
  if (!std::isfinite(in.mass)) throw UrdfError(owner, "mass is not finite");
  if (in.mass < 0) throw UrdfError(owner, "mass " + std::to_string(in.mass) + " is negative");
  Matrix3d I;
  I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
  if (!I.allFinite()) throw UrdfError(owner, "inertia is not finite");
  if (I.cwiseAbs().maxCoeff() > 0) {
    // Principal moments l1 <= l2 <= l3 must be > 0 (positive definite) and satisfy the
    // triangle inequality l3 <= l1 + l2 (a real body's moments do), with a relative tolerance
    // of 1e-4 of the trace for rounded numbers in real files.
    const Eigen::SelfAdjointEigenSolver<Matrix3d> es(I);
    const Vector3d l = es.eigenvalues();
    std::ostringstream moments;
    moments.precision(6);
    moments << "(principal moments " << l[0] << ", " << l[1] << ", " << l[2] << ")";
    if (!(l[0] > 0)) throw UrdfError(owner, "inertia is not positive definite " + moments.str());
    if (l[2] > l[0] + l[1] + 1e-4 * l.sum())
      throw UrdfError(owner, "inertia breaks the triangle inequality " + moments.str());
  }
  // (A zero tensor with mass > 0 is a point mass, as in the textbook 2R arm: allowed.)
  const SE3 X = ToSE3(in.origin);
  return SpatialInertia(in.mass, X.p, X.R * I * X.R.transpose());
}

std::string ReadFile(const fs::path& file, std::size_t max_bytes) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) throw UrdfError("", "cannot open URDF file '" + file.string() + "'");
  const auto size = fs::file_size(file, ec);
  if (!ec && size > max_bytes)
    throw UrdfError("", "URDF is " + std::to_string(size) + " bytes, larger than the limit of " +
                            std::to_string(max_bytes) + " bytes");
  std::ifstream in(file, std::ios::binary);
  if (!in) throw UrdfError("", "cannot open URDF file '" + file.string() + "'");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Turns core's InvalidArgument from the ModelBuilder into a UrdfError naming the element.
template <class F>
auto Named(const std::string& owner, F&& f) {
  try {
    return f();
  } catch (const InvalidArgument& e) {
    throw UrdfError(owner, e.what());
  }
}

// M(q) by the composite rigid body algorithm (core/mass_matrix.hpp); "singular" when its
// smallest eigenvalue is below 1e-12 of the largest (used only for the load-time check).
bool MassMatrixSingularAt(const Model& model, Data& data, const VectorXd& q) {
  const MatrixXd& M = MassMatrix(model, data, q);
  const Eigen::SelfAdjointEigenSolver<MatrixXd> es(M, Eigen::EigenvaluesOnly);
  const double lmax = es.eigenvalues().cwiseAbs().maxCoeff();
  return !(es.eigenvalues().minCoeff() > 1e-12 * std::max(lmax, 1e-300));
}

}  // namespace

Robot LoadUrdfString(const std::string& xml, const fs::path& base_dir, const LoadOptions& options) {
  // ---- 1-3: text, numbers, tree (before urdfdom) -------------------------------------------
  detail::CheckXmlText(xml, options);
  const detail::XmlSummary doc = detail::ScanUrdfDocument(xml);
  const std::string root = detail::CheckTree(doc, options);

  // ---- 4: urdfdom ----------------------------------------------------------------------------
  const ::urdf::ModelInterfaceSharedPtr urdf = ParseWithUrdfdom(xml);

  Robot robot;
  robot.urdf = xml;
  robot.source_dir = base_dir;

  // Children of each link in URDF document order (urdfdom orders them by name).
  std::map<std::string, std::vector<const detail::XmlJoint*>> children;
  for (const auto& j : doc.joints) children[j.parent].push_back(&j);

  // ---- 5: depth-first build from the root, children in document order -----------------------
  // Joint order = this pre-order: a joint's index is the order in which the walk reaches it.
  ModelBuilder builder(urdf->getName().empty() ? "robot" : urdf->getName(), root);
  struct Item {
    std::string link;
    const detail::XmlJoint* joint;  // the joint that reaches `link` (nullptr: the root)
    int parent_body;                // body the parent link is attached to (-1: the base)
    SE3 X_parent;                   // T_{parent_body,parent_link}
    int depth;                      // links from the root
    int moving;                     // moving joints from the root
  };
  struct Placed {
    int body;
    int depth;
    int moving;
  };
  std::map<std::string, Placed> placed;
  std::vector<std::string> link_order;
  std::vector<Item> stack{{root, nullptr, -1, SE3(), 0, 0}};
  while (!stack.empty()) {
    const Item it = stack.back();
    stack.pop_back();
    int body = -1;  // the body `it.link` is attached to
    SE3 X;          // T_{body,link}
    int moving = it.moving;
    if (it.joint) {
      const ::urdf::JointConstSharedPtr j = urdf->getJoint(it.joint->name);
      const ::urdf::LinkConstSharedPtr child = urdf->getLink(it.link);
      if (!j || !child) throw UrdfError("joint '" + it.joint->name + "'", "missing after parsing");
      const std::string owner = "joint '" + j->name + "'";
      const SE3 origin = it.X_parent * ToSE3(j->parent_to_joint_origin_transform);  // T_{parent_body,child}
      const SpatialInertia I = child->inertial ? ToInertia(*child->inertial, child->name) : SpatialInertia();
      if (j->type == ::urdf::Joint::FIXED) {
        // Merged into the parent body; the link stays a frame.
        Named(owner, [&] { return builder.AddFrame(child->name, it.parent_body, origin); });
        Named("link '" + child->name + "'", [&] {
          builder.AddFixedInertia(it.parent_body, origin, I);
          return 0;
        });
        body = it.parent_body;
        X = origin;
      } else {
        JointSpec spec;
        spec.name = j->name;
        spec.parent = it.parent_body;
        spec.origin = origin;  // M_{parent,child}
        const Vector3d axis = ToVec(j->axis);
        if (!(axis.norm() > 1e-12)) throw UrdfError(owner, "axis is zero");
        // URDF semantics: the axis is normalised. The chaindyn extension normalize="false" keeps
        // it as written (the book's screw axes need not be unit: exp([S] theta), |omega| != 1).
        const Vector3d a = it.joint->axis_as_written ? axis : Vector3d(axis.normalized());
        if (j->type == ::urdf::Joint::PRISMATIC) {
          spec.type = JointType::kPrismatic;
          spec.A << Vector3d::Zero(), a;  // A = (0, axis)
        } else {
          spec.type = j->type == ::urdf::Joint::CONTINUOUS ? JointType::kContinuous : JointType::kRevolute;
          spec.A << a, Vector3d::Zero();  // A = (axis, 0)
        }
        if (j->limits) {
          const auto& L = *j->limits;
          if (spec.type != JointType::kContinuous) {
            if (L.lower > L.upper)
              throw UrdfError(owner, "limit lower " + std::to_string(L.lower) + " > upper " + std::to_string(L.upper));
            spec.limits.lower = L.lower;
            spec.limits.upper = L.upper;
          }
          if (L.velocity < 0) throw UrdfError(owner, "limit velocity is negative");
          if (L.effort < 0) throw UrdfError(owner, "limit effort is negative");
          spec.limits.velocity = L.velocity;
          spec.limits.effort = L.effort;
        }
        if (j->dynamics) {
          if (j->dynamics->damping < 0) throw UrdfError(owner, "damping is negative");
          if (j->dynamics->friction < 0) throw UrdfError(owner, "friction is negative");
          spec.damping = j->dynamics->damping;
          spec.friction = j->dynamics->friction;
        }
        body = Named(owner, [&] { return builder.AddBody(spec, I, child->name); });
        ++moving;
      }
    }
    placed[it.link] = Placed{body, it.depth, moving};
    link_order.push_back(it.link);
    const auto ch = children.find(it.link);
    if (ch == children.end()) continue;
    // Push in reverse so the first child in the document is visited (and numbered) first.
    for (auto r = ch->second.rbegin(); r != ch->second.rend(); ++r)
      stack.push_back({(*r)->child, *r, body, X, it.depth + 1, moving});
  }
  if (builder.dof() == 0) throw UrdfError("", "the robot has no moving joints (nothing to compute)");

  // ---- 6: tip frame ----------------------------------------------------------------------
  // Default: the deepest link of the longest chain, counting every joint (fixed ones too);
  // ties go to the link reached through fewer moving joints (a rigid tool/TCP frame beats a
  // gripper finger), then to the first in joint order. See docs/urdf.md.
  if (options.tip_frame) {
    Named("", [&] {
      builder.SetTipFrame(*options.tip_frame);
      return 0;
    });
  } else {
    std::string best;
    int best_depth = -1, best_moving = 0;
    for (const auto& name : link_order) {
      const Placed& p = placed[name];
      if (p.body < 0) continue;
      if (p.depth > best_depth || (p.depth == best_depth && p.moving < best_moving))
        best = name, best_depth = p.depth, best_moving = p.moving;
    }
    builder.SetTipFrame(best);
  }
  robot.model = builder.Build();
  const Model& model = robot.model;

  // ---- 7: visuals and meshes ---------------------------------------------------------------
  std::set<fs::path> meshes;
  for (const auto& name : link_order) {
    const ::urdf::LinkConstSharedPtr link = urdf->getLink(name);
    for (const auto& v : link->visual_array) {
      if (!v || !v->geometry) continue;
      Visual vis;
      vis.link = name;
      vis.frame = model.FindFrame(name);
      vis.origin = ToSE3(v->origin);
      const auto& g = *v->geometry;
      switch (g.type) {
        case ::urdf::Geometry::MESH: {
          const auto& m = static_cast<const ::urdf::Mesh&>(g);
          vis.type = GeometryType::kMesh;
          vis.mesh_uri = m.filename;
          vis.scale = ToVec(m.scale);
          bool found = false;
          const fs::path p = detail::ResolveMeshUri(m.filename, name, base_dir, options.package_paths, found);
          if (!found) {
            if (options.require_meshes)
              throw UrdfError("link '" + name + "'", "mesh '" + m.filename + "' not found" +
                                                         (p.empty() ? std::string() : " at '" + p.string() + "'"));
            robot.warnings.push_back("link '" + name + "': mesh '" + m.filename + "' not found; not drawn");
          } else {
            vis.mesh_path = p;
            meshes.insert(p);
          }
          break;
        }
        case ::urdf::Geometry::BOX:
          vis.type = GeometryType::kBox;
          vis.size = ToVec(static_cast<const ::urdf::Box&>(g).dim);
          break;
        case ::urdf::Geometry::CYLINDER: {
          const auto& c = static_cast<const ::urdf::Cylinder&>(g);
          vis.type = GeometryType::kCylinder;
          vis.size = Vector3d(c.radius, c.length, 0);
          break;
        }
        case ::urdf::Geometry::SPHERE:
          vis.type = GeometryType::kSphere;
          vis.size = Vector3d(static_cast<const ::urdf::Sphere&>(g).radius, 0, 0);
          break;
      }
      vis.material = v->material_name;
      if (v->material) {
        const auto& c = v->material->color;
        vis.color = Color{c.r, c.g, c.b, c.a};
        vis.has_color = true;
        if (vis.material.empty()) vis.material = v->material->name;
      }
      robot.visuals.push_back(std::move(vis));
    }
  }
  robot.meshes.assign(meshes.begin(), meshes.end());

  // ---- 8: warnings: massless links, singular mass matrix -----------------------------------
  // Only bodies moved by a joint: a fixed tool/TCP frame without <inertial> is normal.
  for (const auto& name : link_order) {
    const int b = placed[name].body;
    if (b < 0 || model.body_names[b] != name) continue;
    if (!urdf->getLink(name)->inertial)
      robot.warnings.push_back("link '" + name + "' has no <inertial>: treated as massless");
  }
  // A moving joint whose whole subtree carries no mass and no inertia has M_ii = 0 at every q.
  const int n = model.dof();
  std::vector<double> sub(n, 0.0);
  for (int i = n - 1; i >= 0; --i) {
    sub[i] += model.inertia[i].mass + model.inertia[i].inertia_com.cwiseAbs().sum();
    if (model.parent[i] >= 0) sub[model.parent[i]] += sub[i];
  }
  for (int i = 0; i < n; ++i)
    if (sub[i] == 0) {
      robot.warnings.push_back("joint '" + model.joints[i].name +
                               "' moves only massless links: the mass matrix is singular, forward dynamics "
                               "and simulation will refuse this robot");
      robot.mass_matrix_singular = true;
    }
  // Otherwise M can still be singular at every q (e.g. a point mass on its own joint axis):
  // check two random states within the limits.
  if (!robot.mass_matrix_singular && n <= 64) {
    Data data(model);
    std::mt19937 rng(12345);
    bool singular = true;
    for (int trial = 0; trial < 2 && singular; ++trial) {
      VectorXd q(n);
      for (int i = 0; i < n; ++i) {
        const auto& L = model.joints[i].limits;
        const double lo = std::isfinite(L.lower) ? L.lower : -3.0, hi = std::isfinite(L.upper) ? L.upper : 3.0;
        q[i] = std::uniform_real_distribution<double>(lo, hi)(rng);
      }
      singular = MassMatrixSingularAt(model, data, q);
    }
    if (singular) {
      robot.warnings.push_back("the mass matrix is singular at random states (a moving body without inertia "
                               "about its joint axis): forward dynamics and simulation will refuse this robot");
      robot.mass_matrix_singular = true;
    }
  }
  return robot;
}

Robot LoadUrdfFile(const fs::path& file, const LoadOptions& options) {
  const std::string xml = ReadFile(file, options.max_bytes);
  std::error_code ec;
  fs::path dir = fs::weakly_canonical(file, ec).parent_path();
  if (ec || dir.empty()) dir = file.parent_path();
  return LoadUrdfString(xml, dir, options);
}

}  // namespace chaindyn::urdf
