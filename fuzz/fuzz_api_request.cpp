// chaindyn/fuzz/fuzz_api_request.cpp — libFuzzer target: one HTTP request through the API's
// dispatcher (chaindyn::api::Service::Dispatch), without a socket, on every route of Routes().
//
// Input layout (fuzz/corpus/fuzz_api_request/ has one seed per route, made from docs/api.md):
//   line 1   the route as its Route row names it, method and path template: "POST /simulate",
//            "GET /simulations/{id}/frames/{k}.png" (named, not numbered, so a route added to
//            Routes() leaves every seed on its route); an input naming no route is skipped
//   byte     bits 0-2: Content-Type   none | json | cbor | msgpack | text/plain | xml |
//                                     multipart/form-data | "application/json; charset=utf-8"
//            bits 3-5: Accept         none | json | cbor | msgpack | */* | image/png | text/html | q-list
//   then     the path parameters, '|'-separated, up to the first '\n' (also ?name= of an upload;
//            "@sim" stands for the id of a small simulation made at start-up)
//   rest     the body. With multipart, parts separated by "\n--\n", each "<name> <filename>\n<content>".
//
// Contract under test (docs/api.md, api/http/service.hpp): every request gets a status and a body;
// bad input is a 4xx problem document naming the field; a 500 means a handler let an
// unexpected exception through (a validation gap), so it is reported as a bug here, as are
// crashes, hangs, leaks and sanitizer reports. Uploads must not write outside the data dir.
//
// The service runs on the bundled robots with small limits (so inputs stay fast) and a data
// dir in a private tmpfs folder; it is rebuilt, with an empty data dir, every 512 inputs so
// stored simulations do not pile up.
#include "api/http/http.hpp"
#include "api/http/service.hpp"

#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "fuzz/fuzz_util.hpp"

namespace {

namespace fs = std::filesystem;
using chaindyn::fuzz::Fail;

constexpr const char* kContentTypes[] = {"",           "application/json", "application/cbor",   "application/msgpack",
                                         "text/plain", "application/xml",  "multipart/form-data", "application/json; charset=utf-8"};
constexpr const char* kAccepts[] = {"",    "application/json", "application/cbor", "application/msgpack",
                                    "*/*", "image/png",        "text/html",        "application/cbor;q=0.5, application/json"};

struct Setup {
  chaindyn::fuzz::TempDir dir;
  fs::path data = dir.path() / "a" / "b" / "data";  // uploads escaping by '..' would land in a/ or b/
  std::unique_ptr<chaindyn::api::Service> service;
  std::string sim_id;
  std::size_t inputs = 0;

  Setup() { Reset(); }

  void Reset() {
    service.reset();
    std::error_code ec;
    fs::remove_all(data, ec);
    fs::create_directories(data);
    chaindyn::api::Options o;
    o.robots_dir = CHAINDYN_ROBOTS_DIR;
    o.data_dir = data;
    o.access_log = "off";
    o.threads = 1;
    auto& l = o.limits;
    l.max_body_bytes = 64u << 10;
    l.max_batch = 16;
    l.max_steps_dof = 4000;
    l.max_frames = 4;
    l.max_pixels = 64 * 48;
    l.max_image_side = 64;
    l.max_urdf_bytes = 32u << 10;
    l.max_json_depth = 32;
    l.max_ik_iterations = 30;
    l.compute_timeout_s = 2;
    l.inline_robot_cache = 4;
    l.result_cache = 4;
    service = std::make_unique<chaindyn::api::Service>(o);
    service->Start();
    // One stored simulation with frames, so GET /simulations/@sim/... reaches the frame code.
    httplib::Request req;
    httplib::Response res;
    req.method = "POST";
    req.path = "/simulate";
    req.set_header("Content-Type", "application/json");
    req.body = R"({"robot":"planar_2r","q0":[0.3,-0.2],"dt":0.01,"steps":20,"render":{"fps":10,"width":32,"height":24}})";
    service->Dispatch(req, res);
    if (res.status != 200) {
      std::fprintf(stderr, "setup simulation failed (%d): %s\n", res.status, res.body.c_str());
      std::abort();
    }
    sim_id = res.get_header_value("Location");
    sim_id = sim_id.substr(sim_id.rfind('/') + 1);
  }

