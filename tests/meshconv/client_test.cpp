// The confined converter through ConvertMesh: real meshes, the fuzzers' reproducers, files
// outside the folder, the confinement itself, and crashes/hangs of a stand-in converter.
#include "meshconv/client.hpp"

#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>

#include "meshconv/format.hpp"
#include "meshconv_test_util.hpp"

namespace chaindyn::meshconv {
namespace {
namespace fs = std::filesystem;

const fs::path kSource = CHAINDYN_SOURCE_DIR;

class Convert : public ::testing::Test {
 protected:
  fs::path dir = test::TempDir(::testing::UnitTest::GetInstance()->current_test_info()->name());
  void TearDown() override {
    SetConverterPath({});
    fs::remove_all(dir);
  }
  TriMesh Read(const fs::path& p) { return ReadTriMesh(test::ReadText(p)); }
  bool AnyWarning(const ConvertResult& r, const std::string& text) {
    for (const auto& w : r.warnings)
      if (w.find(text) != std::string::npos) return true;
    return false;
  }
};

TEST_F(Convert, ConverterIsFound) { EXPECT_TRUE(fs::exists(ConverterPath())) << ConverterPath(); }

TEST_F(Convert, PublishedColladaWithSeveralMeshesConverts) {
  const fs::path src = kSource / "tests/data/realworld/ur_description/meshes/ur5/visual/upperarm.dae";
  const ConvertResult r = ConvertMesh(src, dir / "upperarm.cdm");
  ASSERT_TRUE(r.ok) << r.error;
  const TriMesh m = Read(dir / "upperarm.cdm");
  EXPECT_GT(m.submeshes.size(), 1u);
  EXPECT_GT(m.triangles(), 1000u);
  // the UR5 upper arm is 0.425 m between its joint axes, along +z of its link frame (Z_UP)
  EXPECT_GT(m.bounds_max[2] - m.bounds_min[2], 0.4f);
  EXPECT_LT(m.bounds_max[2] - m.bounds_min[2], 0.6f);
  // nothing but the output is left beside it
  int entries = 0;
  for (const auto& e : fs::directory_iterator(dir)) entries += 1 + 0 * e.path().empty();
  EXPECT_EQ(entries, 1);
}

// The regression packages through the real converter: the COLLADA whose two cameras share a
// name converts; the Y_UP file authored for rviz stands along +z by default and lies along -y
// with --collada-up-axis honour (ConvertLimits::collada_honour_up_axis).
TEST_F(Convert, RegressionColladaCamerasDroppedAndUpAxisRule) {
  const fs::path regressions = kSource / "tests/data/regressions";
  ConvertResult r = ConvertMesh(regressions / "dae_duplicate_cameras/meshes/upper_arm.dae", dir / "cam.cdm");
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(Read(dir / "cam.cdm").triangles(), 12u);
  r = ConvertMesh(regressions / "collada_y_up/meshes/upper_arm.dae", dir / "ignored.cdm");
  ASSERT_TRUE(r.ok) << r.error;
  const TriMesh ignored = Read(dir / "ignored.cdm");
  EXPECT_NEAR(ignored.bounds_max[2], 0.3f, 1e-6);
  EXPECT_NEAR(ignored.bounds_min[1], -0.02f, 1e-6);
  ConvertLimits honour;
  honour.collada_honour_up_axis = true;
  r = ConvertMesh(regressions / "collada_y_up/meshes/upper_arm.dae", dir / "honoured.cdm", honour);
  ASSERT_TRUE(r.ok) << r.error;
  const TriMesh honoured = Read(dir / "honoured.cdm");
  EXPECT_NEAR(honoured.bounds_min[1], -0.3f, 1e-6);
  EXPECT_NEAR(honoured.bounds_max[2], 0.02f, 1e-6);
}

// The vendor's own evidence for rviz's rule: the Robotiq 2F-85's finger parts each have a Z_UP
// visual and a Y_UP collision COLLADA of the same shape; they coincide only with <up_axis>
// ignored (honoured, the Y_UP one is turned by 90 degrees about x).
TEST_F(Convert, RobotiqVisualAndCollisionMeshesCoincideOnlyWithTheUpAxisIgnored) {
  const fs::path meshes = kSource / "tests/data/realworld/kortex_description/grippers/robotiq_2f_85/meshes";
  ConvertLimits honour;
  honour.collada_honour_up_axis = true;
  for (const char* part : {"inner_knuckle", "inner_finger", "outer_finger"}) {
    SCOPED_TRACE(part);
    const std::string file = std::string("robotiq_arg2f_85_") + part + ".dae";
    ASSERT_TRUE(ConvertMesh(meshes / "visual" / file, dir / "v.cdm").ok);
    ASSERT_TRUE(ConvertMesh(meshes / "collision" / file, dir / "c.cdm").ok);
    ASSERT_TRUE(ConvertMesh(meshes / "collision" / file, dir / "h.cdm", honour).ok);
    const TriMesh v = Read(dir / "v.cdm"), c = Read(dir / "c.cdm"), h = Read(dir / "h.cdm");
    float ignored = 0, honoured = 0;
    for (int k = 0; k < 3; ++k) {
      ignored =
          std::max({ignored, std::abs(v.bounds_min[k] - c.bounds_min[k]), std::abs(v.bounds_max[k] - c.bounds_max[k])});
      honoured = std::max(
          {honoured, std::abs(v.bounds_min[k] - h.bounds_min[k]), std::abs(v.bounds_max[k] - h.bounds_max[k])});
    }
    EXPECT_LT(ignored, 0.01f);  // the file's units: millimetres (the URDF scales by 0.001)
    EXPECT_GT(honoured, 10.0f);
  }
}

TEST_F(Convert, EveryFuzzReproducerFailsCleanlyNamingTheFile) {
  ConvertLimits limits;
  limits.max_memory_bytes = 512ull << 20;
  limits.max_cpu_seconds = 5;
  int n = 0;
  for (const auto& e : fs::directory_iterator(kSource / "fuzz/known/fuzz_mesh_dae")) {
    const std::string name = e.path().filename().string();
    const auto t0 = std::chrono::steady_clock::now();
    const ConvertResult r = ConvertMesh(e.path(), dir / "out.cdm", limits);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_FALSE(r.ok) << name;
    EXPECT_EQ(r.error.rfind(name + ": ", 0), 0u) << r.error;
    EXPECT_FALSE(r.reason.empty()) << name;
    EXPECT_FALSE(fs::exists(dir / "out.cdm")) << name;
    EXPECT_LT(s, limits.timeout_seconds + 5) << name;  // bounded by the wall-clock timeout (plus the kill)
    ++n;
  }
  EXPECT_GE(n, 8);
}

// An OBJ whose mtllib hides behind a form feed or a NUL (bytes the OBJ parser treats as line
// ends), naming a file outside its folder: the converter cannot read it.
TEST_F(Convert, ObjMtllibCannotReadOutsideItsFolder) {
  fs::create_directories(dir / "robot/meshes");
  test::WriteText(dir / "secret.mtl", "newmtl red\nKd 0.8 0.1 0.1\n");
  const std::string abs = (dir / "secret.mtl").string();
  int k = 0;
  for (const std::string& before : {std::string("\f"), std::string("#\0", 2), std::string("\0", 1), std::string("")})
    for (const std::string& lib : {std::string("../../secret.mtl"), abs, std::string("../../../../etc/hostname")}) {
      const fs::path obj = dir / "robot/meshes" / ("m" + std::to_string(k++) + ".obj");
      test::WriteText(obj, test::CubeObj(lib, "red", before));
      const ConvertResult r = ConvertMesh(obj, dir / "out.cdm");
      ASSERT_TRUE(r.ok) << r.error;
      const TriMesh m = Read(dir / "out.cdm");
      ASSERT_EQ(m.submeshes.size(), 1u);
      EXPECT_NE(m.submeshes[0].color[0], 0.8f) << lib;  // not the secret MTL's red
    }
}

TEST_F(Convert, ObjReadsTheMtlBesideIt) {
  test::WriteText(dir / "c.mtl", "newmtl red\nKd 0.8 0.1 0.1\n");
  test::WriteText(dir / "c.obj", test::CubeObj("c.mtl"));
  fs::create_directories(dir / "out");
  const ConvertResult r = ConvertMesh(dir / "c.obj", dir / "out/c.cdm");
  ASSERT_TRUE(r.ok) << r.error;
  const TriMesh m = Read(dir / "out/c.cdm");
  EXPECT_TRUE(m.submeshes[0].has_color);
  EXPECT_NEAR(m.submeshes[0].color[0], 0.8f, 1e-6);
}

TEST_F(Convert, AnMtlRenamedStlIsNotReadAsMtl) {
  test::WriteText(dir / "c.stl", "newmtl red\nKd 0.8 0.1 0.1\n");
  test::WriteText(dir / "c.obj", test::CubeObj("c.stl"));
  ConvertResult r = ConvertMesh(dir / "c.obj", dir / "c.cdm");
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_NE(Read(dir / "c.cdm").submeshes[0].color[0], 0.8f);  // not the renamed MTL's red
  r = ConvertMesh(dir / "c.stl", dir / "d.cdm");  // and as a mesh it is a corrupt STL
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("c.stl: "), std::string::npos);
}

TEST_F(Convert, OpacityZeroWarningReachesTheCaller) {
  test::WriteText(dir / "t.dae", test::TwoNodeDae("1", "Z_UP", 0, "0"));
  const ConvertResult r = ConvertMesh(dir / "t.dae", dir / "t.cdm");
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_TRUE(AnyWarning(r, "opacity 0, taken as opaque"));
}

TEST_F(Convert, LimitsAreRefusedWithTheirNumbers) {
  test::WriteText(dir / "c.obj", test::CubeObj(""));
  ConvertLimits limits;
  limits.max_triangles = 10;
  ConvertResult r = ConvertMesh(dir / "c.obj", dir / "c.cdm", limits);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.reason.find("has 12 triangles, the limit is 10"), std::string::npos) << r.reason;
  limits = {};
  limits.max_input_bytes = 10;
  r = ConvertMesh(dir / "c.obj", dir / "c.cdm", limits);
  EXPECT_NE(r.reason.find("bytes, the limit is 10"), std::string::npos) << r.reason;
#ifndef CHAINDYN_SANITIZE  // sanitizer builds have no address-space cap (meshconv/confine.cpp)
  // a memory cap below what assimp needs for the UR5 upper arm (its peak RSS is ~28 MiB): reported
  limits = {};
  limits.max_memory_bytes = 16ull << 20;
  r = ConvertMesh(kSource / "tests/data/realworld/ur_description/meshes/ur5/visual/upperarm.dae", dir / "u.cdm", limits);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.reason.find("out of memory (the limit is 16 MiB)"), std::string::npos) << r.reason;
