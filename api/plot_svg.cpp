// chaindyn/api/plot_svg.cpp
#include "api/plot_svg.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace chaindyn::api {

namespace {

const char* kColors[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
                         "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};

std::string Fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f", v);
  return b;
}

std::string Tick(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3g", v);
  return b;
}

std::string Escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<') o += "&lt;";
    else if (c == '>') o += "&gt;";
    else if (c == '&') o += "&amp;";
    else o += c;
  }
  return o;
}

// "Nice" tick step for a range (1, 2, 5 x 10^k) giving about `count` ticks.
double NiceStep(double range, int count) {
  if (!(range > 0)) return 1;
  const double raw = range / count;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;
  return (f < 1.5 ? 1 : f < 3.5 ? 2 : f < 7.5 ? 5 : 10) * mag;
}

}  // namespace

std::string PlotSvg(const std::string& title, const std::vector<double>& t, const std::vector<PlotPanel>& panels,
                    int width, int panel_height) {
  const int left = 70, right = 150, top = 40, gap = 40;
  const int plot_w = width - left - right;
  const int height = top + static_cast<int>(panels.size()) * (panel_height + gap) + 10;
  const double t0 = t.empty() ? 0 : t.front();
  const double t1 = t.empty() ? 1 : (t.back() > t0 ? t.back() : t0 + 1);
  auto X = [&](double tt) { return left + (tt - t0) / (t1 - t0) * plot_w; };

  std::string s;
  s.reserve(64 * 1024);
  s += "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + std::to_string(width) + "\" height=\"" +
       std::to_string(height) + "\" viewBox=\"0 0 " + std::to_string(width) + " " + std::to_string(height) +
       "\" font-family=\"sans-serif\" font-size=\"12\">\n";
  s += "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  s += "<text x=\"" + std::to_string(left) + "\" y=\"22\" font-size=\"15\">" + Escape(title) + "</text>\n";

  for (std::size_t p = 0; p < panels.size(); ++p) {
    const PlotPanel& panel = panels[p];
    const int y_top = top + static_cast<int>(p) * (panel_height + gap) + 14;
    const int y_bot = y_top + panel_height - 14;
    double lo = INFINITY, hi = -INFINITY;
    for (const auto& ser : panel.series)
      for (double v : ser.y)
        if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
    if (!std::isfinite(lo)) lo = -1, hi = 1;
    if (hi - lo < 1e-12 * std::max(1.0, std::abs(hi))) lo -= 0.5, hi += 0.5;
    const double pad = 0.05 * (hi - lo);
    lo -= pad;
    hi += pad;
    auto Y = [&](double v) { return y_bot - (v - lo) / (hi - lo) * (y_bot - y_top); };

    s += "<text x=\"" + std::to_string(left) + "\" y=\"" + std::to_string(y_top - 4) + "\" font-weight=\"bold\">" +
         Escape(panel.title) + "</text>\n";
    s += "<rect x=\"" + std::to_string(left) + "\" y=\"" + std::to_string(y_top) + "\" width=\"" +
         std::to_string(plot_w) + "\" height=\"" + std::to_string(y_bot - y_top) +
         "\" fill=\"none\" stroke=\"#888\"/>\n";
    // y ticks and grid
    const double ys = NiceStep(hi - lo, 5);
    for (double v = std::ceil(lo / ys) * ys; v <= hi; v += ys) {
      const std::string yy = Fmt(Y(v));
      s += "<line x1=\"" + std::to_string(left) + "\" x2=\"" + std::to_string(left + plot_w) + "\" y1=\"" + yy +
           "\" y2=\"" + yy + "\" stroke=\"#eee\"/>";
      s += "<text x=\"" + std::to_string(left - 6) + "\" y=\"" + yy + "\" text-anchor=\"end\" dy=\"4\">" +
           Tick(std::abs(v) < ys * 1e-9 ? 0 : v) + "</text>\n";
    }
    // x ticks
    const double xs = NiceStep(t1 - t0, 8);
    for (double v = std::ceil(t0 / xs) * xs; v <= t1 + 1e-12; v += xs) {
      const std::string xx = Fmt(X(v));
      s += "<line x1=\"" + xx + "\" x2=\"" + xx + "\" y1=\"" + std::to_string(y_top) + "\" y2=\"" +
           std::to_string(y_bot) + "\" stroke=\"#eee\"/>";
      if (p + 1 == panels.size() || true)
        s += "<text x=\"" + xx + "\" y=\"" + std::to_string(y_bot + 14) + "\" text-anchor=\"middle\">" + Tick(v) +
             "</text>\n";
    }
    // series, decimated per pixel column (min and max kept)
    for (std::size_t k = 0; k < panel.series.size(); ++k) {
      const auto& y = panel.series[k].y;
      const char* color = kColors[k % 10];
      std::string pts;
      int col = -1;
      double cmin = 0, cmax = 0, cfirst = 0, clast = 0;
      auto flush = [&]() {
        if (col < 0) return;
        const std::string xx = Fmt(left + col + 0.5);
        pts += xx + "," + Fmt(Y(cfirst)) + " ";
        if (cmin != cfirst && cmin != clast) pts += xx + "," + Fmt(Y(cmin)) + " ";
        if (cmax != cfirst && cmax != clast) pts += xx + "," + Fmt(Y(cmax)) + " ";
        if (clast != cfirst) pts += xx + "," + Fmt(Y(clast)) + " ";
      };
      for (std::size_t i = 0; i < y.size() && i < t.size(); ++i) {
        if (!std::isfinite(y[i])) continue;
        const int c = std::clamp(static_cast<int>(X(t[i])) - left, 0, plot_w - 1);
        if (c != col) {
          flush();
          col = c;
          cmin = cmax = cfirst = clast = y[i];
        } else {
          cmin = std::min(cmin, y[i]);
          cmax = std::max(cmax, y[i]);
          clast = y[i];
        }
      }
      flush();
      s += "<polyline fill=\"none\" stroke=\"" + std::string(color) + "\" stroke-width=\"1.5\" points=\"" + pts +
           "\"/>\n";
      const int ly = y_top + 14 + static_cast<int>(k) * 16;
      s += "<line x1=\"" + std::to_string(left + plot_w + 12) + "\" x2=\"" + std::to_string(left + plot_w + 32) +
           "\" y1=\"" + std::to_string(ly - 4) + "\" y2=\"" + std::to_string(ly - 4) + "\" stroke=\"" + color +
           "\" stroke-width=\"2\"/><text x=\"" + std::to_string(left + plot_w + 36) + "\" y=\"" +
           std::to_string(ly) + "\">" + Escape(panel.series[k].label) + "</text>\n";
    }
  }
  s += "<text x=\"" + std::to_string(left + plot_w / 2) + "\" y=\"" + std::to_string(height - 2) +
       "\" text-anchor=\"middle\">t (s)</text>\n";
  s += "</svg>\n";
  return s;
}

}  // namespace chaindyn::api
