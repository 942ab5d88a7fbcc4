// A real chaindyn server on a free loopback port, for the integration tests.
#pragma once

#include "api/http/http.hpp"

#include <chrono>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "api/http/gate.hpp"
#include "api/http/service.hpp"

namespace chaindyn::api::test {

// Planar 2R arm (book 8.1.1): links of length L1, L2 along x, point-like masses m1, m2 at the
// link ends, joints about z. The tests pass gravity along -y, as in the book's figure.
constexpr double kL1 = 0.7, kL2 = 0.5, kM1 = 1.3, kM2 = 0.9;
inline std::string Planar2R(const std::string& name = "planar2r") {
  auto link = [](const std::string& n, double m, double x) {
    const double I = 1e-9;  // tiny, so the closed form of point masses holds to ~1e-9
    return "<link name=\"" + n + "\"><inertial><origin xyz=\"" + std::to_string(x) +
           " 0 0\"/><mass value=\"" + std::to_string(m) + "\"/><inertia ixx=\"" + std::to_string(I) +
           "\" iyy=\"" + std::to_string(I) + "\" izz=\"" + std::to_string(I) +
           "\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial>"
           "<visual><origin xyz=\"" + std::to_string(x / 2) + " 0 0\"/><geometry><box size=\"" +
           std::to_string(x) + " 0.04 0.04\"/></geometry></visual></link>";
  };
  return "<?xml version=\"1.0\"?><robot name=\"" + name + "\"><link name=\"base\"/>" + link("link1", kM1, kL1) +
         link("link2", kM2, kL2) +
         "<link name=\"tool\"/>"
         "<joint name=\"shoulder\" type=\"revolute\"><parent link=\"base\"/><child link=\"link1\"/>"
         "<origin xyz=\"0 0 0\"/><axis xyz=\"0 0 1\"/><limit lower=\"-3\" upper=\"3\" effort=\"50\" velocity=\"5\"/></joint>"
         "<joint name=\"elbow\" type=\"revolute\"><parent link=\"link1\"/><child link=\"link2\"/>"
         "<origin xyz=\"" + std::to_string(kL1) + " 0 0\"/><axis xyz=\"0 0 1\"/>"
         "<limit lower=\"-3\" upper=\"3\" effort=\"50\" velocity=\"5\"/></joint>"
         "<joint name=\"tool_joint\" type=\"fixed\"><parent link=\"link2\"/><child link=\"tool\"/>"
         "<origin xyz=\"" + std::to_string(kL2) + " 0 0\"/></joint></robot>";
}

// A 3-joint arm, gravity on; with `mimic`, joint c follows b: q_c = -0.7 q_b + 0.3.
inline std::string ThreeJointArm(bool mimic) {
  std::string x = "<robot name=\"arm3\"><link name=\"base\"/>";
  const char* names[] = {"a", "b", "c"};
  for (int i = 0; i < 3; ++i) {
    const std::string l = std::string("l") + names[i], p = i == 0 ? "base" : std::string("l") + names[i - 1];
    x += "<link name=\"" + l + "\"><inertial><origin xyz=\"0.2 0.01 0.02\"/><mass value=\"" +
         std::to_string(1.5 - 0.4 * i) + "\"/><inertia ixx=\"0.02\" iyy=\"0.03\" izz=\"0.025\" ixy=\"0.001\" "
         "ixz=\"0\" iyz=\"0.002\"/></inertial></link><joint name=\"" + names[i] + "\" type=\"revolute\"><parent link=\"" +
         p + "\"/><child link=\"" + l + "\"/><origin xyz=\"0.3 0 0.1\" rpy=\"0.2 0 0\"/><axis xyz=\"" +
         (i == 1 ? "0 1 0" : "0 0 1") + "\"/><limit lower=\"-3\" upper=\"3\" effort=\"10\" velocity=\"1\"/>" +
         (mimic && i == 2 ? "<mimic joint=\"b\" multiplier=\"-0.7\" offset=\"0.3\"/>" : "") + "</joint>";
  }
  return x + "<link name=\"tool\"/><joint name=\"t\" type=\"fixed\"><parent link=\"lc\"/><child link=\"tool\"/>"
             "<origin xyz=\"0.25 0 0\"/></joint></robot>";
}

class TestServer {
 public:
  // A server on `robots` (a folder of URDFs) and `data`; both created if missing.
  TestServer(const std::filesystem::path& robots, const std::filesystem::path& data, Limits limits = {})
      : TestServer(MakeOptions(robots, data, limits)) {}
  // A server with any Options (host, robots_dir, data_dir set by the caller).
  explicit TestServer(const Options& o) {
    service_ = std::make_unique<Service>(o);
    service_->Start();
    server_ = std::make_unique<GatedServer>(o);
    service_->Attach(*server_);
    port_ = server_->Bind("127.0.0.1", 0);
    thread_ = std::thread([this] { server_->listen_after_bind(); });
    for (int i = 0; i < 2000 && !server_->is_running(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ~TestServer() {
    server_->stop();
    thread_.join();
  }
  static Options MakeOptions(const std::filesystem::path& robots, const std::filesystem::path& data,
                             Limits limits = {}) {
    Options o;
    o.host = "127.0.0.1";
    o.robots_dir = robots;
    o.data_dir = data;
    o.threads = 16;
    o.access_log = "off";
    o.limits = limits;
    return o;
  }
  int port() const { return port_; }
  Service& service() { return *service_; }
  GatedServer& server() { return *server_; }
  httplib::Client Client() const {
    httplib::Client c("127.0.0.1", port_);
    c.set_read_timeout(60, 0);
    c.set_tcp_nodelay(true);
    return c;
  }

 private:
  std::unique_ptr<Service> service_;
  std::unique_ptr<GatedServer> server_;
  int port_ = 0;
  std::thread thread_;
};

// A fresh temporary folder, removed at the end of the test program.
inline std::filesystem::path TempDir(const std::string& tag) {
  static int counter = 0;
  const auto p = std::filesystem::temp_directory_path() /
                 ("chaindyn-api-" + tag + "-" + std::to_string(::getpid()) + "-" + std::to_string(++counter));
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p;
}

// A robots folder: the project's bundled robots (if present) plus the planar 2R test arm.
inline std::filesystem::path TestRobotsDir() {
  static const std::filesystem::path dir = [] {
    const auto d = TempDir("robots");
    const std::filesystem::path src = std::filesystem::path(CHAINDYN_SOURCE_DIR) / "robots";
    std::error_code ec;
    // Hard links where the file system allows (the tests never write into this folder): the
    // converted-mesh cache knows a mesh by its file, so every test process finds the bundled
    // robots' meshes converted once instead of converting its own copies at start-up.
    if (std::filesystem::is_directory(src)) {
      std::filesystem::copy(src, d, std::filesystem::copy_options::recursive | std::filesystem::copy_options::create_hard_links, ec);
      if (ec) std::filesystem::copy(src, d, std::filesystem::copy_options::recursive | std::filesystem::copy_options::overwrite_existing, ec);
    }
    std::ofstream(d / "planar2r.urdf") << Planar2R();
    return d;
  }();
  return dir;
}

// A serial chain of n revolute joints (alternating axes), 0.1 m links.
inline std::string ChainUrdf(int n) {
  std::string x = "<robot name=\"chain\"><link name=\"l0\"/>";
  for (int i = 1; i <= n; ++i)
    x += "<link name=\"l" + std::to_string(i) + "\"><inertial><origin xyz=\"0.05 0 0\"/><mass value=\"0.5\"/>"
         "<inertia ixx=\"0.001\" iyy=\"0.001\" izz=\"0.001\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial></link>"
         "<joint name=\"j" + std::to_string(i) + "\" type=\"revolute\"><parent link=\"l" + std::to_string(i - 1) +
         "\"/><child link=\"l" + std::to_string(i) + "\"/><origin xyz=\"0.1 0 0\"/><axis xyz=\"" +
         (i % 2 ? "0 0 1" : "0 1 0") + "\"/><limit lower=\"-3\" upper=\"3\" effort=\"1\" velocity=\"1\"/></joint>";
  return x + "</robot>";
}

inline nlohmann::json Json(const httplib::Result& r) { return nlohmann::json::parse(r->body); }

}  // namespace chaindyn::api::test