#endif
}

// The real converter's limits, descriptors and system-call filter.
TEST_F(Convert, ConverterIsConfined) {
  const std::string exe = ConverterPath().string();
  int out[2];
  ASSERT_EQ(pipe(out), 0);
  const int leaked = dup(out[1]);  // an extra descriptor the child must not keep
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, out[1], 1);
  std::vector<std::string> args{exe, "--max-memory-mb", "300", "--max-cpu-s", "3", "--max-output-mb", "7", "--check-confinement"};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  ASSERT_EQ(posix_spawn(&pid, exe.c_str(), &fa, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&fa);
  close(out[1]);
  close(leaked);
  std::string text;
  char buf[512];
  for (ssize_t n; (n = read(out[0], buf, sizeof buf)) > 0;) text.append(buf, n);
  close(out[0]);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
#ifndef CHAINDYN_SANITIZE
  EXPECT_NE(text.find("as=" + std::to_string(300ull << 20) + " "), std::string::npos) << text;
#endif
  EXPECT_NE(text.find("cpu=3 "), std::string::npos) << text;
  EXPECT_NE(text.find("fsize=" + std::to_string(7ull << 20) + " "), std::string::npos) << text;
  EXPECT_NE(text.find("fds=0,1,2,\n"), std::string::npos) << text;
  ASSERT_TRUE(WIFSIGNALED(status)) << "exit status " << WEXITSTATUS(status) << ": " << text;
  EXPECT_EQ(WTERMSIG(status), SIGSYS);
}

