// chaindyn/core/urdf/mesh_uri.cpp — mesh URIs, package lookup, upload matching (mesh_uri.hpp).
#include "core/urdf/mesh_uri.hpp"

#include <tinyxml.h>

#include <deque>
#include <fstream>
#include <set>
#include <sstream>

#include "core/urdf/xml_checks.hpp"

namespace chaindyn::urdf {

namespace fs = std::filesystem;

namespace {

std::string Owner(const std::string& link) { return link.empty() ? std::string() : "link '" + link + "'"; }

bool Inside(const fs::path& p, const fs::path& root) {
  const fs::path rel = p.lexically_relative(root);
  if (rel.empty() || rel == ".") return false;
  return *rel.begin() != "..";
}

fs::path Canonical(const fs::path& p) {
  std::error_code ec;
  fs::path c = fs::weakly_canonical(p, ec);
  return ec ? p.lexically_normal() : c;
}

// <name>...</name> of a package.xml (at most 256 kB read), trimmed; empty if none.
std::string PackageXmlName(const fs::path& dir) {
  std::error_code ec;
  const fs::path file = dir / "package.xml";
  if (!fs::is_regular_file(file, ec) || fs::is_symlink(file, ec)) return {};
  std::ifstream in(file, std::ios::binary);
  std::string text(256 * 1024, '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  text.resize(static_cast<std::size_t>(in.gcount()));
  const std::size_t open = text.find("<name>");
  if (open == std::string::npos) return {};
  const std::size_t close = text.find("</name>", open);
  if (close == std::string::npos) return {};
  std::string name = text.substr(open + 6, close - open - 6);
  const auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; };
  while (!name.empty() && blank(name.back())) name.pop_back();
  std::size_t b = 0;
  while (b < name.size() && blank(name[b])) ++b;
  return name.substr(b);
}

}  // namespace

MeshUri ParseMeshUri(const std::string& uri, const std::string& link) {
  const std::string owner = Owner(link);
  MeshUri out;
  if (uri.rfind("package://", 0) == 0) {
    std::string rest = uri.substr(10);
    if (!rest.empty() && rest[0] == '/') {
      out.three_slashes = true;
      rest = rest.substr(1);
    }
    const size_t slash = rest.find('/');
    out.kind = MeshUri::Kind::kPackage;
    out.package = rest.substr(0, slash);
    out.path = slash == std::string::npos ? "" : rest.substr(slash + 1);
    if (out.package.empty() || out.package == "." || out.package == ".." || out.path.empty())
      throw UrdfError(owner, "mesh '" + uri + "': a package URI is package://<package>/<path>");
    return out;
  }
  std::string path = uri;
  if (uri.rfind("file://", 0) == 0) {
    path = uri.substr(7);
  } else if (uri.find("://") != std::string::npos) {
    throw UrdfError(owner, "mesh '" + uri + "': unsupported URI scheme (use package://, file:// or a relative path)");
  }
  if (path.empty()) throw UrdfError(owner, "mesh filename is empty");
  const fs::path p(path);
  out.kind = p.is_absolute() ? MeshUri::Kind::kAbsolute : MeshUri::Kind::kRelative;
  out.path = path;
  if (out.kind == MeshUri::Kind::kRelative) {
    const fs::path norm = p.lexically_normal();
    if (!norm.empty() && *norm.begin() == "..")
      throw UrdfError(owner, "mesh '" + uri + "' leaves the URDF's folder ('..')");
  }
  return out;
}

std::vector<std::string> MeshUris(const std::string& xml, const LoadOptions& options) {
  detail::CheckXmlText(xml, options);
  TiXmlDocument doc;
  doc.Parse(xml.c_str());
  if (doc.Error()) throw UrdfError("", std::string("malformed XML: ") + doc.ErrorDesc());
  const TiXmlElement* robot = doc.RootElement();
  std::vector<std::string> out;
  std::set<std::string> seen;
  if (!robot) return out;
  for (const TiXmlElement* l = robot->FirstChildElement("link"); l; l = l->NextSiblingElement("link"))
    for (const TiXmlElement* v = l->FirstChildElement("visual"); v; v = v->NextSiblingElement("visual")) {
      const TiXmlElement* g = v->FirstChildElement("geometry");
      const TiXmlElement* m = g ? g->FirstChildElement("mesh") : nullptr;
      const char* f = m ? m->Attribute("filename") : nullptr;
      if (f && seen.insert(f).second) out.emplace_back(f);
    }
  return out;
}

std::map<std::string, std::string> MatchMeshParts(const std::vector<std::string>& uris,
                                                  const std::vector<std::string>& parts, std::vector<Warning>* missing) {
  const std::set<std::string> have(parts.begin(), parts.end());
  std::map<std::string, std::string> out;
  for (const std::string& uri : uris) {
    std::vector<std::string> names{uri};
    try {
      const MeshUri u = ParseMeshUri(uri);
      if (u.kind == MeshUri::Kind::kPackage) {
        names.push_back(fs::path(u.path).lexically_normal().generic_string());
        names.push_back(u.package + "/" + names.back());
      } else if (u.kind == MeshUri::Kind::kRelative) {
        names.push_back(fs::path(u.path).lexically_normal().generic_string());
      }
    } catch (const UrdfError&) {
      // A malformed URI can still be provided by a part of exactly its name; the loader
      // reports it with the link's name.
    }
    const auto it = std::find_if(names.begin(), names.end(), [&](const std::string& n) { return have.count(n) > 0; });
    if (it != names.end()) {
      out[uri] = *it;
    } else if (missing) {
      missing->push_back({"", kWarnMeshMissing, "mesh '" + uri + "' is not among the uploaded files; not drawn"});
    }
  }
  return out;
}

fs::path FindPackage(const std::string& name, const fs::path& root, int max_depth) {
  // Breadth first; at most 20000 folders visited whatever the tree (bounded work per load).
  std::deque<std::pair<fs::path, int>> queue{{root, 0}};
  fs::path by_folder_name;
  int visited = 0;
  while (!queue.empty() && visited < 20000) {
    auto [dir, depth] = queue.front();
    queue.pop_front();
    ++visited;
    if (PackageXmlName(dir) == name) return dir;
    if (depth > 0 && by_folder_name.empty() && dir.filename() == name) by_folder_name = dir;
    if (depth >= max_depth) continue;
    std::error_code ec;
    for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
      const std::string leaf = it->path().filename().string();
      std::error_code e2;
      if (leaf.empty() || leaf[0] == '.' || it->is_symlink(e2) || !it->is_directory(e2)) continue;
      queue.emplace_back(it->path(), depth + 1);
    }
  }
  return by_folder_name;
}

