// chaindyn/core/urdf/robot.cpp — URDF -> chaindyn::Model (see robot.hpp and docs/urdf.md).
//
// Pipeline (one function per stage, LoadUrdfString runs them in order): text checks (size,
// depth, no DTD) -> TinyXML scan (numbers finite, document order) -> tree check from the joint
// lists (cycles, roots, missing links) -> urdfdom under a mutex in the C locale -> BuildTree:
// physical checks (mass, inertia) and the depth-first model build through ModelBuilder ->
// ChooseTip -> BuildCoupling (<mimic>) -> AddVisuals (mesh URIs) -> MassWarnings (massless
// coordinates, singular M).
#include "core/urdf/robot.hpp"

#include <clocale>
#include <locale.h>

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <mutex>
#include <random>
#include <set>
#include <sstream>

#include "core/coupled_dynamics.hpp"
#include "core/urdf/inertia.hpp"
#include "core/urdf/mesh_uri.hpp"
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
// <inertia> tensor in the inertial frame; all expressed in the link frame. Checked (and
// possibly clamped) by detail::CheckInertia.
SpatialInertia ToInertia(const ::urdf::Inertial& in, const std::string& link, const detail::InertiaContext& context,
                         std::vector<Warning>& warnings) {
  detail::InertialValues v;
  v.mass = in.mass;
  v.I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
  const detail::InertialValues checked = detail::CheckInertia(v, link, context, warnings);
  const SE3 X = ToSE3(in.origin);
  return SpatialInertia(checked.mass, X.p, X.R * checked.I * X.R.transpose());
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

// ---- stage: urdfdom and the document ---------------------------------------------------------
struct Parsed {
  detail::XmlSummary doc;
  std::string root;                     // root link
  std::string dropped;                  // the world link dropped (DropWorldLink), or empty
  bool floating_joint = false;          // it came from a `floating` joint
  bool world_root_fixed = false;        // the root is a `world` link fixed to the robot
  ::urdf::ModelInterfaceSharedPtr urdf;
  // Children of each link in URDF document order (urdfdom orders them by name).
  std::map<std::string, std::vector<const detail::XmlJoint*>> children;
};

// The world link below which the free root goes: the parent of the one `floating` joint (a link
// no joint reaches, with no other joint), or, when `floating_wanted`, a root link named "world"
// whose only joint is fixed. Removes that link and joint from the summary; returns its name
// (empty: none) and sets floating_joint when it came from a `floating` joint.
std::string DropWorldLink(detail::XmlSummary& doc, bool floating_wanted, bool& floating_joint,
                          bool& world_root_fixed) {
  floating_joint = false;
  world_root_fixed = false;
  int fj = -1;
  for (size_t k = 0; k < doc.joints.size(); ++k)
    if (doc.joints[k].type == "floating") {
      if (fj >= 0) return "";  // two: CheckTree refuses them
      fj = static_cast<int>(k);
    }
  const auto is_child = [&](const std::string& link) {
    for (const auto& j : doc.joints)
      if (j.child == link) return true;
    return false;
  };
  const auto joints_of = [&](const std::string& link) {
    int count = 0;
    for (const auto& j : doc.joints) count += (j.parent == link) + (j.child == link);
    return count;
  };
  int drop = -1;
  if (fj >= 0) {
    const std::string& world = doc.joints[fj].parent;
    if (is_child(world) || joints_of(world) != 1) return "";  // not from a root world link: refused
    drop = fj;
    floating_joint = true;
  } else {
    for (size_t k = 0; k < doc.joints.size(); ++k) {
      const auto& j = doc.joints[k];
      if (j.parent == "world" && j.type == "fixed" && !is_child("world") && joints_of("world") == 1) {
        world_root_fixed = true;
        if (floating_wanted) drop = static_cast<int>(k);
      }
    }
  }
  if (drop < 0) return "";
  const std::string world = doc.joints[drop].parent;
  doc.joints.erase(doc.joints.begin() + drop);
  for (auto it = doc.links.begin(); it != doc.links.end(); ++it)
    if (*it == world) {
      doc.links.erase(it);
      break;
    }
  return world;
}

void Parse(const std::string& xml, const LoadOptions& options, Parsed& out) {
  detail::CheckXmlText(xml, options);
  out.doc = detail::ScanUrdfDocument(xml);
  out.dropped = DropWorldLink(out.doc, options.base == BaseMode::kFloating, out.floating_joint, out.world_root_fixed);
  out.root = detail::CheckTree(out.doc, options);
  out.urdf = ParseWithUrdfdom(xml);
  for (const auto& j : out.doc.joints) out.children[j.parent].push_back(&j);
}

// ---- stage: the depth-first build -------------------------------------------------------------
struct Placed {
  int body;    // body the link is attached to (-1: the base)
  int depth;   // links from the root
  int moving;  // moving joints from the root
};

struct Tree {
  std::map<std::string, Placed> placed;
  std::vector<std::string> link_order;  // the pre-order of the walk
};

// The JointSpec of a moving joint: type, screw axis A, limits, damping and friction.
JointSpec MovingJointSpec(const ::urdf::Joint& j, const detail::XmlJoint& xml, int parent, const SE3& origin) {
  const std::string owner = "joint '" + j.name + "'";
  JointSpec spec;
  spec.name = j.name;
  spec.parent = parent;
  spec.origin = origin;  // M_{parent,child}
  const Vector3d axis = ToVec(j.axis);
  if (!(axis.norm() > 1e-12)) throw UrdfError(owner, "axis is zero");
  // URDF semantics: the axis is normalised. The chaindyn extension normalize="false" keeps
  // it as written (the book's screw axes need not be unit: exp([S] theta), |omega| != 1).
  const Vector3d a = xml.axis_as_written ? axis : Vector3d(axis.normalized());
  if (j.type == ::urdf::Joint::PRISMATIC) {
    spec.type = JointType::kPrismatic;
    spec.A << Vector3d::Zero(), a;  // A = (0, axis)
  } else {
    spec.type = j.type == ::urdf::Joint::CONTINUOUS ? JointType::kContinuous : JointType::kRevolute;
    spec.A << a, Vector3d::Zero();  // A = (axis, 0)
  }
  if (j.limits) {
    const auto& L = *j.limits;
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
  if (j.dynamics) {
    if (j.dynamics->damping < 0) throw UrdfError(owner, "damping is negative");
    if (j.dynamics->friction < 0) throw UrdfError(owner, "friction is negative");
    spec.damping = j.dynamics->damping;
    spec.friction = j.dynamics->friction;
  }
  return spec;
}

// The farthest a joint origin or a centre of mass may lie from the base origin at q = 0 (m).
// The dynamics carry each link's inertia about the base (terms m |p|^2) and cancel them again:
// the rounding left is ~eps m |p|^2 (eps = 2.2e-16), 2e-8 kg m^2 per kg at 1e4 m, far below a
// real link's own inertia; at 1e6 m it is 2e-4, and at 1e8 m it swamps it (the mass matrix of a
// 1-joint arm came out [[0]]). Loading refuses a model beyond it, naming the joint or link.
constexpr double kMaxModelDistance = 1e4;

// A point of the model (a joint origin, a centre of mass) at q = 0 within kMaxModelDistance.
void CheckDistance(const std::string& owner, const char* what, const Vector3d& p) {
  if (p.norm() <= kMaxModelDistance) return;
  char text[320];
  std::snprintf(text, sizeof text,
                "%s is %.3g m from the base origin at q = 0, beyond the bound of %g m (docs/urdf.md: at that "
                "distance rounding in the dynamics, ~1e-16 m |p|^2 per kg, outgrows a link's own inertia)",
                what, p.norm(), kMaxModelDistance);
  throw UrdfError(owner, text);
}

// The robot's length scale L for judging inertias (core/urdf/inertia.hpp): the largest distance
// from the base origin of a joint origin or a centre of mass at q = 0. A link of mass m then
// contributes up to ~m L^2 to the mass matrix, the scale its inertia's rounding is measured on.
double RobotLengthScale(const Parsed& p) {
  double L = 0;
  std::vector<std::pair<std::string, SE3>> stack{{p.root, SE3()}};  // link, T_{0,link} at q = 0
  while (!stack.empty()) {
    const auto [name, world] = stack.back();
    stack.pop_back();
    const ::urdf::LinkConstSharedPtr link = p.urdf->getLink(name);
    if (link && link->inertial) L = std::max(L, (world * ToSE3(link->inertial->origin)).p.norm());
    const auto ch = p.children.find(name);
    if (ch == p.children.end()) continue;
    for (const detail::XmlJoint* xj : ch->second) {
      const ::urdf::JointConstSharedPtr j = p.urdf->getJoint(xj->name);
      if (!j) continue;
      const SE3 child = world * ToSE3(j->parent_to_joint_origin_transform);
      L = std::max(L, child.p.norm());
      stack.push_back({xj->child, child});
    }
  }
  return std::isfinite(L) ? L : 0.0;
}

// Joint order = the pre-order of a depth-first walk from the root, children in document
// order: a joint's index is the order in which the walk reaches it. Fixed joints merge their
// child into the parent body (the link stays a frame).
Tree BuildTree(const Parsed& p, const LoadOptions& options, ModelBuilder& builder, std::vector<Warning>& warnings) {
  struct Item {
    std::string link;
    const detail::XmlJoint* joint;  // the joint that reaches `link` (nullptr: the root)
    int parent_body;                // body the parent link is attached to (-1: the base)
    SE3 X_parent;                   // T_{parent_body,parent_link}
    int depth, moving;
    SE3 world;                      // T_{0,link} at q = 0
  };
  Tree tree;
  detail::InertiaContext judge;
  judge.strict = options.strict;
  judge.length_scale = RobotLengthScale(p);
  std::vector<Item> stack{{p.root, nullptr, -1, SE3(), 0, 0, SE3()}};
  while (!stack.empty()) {
    const Item it = stack.back();
    stack.pop_back();
    int body = -1;  // the body `it.link` is attached to
    SE3 X;          // T_{body,link}
    SE3 world;      // T_{0,link} at q = 0
    int moving = it.moving;
    if (it.joint) {
      const ::urdf::JointConstSharedPtr j = p.urdf->getJoint(it.joint->name);
      const ::urdf::LinkConstSharedPtr child = p.urdf->getLink(it.link);
      if (!j || !child) throw UrdfError("joint '" + it.joint->name + "'", "missing after parsing");
      const std::string owner = "joint '" + j->name + "'";
      const SE3 origin = it.X_parent * ToSE3(j->parent_to_joint_origin_transform);  // T_{parent_body,child}
      world = it.world * ToSE3(j->parent_to_joint_origin_transform);
      CheckDistance(owner, "its origin", world.p);
      if (child->inertial) CheckDistance("link '" + child->name + "'", "its centre of mass", (world * ToSE3(child->inertial->origin)).p);
      // A fixed joint on a link attached to the base welds the child to the base: to the world
      // when the base is fixed; a floating root carries it along, so it is judged as moving.
      judge.welded = j->type == ::urdf::Joint::FIXED && it.parent_body == -1 && !builder.model().floating;
      const SpatialInertia I =
          child->inertial ? ToInertia(*child->inertial, child->name, judge, warnings) : SpatialInertia();
      if (j->type == ::urdf::Joint::FIXED) {
        Named(owner, [&] { return builder.AddFrame(child->name, it.parent_body, origin); });
        Named("link '" + child->name + "'", [&] {
          builder.AddFixedInertia(it.parent_body, origin, I);
          return 0;
        });
        body = it.parent_body;
        X = origin;
      } else {
        const JointSpec spec = MovingJointSpec(*j, *it.joint, it.parent_body, origin);
        body = Named(owner, [&] { return builder.AddBody(spec, I, child->name); });
        ++moving;
      }
    }
    tree.placed[it.link] = Placed{body, it.depth, moving};
    tree.link_order.push_back(it.link);
    const auto ch = p.children.find(it.link);
    if (ch == p.children.end()) continue;
    // Push in reverse so the first child in the document is visited (and numbered) first.
    for (auto r = ch->second.rbegin(); r != ch->second.rend(); ++r)
      stack.push_back({(*r)->child, *r, body, X, it.depth + 1, moving, world});
  }
  if (builder.dof() == 0 && !builder.model().floating && !options.allow_no_moving_joints)
    throw UrdfError("", "the robot has no moving joints (nothing to compute)");
  return tree;
}

// ---- stage: tip frame --------------------------------------------------------------------------
// Default: the deepest link of the longest chain, counting every joint (fixed ones too); ties
// go to the link reached through fewer moving joints (a rigid tool/TCP frame beats a gripper
// finger), then to the first in joint order. See docs/urdf.md.
void ChooseTip(const Tree& tree, const LoadOptions& options, ModelBuilder& builder) {
  if (options.tip_frame) {
    Named("", [&] {
      builder.SetTipFrame(*options.tip_frame);
      return 0;
    });
    return;
  }
  std::string best;
  int best_depth = -1, best_moving = 0;
  for (const auto& name : tree.link_order) {
    const Placed& p = tree.placed.at(name);
    if (p.body < 0) continue;
    if (p.depth > best_depth || (p.depth == best_depth && p.moving < best_moving))
      best = name, best_depth = p.depth, best_moving = p.moving;
  }
  if (best.empty()) return;  // no moving joint: ModelBuilder::Build's default (the root's last frame)
  builder.SetTipFrame(best);
}

// ---- stage: <mimic> -> JointCoupling -------------------------------------------------------------
// On a moving joint K: q_K = m q_J + o with J a moving joint (chains resolved by JointCoupling,
// cycles refused); on a fixed joint: ignored, warned. A J that does not exist (a published
// URDF bug): the tag is ignored with a warning and K stays independent, as Pinocchio loads it;
// strict refuses it.
void BuildCoupling(const Parsed& p, const LoadOptions& options, Robot& robot, std::vector<Warning>& warnings) {
  const Model& model = robot.model;
  std::vector<MimicSpec> specs;
  for (const auto& xj : p.doc.joints) {
    const ::urdf::JointConstSharedPtr j = p.urdf->getJoint(xj.name);
    if (!j || !j->mimic) continue;
    const std::string owner = "joint '" + j->name + "'";
    const std::string& leader = j->mimic->joint_name;
    if (j->type == ::urdf::Joint::FIXED) {
      warnings.push_back({j->child_link_name, kWarnMimicOnFixedJoint,
                          owner + " is fixed: its <mimic joint=\"" + leader + "\"> is ignored"});
      continue;
    }
    const ::urdf::JointConstSharedPtr lj = p.urdf->getJoint(leader);
    if (!lj) {
      if (options.strict) throw UrdfError(owner, "<mimic joint=\"" + leader + "\"> names a joint that does not exist");
      warnings.push_back({j->child_link_name, kWarnMimicJointMissing,
                          owner + ": <mimic joint=\"" + leader + "\"> names a joint that does not exist: the tag is " +
                              "ignored, the joint moves on its own"});
      continue;
    }
    if (lj->type == ::urdf::Joint::FIXED)
      throw UrdfError(owner, "<mimic joint=\"" + leader + "\"> names a fixed joint (it has no coordinate to follow)");
    specs.push_back({model.FindJoint(j->name), model.FindJoint(leader), j->mimic->multiplier, j->mimic->offset});
    robot.mimic.push_back({j->name, leader, j->mimic->multiplier, j->mimic->offset});
  }
  try {
    robot.coupling = JointCoupling(model, specs);
  } catch (const InvalidArgument& e) {
    throw UrdfError("joint '" + e.argument() + "'", e.what());
  }
  for (int k : robot.coupling.independent_joints()) robot.joints.push_back(model.joints[k].name);
}

// ---- stage: visuals and mesh paths -------------------------------------------------------------
Visual ToVisual(const ::urdf::Visual& v, const std::string& link, const Model& model) {
  Visual vis;
  vis.link = link;
  vis.frame = model.FindFrame(link);
  vis.origin = ToSE3(v.origin);
  const auto& g = *v.geometry;
  switch (g.type) {
    case ::urdf::Geometry::MESH: {
      const auto& m = static_cast<const ::urdf::Mesh&>(g);
      vis.type = GeometryType::kMesh;
      vis.mesh_uri = m.filename;
      vis.scale = ToVec(m.scale);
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
  vis.material = v.material_name;
  if (v.material) {
    const auto& c = v.material->color;
    vis.color = Color{c.r, c.g, c.b, c.a};
    vis.has_color = true;
    if (vis.material.empty()) vis.material = v.material->name;
  }
  return vis;
}

void AddVisuals(const Parsed& p, const Tree& tree, const fs::path& base_dir, const LoadOptions& options, Robot& robot,
                std::vector<Warning>& warnings) {
  detail::MeshResolver resolver(base_dir, options);
  std::set<fs::path> meshes;
  for (const auto& name : tree.link_order) {
    for (const auto& v : p.urdf->getLink(name)->visual_array) {
      if (!v || !v->geometry) continue;
      Visual vis = ToVisual(*v, name, robot.model);
      if (vis.type == GeometryType::kMesh) {
        bool found = false;
        const fs::path path = resolver.Resolve(vis.mesh_uri, name, found, warnings);
        const std::string where = path.empty() ? std::string() : " at '" + path.string() + "'";
        if (found) {
          vis.mesh_path = path;
          meshes.insert(path);
        } else {
          const std::string why = resolver.outside()
                                      ? " not found (an absolute path outside the URDF's folder and the package roots)"
                                      : " not found";
          if (options.require_meshes)
            throw UrdfError("link '" + name + "'", "mesh '" + vis.mesh_uri + "'" + why + where);
          warnings.push_back(
              {name, kWarnMeshMissing, "link '" + name + "': mesh '" + vis.mesh_uri + "'" + why + "; not drawn"});
        }
      }
      robot.visuals.push_back(std::move(vis));
    }
  }
  robot.meshes.assign(meshes.begin(), meshes.end());
}

// ---- stage: collision shapes -------------------------------------------------------------------
// The geometry of a <collision> (box, cylinder, sphere, mesh), on the frame of its link.
Collision ToCollision(const ::urdf::Collision& c, const std::string& link, const Model& model) {
  Collision col;
  col.link = link;
  col.frame = model.FindFrame(link);
  col.origin = ToSE3(c.origin);
  const auto& g = *c.geometry;
  switch (g.type) {
    case ::urdf::Geometry::MESH: {
      const auto& m = static_cast<const ::urdf::Mesh&>(g);
      col.type = GeometryType::kMesh;
      col.mesh_uri = m.filename;
      col.scale = ToVec(m.scale);
      break;
    }
    case ::urdf::Geometry::BOX:
      col.type = GeometryType::kBox;
      col.size = ToVec(static_cast<const ::urdf::Box&>(g).dim);
      break;
    case ::urdf::Geometry::CYLINDER: {
      const auto& cy = static_cast<const ::urdf::Cylinder&>(g);
      col.type = GeometryType::kCylinder;
      col.size = Vector3d(cy.radius, cy.length, 0);
      break;
    }
    case ::urdf::Geometry::SPHERE:
      col.type = GeometryType::kSphere;
      col.size = Vector3d(static_cast<const ::urdf::Sphere&>(g).radius, 0, 0);
      break;
  }
  return col;
}

// Every link's <collision> elements; a mesh that is not found collides as nothing (a
// mesh_missing warning, or an error with require_meshes). A link without any shape touches
// nothing; the contact simulation names those links (contact/geometry.hpp), not the loader,
// so that a robot's load warnings stay about its dynamics.
void AddCollisions(const Parsed& p, const Tree& tree, const fs::path& base_dir, const LoadOptions& options,
                   Robot& robot, std::vector<Warning>& warnings) {
  detail::MeshResolver resolver(base_dir, options);
  for (const auto& name : tree.link_order) {
    for (const auto& c : p.urdf->getLink(name)->collision_array) {
      if (!c || !c->geometry) continue;
      Collision col = ToCollision(*c, name, robot.model);
      if (col.type == GeometryType::kMesh) {
        bool found = false;
        const fs::path path = resolver.Resolve(col.mesh_uri, name, found, warnings);
        if (found) {
          col.mesh_path = path;
        } else if (options.require_meshes) {
          throw UrdfError("link '" + name + "'", "collision mesh '" + col.mesh_uri + "' not found");
        } else {
          warnings.push_back(
              {name, kWarnMeshMissing,
               "link '" + name + "': collision mesh '" + col.mesh_uri + "' not found; it touches nothing"});
          continue;
        }
      }
      robot.collisions.push_back(std::move(col));
    }
  }
}

// ---- stage: massless links and a singular mass matrix ------------------------------------------
// M(q) on the independent coordinates (G^T M_full G); "singular" when its smallest eigenvalue
// is below 1e-12 of the largest (used only for the load-time check).
bool MassMatrixSingularAt(const Model& model, const JointCoupling& coupling, CoupledData& data, const VectorXd& q) {
  const MatrixXd& M = CoupledMassMatrix(model, coupling, data, q);
  const Eigen::SelfAdjointEigenSolver<MatrixXd> es(M, Eigen::EigenvaluesOnly);
  const double lmax = es.eigenvalues().cwiseAbs().maxCoeff();
  return !(es.eigenvalues().minCoeff() > 1e-12 * std::max(lmax, 1e-300));
}

void MassWarnings(const Parsed& p, const Tree& tree, Robot& robot, std::vector<Warning>& warnings) {
  const Model& model = robot.model;
  const JointCoupling& G = robot.coupling;
  // Only bodies moved by a joint: a fixed tool/TCP frame without <inertial> is normal.
  for (const auto& name : tree.link_order) {
    const int b = tree.placed.at(name).body;
    if (b >= 0 && model.body_names[b] == name && !p.urdf->getLink(name)->inertial)
      warnings.push_back({name, kWarnMissingInertial, "link '" + name + "' has no <inertial>: treated as massless"});
  }
  // An independent coordinate all of whose joints move only massless subtrees has M_aa = 0.
  const int N = model.dof(), n = G.dof();
  std::vector<double> sub(N, 0.0), coordinate(n, 0.0);
  for (int i = N - 1; i >= 0; --i) {
    sub[i] += model.inertia[i].mass + model.inertia[i].inertia_com.cwiseAbs().sum();
    if (model.parent[i] >= 0) sub[model.parent[i]] += sub[i];
  }
  for (int i = 0; i < N; ++i) coordinate[G.independent_of(i)] += sub[i];
  for (int a = 0; a < n; ++a)
    if (coordinate[a] == 0) {
      const int k = G.independent_joints()[a];
      warnings.push_back({model.body_names[k], kWarnMasslessBody,
                          "joint '" + model.joints[k].name +
                              "' moves only massless links: the mass matrix is singular, forward dynamics "
                              "and simulation will refuse this robot"});
      robot.mass_matrix_singular = true;
    }
  // Otherwise M can still be singular at every q (e.g. a point mass on its own joint axis):
  // check two random states within the limits.
  if (robot.mass_matrix_singular || n > 64 || n == 0) return;
  // the joints' block (a floating robot's root adds its own positive-definite 6 x 6 when it has mass)
  const Model fixed = model.floating ? WithBase(model, false) : Model();
  const Model& joints = model.floating ? fixed : model;
  CoupledData data(joints, G);
  std::mt19937 rng(12345);
  bool singular = true;
  for (int trial = 0; trial < 2 && singular; ++trial) {
    VectorXd q(n);
    for (int a = 0; a < n; ++a) {
      const auto& L = model.joints[G.independent_joints()[a]].limits;
      const double lo = std::isfinite(L.lower) ? L.lower : -3.0, hi = std::isfinite(L.upper) ? L.upper : 3.0;
      q[a] = std::uniform_real_distribution<double>(lo, hi)(rng);
    }
    singular = MassMatrixSingularAt(joints, G, data, q);
  }
  if (singular) {
    warnings.push_back({"", kWarnSingularMassMatrix,
                        "the mass matrix is singular at random states (a moving body without inertia "
                        "about its joint axis): forward dynamics and simulation will refuse this robot"});
    robot.mass_matrix_singular = true;
  }
}

}  // namespace

Robot LoadUrdfString(const std::string& xml, const fs::path& base_dir, const LoadOptions& options) {
  Parsed parsed;
  Parse(xml, options, parsed);
  Robot robot;
  robot.urdf = xml;
  robot.source_dir = base_dir;
  std::vector<Warning>& warnings = robot.load_warnings;
  ModelBuilder builder(parsed.urdf->getName().empty() ? "robot" : parsed.urdf->getName(), parsed.root);
  const bool floating = options.base == BaseMode::kFloating ||
                        (options.base == BaseMode::kAsUrdf && parsed.floating_joint);
  builder.SetFloating(floating);
  robot.floating_in_urdf = parsed.floating_joint;
  robot.dropped_world_link = parsed.dropped;
  robot.world_root_fixed = parsed.world_root_fixed;
  // The root link's own inertia (the links fixed to it add theirs in BuildTree). A fixed robot's
  // root link never moves: its inertia counts only for the mass and CoM, so it is read leniently
  // (no warnings, an unusable one is zero), as before it was not read at all.
  const ::urdf::LinkConstSharedPtr root_link = parsed.urdf->getLink(parsed.root);
  if (root_link && root_link->inertial) {
    detail::InertiaContext root_context;
    root_context.strict = options.strict;
    root_context.length_scale = RobotLengthScale(parsed);
    if (floating) {
      Named("link '" + parsed.root + "'", [&] {
        builder.SetBaseInertia(ToInertia(*root_link->inertial, parsed.root, root_context, warnings));
        return 0;
      });
    } else {
      try {
        std::vector<Warning> ignored;
        root_context.strict = false;
        root_context.welded = true;
        builder.SetBaseInertia(ToInertia(*root_link->inertial, parsed.root, root_context, ignored));
      } catch (const std::exception&) {
        builder.SetBaseInertia(SpatialInertia());
      }
    }
  }
  const Tree tree = BuildTree(parsed, options, builder, warnings);
  ChooseTip(tree, options, builder);
  robot.model = builder.Build();
  BuildCoupling(parsed, options, robot, warnings);
  AddVisuals(parsed, tree, base_dir, options, robot, warnings);
  AddCollisions(parsed, tree, base_dir, options, robot, warnings);
  MassWarnings(parsed, tree, robot, warnings);
  for (const Warning& w : warnings) robot.warnings.push_back(w.detail);
  return robot;
}

bool FloatingVariantDropsWorldLink(const Robot& robot) { return robot.world_root_fixed; }

Robot LoadUrdfFile(const fs::path& file, const LoadOptions& options) {
  const std::string xml = ReadFile(file, options.max_bytes);
  std::error_code ec;
  fs::path dir = fs::weakly_canonical(file, ec).parent_path();
  if (ec || dir.empty()) dir = file.parent_path();
  return LoadUrdfString(xml, dir, options);
}

}  // namespace chaindyn::urdf
