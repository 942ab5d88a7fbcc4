// Mesh URIs: package:// against the package roots, file:// and relative paths against the
// URDF's folder, scale honoured, and no path may leave the allowed roots ('..', symlinks
// pointing out); an absolute path elsewhere is a missing mesh, never read.
#include <gtest/gtest.h>

#include <fstream>
#include <unistd.h>

#include "core/urdf/mesh_uri.hpp"
#include "tests/urdf/urdf_test_util.hpp"

namespace chaindyn::test {
namespace {

namespace fs = std::filesystem;
using urdf::LoadOptions;
using urdf::LoadUrdfString;
using urdf::UrdfError;

class MeshUri : public ::testing::Test {
 protected:
  void SetUp() override {
    tmp_ = fs::temp_directory_path() / ("chaindyn_mesh_uri_" + std::to_string(::getpid()));
    fs::remove_all(tmp_);
    root_ = tmp_ / "ws";                 // a package root (like ROS_PACKAGE_PATH)
    pkg_ = root_ / "mybot";              // package "mybot"
    fs::create_directories(pkg_ / "meshes");
    fs::create_directories(pkg_ / "urdf");
    fs::create_directories(tmp_ / "outside");
    Touch(pkg_ / "meshes" / "a.stl");
    Touch(pkg_ / "urdf" / "local.obj");
    Touch(tmp_ / "outside" / "secret.stl");
    fs::create_symlink(tmp_ / "outside" / "secret.stl", pkg_ / "urdf" / "link_out.stl");
    fs::create_symlink(pkg_ / "meshes" / "a.stl", pkg_ / "urdf" / "link_in.stl");
    base_ = pkg_ / "urdf";
    opt_.package_paths = {root_};
  }
  void TearDown() override { fs::remove_all(tmp_); }
  static void Touch(const fs::path& p) { std::ofstream(p) << "solid x\nendsolid x\n"; }

  static std::string WithMesh(const std::string& uri, const std::string& scale = "") {
    return "<robot name=\"m\"><link name=\"base\"/><link name=\"arm\"><inertial><mass value=\"1\"/>"
           "<inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.01\"/></inertial>"
           "<visual><geometry><mesh filename=\"" + uri + "\"" + (scale.empty() ? "" : " scale=\"" + scale + "\"") +
           "/></geometry></visual></link><joint name=\"j\" type=\"continuous\"><parent link=\"base\"/>"
           "<child link=\"arm\"/></joint></robot>";
  }
  void ExpectEscape(const std::string& uri, const std::string& text) {
    try {
      LoadUrdfString(WithMesh(uri), base_, opt_);
      ADD_FAILURE() << uri << ": no error";
    } catch (const UrdfError& e) {
      EXPECT_EQ(e.element(), "link 'arm'") << e.what();
      EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
      // The server's folders are not named (the message goes back to whoever sent the URDF);
      // the URI itself is echoed.
      std::string rest = e.what();
      if (const auto at = rest.find(uri); at != std::string::npos) rest.erase(at, uri.size());
      EXPECT_EQ(rest.find(tmp_.string()), std::string::npos) << e.what();
    }
  }

