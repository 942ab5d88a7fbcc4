// chaindyn/api/endpoints/meta.cpp — GET /, /healthz, /metrics, /openapi.json: the service
// describing itself.
#include "api/endpoints/families.hpp"
#include "api/http/http.hpp"
#include "api/endpoints/openapi.hpp"
#include "api/http/service.hpp"
#include "api/storage/store.hpp"

namespace chaindyn::api::endpoints {

namespace {

using namespace openapi;

std::string Escape(std::string_view s) {
  std::string o;
  for (char c : s) {
    if (c == '<') o += "&lt;";
    else if (c == '>') o += "&gt;";
    else if (c == '&') o += "&amp;";
    else if (c == '"') o += "&quot;";
    else o += c;
  }
  return o;
}

// GET /: every route of the table with its summary and example, BASE replaced by this
// server's address (from the Host header).
void Index(Call& call) {
  std::string host = call.req.get_header_value("Host");
  const std::string base = "http://" + (host.empty() ? std::string("localhost:8080") : host);
  std::string html =
      "<!doctype html><html><head><meta charset=\"utf-8\"><title>chaindyn</title>"
      "<style>body{font-family:sans-serif;max-width:70em;margin:2em auto;padding:0 1em}"
      "code,pre{background:#f4f4f4}pre{padding:.4em;overflow-x:auto}td{vertical-align:top;padding:.3em}"
      "</style></head><body><h1>chaindyn: robot dynamics as a service</h1>"
      "<p>Modern Robotics (Lynch &amp; Park) screw-theory dynamics over HTTP. SI units, radians; twists "
      "<code>V = (omega, v)</code> and wrenches <code>F = (m, f)</code> <b>angular part first</b>; "
      "<code>gravity</code> in the base frame (default [0, 0, -9.81]); <code>f_tip</code> is the wrench the "
      "end-effector applies to the environment, in the tip frame. JSON by default; send/accept "
      "<code>application/cbor</code> or <code>application/msgpack</code> for big batches. "
      "Machine-readable: <a href=\"/openapi.json\">/openapi.json</a>.</p><table>";
  for (const Route& r : Routes()) {
    std::string ex = r.example;
    for (std::size_t at = 0; (at = ex.find("BASE", at)) != std::string::npos; at += base.size()) ex.replace(at, 4, base);
    html += "<tr><td><code>" + std::string(r.method) + " " + Escape(r.path) + "</code></td><td>" +
            Escape(r.summary) + "<pre>" + Escape(ex) + "</pre></td></tr>";
  }
  html += "</table></body></html>\n";
  call.ReplyText(std::move(html), "text/html; charset=utf-8");
}

void Healthz(Call& call) {
  Writer w = call.MakeWriter();
  w.BeginObject();
  w.Member("status", "ok");
  w.MemberInt("robots", static_cast<std::int64_t>(call.service.robots().List().size()));
  w.End();
  call.Reply(w);
}

// The route counters of Metrics, then the result store's gauges.
void MetricsText(Call& call) {
  std::string text = call.service.metrics().Text();
  const ResultStore::Usage u = call.service.store().usage();
  auto gauge = [&](const char* name, const char* help, const char* type, std::uint64_t v) {
    text += std::string("# HELP ") + name + " " + help + "\n# TYPE " + name + " " + type + "\n" + name + " " +
            std::to_string(v) + "\n";
  };
  gauge("chaindyn_results_stored", "Simulation results that have not expired.", "gauge", u.results);
  gauge("chaindyn_results_bytes", "Bytes of the result store (trajectories, metadata, cached frames).", "gauge",
        u.bytes);
  gauge("chaindyn_results_expired_total", "Results deleted after their expiry by this process.", "counter",
        u.expired_total);
  call.ReplyText(std::move(text), "text/plain; version=0.0.4; charset=utf-8");
}

void OpenApi(Call& call) { call.ReplyText(OpenApiJson(call.service.options()), "application/json"); }

const std::vector<Route>& MetaRoutes() {
  static const std::vector<Route> routes = {
      {"GET", "/", Index, "this page: the endpoints with a curl example each", "curl BASE/",
       [](const Limits&) -> json { return {{"responses", {{"200", MediaOk("HTML", "text/html")}}}}; }},
      {"GET", "/healthz", Healthz, "liveness and readiness", "curl BASE/healthz",
       [](const Limits&) -> json {
         return {{"responses",
                  {{"200", JsonOk(Obj({{"status", {{"type", "string"}}}, {"robots", {{"type", "integer"}}}}))}}}};
       },
       kFrontMayAnswer},
      {"GET", "/metrics", MetricsText, "Prometheus metrics", "curl BASE/metrics",
       [](const Limits&) -> json {
         return {{"responses", {{"200", MediaOk("Prometheus text format 0.0.4", "text/plain")}}}};
       }},
      {"GET", "/openapi.json", OpenApi, "the OpenAPI 3.1 document of this API", "curl BASE/openapi.json",
       [](const Limits&) -> json { return {{"responses", {{"200", MediaOk("this document", "application/json")}}}}; }},
  };
  return routes;
}

}  // namespace

const EndpointFamily kMeta = {"meta", MetaRoutes, nullptr};

}  // namespace chaindyn::api::endpoints