// A stand-in converter that hangs, crashes or writes garbage: each is a failure naming the file.
TEST_F(Convert, HangsCrashesAndGarbageAreFailures) {
  test::WriteText(dir / "c.obj", test::CubeObj(""));
  auto with = [&](const std::string& script, double timeout) {
    const fs::path exe = dir / "fake-meshconv";
    test::WriteText(exe, "#!/bin/sh\n" + script + "\n");
    fs::permissions(exe, fs::perms::owner_all);
    SetConverterPath(exe);
    ConvertLimits limits;
    limits.timeout_seconds = timeout;
    return ConvertMesh(dir / "c.obj", dir / "c.cdm", limits);
  };
  const auto t0 = std::chrono::steady_clock::now();
  ConvertResult r = with("exec sleep 30", 0.5);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("c.obj: conversion timed out"), std::string::npos) << r.error;
  r = with("kill -SEGV $$", 10);
  EXPECT_NE(r.reason.find("crashed on this file (SIGSEGV)"), std::string::npos) << r.reason;
  r = with("echo garbage", 10);
  EXPECT_NE(r.reason.find("invalid mesh"), std::string::npos) << r.reason;
  r = with("echo 'error: refused for a reason' >&2; exit 2", 10);
  EXPECT_EQ(r.reason, "refused for a reason");
  EXPECT_FALSE(fs::exists(dir / "c.cdm"));
  SetConverterPath(dir / "does-not-exist");
  r = ConvertMesh(dir / "c.obj", dir / "c.cdm");
  EXPECT_NE(r.reason.find("cannot start"), std::string::npos) << r.reason;
}

}  // namespace
}  // namespace chaindyn::meshconv
