// POST /robots with a whole package archive (api/storage/archive.cpp): the real Kinova kortex_description
// package as .tar.gz and .zip (written here with libarchive), the Gen3 and the Gen3 + Robotiq
// 2F-85 (mimic fingers) loaded from it, computed and drawn; hostile archives refused naming the
// entry: links, '..', absolute paths, too many files, a compression bomb.
#include <archive.h>
#include <archive_entry.h>
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>

#include "api/wire/gzip.hpp"
#include "test_server.hpp"

namespace chaindyn::api::test {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

struct Entry {
  std::string path;
  std::string content;
  std::string symlink = {};  // non-empty: a symbolic link to this target
  bool hardlink = false;
};

// An archive of `entries`: format "tar.gz" or "zip".
std::string MakeArchive(const std::vector<Entry>& entries, const std::string& format) {
  archive* a = archive_write_new();
  if (format == "zip" || format == "zip-store") {
    archive_write_set_format_zip(a);
    // Entries stored, not deflated: a zip as large as its contents.
    if (format == "zip-store") archive_write_set_format_option(a, "zip", "compression", "store");
  } else {
    archive_write_set_format_pax_restricted(a);
    archive_write_add_filter_gzip(a);
  }
  std::string out;
  out.resize(64u << 20);
  size_t used = 0;
  EXPECT_EQ(archive_write_open_memory(a, out.data(), out.size(), &used), ARCHIVE_OK);
  for (const auto& e : entries) {
    archive_entry* en = archive_entry_new();
    archive_entry_set_pathname(en, e.path.c_str());
    archive_entry_set_perm(en, 0644);
    if (!e.symlink.empty()) {
      archive_entry_set_filetype(en, AE_IFLNK);
      archive_entry_set_symlink(en, e.symlink.c_str());
    } else if (e.hardlink) {
      archive_entry_set_filetype(en, AE_IFREG);
      archive_entry_set_hardlink(en, "package.xml");
    } else {
      archive_entry_set_filetype(en, AE_IFREG);
      archive_entry_set_size(en, static_cast<la_int64_t>(e.content.size()));
    }
    EXPECT_EQ(archive_write_header(a, en), ARCHIVE_OK) << e.path << ": " << archive_error_string(a);
    if (e.symlink.empty() && !e.hardlink) archive_write_data(a, e.content.data(), e.content.size());
    archive_entry_free(en);
  }
  archive_write_close(a);
  archive_write_free(a);
  out.resize(used);
  return out;
}

std::string ReadFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// Every file of the published package under kortex_description/, and the Gen3 + 2F-85 URDF at
// the top of the archive (it names both packages' meshes as package://kortex_description/...).
std::vector<Entry> KortexEntries() {
  const fs::path src = fs::path(CHAINDYN_SOURCE_DIR) / "tests" / "data" / "realworld" / "kortex_description";
  std::vector<Entry> entries;
  for (const auto& f : fs::recursive_directory_iterator(src))
    if (f.is_regular_file())
      entries.push_back({"kortex_description/" + f.path().lexically_relative(src).generic_string(), ReadFile(f.path())});
  entries.push_back({"gen3_robotiq_2f_85.urdf",
                     ReadFile(fs::path(CHAINDYN_SOURCE_DIR) / "tests" / "data" / "robots" / "gen3_robotiq_2f_85.urdf")});
  return entries;
}

constexpr const char* kGen3 = "kortex_description/arms/gen3/7dof/urdf/GEN3-7DOF-NOVISION_FOR_URDF_ARM_V12.urdf";

httplib::Result PostArchive(TestServer& s, const std::string& query, const std::string& body, const std::string& ct) {
  return s.Client().Post("/robots?" + query, body, ct);
}

TEST(ArchiveUpload, TheKortexPackageAsTarGzAndZipComputesAndDraws) {
  TestServer s(TestRobotsDir(), TempDir("data-archive"));
  const std::vector<Entry> entries = KortexEntries();
  const std::string tgz = MakeArchive(entries, "tar.gz"), zip = MakeArchive(entries, "zip");
  auto r = PostArchive(s, std::string("name=gen3&urdf=") + kGen3, tgz, "application/gzip");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 201) << r->body;
  const json gen3 = json::parse(r->body);
  EXPECT_EQ(gen3["dof"], 7);
  EXPECT_EQ(gen3["meshes"].size(), 8u) << gen3["meshes"].dump();
  for (const auto& w : gen3["warnings"]) EXPECT_NE(w["kind"], "mesh_missing") << w.dump();
  EXPECT_EQ(s.Client().Get("/robots/gen3/urdf")->body, ReadFile(fs::path(CHAINDYN_SOURCE_DIR) / "tests" / "data" /
                                                                "realworld" / kGen3));
  // Several packages' worth of URIs, from a URDF outside them, with mimic fingers: as a .zip.
  auto rz = PostArchive(s, "name=gen3_2f85&urdf=gen3_robotiq_2f_85.urdf", zip, "application/zip");
  ASSERT_TRUE(rz);
  ASSERT_EQ(rz->status, 201) << rz->body;
  const json g = json::parse(rz->body);
  EXPECT_EQ(g["dof"], 8);  // 7 arm joints and the gripper's one independent joint
  EXPECT_EQ(g["mimic"].size(), 5u) << g["mimic"].dump();
  for (const auto& w : g["warnings"]) EXPECT_NE(w["kind"], "mesh_missing") << w.dump();
  for (const char* robot : {"gen3", "gen3_2f85"}) {
    const int n = robot == std::string("gen3") ? 7 : 8;
    const json q = {{"robot", robot}, {"q", std::vector<double>(static_cast<std::size_t>(n), 0.3)}};
    json id = q;
    id["qd"] = std::vector<double>(static_cast<std::size_t>(n), 0.0);
    id["qdd"] = std::vector<double>(static_cast<std::size_t>(n), 0.0);
    auto t = s.Client().Post("/inverse-dynamics", id.dump(), "application/json");
    ASSERT_EQ(t->status, 200) << robot << t->body;
    EXPECT_EQ(json::parse(t->body)["tau"].size(), static_cast<std::size_t>(n));
    json pic = q;
    pic["width"] = 160;
    pic["height"] = 120;
    auto png = s.Client().Post("/render", pic.dump(), "application/json");
    ASSERT_EQ(png->status, 200) << robot << png->body;
    EXPECT_EQ(png->body.substr(1, 3), "PNG");
    const json warnings = json::parse(png->get_header_value("Chaindyn-Warnings"));
    for (const auto& w : warnings) EXPECT_NE(w["kind"], "mesh_failed") << robot << w.dump();
  }
}

