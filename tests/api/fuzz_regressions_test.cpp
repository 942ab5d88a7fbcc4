// Regression tests for what fuzz/fuzz_api_request found (docs/fuzzing.md).
#include <gtest/gtest.h>

#include "test_server.hpp"

namespace chaindyn::api::test {
namespace {

// A multipart upload whose file names make one file a folder of another used to fail in the
// filesystem ("cannot create .../meshes: Is a directory") and answer 500; it is a bad request.
TEST(FuzzRegressions, UploadFileThatIsAlsoAFolderIs400) {
  TestServer s(TestRobotsDir(), TempDir("data-fuzz-upload"));
  const std::string urdf = Planar2R("up");
  const std::string stl = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"
                          "endloop\nendfacet\nendsolid t\n";
  for (const auto& [a, b] : {std::pair{"meshes/m.stl", "meshes"}, {"meshes", "meshes/m.stl"},
                             {"a/b/c.stl", "a/b"}, {"robot.urdf/x.stl", "m.stl"}}) {
    httplib::MultipartFormDataItems items = {{"urdf", urdf, "robot.urdf", "application/xml"},
                                             {"mesh1", stl, a, "model/stl"},
                                             {"mesh2", stl, b, "model/stl"}};
    auto r = s.Client().Post("/robots?name=up", items);
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 400) << a << " + " << b << ": " << r->body;
    EXPECT_NE(r->body.find("conflict: a file cannot also be a folder"), std::string::npos) << r->body;
  }
  // Nothing was left behind: the same name uploads cleanly afterwards.
  httplib::MultipartFormDataItems ok = {{"urdf", urdf, "robot.urdf", "application/xml"},
                                        {"mesh", stl, "meshes/m.stl", "model/stl"}};
  auto r = s.Client().Post("/robots?name=up", ok);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 201) << r->body;
}

}  // namespace
}  // namespace chaindyn::api::test
