// chaindyn/api/endpoints/plot_svg.hpp — a self-drawn SVG of a simulation: panels sharing the time axis
// (joint angles in rad and joint positions in m on separate panels, likewise torques in N m and
// forces in N; the tracking error of controller runs; the energy). No library: lines are
// polylines, decimated per horizontal pixel (min and max of each pixel column kept, so spikes
// survive decimation). The legend column is as wide as the longest label and every panel as
// tall as its legend, so no label is clipped; dashed series (a controller's reference) share
// their joint's colour and one legend entry; markers are vertical lines at event times.
#pragma once

#include <string>
#include <vector>

#include "core/types.hpp"

namespace chaindyn::api {

struct PlotSeries {
  std::string label;
  std::vector<double> y;  // one per time sample
  int color = -1;         // index into the palette; -1: the series' position in the panel
  bool dashed = false;    // drawn dashed, listed once in the legend as "dashed: <label>"
};

// A vertical line at time t, labelled (e.g. "limit: elbow").
struct PlotMarker {
  double t = 0;
  std::string label;
};

struct PlotPanel {
  std::string title;      // e.g. "joint angles q (rad)"
  std::vector<PlotSeries> series;
  std::vector<PlotMarker> markers;
};

// t: the shared time samples (s). Non-finite samples are skipped. width/height in px.
// notes: lines drawn in red under the title (how a run failed, its warnings), each cut to the
// plot's width.
std::string PlotSvg(const std::string& title, const std::vector<double>& t, const std::vector<PlotPanel>& panels,
                    int width = 900, int panel_height = 220, const std::vector<std::string>& notes = {});

}  // namespace chaindyn::api
