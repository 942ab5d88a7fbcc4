// The .cdm format: the documented byte layout, a round trip, and every kind of damage refused.
#include "meshconv/format.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

namespace chaindyn::meshconv {
namespace {

TriMesh TwoSubmeshes() {
  TriMesh m;
  Submesh a;
  a.positions = {0, 0, 0, 1, 0, 0, 0, 2, 0};
  a.normals = {0, 0, 1, 0, 0, 1, 0, 0, 1};
  a.indices = {0, 1, 2};
  a.color[0] = 0.9f, a.color[1] = 0.1f, a.color[2] = 0.2f, a.color[3] = 1.0f;
  a.opacity = 0.5f;
  a.has_color = true;
  Submesh b;
  b.positions = {0, 0, -1, 0, 0, 3, 0, 1, 0, 1, 1, 1};
  b.normals = {1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0};
  b.indices = {0, 1, 2, 2, 1, 3};
  m.submeshes = {a, b};
  m.ComputeBounds();
  return m;
}

std::uint32_t U32At(const std::string& s, std::size_t off) {
  std::uint32_t v = 0;
  for (int k = 0; k < 4; ++k) v |= static_cast<std::uint32_t>(static_cast<unsigned char>(s[off + k])) << (8 * k);
  return v;
}
float F32At(const std::string& s, std::size_t off) {
  const std::uint32_t v = U32At(s, off);
  float f;
  std::memcpy(&f, &v, 4);
  return f;
}
void PutU32At(std::string& s, std::size_t off, std::uint32_t v) {
  for (int k = 0; k < 4; ++k) s[off + k] = static_cast<char>((v >> (8 * k)) & 0xff);
}
void PutF32At(std::string& s, std::size_t off, float f) {
  std::uint32_t v;
  std::memcpy(&v, &f, 4);
  PutU32At(s, off, v);
}

std::string ReadError(const std::string& bytes, const FormatLimits& limits = {}) {
  try {
    ReadTriMesh(bytes, limits);
  } catch (const FormatError& e) {
    return e.what();
  }
  return "";
}

TEST(Format, BoundsAreThoseOfEveryVertex) {
  const TriMesh m = TwoSubmeshes();
  EXPECT_EQ(m.bounds_min[0], 0.0f);
  EXPECT_EQ(m.bounds_min[2], -1.0f);
  EXPECT_EQ(m.bounds_max[1], 2.0f);
  EXPECT_EQ(m.bounds_max[2], 3.0f);
  EXPECT_EQ(m.triangles(), 3u);
  EXPECT_EQ(m.vertices(), 7u);
}

TEST(Format, LayoutIsTheDocumentedOne) {
  const std::string s = WriteTriMesh(TwoSubmeshes());
  // 40 + 32 S + sum (24 V + 12 T)
  EXPECT_EQ(s.size(), 40u + 32 * 2 + (24 * 3 + 12 * 1) + (24 * 4 + 12 * 2));
  EXPECT_EQ(s.substr(0, 8), std::string("CDMESH\r\n"));
  EXPECT_EQ(U32At(s, 8), 1u);   // version
  EXPECT_EQ(U32At(s, 12), 2u);  // S
  EXPECT_EQ(F32At(s, 16 + 8), -1.0f);  // min z
  EXPECT_EQ(F32At(s, 28 + 4), 2.0f);   // max y
  EXPECT_EQ(U32At(s, 40), 3u);         // V of submesh 0
  EXPECT_EQ(U32At(s, 44), 1u);         // T of submesh 0
  EXPECT_EQ(F32At(s, 48), 0.9f);       // r
  EXPECT_EQ(F32At(s, 64), 0.5f);       // opacity
  EXPECT_EQ(U32At(s, 68), 1u);         // flags: has colour
  EXPECT_EQ(U32At(s, 72 + 28), 0u);    // submesh 1: no colour
  EXPECT_EQ(F32At(s, 104 + 4 * 3), 1.0f);  // submesh 0 positions: vertex 1 x
  EXPECT_EQ(F32At(s, 104 + 4 * 7), 2.0f);  // vertex 2 y
  EXPECT_EQ(U32At(s, 104 + 72 + 8), 2u);   // submesh 0 indices after its 9 + 9 floats
}

TEST(Format, RoundTripIsExact) {
  const TriMesh m = TwoSubmeshes();
  const TriMesh r = ReadTriMesh(WriteTriMesh(m));
  ASSERT_EQ(r.submeshes.size(), 2u);
  for (size_t s = 0; s < 2; ++s) {
    EXPECT_EQ(r.submeshes[s].positions, m.submeshes[s].positions);
    EXPECT_EQ(r.submeshes[s].normals, m.submeshes[s].normals);
    EXPECT_EQ(r.submeshes[s].indices, m.submeshes[s].indices);
    EXPECT_EQ(r.submeshes[s].has_color, m.submeshes[s].has_color);
    EXPECT_EQ(r.submeshes[s].opacity, m.submeshes[s].opacity);
    for (int k = 0; k < 4; ++k) EXPECT_EQ(r.submeshes[s].color[k], m.submeshes[s].color[k]);
  }
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(r.bounds_min[k], m.bounds_min[k]);
    EXPECT_EQ(r.bounds_max[k], m.bounds_max[k]);
  }
}

TEST(Format, EveryTruncationAndEveryExtraByteIsRefused) {
  const std::string s = WriteTriMesh(TwoSubmeshes());
  for (std::size_t n = 0; n < s.size(); ++n) EXPECT_NE(ReadError(s.substr(0, n)), "") << n;
  EXPECT_NE(ReadError(s + '\0').find("bytes, its counts need"), std::string::npos);
}

TEST(Format, DamagedFieldsAreRefusedByName) {
  const std::string good = WriteTriMesh(TwoSubmeshes());
  auto damaged = [&](std::size_t off, std::uint32_t v) {
    std::string s = good;
    PutU32At(s, off, v);
    return ReadError(s);
  };
  EXPECT_NE(damaged(0, 0x4d444358).find("bad magic"), std::string::npos);
  EXPECT_NE(damaged(8, 2).find("version 2"), std::string::npos);
  EXPECT_NE(damaged(12, 0).find("submesh count 0"), std::string::npos);
  EXPECT_NE(damaged(12, 0xffffffffu).find("submesh count"), std::string::npos);
  // counts that need far more bytes than the file has (no allocation before the length check)
  EXPECT_NE(damaged(40, 0xffffffffu).find("vertices, the limit"), std::string::npos);
  EXPECT_NE(damaged(44, 0x7fffffffu).find("triangles, the limit"), std::string::npos);
  EXPECT_NE(damaged(40, 4).find("its counts need"), std::string::npos);
  EXPECT_NE(damaged(68, 6).find("unknown flags"), std::string::npos);
  // an index past its submesh's vertices: the last index of submesh 1 (V = 4)
  EXPECT_NE(damaged(good.size() - 4, 4).find("submesh 1: index 5 is 4, the submesh has 4 vertices"), std::string::npos);
  std::string s = good;
  PutF32At(s, 104, std::numeric_limits<float>::quiet_NaN());
  EXPECT_NE(ReadError(s).find("not finite"), std::string::npos);
  s = good;
  PutF32At(s, 16, 0.5f);  // min x above the vertices at x = 0
  EXPECT_NE(ReadError(s).find("outside the bounds"), std::string::npos);
  s = good;
  PutF32At(s, 64, 0.0f);
  EXPECT_NE(ReadError(s).find("opacity"), std::string::npos);
  s = good;
  PutF32At(s, 48, 1.5f);
  EXPECT_NE(ReadError(s).find("colour"), std::string::npos);
}

TEST(Format, LimitsApplyBeforeTheData) {
  const std::string s = WriteTriMesh(TwoSubmeshes());
  FormatLimits two;
  two.max_triangles = 2;
  EXPECT_NE(ReadError(s, two).find("has 3 triangles, the limit is 2"), std::string::npos);
  FormatLimits one;
  one.max_submeshes = 1;
  EXPECT_NE(ReadError(s, one).find("submesh count 2"), std::string::npos);
}

TEST(Format, WriterRefusesWhatTheReaderWould) {
  TriMesh m = TwoSubmeshes();
  m.submeshes[0].indices[2] = 3;
  EXPECT_THROW(WriteTriMesh(m), FormatError);
  EXPECT_THROW(WriteTriMesh(TriMesh{}), FormatError);
}

TEST(Format, SupportedExtensions) {
  for (const char* e : {".stl", ".STL", ".obj", ".dae", ".DAE", ".ply"}) EXPECT_TRUE(IsSupportedMeshExtension(e)) << e;
  for (const char* e : {".mtl", ".3ds", ".fbx", "", ".cdm"}) EXPECT_FALSE(IsSupportedMeshExtension(e)) << e;
}

}  // namespace
}  // namespace chaindyn::meshconv