  // Nothing may appear outside the data dir (a/ holds only b/, b/ only data/).
  void CheckNoEscape() const {
    for (const auto& [folder, only] : {std::pair{dir.path(), "a"}, {dir.path() / "a", "b"}, {dir.path() / "a" / "b", "data"}})
      for (const auto& e : fs::directory_iterator(folder))
        if (e.path().filename() != only) {
          std::fprintf(stderr, "file outside the data dir: %s\n", e.path().c_str());
          Fail("an upload wrote outside the data dir");
        }
  }
};

// The body a content provider streams (a stored answer read from disk, a problem document sent
// before the connection closes), as httplib's server would write it: the provider is called from
// the offset reached until it has written Content-Length bytes or reports failure. A provider
// that stops writing without failing would hang the server's connection: reported as a bug.
std::string DrainProvider(httplib::Response& res) {
  std::string out;
  httplib::DataSink sink;
  sink.write = [&out](const char* d, std::size_t n) {
    out.append(d, n);
    return true;
  };
  sink.is_writable = [] { return true; };
  sink.done = [] {};
  while (out.size() < res.content_length_) {
    const std::size_t before = out.size();
    const bool ok = res.content_provider_(out.size(), res.content_length_ - out.size(), sink);
    if (!ok) break;
    if (out.size() == before) Fail("a content provider wrote nothing and did not fail (a hung connection)");
  }
  if (out.size() > res.content_length_) Fail("a content provider wrote past its Content-Length");
  return out;
}

// The route named by an input's first line "<method> <path template>"; null if none is.
const chaindyn::api::Route* NamedRoute(std::string_view line) {
  const std::size_t sp = line.find(' ');
  if (sp == std::string_view::npos) return nullptr;
  const std::string_view method = line.substr(0, sp), path = line.substr(sp + 1);
  for (const chaindyn::api::Route& r : chaindyn::api::Routes())
    if (method == r.method && path == r.path) return &r;
  return nullptr;
}

std::vector<std::string> Split(std::string_view s, std::string_view sep) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (std::size_t at; (at = s.find(sep, start)) != std::string_view::npos; start = at + sep.size())
    out.emplace_back(s.substr(start, at - start));
  out.emplace_back(s.substr(start));
  return out;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static Setup setup;
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  const std::size_t eol = input.find('\n');
  if (eol == std::string_view::npos || eol + 1 >= input.size()) return 0;
  const chaindyn::api::Route* named = NamedRoute(input.substr(0, eol));
  if (!named) return 0;
  const chaindyn::api::Route& route = *named;
  if (++setup.inputs % 512 == 0) setup.Reset();
  const auto flags = static_cast<unsigned char>(input[eol + 1]);
  const int ct = flags & 7, accept = (flags >> 3) & 7;
  const std::string_view rest = input.substr(eol + 2);
  const std::size_t nl = rest.find('\n');
  std::vector<std::string> params = Split(rest.substr(0, nl == std::string_view::npos ? rest.size() : nl), "|");
  const std::string_view body = nl == std::string_view::npos ? std::string_view() : rest.substr(nl + 1);

  // The path: each "{x}" of the template replaced by the next parameter.
  std::string path;
  std::size_t next = 0;
  for (const char* p = route.path; *p;) {
    if (*p == '{') {
      std::string v = next < params.size() ? params[next] : "";
      ++next;
      if (v == "@sim") v = setup.sim_id;
      path += v;
      while (*p && *p != '}') ++p;
      if (*p) ++p;
    } else {
      path += *p++;
    }
  }

  httplib::Request req;
  httplib::Response res;
  req.method = route.method;
  req.path = path;
  req.remote_addr = "127.0.0.1";
  if (kContentTypes[ct][0]) req.set_header("Content-Type", kContentTypes[ct]);
  if (kAccepts[accept][0]) req.set_header("Accept", kAccepts[accept]);
  if (std::string_view(route.path) == "/robots" && std::string_view(route.method) == "POST")
    req.params.emplace("name", params.empty() ? "" : params[0]);
  if (ct == 6) {  // multipart: httplib would have parsed the parts into req.files
    for (const std::string& part : Split(body, "\n--\n")) {
      const std::size_t eol = part.find('\n');
      const std::string head = part.substr(0, eol);
      const std::size_t sp = head.find(' ');
      httplib::MultipartFormData f;
      f.name = head.substr(0, sp);
      f.filename = sp == std::string::npos ? "" : head.substr(sp + 1);
      f.content = eol == std::string::npos ? "" : part.substr(eol + 1);
      req.files.emplace(f.name, f);
    }
  } else {
    req.body = std::string(body);
  }

  setup.service->Dispatch(req, res);

  if (res.status < 200 || res.status > 599) Fail("no HTTP status set");
  if (res.status >= 500 && res.status != 503 && res.status != 507) {
    std::fprintf(stderr, "%s %s -> %d\n%.2000s\n", req.method.c_str(), req.path.c_str(), res.status, res.body.c_str());
    Fail("5xx answer: an unexpected exception reached the dispatcher");
  }
  if (res.content_provider_) {
    if (!res.body.empty()) Fail("a body and a content provider");
    res.body = DrainProvider(res);
    if (res.status == 200 && res.body.size() != res.content_length_)
      Fail("a 200 answer streamed short of its Content-Length");
  }
  if (res.status != 204 && res.body.empty()) {
    std::fprintf(stderr, "%s %s -> %d, Content-Length %zu, Content-Type %s\n", req.method.c_str(), req.path.c_str(),
                 res.status, res.content_length_, res.get_header_value("Content-Type").c_str());
    Fail("empty body");
  }
  if (res.status >= 400 && res.get_header_value("Content-Type") != "application/problem+json" &&
      std::string_view(route.method) != "HEAD")
    Fail("an error answer that is not a problem document");
  if (res.status == 201 && std::string_view(route.method) == "POST") {
    setup.CheckNoEscape();
    // Keep the registry small: delete what was uploaded.
    httplib::Request del;
    httplib::Response dres;
    del.method = "DELETE";
    del.path = res.get_header_value("Location");
    setup.service->Dispatch(del, dres);
  }
  // Frames drawn ahead in the background finish within the input that asked for them: the
  // input's effects stay its own, and no draw is left running when libFuzzer exits (the OSMesa
  // library's exit handlers would run beside it).
  setup.service->background().WaitIdle();
  return 0;
}
