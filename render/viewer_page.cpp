#include "render/viewer_page.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>

#include "core/types.hpp"

namespace chaindyn::render {

std::string HtmlEscape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string JsString(const std::string& text) {
  std::string out(1, '"');
  for (unsigned char c : text) {
    // escape quotes, backslash, controls and <, >, & (no "</script>" or "<!--" can form)
    if (c == '"' || c == '\\' || c < 0x20 || c == '<' || c == '>' || c == '&' || c == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else {
      out += static_cast<char>(c);
    }
  }
  out += '"';
  return out;
}

namespace {
std::string Num(double x) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}
}  // namespace

std::vector<std::string> SimulationFrameUrls(int frame_count) {
  std::vector<std::string> urls;
  for (int k = 0; k < frame_count; ++k) urls.push_back("frames/" + std::to_string(k) + ".png");
  return urls;
}

namespace {

// <head>: the title, a Content-Security-Policy that allows only same-origin images and the
// inline style and script, and the style (the frame box sized w x h before a frame loads).
std::string PageHead(const std::string& title, int w, int h) {
  return R"(<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<meta http-equiv="Content-Security-Policy" content="default-src 'none'; img-src 'self' data:; style-src 'unsafe-inline'; script-src 'unsafe-inline'">
<title>)" + HtmlEscape(title) + R"(</title>
<style>
body { font: 14px/1.4 system-ui, sans-serif; margin: 16px; background: #fafafa; color: #222; }
h1 { font-size: 18px; margin: 0 0 12px; }
.row { display: flex; flex-wrap: wrap; gap: 16px; align-items: flex-start; }
.panel { background: #fff; border: 1px solid #ddd; border-radius: 6px; padding: 8px; }
#frame { display: block; width: )" + std::to_string(w) + "px; height: " + std::to_string(h) + R"(px; max-width: 100%; object-fit: contain; background: #eef; }
#plot { display: block; max-width: 100%; }
.controls { display: flex; gap: 8px; align-items: center; margin-top: 8px; }
#slider { flex: 1; }
button { min-width: 36px; }
#time { font-variant-numeric: tabular-nums; min-width: 11ch; text-align: right; }
</style>
</head>
)";
}

// The visible page: the heading, the frame with its controls (play/pause, step, slider, time),
// and the plot beside it when there is one.
std::string PageBody(const std::string& title, int w, int h, const std::string& plot_url,
                     const std::vector<std::string>& notes) {
  std::string body = R"(<body>
<h1>)" + HtmlEscape(title) + R"(</h1>
)";
  if (!notes.empty()) {
    body += "<ul class=\"notes\" style=\"color:#b00\">\n";
    for (const auto& n : notes) body += "<li>" + HtmlEscape(n) + "</li>\n";
    body += "</ul>\n";
  }
  body += R"(<div class="row">
<div class="panel">
<img id="frame" alt="simulation frame" width=")" + std::to_string(w) + "\" height=\"" + std::to_string(h) + R"(">
<div class="controls">
<button id="play" type="button" title="play or pause: space bar">&#9654;</button>
<button id="prev" type="button" title="previous frame">&#8249;</button>
<button id="next" type="button" title="next frame">&#8250;</button>
<input id="slider" type="range" min="0" max="0" value="0" step="1" aria-label="time">
<span id="time"></span>
</div>
</div>
)";
  if (!plot_url.empty())
    body += "<div class=\"panel\"><img id=\"plot\" alt=\"plot\" src=\"" + HtmlEscape(plot_url) + "\"></div>\n";
  body += "</div>\n";
  return body;
}

// The player: preloads every frame, shows frame k with its time t0 + k / fps, and plays at fps
// (looping) from requestAnimationFrame; the slider, the buttons and the space bar drive it.
std::string PlayerScript(const std::vector<std::string>& frame_urls, double fps, double t0, bool autoplay) {
  std::string urls = "[";
  for (size_t k = 0; k < frame_urls.size(); ++k) {
    if (k) urls += ',';
    urls += JsString(frame_urls[k]);
  }
  urls += "]";
  return R"(<script>
"use strict";
(function () {
  var urls = )" + urls + R"(;
  var fps = )" + Num(fps) + R"(, t0 = )" + Num(t0) + R"(;
  var frame = document.getElementById("frame"), slider = document.getElementById("slider");
  var play = document.getElementById("play"), label = document.getElementById("time");
  var cache = urls.map(function (u) { var im = new Image(); im.src = u; return im; });
  var k = 0, playing = false, start = 0, startK = 0;
  slider.max = String(urls.length - 1);
  function show(i) {
    k = ((i % urls.length) + urls.length) % urls.length;
    frame.src = cache[k].src;
    slider.value = String(k);
    label.textContent = "t = " + (t0 + k / fps).toFixed(3) + " s";
  }
  function setPlaying(p) {
    playing = p && urls.length > 1;
    play.innerHTML = playing ? "&#10074;&#10074;" : "&#9654;";
    if (playing) { start = performance.now(); startK = k; requestAnimationFrame(tick); }
  }
  function tick(now) {
    if (!playing) return;
    var i = startK + Math.floor((now - start) * fps / 1000);
    if (i !== k) show(i);
    requestAnimationFrame(tick);
  }
  play.addEventListener("click", function () { setPlaying(!playing); });
  document.getElementById("prev").addEventListener("click", function () { setPlaying(false); show(k - 1); });
  document.getElementById("next").addEventListener("click", function () { setPlaying(false); show(k + 1); });
  slider.addEventListener("input", function () { setPlaying(false); show(parseInt(slider.value, 10)); });
  document.addEventListener("keydown", function (e) {
    if (e.key === " ") { e.preventDefault(); setPlaying(!playing); }
  });
  show(0);
  setPlaying()" + std::string(autoplay ? "true" : "false") + R"();
})();
</script>
)";
}

}  // namespace

std::string ViewerPage(const ViewerPageOptions& o) {
  if (o.frame_urls.empty()) throw InvalidArgument("frame_urls", "the page needs at least one frame");
  if (!std::isfinite(o.fps) || o.fps <= 0) throw InvalidArgument("fps", "fps must be positive");
  if (!std::isfinite(o.t0)) throw InvalidArgument("t0", "t0 is not finite");
  const int w = o.width > 0 ? o.width : 640, h = o.height > 0 ? o.height : 480;
  return PageHead(o.title, w, h) + PageBody(o.title, w, h, o.plot_url, o.notes) +
         PlayerScript(o.frame_urls, o.fps, o.t0, o.autoplay) + "</body>\n</html>\n";
}

}  // namespace chaindyn::render
