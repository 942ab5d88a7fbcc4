// Mesh URIs: package:// against the package roots, file:// and relative paths against the
// URDF's folder, scale honoured, and no path may leave the allowed roots ('..', absolute
// paths elsewhere, symlinks pointing out).
#include <gtest/gtest.h>

#include <fstream>
#include <unistd.h>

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
  ExpectEscape("/etc/passwd", "outside the allowed roots");
  ExpectEscape("file:///etc/passwd", "outside the allowed roots");
  ExpectEscape("file://" + (tmp_ / "outside" / "secret.stl").string(), "outside the allowed roots");
  ExpectEscape("link_out.stl", "outside the allowed roots");  // symlink pointing out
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

}  // namespace
}  // namespace chaindyn::test
