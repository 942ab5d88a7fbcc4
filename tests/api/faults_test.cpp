// Faults of the data dir (issue 7): the start-up sweep of crash leftovers, write errors that
// carry errno (a full disk is told apart), and uploads that fail to store answering a problem
// document (503/507, never 500) without leaving anything behind. The end-to-end proofs (kill -9
// during writes, a real full tmpfs) are tests/deploy/faults.sh; see docs/faults.md.
#include <gtest/gtest.h>

#include <cerrno>
#include <chrono>
#include <fstream>

#include "api/storage/atomic_file.hpp"
#include "test_server.hpp"

namespace chaindyn::api::test {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

void Touch(const fs::path& p, const std::string& text = "x") {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

// Sets the modification time of `p` and everything inside it `age` into the past.
void Age(const fs::path& p, std::chrono::seconds age) {
  const auto t = fs::file_time_type::clock::now() - age;
  if (fs::is_directory(p))
    for (const auto& e : fs::recursive_directory_iterator(p)) fs::last_write_time(e.path(), t);
  fs::last_write_time(p, t);
}

TEST(Faults, SweepRemovesOnlyStaleTempsDownToTheDepth) {
  const fs::path d = TempDir("sweep");
  const auto two_hours = std::chrono::hours(2);
  // Stale: an upload's temp folder, a delete's trash folder, a frame's temp file, a result's temp.
  Touch(d / "robots/.tmp-0011223344556677-arm/robot.urdf", "<robot name=\"ha");
  Touch(d / "robots/.tmp-0011223344556677-arm/meshes/m.stl");
  Age(d / "robots/.tmp-0011223344556677-arm", two_hours);
  Touch(d / "robots/.trash-8899aabbccddeeff/robot.urdf");
  Age(d / "robots/.trash-8899aabbccddeeff", two_hours);
  const std::string id(32, 'a');
  Touch(d / "simulations" / id / "frames/0.png");
  Touch(d / "simulations" / id / "frames/.tmp-0123456789abcdef-1.png");
  Age(d / "simulations" / id, two_hours);
  Touch(d / "simulations" / (".tmp-" + std::string(32, 'b')) / "meta.json");
  Age(d / "simulations" / (".tmp-" + std::string(32, 'b')), two_hours);
  // Kept: a temp folder whose folder is old but holds a file written a minute ago (another
  // replica is still writing into it), a fresh temp, ordinary old entries, a temp deeper than
  // the depth limit.
  Touch(d / "robots/.tmp-1111111111111111-busy/robot.urdf");
  Touch(d / "robots/.tmp-1111111111111111-busy/meshes/new.stl");
  Age(d / "robots/.tmp-1111111111111111-busy", two_hours);  // the folders too: only the file is new
  fs::last_write_time(d / "robots/.tmp-1111111111111111-busy/meshes/new.stl",
                      fs::file_time_type::clock::now() - std::chrono::minutes(1));
  Touch(d / "robots/.tmp-2222222222222222-fresh/robot.urdf");
  Touch(d / "robots/old_robot/robot.urdf");
  Age(d / "robots/old_robot", two_hours);
  Touch(d / "a/b/c/d/.tmp-deep");
  Age(d / "a", two_hours);

  EXPECT_EQ(SweepStaleTemps(d, std::chrono::hours(1), 3), 4u);
  EXPECT_FALSE(fs::exists(d / "robots/.tmp-0011223344556677-arm"));
  EXPECT_FALSE(fs::exists(d / "robots/.trash-8899aabbccddeeff"));
  EXPECT_FALSE(fs::exists(d / "simulations" / id / "frames/.tmp-0123456789abcdef-1.png"));
  EXPECT_FALSE(fs::exists(d / "simulations" / (".tmp-" + std::string(32, 'b'))));
  EXPECT_TRUE(fs::exists(d / "simulations" / id / "frames/0.png"));
  EXPECT_TRUE(fs::exists(d / "robots/.tmp-1111111111111111-busy/meshes/new.stl"));
  EXPECT_TRUE(fs::exists(d / "robots/.tmp-2222222222222222-fresh/robot.urdf"));
  EXPECT_TRUE(fs::exists(d / "robots/old_robot/robot.urdf"));
  EXPECT_TRUE(fs::exists(d / "a/b/c/d/.tmp-deep"));
  // Idempotent; a missing root is not an error.
  EXPECT_EQ(SweepStaleTemps(d, std::chrono::hours(1), 3), 0u);
  EXPECT_EQ(SweepStaleTemps(d / "missing", std::chrono::hours(1), 3), 0u);
}

TEST(Faults, WriteErrorsCarryErrnoAndTellAFullDisk) {
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  // /dev/full: open works, every write fails with ENOSPC.
  try {
    WriteFileSynced("/dev/full", std::string(1000, 'x'));
    FAIL() << "writing to /dev/full succeeded";
  } catch (const FileError& e) {
    EXPECT_EQ(e.error(), ENOSPC);
    EXPECT_TRUE(IsDiskFull(e.error()));
    EXPECT_NE(std::string(e.what()).find("/dev/full"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(IsDiskFull(EDQUOT));
  EXPECT_FALSE(IsDiskFull(EIO));
  EXPECT_FALSE(IsDiskFull(EACCES));
  // A folder that does not exist: ENOENT, not a full disk.
  try {
    WriteFileAtomic(TempDir("nofolder") / "missing" / "f", "x");
    FAIL() << "writing into a missing folder succeeded";
  } catch (const FileError& e) {
    EXPECT_EQ(e.error(), ENOENT);
    EXPECT_FALSE(IsDiskFull(e.error()));
  }
}

TEST(Faults, AnUploadThatCannotBeStoredIsA503ProblemAndLeavesNothing) {
  // The uploads folder is a file: every write under it fails (ENOTDIR), as a broken volume would.
  const fs::path data = TempDir("data-broken");
  Touch(data / "robots", "not a folder");
  TestServer s(TestRobotsDir(), data);
  auto r = s.Client().Post("/robots?name=arm", Planar2R("arm"), "application/xml");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 503) << r->body;
  EXPECT_EQ(r->get_header_value("Content-Type"), "application/problem+json");
  const json p = json::parse(r->body);
  EXPECT_EQ(p["status"], 503);
  EXPECT_EQ(p["type"], "urn:chaindyn:problem:storage");
  EXPECT_NE(p["detail"].get<std::string>().find("could not be stored"), std::string::npos) << p.dump();
  // Queries on bundled robots still work; nothing was created.
  EXPECT_EQ(s.Client().Get("/robots/planar2r")->status, 200);
  EXPECT_TRUE(fs::is_regular_file(data / "robots"));
}

TEST(Faults, CrashLeftoversAreNeverListedAndDoNotBlockTheName) {
  // What kill -9 in the middle of an upload leaves: a temp folder with a half-written URDF.
  const fs::path data = TempDir("data-leftover");
  Touch(data / "robots/.tmp-0123456789abcdef-arm/robot.urdf", "<robot name=\"arm\"><link na");
  Touch(data / "robots/.trash-0123456789abcdef/robot.urdf", Planar2R("gone"));
  TestServer s(TestRobotsDir(), data);
  auto c = s.Client();
  auto list = c.Get("/robots");
  ASSERT_EQ(list->status, 200);
  const json robots = json::parse(list->body);  // named: a range-for over a temporary's member dangles
  for (const auto& e : robots.at("robots")) {
    EXPECT_NE(e["name"], "arm");
    EXPECT_EQ(e["name"].get<std::string>().find(".tmp-"), std::string::npos);
    EXPECT_EQ(e["name"].get<std::string>().find(".trash-"), std::string::npos);
  }
  EXPECT_EQ(c.Get("/robots/arm")->status, 404);
  EXPECT_EQ(c.Get("/robots/.tmp-0123456789abcdef-arm")->status, 404);
  auto up = c.Post("/robots?name=arm", Planar2R("arm"), "application/xml");
  ASSERT_TRUE(up);
  EXPECT_EQ(up->status, 201) << up->body;
  EXPECT_EQ(c.Get("/robots/arm")->status, 200);
}

}  // namespace
}  // namespace chaindyn::api::test