namespace detail {

MeshResolver::MeshResolver(const fs::path& base_dir, const LoadOptions& options)
    : base_dir_(base_dir), options_(options) {}

const MeshResolver::Package* MeshResolver::Lookup(const std::string& name) {
  auto it = packages_.find(name);
  if (it != packages_.end()) return it->second.dir.empty() ? nullptr : &it->second;
  Package found;
  for (const auto& root : options_.package_paths) {
    const fs::path dir = FindPackage(name, root, options_.package_search_depth);
    if (!dir.empty()) {
      found = {Canonical(root), dir};
      break;
    }
  }
  if (found.dir.empty() && !base_dir_.empty()) {
    // Fallback, as ROS users expect: the URDF's folder or an ancestor that is the package
    // (its package.xml names it, up to 8 levels; or, up to 3 levels, it is named like it).
    fs::path d = Canonical(base_dir_);
    for (int up = 0; up < 8 && !d.empty(); ++up, d = d.parent_path()) {
      if (PackageXmlName(d) == name || (up < 3 && d.filename() == name)) {
        found = {d, d};
        break;
      }
      if (d == d.parent_path()) break;
    }
  }
  it = packages_.emplace(name, found).first;
  return found.dir.empty() ? nullptr : &it->second;
}

fs::path MeshResolver::Resolve(const std::string& uri, const std::string& link, bool& found,
                               std::vector<Warning>& warnings) {
  const std::string owner = Owner(link);
  found = false;
  outside_ = false;
  const MeshUri u = ParseMeshUri(uri, link);
  std::vector<fs::path> roots;  // canonical allowed roots
  if (!base_dir_.empty()) roots.push_back(Canonical(base_dir_));
  for (const auto& r : options_.package_paths) roots.push_back(Canonical(r));
  fs::path candidate;
  if (u.three_slashes)
    warnings.push_back({link, kWarnPackageUriThreeSlashes,
                        "mesh '" + uri + "' has three slashes after package:, read as package://" + u.package + "/" + u.path});
  const auto chosen = options_.mesh_files.find(uri);
  if (chosen != options_.mesh_files.end()) {
    candidate = chosen->second;
  } else if (u.kind == MeshUri::Kind::kPackage) {
    const Package* pkg = Lookup(u.package);
    if (!pkg) return {};  // unknown package: not found (warning or error by the caller)
    roots.push_back(pkg->root);
    candidate = pkg->dir / u.path;
  } else if (u.kind == MeshUri::Kind::kRelative) {
    if (base_dir_.empty()) return {};
    candidate = base_dir_ / u.path;
  } else {
    candidate = u.path;
  }
  // Canonicalise (follows symlinks) and check the prefix: the file must stay inside a root.
  const fs::path resolved = Canonical(candidate);
  bool inside = false;
  for (const auto& r : roots) inside = inside || Inside(resolved, r);
  // An absolute path that does not name a place inside a root (as written, before symlinks)
  // is a vendor's path on another machine (file:///home/them/ws/...): not found, like an
  // unknown package, whether or not the server has such a file (no existence oracle). One
  // that is inside a root as written but leaves it through a symlink is refused below.
  if (!inside && u.kind == MeshUri::Kind::kAbsolute && chosen == options_.mesh_files.end()) {
    const fs::path as_written = candidate.lexically_normal();
    bool written_inside = false;
    for (const auto& r : roots) written_inside = written_inside || Inside(as_written, r);
    if (!base_dir_.empty()) written_inside = written_inside || Inside(as_written, base_dir_.lexically_normal());
    for (const auto& r : options_.package_paths)
      written_inside = written_inside || Inside(as_written, r.lexically_normal());
    if (!written_inside) {
      outside_ = true;
      return {};
    }
  }
  // The message names neither the resolved path nor the roots: both are the server's folders
  // (an inline URDF could otherwise map them, e.g. through /proc/self/cwd).
  if (!inside)
    throw UrdfError(owner, "mesh '" + uri + "' is outside the allowed roots (the URDF's own folder and the " +
                               "package:// roots; no '..', absolute paths or symlinks out of them)");
  std::error_code ec;
  found = fs::is_regular_file(resolved, ec);
  return resolved;
}

}  // namespace detail

}  // namespace chaindyn::urdf
