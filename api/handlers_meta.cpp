// chaindyn/api/handlers_meta.cpp — GET /, /healthz, /metrics, /openapi.json.
#include "api/service.hpp"

#include <httplib.h>  // after Eigen: <resolv.h> defines a macro _res that breaks Eigen

#include "api/store.hpp"

namespace chaindyn::api {

namespace {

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

// A copy-paste example per route (BASE is replaced by the server's address).
std::string CurlExample(const Route& r) {
  const std::string m = r.method, p = r.path;
  const std::string json = "-H 'Content-Type: application/json' -d ";
  if (m == "GET" && p == "/robots/{name}") return "curl BASE/robots/ur5";
  if (m == "GET" && p == "/robots/{name}/urdf") return "curl BASE/robots/ur5/urdf";
  if (m == "DELETE") return "curl -X DELETE BASE/robots/my_arm";
  if (p == "/robots" && m == "POST")
    return "curl -X POST 'BASE/robots?name=my_arm' -H 'Content-Type: application/xml' --data-binary @my_arm.urdf";
  if (p == "/inverse-dynamics")
    return "curl BASE/inverse-dynamics " + json +
           "'{\"robot\":\"ur5\",\"q\":[0,0,0,0,0,0],\"qd\":[0,0,0,0,0,0],\"qdd\":[0,0,0,0,0,0]}'";
  if (p == "/mass-matrix") return "curl BASE/mass-matrix " + json + "'{\"robot\":\"ur5\",\"q\":[0,0.5,0,0,0,0]}'";
  if (p == "/forward-dynamics")
    return "curl BASE/forward-dynamics " + json +
           "'{\"robot\":\"ur5\",\"q\":[0,0,0,0,0,0],\"qd\":[0,0,0,0,0,0],\"tau\":[0,0,0,0,0,0]}'";
  if (p == "/bias-forces")
    return "curl BASE/bias-forces " + json + "'{\"robot\":\"ur5\",\"q\":[0,0.5,0,0,0,0],\"qd\":[1,0,0,0,0,0]}'";
  if (p == "/forward-kinematics")
    return "curl BASE/forward-kinematics " + json + "'{\"robot\":\"ur5\",\"q\":[0,0,0,0,0,0]}'";
  if (p == "/jacobian")
    return "curl BASE/jacobian " + json + "'{\"robot\":\"ur5\",\"q\":[0,0,0,0,0,0],\"kind\":\"space\"}'";
  if (p == "/inverse-kinematics")
    return "curl BASE/inverse-kinematics " + json +
           "'{\"robot\":\"ur5\",\"target\":[[1,0,0,0.4],[0,1,0,0.1],[0,0,1,0.4],[0,0,0,1]],\"q0\":[0,-1,1,0,1,0]}'";
  if (p == "/simulate")
    return "curl BASE/simulate " + json +
           "'{\"robot\":\"ur5\",\"q0\":[0,0,0,0,0,0],\"qd0\":[0,0,0,0,0,0],\"dt\":0.001,\"duration\":1,"
           "\"integrator\":\"rk4\",\"render\":{\"fps\":30}}'";
  if (p == "/render")
    return "curl BASE/render " + json + "'{\"robot\":\"ur5\",\"q\":[0,-1,1,0,1,0]}' -o robot.png";
  if (p == "/simulations/{id}") return "curl BASE/simulations/ID";
  if (p == "/simulations/{id}/frames/{k}.png") return "curl BASE/simulations/ID/frames/0.png -o frame0.png";
  if (p == "/simulations/{id}/plot.svg") return "curl BASE/simulations/ID/plot.svg -o plot.svg";
  if (p == "/simulations/{id}/view") return "open BASE/simulations/ID/view in a browser";
  return "curl BASE" + p;
}

}  // namespace

namespace handlers {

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
    std::string ex = CurlExample(r);
    for (std::size_t at; (at = ex.find("BASE")) != std::string::npos;) ex.replace(at, 4, base);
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

void Metrics(Call& call) {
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

void OpenApi(Call& call) {
  call.ReplyText(OpenApiJson(call.service.options()), "application/json");
}

}  // namespace handlers
}  // namespace chaindyn::api
