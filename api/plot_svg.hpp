// chaindyn/api/plot_svg.hpp — a self-drawn SVG of a simulation: joint positions, joint torques
// and total energy against time, three panels sharing the time axis. No library: lines are
// polylines, decimated per horizontal pixel (min and max of each pixel column kept, so spikes
// survive decimation).
#pragma once

#include <string>
#include <vector>

#include "core/types.hpp"

namespace chaindyn::api {

struct PlotSeries {
  std::string label;
  std::vector<double> y;  // one per time sample
};

struct PlotPanel {
  std::string title;      // e.g. "joint positions q (rad | m)"
  std::vector<PlotSeries> series;
};

// t: the shared time samples (s). Non-finite samples are skipped. width/height in px.
std::string PlotSvg(const std::string& title, const std::vector<double>& t, const std::vector<PlotPanel>& panels,
                    int width = 900, int panel_height = 220);

}  // namespace chaindyn::api
