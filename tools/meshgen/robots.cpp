// tools/meshgen/robots.cpp — link shapes of the bundled robots (robots/<name>/meshes/).
//
// Each mesh is built in its URDF link's frame from the joint placements of that robot's URDF
// (robots/<name>/<name>.urdf): housings (short cylinders) around the joint axes, tubes and
// capsules along the links, flanges at the tool. Recognisable, small (< 3,000 triangles per
// link), written by this project.
#include "meshgen/robots.hpp"

#include <cmath>

namespace meshgen {

namespace {

const Vec3 X = Vec3::UnitX(), Y = Vec3::UnitY(), Z = Vec3::UnitZ();

MeshFile File(const std::string& path) { return MeshFile{path, Mesh{}}; }

void PlanarTwoR(std::vector<MeshFile>& out) {
  // URDF: joints about -y at the origin of link1 and at (0.5, 0, 0) of link1; link2 0.4 long.
  MeshFile base = File("planar_2r/meshes/base_link.stl");
  base.mesh.Box(Vec3(0, 0, -0.62), Vec3(0.15, 0.15, 0.02));
  base.mesh.Cylinder(Vec3(0, 0, -0.6), Vec3(0, 0, -0.07), 0.04);
  base.mesh.Box(Vec3(0, 0.07, -0.03), Vec3(0.04, 0.01, 0.05));  // clevis plates either side of
  base.mesh.Box(Vec3(0, -0.07, -0.03), Vec3(0.04, 0.01, 0.05)); // the first housing
  out.push_back(base);
  MeshFile l1 = File("planar_2r/meshes/link1.stl");
  l1.mesh.Housing(Vec3::Zero(), Y, 0.05, 0.1);
  l1.mesh.Cylinder(Vec3::Zero(), Vec3(0.5, 0, 0), 0.02);
  l1.mesh.Sphere(Vec3(0.5, 0, 0), 0.05);  // the point mass m1 at the link's end
  out.push_back(l1);
  MeshFile l2 = File("planar_2r/meshes/link2.stl");
  l2.mesh.Housing(Vec3(0, 0.08, 0), Y, 0.04, 0.05);
  l2.mesh.Cylinder(Vec3(0, 0.08, 0), Vec3(0.4, 0.08, 0), 0.018);
  l2.mesh.Sphere(Vec3(0.4, 0.08, 0), 0.04);  // m2 (drawn beside link1, the mass is on the axis line)
  out.push_back(l2);
}

void MrExample(std::vector<MeshFile>& out) {
  // URDF frames (robots/mr_example/README.md): joint 1 about (1,0,1)/sqrt2 through (-0.5,0,0.5);
  // link frames on the joint axes, link2/link3 rotated by Ry(pi/2).
  const double s = std::sqrt(0.5);
  MeshFile base = File("mr_example/meshes/base.obj");
  base.mesh.Box(Vec3(0, 0, -0.02), Vec3(0.12, 0.12, 0.02));
  base.mesh.Capsule(Vec3::Zero(), Vec3(-0.5, 0, 0.5), 0.035, 0.035, 24);
  out.push_back(base);
  MeshFile l1 = File("mr_example/meshes/link1.obj");
  l1.mesh.Housing(Vec3::Zero(), Vec3(s, 0, s), 0.06, 0.12);
  l1.mesh.Capsule(Vec3::Zero(), Vec3(0.5, 0, -0.410841), 0.04, 0.05, 24);
  l1.mesh.Capsule(Vec3(0.5, 0, -0.410841), Vec3(0.5, 0.13585, -0.411), 0.05, 0.05, 24);
  out.push_back(l1);
  MeshFile l2 = File("mr_example/meshes/link2.obj");
  l2.mesh.Housing(Vec3::Zero(), Y, 0.06, 0.12);
  l2.mesh.Capsule(Vec3::Zero(), Vec3(0, 0, 0.425), 0.055, 0.045, 24);
  l2.mesh.Cylinder(Vec3(0, 0, 0.425), Vec3(0, -0.1197, 0.425), 0.045, 24);
  out.push_back(l2);
  MeshFile l3 = File("mr_example/meshes/link3.obj");
  l3.mesh.Housing(Vec3::Zero(), Y, 0.05, 0.1);
  l3.mesh.Capsule(Vec3::Zero(), Vec3(0, 0, 0.36), 0.04, 0.035, 24);
  l3.mesh.Cylinder(Vec3(0, 0, 0.36), Vec3(0, 0, 0.39225), 0.045, 24);  // flange at the tip
  out.push_back(l3);
}

void Ur5(std::vector<MeshFile>& out) {
  // ur_description-style frames: shoulder lift at (0, 0.13585, 0) of shoulder_link, elbow at
  // (0, -0.1197, 0.425) of upper_arm_link, wrist 1 at (0, 0, 0.39225) of forearm_link, wrist 2
  // at (0, 0.093, 0), wrist 3 at (0, 0, 0.09465), tool0 at (0, 0.0823, 0).
  MeshFile base = File("ur5/meshes/base.stl");
  base.mesh.Cylinder(Vec3(0, 0, 0), Vec3(0, 0, 0.012), 0.09, 48);
  base.mesh.Cylinder(Vec3(0, 0, 0.012), Vec3(0, 0, 0.075), 0.075, 48);
  out.push_back(base);
  MeshFile sh = File("ur5/meshes/shoulder.stl");
  sh.mesh.Cylinder(Vec3(0, 0, -0.012), Vec3(0, 0, 0.06), 0.06, 48);
  sh.mesh.Cylinder(Vec3(0, 0.0, 0), Vec3(0, 0.075, 0), 0.06, 48);
  out.push_back(sh);
  MeshFile ua = File("ur5/meshes/upperarm.stl");
  ua.mesh.Housing(Vec3(0, 0.0, 0), Y, 0.06, 0.12, 48);
  ua.mesh.Capsule(Vec3(0, 0, 0.06), Vec3(0, 0, 0.38), 0.05, 0.045, 32);
  ua.mesh.Housing(Vec3(0, -0.04, 0.425), Y, 0.055, 0.1, 48);
  ua.mesh.Cylinder(Vec3(0, 0, 0.38), Vec3(0, 0, 0.425), 0.045, 32);
  out.push_back(ua);
  MeshFile fa = File("ur5/meshes/forearm.stl");
  fa.mesh.Housing(Vec3(0, 0, 0), Y, 0.05, 0.1, 48);
  fa.mesh.Capsule(Vec3(0, 0, 0.05), Vec3(0, 0, 0.36), 0.04, 0.035, 32);
  fa.mesh.Housing(Vec3(0, 0.0, 0.39225), Y, 0.045, 0.09, 48);
  out.push_back(fa);
  MeshFile w1 = File("ur5/meshes/wrist1.stl");
  w1.mesh.Cylinder(Vec3(0, 0.045, 0), Vec3(0, 0.093, 0), 0.04, 32);
  w1.mesh.Housing(Vec3(0, 0.093, 0), Z, 0.045, 0.09, 48);
  out.push_back(w1);
  MeshFile w2 = File("ur5/meshes/wrist2.stl");
  w2.mesh.Cylinder(Vec3(0, 0, 0.045), Vec3(0, 0, 0.09465), 0.04, 32);
  w2.mesh.Housing(Vec3(0, 0, 0.09465), Y, 0.045, 0.09, 48);
  out.push_back(w2);
  MeshFile w3 = File("ur5/meshes/wrist3.stl");
  w3.mesh.Cylinder(Vec3(0, 0.045, 0), Vec3(0, 0.0823, 0), 0.032, 48);
  out.push_back(w3);
}

void Iiwa14(std::vector<MeshFile>& out) {
  // iiwa_stack-style frames: joint i+1 at (0,0,0.2025), (0,0.2045,0), (0,0,0.2155),
  // (0,0.1845,0), (0,0,0.2155), (0,0.081,0) of links 1..6; the flange 0.045 above link 7.
  // Links 0-4 binary STL, links 5-7 OBJ.
  MeshFile l0 = File("iiwa14/meshes/link_0.stl");
  l0.mesh.Box(Vec3(-0.03, 0, 0.01), Vec3(0.14, 0.11, 0.01));
  l0.mesh.Cylinder(Vec3(0, 0, 0.02), Vec3(0, 0, 0.1575), 0.1, 48);
  out.push_back(l0);
  MeshFile l1 = File("iiwa14/meshes/link_1.stl");
  l1.mesh.Cylinder(Vec3(0, 0, 0), Vec3(0, 0, 0.1), 0.095, 48);
  l1.mesh.Capsule(Vec3(0, 0, 0.1), Vec3(0, 0, 0.2025), 0.09, 0.085, 32);
  l1.mesh.Housing(Vec3(0, 0, 0.2025), Y, 0.085, 0.17, 48);
  out.push_back(l1);
  MeshFile l2 = File("iiwa14/meshes/link_2.stl");
  l2.mesh.Housing(Vec3::Zero(), Z, 0.085, 0.17, 48);
  l2.mesh.Capsule(Vec3::Zero(), Vec3(0, 0.2045, 0), 0.08, 0.08, 32);
  out.push_back(l2);
  MeshFile l3 = File("iiwa14/meshes/link_3.stl");
  l3.mesh.Cylinder(Vec3(0, 0, 0), Vec3(0, 0, 0.12), 0.08, 48);
  l3.mesh.Capsule(Vec3(0, 0, 0.12), Vec3(0, 0, 0.2155), 0.08, 0.075, 32);
  l3.mesh.Housing(Vec3(0, 0, 0.2155), Y, 0.075, 0.15, 48);
  out.push_back(l3);
  MeshFile l4 = File("iiwa14/meshes/link_4.stl");
  l4.mesh.Housing(Vec3::Zero(), Z, 0.075, 0.15, 48);
  l4.mesh.Capsule(Vec3::Zero(), Vec3(0, 0.1845, 0), 0.07, 0.07, 32);
  out.push_back(l4);
  MeshFile l5 = File("iiwa14/meshes/link_5.obj");
  l5.mesh.Cylinder(Vec3(0, 0, 0), Vec3(0, 0, 0.13), 0.07, 48);
  l5.mesh.Capsule(Vec3(0, 0, 0.13), Vec3(0, 0, 0.2155), 0.065, 0.065, 32);
  l5.mesh.Housing(Vec3(0, 0, 0.2155), Y, 0.065, 0.13, 48);
  out.push_back(l5);
  MeshFile l6 = File("iiwa14/meshes/link_6.obj");
  l6.mesh.Housing(Vec3::Zero(), Z, 0.065, 0.13, 48);
  l6.mesh.Cylinder(Vec3::Zero(), Vec3(0, 0.081, 0), 0.055, 48);
  out.push_back(l6);
  MeshFile l7 = File("iiwa14/meshes/link_7.obj");
  l7.mesh.Cylinder(Vec3(0, 0, 0), Vec3(0, 0, 0.03), 0.05, 48);
  l7.mesh.Cylinder(Vec3(0, 0, 0.03), Vec3(0, 0, 0.045), 0.04, 48);
  out.push_back(l7);
}

void Panda(std::vector<MeshFile>& out) {
  // franka_description-style frames (robots/panda/README.md). Arm links binary STL; the hand
  // and fingers COLLADA.
  MeshFile l0 = File("panda/meshes/link0.stl");
  l0.mesh.Box(Vec3(-0.05, 0, 0.015), Vec3(0.13, 0.1, 0.015));
  l0.mesh.Cylinder(Vec3(0, 0, 0.03), Vec3(0, 0, 0.14), 0.085, 48);
  out.push_back(l0);
  MeshFile l1 = File("panda/meshes/link1.stl");
  l1.mesh.Cylinder(Vec3(0, 0, -0.193), Vec3(0, 0, -0.06), 0.065, 48);
  l1.mesh.Capsule(Vec3(0, 0, -0.06), Vec3(0, 0, 0), 0.065, 0.06, 32);
  l1.mesh.Housing(Vec3::Zero(), Y, 0.06, 0.12, 48);
  out.push_back(l1);
  MeshFile l2 = File("panda/meshes/link2.stl");
  l2.mesh.Housing(Vec3::Zero(), Z, 0.06, 0.12, 48);
  l2.mesh.Capsule(Vec3::Zero(), Vec3(0, -0.2, 0), 0.06, 0.06, 32);
  out.push_back(l2);
  MeshFile l3 = File("panda/meshes/link3.stl");
  l3.mesh.Capsule(Vec3(0, 0, -0.12), Vec3(0, 0, 0), 0.06, 0.06, 32);
  l3.mesh.Capsule(Vec3::Zero(), Vec3(0.0825, 0, 0), 0.055, 0.055, 32);
  l3.mesh.Housing(Vec3(0.0825, 0, 0), Y, 0.055, 0.11, 48);
  out.push_back(l3);
  MeshFile l4 = File("panda/meshes/link4.stl");
  l4.mesh.Housing(Vec3::Zero(), Z, 0.055, 0.11, 48);
  l4.mesh.Capsule(Vec3::Zero(), Vec3(0, 0.1, 0), 0.055, 0.055, 32);
  l4.mesh.Capsule(Vec3(0, 0.1, 0), Vec3(-0.0825, 0.13, 0), 0.05, 0.05, 32);
  out.push_back(l4);
  MeshFile l5 = File("panda/meshes/link5.stl");
  l5.mesh.Capsule(Vec3(0, 0, -0.25), Vec3(0, 0, -0.05), 0.05, 0.045, 32);
  l5.mesh.Box(Vec3(0, 0.03, -0.15), Vec3(0.03, 0.03, 0.08));
  l5.mesh.Housing(Vec3::Zero(), Y, 0.05, 0.1, 48);
  out.push_back(l5);
  MeshFile l6 = File("panda/meshes/link6.stl");
  l6.mesh.Housing(Vec3::Zero(), Z, 0.05, 0.1, 48);
  l6.mesh.Capsule(Vec3::Zero(), Vec3(0.088, 0, 0), 0.045, 0.045, 32);
  l6.mesh.Housing(Vec3(0.088, 0, 0), Y, 0.045, 0.09, 48);
  out.push_back(l6);
  MeshFile l7 = File("panda/meshes/link7.stl");
  l7.mesh.Cylinder(Vec3(0, 0, -0.02), Vec3(0, 0, 0.09), 0.045, 48);
  l7.mesh.Cylinder(Vec3(0, 0, 0.09), Vec3(0, 0, 0.107), 0.032, 48);
  out.push_back(l7);
  MeshFile hand = File("panda/meshes/hand.dae");
  hand.mesh.Cylinder(Vec3(0, 0, 0), Vec3(0, 0, 0.012), 0.04, 48);
  hand.mesh.Box(Vec3(0, 0, 0.035), Vec3(0.025, 0.1, 0.023));
  hand.mesh.Box(Vec3(0, 0, 0.0555), Vec3(0.02, 0.09, 0.003));
  out.push_back(hand);
  MeshFile finger = File("panda/meshes/finger.dae");
  finger.mesh.Box(Vec3(0, 0.009, 0.026), Vec3(0.01, 0.009, 0.026));
  out.push_back(finger);
}

void Scara(std::vector<MeshFile>& out) {
  // Joint 1 at z = 0.4 of the base, joint 2 at (0.325, 0, 0.09) of link1, the quill (prismatic,
  // down) at (0.275, 0, 0) of link2, joint 4 at (0, 0, -0.25) of the quill. All COLLADA.
  MeshFile base = File("scara/meshes/base.dae");
  base.mesh.Box(Vec3(0, 0, 0.015), Vec3(0.14, 0.14, 0.015));
  base.mesh.Cylinder(Vec3(0, 0, 0.03), Vec3(0, 0, 0.35), 0.09, 48);
  out.push_back(base);
  MeshFile l1 = File("scara/meshes/link1.dae");
  l1.mesh.Housing(Vec3(0, 0, 0), Z, 0.09, 0.1, 48);
  l1.mesh.Box(Vec3(0.1625, 0, 0), Vec3(0.1625, 0.06, 0.04));
  l1.mesh.Housing(Vec3(0.325, 0, 0.02), Z, 0.07, 0.1, 48);
  out.push_back(l1);
  MeshFile l2 = File("scara/meshes/link2.dae");
  l2.mesh.Housing(Vec3(0, 0, 0), Z, 0.07, 0.08, 48);
  l2.mesh.Box(Vec3(0.1375, 0, 0), Vec3(0.1375, 0.05, 0.035));
  l2.mesh.Housing(Vec3(0.275, 0, 0), Z, 0.05, 0.1, 48);
  out.push_back(l2);
  MeshFile l3 = File("scara/meshes/quill.dae");
  l3.mesh.Cylinder(Vec3(0, 0, -0.25), Vec3(0, 0, 0.1), 0.012, 24);
  out.push_back(l3);
  MeshFile l4 = File("scara/meshes/flange.dae");
  l4.mesh.Cylinder(Vec3(0, 0, -0.03), Vec3(0, 0, 0), 0.03, 48);
  l4.mesh.Box(Vec3(0.0, 0, -0.035), Vec3(0.012, 0.012, 0.005));
  out.push_back(l4);
}

}  // namespace

std::vector<MeshFile> AllRobotMeshes() {
  std::vector<MeshFile> out;
  PlanarTwoR(out);
  MrExample(out);
  Ur5(out);
  Iiwa14(out);
  Panda(out);
  Scara(out);
  return out;
}

std::string Encode(const MeshFile& file) {
  const std::string& p = file.path;
  const auto slash = p.find_last_of('/');
  const auto dot = p.find_last_of('.');
  const std::string name = p.substr(slash + 1, dot - slash - 1), ext = p.substr(dot + 1);
  if (ext == "stl") return ToBinaryStl(file.mesh, name);
  if (ext == "obj") return ToObj(file.mesh, name);
  return ToCollada(file.mesh, name);
}

}  // namespace meshgen
