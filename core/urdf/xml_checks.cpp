// chaindyn/core/urdf/xml_checks.cpp — pre-urdfdom checks of the URDF text (see xml_checks.hpp).
#include "core/urdf/xml_checks.hpp"

#include <tinyxml.h>

#include <charconv>
#include <cmath>
#include <map>
#include <set>
#include <utility>

namespace chaindyn::urdf::detail {

namespace fs = std::filesystem;

namespace {

int LineOf(const std::string& s, size_t pos) {
  int line = 1;
  for (size_t k = 0; k < pos && k < s.size(); ++k) line += s[k] == '\n';
  return line;
}

bool At(const std::string& s, size_t i, const char* lit) { return s.compare(i, std::char_traits<char>::length(lit), lit) == 0; }

}  // namespace

// ---- 1. the raw text: size, nesting depth, no DTD -------------------------------------------
void CheckXmlText(const std::string& xml, const LoadOptions& options) {
  if (xml.size() > options.max_bytes)
    throw UrdfError("", "URDF is " + std::to_string(xml.size()) + " bytes, larger than the limit of " +
                            std::to_string(options.max_bytes) + " bytes");
  int depth = 0;
  size_t i = 0;
  const size_t n = xml.size();
  while (i < n) {
    const char c = xml[i];
    if (c == '\0') throw UrdfError("", "malformed XML: NUL byte at line " + std::to_string(LineOf(xml, i)));
    if (c != '<') {
      ++i;
      continue;
    }
    size_t end = std::string::npos;
    if (At(xml, i, "<!--")) {
      end = xml.find("-->", i + 4);
      if (end == std::string::npos) throw UrdfError("", "malformed XML: unterminated comment at line " + std::to_string(LineOf(xml, i)));
      i = end + 3;
      continue;
    }
    if (At(xml, i, "<![CDATA[")) {
      end = xml.find("]]>", i + 9);
      if (end == std::string::npos) throw UrdfError("", "malformed XML: unterminated CDATA at line " + std::to_string(LineOf(xml, i)));
      i = end + 3;
      continue;
    }
    if (At(xml, i, "<!")) {
      // <!DOCTYPE ...> or <!ENTITY ...>: DTDs and entity declarations (billion laughs, external
      // entities) have no place in a URDF.
      throw UrdfError("", "DOCTYPE/ENTITY declarations are not allowed in a URDF (line " +
                              std::to_string(LineOf(xml, i)) + ")");
    }
    if (At(xml, i, "<?")) {
      end = xml.find("?>", i + 2);
      if (end == std::string::npos) throw UrdfError("", "malformed XML: unterminated <? at line " + std::to_string(LineOf(xml, i)));
      // TinyXML ends a <?...> at its first '>', not at "?>": a '>' before "?>" would let it read
      // elements that this scan skipped as part of the declaration (docs/fuzzing.md).
      if (xml.find('>', i + 2) < end + 1)
        throw UrdfError("", "malformed XML: '>' inside <?...?> at line " + std::to_string(LineOf(xml, i)));
      i = end + 2;
      continue;
    }
    const bool closing = At(xml, i, "</");
    // TinyXML reads '<' + anything but a letter or '_' as an "unknown" node ending at the first
    // '>' (quotes not honoured), so it could see elements inside what this scan takes for a
    // quoted attribute value. A URDF has no such nodes: reject them (docs/fuzzing.md).
    const unsigned char first = i + 1 < n ? static_cast<unsigned char>(xml[i + 1]) : 0;
    if (!closing && !((first >= 'a' && first <= 'z') || (first >= 'A' && first <= 'Z') || first == '_'))
      throw UrdfError("", "malformed XML: '<' not followed by an element name at line " + std::to_string(LineOf(xml, i)));
    // Find the end of the tag, skipping quoted attribute values (they may contain '>').
    size_t j = i + 1;
    char quote = 0;
    for (; j < n; ++j) {
      const char d = xml[j];
      if (quote) {
        if (d == quote) quote = 0;
      } else if (d == '"' || d == '\'') {
        quote = d;
      } else if (d == '>') {
        break;
      }
    }
    if (j >= n) throw UrdfError("", "malformed XML: unterminated tag at line " + std::to_string(LineOf(xml, i)));
    if (closing) {
      // A closing tag with nothing open (before or after the root element) would lower the
      // count and let the elements after it nest deeper than max_depth (docs/fuzzing.md).
      if (--depth < 0)
        throw UrdfError("", "malformed XML: closing tag without an open element at line " + std::to_string(LineOf(xml, i)));
    } else {
      // An element, self-closing (<a/>) or not, sits one level below the open ones.
      if (depth + 1 > options.max_depth)
        throw UrdfError("", "XML nested deeper than the limit of " + std::to_string(options.max_depth) +
                                " elements (line " + std::to_string(LineOf(xml, i)) + ")");
      if (xml[j - 1] != '/') ++depth;
    }
    i = j + 1;
  }
}

// ---- 2. TinyXML: numbers, links and joints in document order --------------------------------
namespace {

// Attribute -> expected count of numbers, per element tag.
const std::map<std::string, std::vector<std::pair<std::string, int>>>& NumericAttributes() {
  static const std::map<std::string, std::vector<std::pair<std::string, int>>> table = {
      {"origin", {{"xyz", 3}, {"rpy", 3}}},
      {"axis", {{"xyz", 3}}},
      {"mass", {{"value", 1}}},
      {"inertia", {{"ixx", 1}, {"ixy", 1}, {"ixz", 1}, {"iyy", 1}, {"iyz", 1}, {"izz", 1}}},
      {"limit", {{"lower", 1}, {"upper", 1}, {"effort", 1}, {"velocity", 1}}},
      {"dynamics", {{"damping", 1}, {"friction", 1}}},
      {"safety_controller", {{"soft_lower_limit", 1}, {"soft_upper_limit", 1}, {"k_position", 1}, {"k_velocity", 1}}},
      {"calibration", {{"rising", 1}, {"falling", 1}, {"reference_position", 1}}},
      {"mimic", {{"multiplier", 1}, {"offset", 1}}},
      {"mesh", {{"scale", 3}}},
      {"box", {{"size", 3}}},
      {"cylinder", {{"radius", 1}, {"length", 1}}},
      {"sphere", {{"radius", 1}}},
      {"color", {{"rgba", 4}}},
  };
  return table;
}

// Locale-independent: std::from_chars never looks at the locale.
void CheckNumbers(const std::string& owner, const std::string& tag, const std::string& attr, const std::string& text,
                  int expected) {
  int count = 0;
  size_t i = 0;
  const auto bad = [&](const std::string& why) {
    throw UrdfError(owner, "<" + tag + " " + attr + "=\"" + text + "\">: " + why);
  };
  while (i < text.size()) {
    while (i < text.size() && std::isspace(static_cast<unsigned char>(text[i]))) ++i;
    if (i >= text.size()) break;
    size_t j = i;
    while (j < text.size() && !std::isspace(static_cast<unsigned char>(text[j]))) ++j;
    std::string tok = text.substr(i, j - i);
    const char* b = tok.data();
    if (*b == '+') ++b;
    double v = 0;
    const auto r = std::from_chars(b, tok.data() + tok.size(), v);
    if (r.ec == std::errc::result_out_of_range) bad("'" + tok + "' is out of range");
    if (r.ec != std::errc() || r.ptr != tok.data() + tok.size()) bad("'" + tok + "' is not a number");
    if (!std::isfinite(v)) bad("'" + tok + "' is not a finite number");
    ++count;
    i = j;
  }
  if (count != expected)
    bad("expects " + std::to_string(expected) + (expected == 1 ? " number" : " numbers") + ", got " + std::to_string(count));
}

void CheckElementNumbers(const TiXmlElement* root, const std::string& owner) {
  // Iterative walk of the element's subtree (depth is bounded already, but no recursion anyway).
  std::vector<const TiXmlElement*> stack{root};
  const auto& table = NumericAttributes();
  while (!stack.empty()) {
    const TiXmlElement* e = stack.back();
    stack.pop_back();
    const auto it = table.find(e->ValueStr());
    if (it != table.end())
      for (const auto& [attr, count] : it->second)
        if (const char* v = e->Attribute(attr.c_str())) CheckNumbers(owner, e->ValueStr(), attr, v, count);
    for (const TiXmlElement* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) stack.push_back(c);
  }
}

std::string NameOf(const TiXmlElement* e) {
  const char* n = e->Attribute("name");
  return n ? n : "";
}

}  // namespace

XmlSummary ScanUrdfDocument(const std::string& xml) {
  TiXmlDocument doc;
  doc.Parse(xml.c_str());
  if (doc.Error())
    throw UrdfError("", std::string("malformed XML: ") + doc.ErrorDesc() + " (line " + std::to_string(doc.ErrorRow()) +
                            ", column " + std::to_string(doc.ErrorCol()) + ")");
  const TiXmlElement* robot = doc.RootElement();
  if (!robot) throw UrdfError("", "malformed XML: no root element");
  if (robot->ValueStr() != "robot")
    throw UrdfError("", "the root element is <" + robot->ValueStr() + ">, a URDF needs <robot>");
  XmlSummary out;
  out.robot_name = NameOf(robot);
  for (const TiXmlElement* e = robot->FirstChildElement(); e; e = e->NextSiblingElement()) {
    const std::string& tag = e->ValueStr();
    if (tag == "link") {
      const std::string name = NameOf(e);
      if (name.empty()) throw UrdfError("", "a <link> has no name");
      CheckElementNumbers(e, "link '" + name + "'");
      out.links.push_back(name);
    } else if (tag == "joint") {
      XmlJoint j;
      j.name = NameOf(e);
      if (j.name.empty()) throw UrdfError("", "a <joint> has no name");
      const std::string owner = "joint '" + j.name + "'";
      CheckElementNumbers(e, owner);
      if (const char* t = e->Attribute("type")) j.type = t;
      const TiXmlElement* p = e->FirstChildElement("parent");
      const TiXmlElement* c = e->FirstChildElement("child");
      if (!p || !p->Attribute("link")) throw UrdfError(owner, "has no <parent link=\"...\"/>");
      if (!c || !c->Attribute("link")) throw UrdfError(owner, "has no <child link=\"...\"/>");
      j.parent = p->Attribute("link");
      j.child = c->Attribute("link");
      j.has_mimic = e->FirstChildElement("mimic") != nullptr;
      j.has_limit = e->FirstChildElement("limit") != nullptr;
      if (const TiXmlElement* axis = e->FirstChildElement("axis")) {
        if (const char* norm = axis->Attribute("normalize")) {
          const std::string v = norm;
          if (v != "true" && v != "false")
            throw UrdfError(owner, "<axis normalize=\"" + v + "\">: expected \"true\" or \"false\"");
          j.axis_as_written = (v == "false");
        }
      }
      out.joints.push_back(std::move(j));
    } else if (tag == "material") {
      CheckElementNumbers(e, "material '" + NameOf(e) + "'");
    }
  }
  return out;
}

// ---- 3. the tree, from the joint parent/child lists (no recursive walk) ---------------------
std::string CheckTree(const XmlSummary& doc, const LoadOptions& options) {
  if (doc.links.empty()) throw UrdfError("", "the robot has no links (empty robot)");
  if (static_cast<int>(doc.links.size()) > options.max_links)
    throw UrdfError("", "the robot has " + std::to_string(doc.links.size()) + " links, more than the limit of " +
                            std::to_string(options.max_links));
  std::map<std::string, int> link_index;
  for (size_t k = 0; k < doc.links.size(); ++k)
    if (!link_index.emplace(doc.links[k], static_cast<int>(k)).second)
      throw UrdfError("link '" + doc.links[k] + "'", "is defined twice");

  std::set<std::string> joint_names;
  std::vector<int> parent_joint(doc.links.size(), -1);
  std::vector<std::vector<int>> child_links(doc.links.size());
  for (size_t k = 0; k < doc.joints.size(); ++k) {
    const XmlJoint& j = doc.joints[k];
    const std::string owner = "joint '" + j.name + "'";
    if (!joint_names.insert(j.name).second) throw UrdfError(owner, "is defined twice");
    if (j.type == "floating")
      throw UrdfError(owner, "type 'floating' is supported only from a world link (the root, with no other "
                             "joint) to the robot's root link");
    if (j.type == "planar") throw UrdfError(owner, "type 'planar' is not supported");
    if (j.type != "revolute" && j.type != "continuous" && j.type != "prismatic" && j.type != "fixed")
      throw UrdfError(owner, "unknown joint type '" + j.type +
                                 "' (supported: revolute, continuous, prismatic, fixed)");
    if ((j.type == "revolute" || j.type == "prismatic") && !j.has_limit)
      throw UrdfError(owner, "a " + j.type + " joint needs <limit lower upper effort velocity>");
    const auto p = link_index.find(j.parent);
    if (p == link_index.end()) throw UrdfError(owner, "parent link '" + j.parent + "' does not exist");
    const auto c = link_index.find(j.child);
    if (c == link_index.end()) throw UrdfError(owner, "child link '" + j.child + "' does not exist");
    if (j.parent == j.child) throw UrdfError(owner, "connects link '" + j.child + "' to itself (a cycle)");
    if (parent_joint[c->second] >= 0)
      throw UrdfError("link '" + j.child + "'", "is the child of two joints ('" + doc.joints[parent_joint[c->second]].name +
                                                    "' and '" + j.name + "'): a URDF must be a tree");
    parent_joint[c->second] = static_cast<int>(k);
    child_links[p->second].push_back(c->second);
  }
  std::vector<int> roots;
  for (size_t k = 0; k < doc.links.size(); ++k)
    if (parent_joint[k] < 0) roots.push_back(static_cast<int>(k));
  if (roots.empty()) throw UrdfError("", "no root link: every link is the child of a joint (the joints form a cycle)");
  if (roots.size() > 1)
    throw UrdfError("", "two root links '" + doc.links[roots[0]] + "' and '" + doc.links[roots[1]] +
                            "': the links must form one tree (connect them with a joint)");
  // Breadth-first from the root; a link not reached sits on a cycle that misses the root
  // (every other link has exactly one parent).
  std::vector<char> seen(doc.links.size(), 0);
  std::vector<int> queue{roots[0]};
  seen[roots[0]] = 1;
  for (size_t h = 0; h < queue.size(); ++h)
    for (int c : child_links[queue[h]])
      if (!seen[c]) seen[c] = 1, queue.push_back(c);
  for (size_t k = 0; k < doc.links.size(); ++k)
    if (!seen[k])
      throw UrdfError("link '" + doc.links[k] + "'", "is not connected to the root link '" + doc.links[roots[0]] +
                                                         "': its joints form a cycle");
  return doc.links[roots[0]];
}

}  // namespace chaindyn::urdf::detail
