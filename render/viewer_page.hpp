// chaindyn/render/viewer_page.hpp — the self-contained HTML page that plays a simulation's
// frames (served by the API as GET /simulations/{id}/view).
//
// Inline CSS and JavaScript only: nothing is fetched except the URLs given here (the frames and
// the plot, normally relative URLs on the same server), no CDN, no fonts. Controls: play/pause
// (also the space bar), a time slider, step buttons, the time of the frame shown; the plot image
// sits beside the animation. Frames are preloaded and shown at `fps`, looping.
#pragma once

#include <string>
#include <vector>

namespace chaindyn::render {

struct ViewerPageOptions {
  std::string title = "chaindyn simulation";
  std::vector<std::string> frame_urls;  // frame k's URL, e.g. SimulationFrameUrls(K)[k]
  double fps = 30;                      // playback rate; frame k is at t0 + k / fps
  double t0 = 0;                        // time of frame 0 (s)
  std::string plot_url;                 // image beside the animation (empty: none)
  int width = 640, height = 480;        // the frames' size in pixels (layout before they load)
  bool autoplay = true;
  // Lines shown in red under the heading (how the run failed, its warnings); none: no list.
  std::vector<std::string> notes;
};

// The URLs of a simulation's frames and plot as the page served at /simulations/{id}/view
// writes them: relative to that route, so "frames/k.png" resolves to
// /simulations/{id}/frames/k.png and "plot.svg" to /simulations/{id}/plot.svg, under any path
// prefix a reverse proxy adds. (A URL starting with the id would resolve to
// /simulations/{id}/{id}/...: the view's last path segment "view" is what gets replaced.)
std::vector<std::string> SimulationFrameUrls(int frame_count);
inline constexpr const char* kSimulationPlotUrl = "plot.svg";

// Throws InvalidArgument("frame_urls" / "fps") for no frames or a non-positive fps.
std::string ViewerPage(const ViewerPageOptions& options);

// Text made safe inside HTML element content and attribute values.
std::string HtmlEscape(const std::string& text);
// A JavaScript string literal (double-quoted) that is also safe inside a <script> element.
std::string JsString(const std::string& text);

}  // namespace chaindyn::render
