// chaindyn/fuzz/fuzz_urdf.cpp — libFuzzer target: chaindyn::urdf::LoadUrdfString on arbitrary bytes.
//
// Contract under test (core/urdf/robot.hpp): any input either loads or throws UrdfError; no
// other exception, no crash, no hang, no leak, no sanitizer report. A robot that loads must be
// usable: its sizes agree, and forward kinematics and inverse dynamics at q = 0 run on it.
//
// Nesting oracle: the loader bounds TinyXML's recursion (which overflows the stack ~40,000
// elements deep) by a linear scan of the text, detail::CheckXmlText. Whenever that scan passes,
// the element tree TinyXML actually builds must be no deeper than max_depth; a deeper tree is
// a bypass of the limit (found: closing tags before the root, '>' inside <?...?>), reported
// even though a 16 KiB input is too small to overflow the stack itself.
//
// The URDF's base folder is a private temp dir holding a tiny mesh (m.stl) and a package
// folder pkg/ (package://pkg/...), so the mesh-URI resolution paths run too. The limits are
// set small so that every input is fast: 64 KiB, nesting 24, 48 links.
#include <tinyxml.h>

#include <algorithm>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "core/data.hpp"
#include "core/forward_kinematics.hpp"
#include "core/inverse_dynamics.hpp"
#include "core/urdf/robot.hpp"
#include "core/urdf/xml_checks.hpp"
#include "fuzz/fuzz_util.hpp"

namespace {

using chaindyn::fuzz::Fail;

struct Setup {
  chaindyn::fuzz::TempDir dir;
  chaindyn::urdf::LoadOptions options;
  Setup() {
    std::filesystem::create_directories(dir.path() / "pkg" / "meshes");
    const std::uint8_t stl[] = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
                               "vertex 0 1 0\nendloop\nendfacet\nendsolid t\n";
    chaindyn::fuzz::WriteFile(dir.path() / "m.stl", stl, sizeof stl - 1);
    chaindyn::fuzz::WriteFile(dir.path() / "pkg" / "meshes" / "m.stl", stl, sizeof stl - 1);
    options.package_paths = {dir.path()};
    options.max_bytes = 64u << 10;
    options.max_depth = 24;
    options.max_links = 48;
  }
};

// Deepest element nesting of TinyXML's tree (iterative: no recursion of our own).
int TinyXmlDepth(const std::string& xml) {
  TiXmlDocument doc;
  doc.Parse(xml.c_str());  // on an error the tree built so far is kept: that is what recursed
  int deepest = 0;
  std::vector<std::pair<const TiXmlNode*, int>> stack{{&doc, 0}};
  while (!stack.empty()) {
    const auto [node, depth] = stack.back();
    stack.pop_back();
    deepest = std::max(deepest, depth);
    for (const TiXmlNode* c = node->FirstChild(); c; c = c->NextSibling())
      if (c->ToElement()) stack.emplace_back(c, depth + 1);
  }
  return deepest;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static Setup setup;
  const std::string xml(reinterpret_cast<const char*>(data), size);
  bool scan_passed = true;
  try {
    chaindyn::urdf::detail::CheckXmlText(xml, setup.options);
  } catch (const chaindyn::urdf::UrdfError&) {
    scan_passed = false;
  }
  if (scan_passed && TinyXmlDepth(xml) > setup.options.max_depth) Fail("TinyXML nests deeper than the text scan allowed");
  chaindyn::urdf::Robot robot;
  try {
    robot = chaindyn::urdf::LoadUrdfString(xml, setup.dir.path(), setup.options);
  } catch (const chaindyn::urdf::UrdfError&) {
    return 0;  // rejected with a message: fine
  }
  // Accepted: check what the API and the renderer rely on.
  const chaindyn::Model& model = robot.model;
  const int n = model.dof();
  if (n < 0 || n > setup.options.max_links) Fail("DOF outside [0, max_links]");
  if (model.frames.empty()) Fail("a loaded model has no frames");
  if (model.tip_frame < 0 || model.tip_frame >= static_cast<int>(model.frames.size())) Fail("tip frame index out of range");
  for (const auto& v : robot.visuals)
    if (v.frame < 0 || v.frame >= static_cast<int>(model.frames.size())) Fail("visual frame index out of range");
  chaindyn::Data d(model);
  const chaindyn::VectorXd zero = chaindyn::VectorXd::Zero(n);
  chaindyn::FramesForwardKinematics(model, d, zero);
  (void)chaindyn::InverseDynamics(model, d, zero, zero, zero);
  return 0;
}