  fs::path tmp_, root_, pkg_, base_;
  LoadOptions opt_;
};

TEST_F(MeshUri, PackageUriResolvesAgainstThePackageRoots) {
  const auto r = LoadUrdfString(WithMesh("package://mybot/meshes/a.stl", "0.001 0.002 0.003"), base_, opt_);
  ASSERT_EQ(r.visuals.size(), 1u);
  EXPECT_EQ(r.visuals[0].mesh_path, fs::canonical(pkg_ / "meshes" / "a.stl"));
  EXPECT_EQ(r.visuals[0].mesh_uri, "package://mybot/meshes/a.stl");
  EXPECT_EQ(r.visuals[0].scale, Vector3d(0.001, 0.002, 0.003));
  EXPECT_EQ(r.meshes, std::vector<fs::path>{fs::canonical(pkg_ / "meshes" / "a.stl")});
  EXPECT_TRUE(r.warnings.empty());
}

TEST_F(MeshUri, PackageFallsBackToTheUrdfFoldersAncestorOfThatName) {
  LoadOptions no_roots;  // URDF in ws/mybot/urdf: package "mybot" is found as its parent folder
  const auto r = LoadUrdfString(WithMesh("package://mybot/meshes/a.stl"), base_, no_roots);
  EXPECT_EQ(r.visuals[0].mesh_path, fs::canonical(pkg_ / "meshes" / "a.stl"));
}

TEST_F(MeshUri, RelativeAndFileUrisResolveAgainstTheUrdfFolder) {
  const fs::path local = fs::canonical(base_ / "local.obj");
  EXPECT_EQ(LoadUrdfString(WithMesh("local.obj"), base_, opt_).visuals[0].mesh_path, local);
  EXPECT_EQ(LoadUrdfString(WithMesh("./local.obj"), base_, opt_).visuals[0].mesh_path, local);
  EXPECT_EQ(LoadUrdfString(WithMesh("file://" + local.string()), base_, opt_).visuals[0].mesh_path, local);
  EXPECT_EQ(LoadUrdfString(WithMesh("file://local.obj"), base_, opt_).visuals[0].mesh_path, local);
  // an absolute path inside a package root is allowed too
  EXPECT_EQ(LoadUrdfString(WithMesh((pkg_ / "meshes" / "a.stl").string()), base_, opt_).visuals[0].mesh_path,
            fs::canonical(pkg_ / "meshes" / "a.stl"));
  // a symlink that stays inside the roots is fine
  EXPECT_EQ(LoadUrdfString(WithMesh("link_in.stl"), base_, opt_).visuals[0].mesh_path,
            fs::canonical(pkg_ / "meshes" / "a.stl"));
}

TEST_F(MeshUri, EscapesAreErrorsNamingTheLink) {
  ExpectEscape("../../../outside/secret.stl", "leaves the URDF's folder ('..')");
  ExpectEscape("package://mybot/../../outside/secret.stl", "outside the allowed roots");
  ExpectEscape("package://mybot/meshes/../../../../../../etc/passwd", "outside the allowed roots");
  ExpectEscape("link_out.stl", "outside the allowed roots");  // symlink pointing out
  // an absolute path inside a root as written, leaving it through a symlink
  ExpectEscape("file://" + (base_ / "link_out.stl").string(), "outside the allowed roots");
  ExpectEscape("package://../outside/secret.stl", "package://<package>/<path>");
  ExpectEscape("http://example.com/a.stl", "unsupported URI scheme");
  ExpectEscape("", "mesh filename is empty");
}

TEST_F(MeshUri, MissingMeshIsAWarningOrAnErrorOnRequest) {
  const auto r = LoadUrdfString(WithMesh("package://otherbot/meshes/a.stl"), base_, opt_);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("mesh 'package://otherbot/meshes/a.stl' not found"), std::string::npos);
  EXPECT_TRUE(r.visuals[0].mesh_path.empty());
  EXPECT_TRUE(r.meshes.empty());
  LoadOptions strict = opt_;
  strict.require_meshes = true;
  EXPECT_THROW(LoadUrdfString(WithMesh("meshes/none.stl"), base_, strict), UrdfError);
  EXPECT_THROW(LoadUrdfString(WithMesh("package://otherbot/a.stl"), base_, strict), UrdfError);
  // no base folder (a URDF uploaded as a string): relative meshes cannot resolve
  const auto s = LoadUrdfString(WithMesh("local.obj"), "", LoadOptions{});
  EXPECT_EQ(s.warnings.size(), 1u);
}

// An absolute path outside every root is a vendor's path on another machine: a mesh_missing
// warning like an unknown package, the same whether or not the server has such a file (an
// existing one is not read and its existence is not told).
TEST_F(MeshUri, AbsolutePathsOutsideTheRootsAreMissingWhetherOrNotTheyExist) {
  const std::vector<std::string> uris{"file:///home/vendor/ws/src/bot/meshes/gone.stl", "/home/vendor/gone.stl",
                                      "file:///etc/passwd", "/etc/passwd",
                                      "file://" + (tmp_ / "outside" / "secret.stl").string()};
  for (const std::string& uri : uris) {
    const auto r = LoadUrdfString(WithMesh(uri), base_, opt_);
    ASSERT_EQ(r.load_warnings.size(), 1u) << uri;
    EXPECT_EQ(r.load_warnings[0].kind, "mesh_missing");
    EXPECT_EQ(r.load_warnings[0].link, "arm");
    EXPECT_EQ(r.warnings[0],
              "link 'arm': mesh '" + uri +
                  "' not found (an absolute path outside the URDF's folder and the package roots); not drawn");
    EXPECT_TRUE(r.visuals[0].mesh_path.empty()) << uri;
    EXPECT_TRUE(r.meshes.empty());
  }
  // require_meshes: an error, again the same for a file that exists and one that does not
  LoadOptions strict = opt_;
  strict.require_meshes = true;
  std::string a, b;
  try {
    LoadUrdfString(WithMesh("file:///etc/passwd"), base_, strict);
  } catch (const UrdfError& e) { a = e.what(); }
  try {
    LoadUrdfString(WithMesh("file:///etc/passwd_gone"), base_, strict);
  } catch (const UrdfError& e) { b = e.what(); }
  EXPECT_NE(a.find("an absolute path outside"), std::string::npos) << a;
  EXPECT_EQ(a.substr(0, a.find("passwd")), b.substr(0, b.find("passwd")));
  EXPECT_EQ(a.substr(a.find("passwd") + 6), b.substr(b.find("passwd_gone") + 11));
}

TEST_F(MeshUri, ThreeSlashesAreAcceptedWithAWarning) {
  const auto r = LoadUrdfString(WithMesh("package:///mybot/meshes/a.stl"), base_, opt_);
  EXPECT_EQ(r.visuals[0].mesh_path, fs::canonical(pkg_ / "meshes" / "a.stl"));
  ASSERT_EQ(r.load_warnings.size(), 1u);
  EXPECT_EQ(r.load_warnings[0].kind, "package_uri_three_slashes");
  EXPECT_EQ(r.load_warnings[0].link, "arm");
}

// A package is the folder whose package.xml names it, at any depth up to the limit, before a
// folder that merely has its name; several packages live under one root.
TEST_F(MeshUri, PackagesAreFoundByTheirPackageXml) {
  const fs::path deep = root_ / "src" / "vendor" / "description_folder";
  fs::create_directories(deep / "meshes");
  std::ofstream(deep / "package.xml") << "<?xml version=\"1.0\"?>\n<package format=\"3\">\n  <name> vendor_description </name>\n</package>\n";
  Touch(deep / "meshes" / "Link.STL");
  const fs::path decoy = root_ / "vendor_description";  // named like it, no package.xml: loses
  fs::create_directories(decoy / "meshes");
  Touch(decoy / "meshes" / "Link.STL");
  const auto r = LoadUrdfString(WithMesh("package://vendor_description/meshes/Link.STL"), base_, opt_);
  EXPECT_EQ(r.visuals[0].mesh_path, fs::canonical(deep / "meshes" / "Link.STL"));
  EXPECT_TRUE(r.warnings.empty());
  // the other package under the same root still resolves by its folder name
  EXPECT_EQ(LoadUrdfString(WithMesh("package://mybot/meshes/a.stl"), base_, opt_).visuals[0].mesh_path,
            fs::canonical(pkg_ / "meshes" / "a.stl"));
  // beyond the search depth it is not found (a warning)
  LoadOptions shallow = opt_;
  shallow.package_search_depth = 2;
  const auto s = LoadUrdfString(WithMesh("package://vendor_description/meshes/Link.STL"), base_, shallow);
  EXPECT_EQ(s.visuals[0].mesh_path, fs::canonical(decoy / "meshes" / "Link.STL"));
  // a symlinked folder is not entered: a package behind it is not found
  fs::create_directories(tmp_ / "outside" / "hidden_pkg");
  std::ofstream(tmp_ / "outside" / "hidden_pkg" / "package.xml") << "<package><name>hidden</name></package>";
  Touch(tmp_ / "outside" / "hidden_pkg" / "a.stl");
  fs::create_directory_symlink(tmp_ / "outside" / "hidden_pkg", root_ / "linked");
  EXPECT_EQ(urdf::FindPackage("hidden", root_, 4), fs::path());
  const auto h = LoadUrdfString(WithMesh("package://hidden/a.stl"), base_, opt_);
  EXPECT_EQ(h.load_warnings.at(0).kind, "mesh_missing");
}

TEST_F(MeshUri, AncestorWithThePackageXmlIsThePackage) {
  const fs::path pkg = tmp_ / "kortex" / "arms" / "gen3" / "7dof";
  fs::create_directories(pkg / "urdf");
  fs::create_directories(pkg / "meshes");
  std::ofstream(tmp_ / "kortex" / "package.xml") << "<package><name>kortex_description</name></package>";
  Touch(pkg / "meshes" / "base.STL");
  const auto r = LoadUrdfString(WithMesh("package://kortex_description/arms/gen3/7dof/meshes/base.STL"), pkg / "urdf",
                                LoadOptions{});
  EXPECT_EQ(r.visuals[0].mesh_path, fs::canonical(pkg / "meshes" / "base.STL"));
}

// Uploaded parts keyed by the URDF's exact string or by the path inside the package; the
// loader takes the chosen files through LoadOptions::mesh_files, still inside the roots.
TEST_F(MeshUri, UploadedPartsMatchTheUrisTheUrdfWrites) {
  const std::string urdf = WithMesh("package://mybot/meshes/a.stl");
  EXPECT_EQ(urdf::MeshUris(urdf), std::vector<std::string>{"package://mybot/meshes/a.stl"});
  std::vector<urdf::Warning> missing;
  const std::vector<std::string> uris{"package://mybot/meshes/a.stl", "package:///mybot/meshes/b.STL", "./m/c.dae",
                                      "file://m/d.stl", "package://mybot/meshes/none.stl"};
  const auto m = urdf::MatchMeshParts(
      uris, {"package://mybot/meshes/a.stl", "meshes/b.STL", "m/c.dae", "mybot/m/d.stl", "m/d.stl"}, &missing);
  EXPECT_EQ(m.at("package://mybot/meshes/a.stl"), "package://mybot/meshes/a.stl");
  EXPECT_EQ(m.at("package:///mybot/meshes/b.STL"), "meshes/b.STL");
  EXPECT_EQ(m.at("./m/c.dae"), "m/c.dae");
  EXPECT_EQ(m.at("file://m/d.stl"), "m/d.stl");
  EXPECT_EQ(m.count("package://mybot/meshes/none.stl"), 0u);
  ASSERT_EQ(missing.size(), 1u);
  EXPECT_EQ(missing[0].kind, "mesh_missing");

  LoadOptions chosen = opt_;
  chosen.mesh_files["package://elsewhere/x.stl"] = base_ / "local.obj";
  EXPECT_EQ(LoadUrdfString(WithMesh("package://elsewhere/x.stl"), base_, chosen).visuals[0].mesh_path,
            fs::canonical(base_ / "local.obj"));
  chosen.mesh_files["package://elsewhere/x.stl"] = tmp_ / "outside" / "secret.stl";
  EXPECT_THROW(LoadUrdfString(WithMesh("package://elsewhere/x.stl"), base_, chosen), UrdfError);
}

TEST_F(MeshUri, ParseMeshUriForms) {
  const auto p = urdf::ParseMeshUri("package:///pkg/a/b.dae");
  EXPECT_EQ(p.kind, urdf::MeshUri::Kind::kPackage);
  EXPECT_EQ(p.package, "pkg");
  EXPECT_EQ(p.path, "a/b.dae");
  EXPECT_TRUE(p.three_slashes);
  EXPECT_EQ(urdf::ParseMeshUri("file://x/y.stl").kind, urdf::MeshUri::Kind::kRelative);
  EXPECT_EQ(urdf::ParseMeshUri("file:///x/y.stl").kind, urdf::MeshUri::Kind::kAbsolute);
  EXPECT_THROW(urdf::ParseMeshUri("../y.stl", "l"), UrdfError);
  EXPECT_THROW(urdf::ParseMeshUri("package://pkg"), UrdfError);
}

}  // namespace
}  // namespace chaindyn::test