TEST(ArchiveUpload, HostileArchivesAreRefusedNamingTheEntry) {
  TestServer s(TestRobotsDir(), TempDir("data-archive-hostile"));
  const std::string urdf = ReadFile(fs::path(CHAINDYN_SOURCE_DIR) / "tests" / "data" / "realworld" / kGen3);
  const std::string pkg = "<package><name>p</name></package>";
  struct Case {
    std::vector<Entry> entries;
    int status;
    std::string named;
  };
  const std::vector<Case> cases = {
      {{{"p/package.xml", pkg}, {"p/r.urdf", urdf}, {"p/link", "", "/etc/passwd"}}, 400, "p/link"},
      {{{"package.xml", pkg}, {"p/r.urdf", urdf}, {"p/hard", "", "", true}}, 400, "p/hard"},
      {{{"p/r.urdf", urdf}, {"../evil.stl", "x"}}, 400, "../evil.stl"},
      {{{"p/r.urdf", urdf}, {"p/../../evil.stl", "x"}}, 400, "p/../../evil.stl"},
      {{{"p/r.urdf", urdf}, {"/etc/evil.stl", "x"}}, 400, "/etc/evil.stl"},
      {{{"p/r.urdf", urdf}, {"p/bomb.stl", std::string(64u << 20, '\0')}}, 400, "p/bomb.stl"},
  };
  int k = 0;
  for (const auto& c : cases) {
    for (const char* format : {"tar.gz", "zip"}) {
      if (c.entries.back().hardlink && format == std::string("zip")) continue;  // zip has no hard links
      const std::string body = MakeArchive(c.entries, format);
      auto r = PostArchive(s, "name=h" + std::to_string(k++) + "&urdf=p/r.urdf", body,
                           format == std::string("zip") ? "application/zip" : "application/gzip");
      ASSERT_TRUE(r) << c.named;
      EXPECT_EQ(r->status, c.status) << c.named << " " << format << ": " << r->body;
      EXPECT_NE(r->body.find("entry \\\"" + c.named + "\\\""), std::string::npos) << r->body;
    }
  }
  std::vector<Entry> many = {{"p/r.urdf", urdf}};
  for (int i = 0; i < 4100; ++i) many.push_back({"p/f" + std::to_string(i), ""});
  auto rm = PostArchive(s, "name=many&urdf=p/r.urdf", MakeArchive(many, "tar.gz"), "application/gzip");
  EXPECT_EQ(rm->status, 400) << rm->body;
  EXPECT_NE(rm->body.find("max-archive-files"), std::string::npos) << rm->body;
  auto nourdf = PostArchive(s, "name=nourdf", MakeArchive({{"p/r.urdf", urdf}}, "zip"), "application/zip");
  EXPECT_EQ(nourdf->status, 400) << nourdf->body;
  auto wrong = PostArchive(s, "name=wrong&urdf=p/x.urdf", MakeArchive({{"p/r.urdf", urdf}}, "zip"), "application/zip");
  EXPECT_EQ(wrong->status, 400) << wrong->body;
  EXPECT_NE(wrong->body.find("p/x.urdf"), std::string::npos) << wrong->body;
  auto junk = PostArchive(s, "name=junk&urdf=p/r.urdf", "not an archive", "application/gzip");
  EXPECT_EQ(junk->status, 400) << junk->body;
  EXPECT_EQ(s.Client().Get("/healthz")->status, 200);
  auto list = json::parse(s.Client().Get("/robots")->body)["robots"];
  for (const auto& r : list) EXPECT_EQ(r["source"], "bundled") << r.dump();
}

