// chaindyn/core/urdf/xml_checks.hpp — the checks the loader runs on the URDF text BEFORE
// urdfdom sees it (internal to chaindyn_urdf).
//
// urdfdom 3.0.1 validates little (docs/urdf.md): it overflows the stack on
// XML nested ~40,000 deep, walks forever on a cycle that misses the root, and accepts negative
// or unparsable masses. So, in this order:
//   1. CheckXmlText: size <= max_bytes, element nesting <= max_depth, no <!DOCTYPE>/<!ENTITY>
//      (a linear scan of the text, no recursion);
//   2. ScanUrdfDocument: parse with TinyXML (depth now bounded), every numeric attribute a
//      finite number with the right count, the links and joints in document order;
//   3. CheckTree: the joint parent/child lists form one tree (unique names, existing links,
//      one parent per link, one root, every link reachable: no cycles), supported joint types.
#pragma once

#include <string>
#include <vector>

#include "core/urdf/robot.hpp"

namespace chaindyn::urdf::detail {

struct XmlJoint {
  std::string name, type, parent, child;
  bool has_mimic = false;
  bool has_limit = false;
  // chaindyn extension <axis xyz="..." normalize="false"/>: keep the axis length as written, so
  // the screw axis is A = (axis, 0) with |omega| != 1 as the book allows (robots/mr_example).
  bool axis_as_written = false;
};

struct XmlSummary {
  std::string robot_name;
  std::vector<std::string> links;   // document order
  std::vector<XmlJoint> joints;     // document order (= the URDF child order)
};

void CheckXmlText(const std::string& xml, const LoadOptions& options);
XmlSummary ScanUrdfDocument(const std::string& xml);
// Returns the root link's name.
std::string CheckTree(const XmlSummary& doc, const LoadOptions& options);

}  // namespace chaindyn::urdf::detail