// gzip around a zip whose padding entry is stored: the zip is as large as what it unpacks to,
// but the request is a few KiB. The bomb ratio counts against the bytes sent.
TEST(ArchiveUpload, GzipAroundAZipBombCountsTheBytesSent) {
  TestServer s(TestRobotsDir(), TempDir("data-archive-gzip-bomb"));
  const std::string urdf = Planar2R("packaged");
  const std::string zip =
      MakeArchive({{"p/r.urdf", urdf, "", false}, {"p/pad.stl", std::string(8u << 20, '\0'), "", false}}, "zip-store");
  ASSERT_GT(zip.size(), 8u << 20);  // stored: the zip itself passes a ratio counted against it
  const std::string sent = Gzip(zip, 9);
  ASSERT_LT(sent.size() * 200, zip.size());
  auto r = s.Client().Post("/robots?name=bomb&urdf=p/r.urdf", {{"Content-Encoding", "gzip"}}, sent, "application/zip");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 400) << r->body;
  EXPECT_NE(r->body.find("max-archive-ratio"), std::string::npos) << r->body;
  // The same zip sent as it is: the ratio against its own size holds, and it is stored.
  auto plain = s.Client().Post("/robots?name=plainzip&urdf=p/r.urdf", zip, "application/zip");
  ASSERT_TRUE(plain);
  EXPECT_EQ(plain->status, 201) << plain->body;
}

// A path that is a file and a folder of other entries, in either order and either format: 400
// naming it (writing the second entry would fail on the first).
TEST(ArchiveUpload, AFileAndAFolderOfTheSameNameIsRefused) {
  TestServer s(TestRobotsDir(), TempDir("data-archive-file-folder"));
  const std::string urdf = Planar2R("packaged");
  int k = 0;
  for (const bool file_first : {true, false}) {
    const Entry file{"p/a", "x", "", false}, inside{"p/a/b", "y", "", false};
    std::vector<Entry> entries = {{"p/r.urdf", urdf, "", false}};
    if (file_first) entries.insert(entries.end(), {file, inside});
    else entries.insert(entries.end(), {inside, file});
    for (const char* format : {"tar.gz", "zip"}) {
      auto r = PostArchive(s, "name=ff" + std::to_string(k++) + "&urdf=p/r.urdf", MakeArchive(entries, format),
                           format == std::string("zip") ? "application/zip" : "application/gzip");
      ASSERT_TRUE(r);
      EXPECT_EQ(r->status, 400) << format << " file first " << file_first << ": " << r->body;
      EXPECT_NE(r->body.find("entry \\\"p/a\\\""), std::string::npos) << r->body;
    }
  }
}

}  // namespace
}  // namespace chaindyn::api::test
