// chaindyn/api/endpoints/plot_svg.cpp
#include "api/endpoints/plot_svg.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>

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

// The length of the well-formed UTF-8 sequence at s[i] whose code point XML 1.0 allows
// (Char ::= #x9 | #xA | #xD | [#x20-#xD7FF] | [#xE000-#xFFFD] | [#x10000-#x10FFFF]), or 0.
std::size_t XmlCharLength(const std::string& s, std::size_t i) {
  const auto b = [&](std::size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char c = b(i);
  if (c < 0x80) return (c >= 0x20 || c == 0x09 || c == 0x0a || c == 0x0d) ? 1 : 0;
  const std::size_t n = c >= 0xf0 ? 4 : c >= 0xe0 ? 3 : c >= 0xc2 ? 2 : 0;
  if (n == 0 || c > 0xf4 || i + n > s.size()) return 0;
  std::uint32_t cp = c & (0x7f >> n);
  for (std::size_t k = 1; k < n; ++k) {
    if ((b(i + k) & 0xc0) != 0x80) return 0;
    cp = (cp << 6) | (b(i + k) & 0x3f);
  }
  const std::uint32_t least[] = {0, 0, 0x80, 0x800, 0x10000};
  if (cp < least[n] || cp > 0x10ffff || (cp >= 0xd800 && cp < 0xe000) || cp == 0xfffe || cp == 0xffff) return 0;
  return n;
}

// Text for an SVG element or attribute: markup characters escaped, and every byte XML 1.0
// cannot hold (control characters such as a joint name's "&#1;", bytes that are not UTF-8)
// replaced by U+FFFD, so the document stays well-formed XML.
std::string Escape(const std::string& s) {
  std::string o;
  o.reserve(s.size());
  for (std::size_t i = 0; i < s.size();) {
    const char c = s[i];
    if (c == '<') o += "&lt;";
    else if (c == '>') o += "&gt;";
    else if (c == '&') o += "&amp;";
    else if (c == '"') o += "&quot;";
    else if (const std::size_t n = XmlCharLength(s, i); n > 0) {
      o.append(s, i, n);
      i += n;
      continue;
    } else o += "\xEF\xBF\xBD";  // U+FFFD
    ++i;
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

// Where things go: margins, the plot width, the time range.
struct Frame {
  int left = 70, right = 150, plot_w = 0;
  double t0 = 0, t1 = 1;
  double X(double tt) const { return left + (tt - t0) / (t1 - t0) * plot_w; }
};

// Legend rows of a panel: one per solid series, one for all dashed ones.
int LegendRows(const PlotPanel& panel) {
  int rows = 0;
  bool dashed = false;
  for (const auto& ser : panel.series) {
    if (ser.dashed) dashed = true;
    else ++rows;
  }
  return rows + (dashed ? 1 : 0) + (panel.markers.empty() ? 0 : 1);
}

void DrawSeries(std::string& s, const Frame& f, const std::vector<double>& t, const PlotSeries& ser,
                const std::function<double(double)>& Y, const char* color) {
  std::string pts;
  int col = -1;
  double cmin = 0, cmax = 0, cfirst = 0, clast = 0;
  auto flush = [&]() {
    if (col < 0) return;
    const std::string xx = Fmt(f.left + col + 0.5);
    pts += xx + "," + Fmt(Y(cfirst)) + " ";
    if (cmin != cfirst && cmin != clast) pts += xx + "," + Fmt(Y(cmin)) + " ";
    if (cmax != cfirst && cmax != clast) pts += xx + "," + Fmt(Y(cmax)) + " ";
    if (clast != cfirst) pts += xx + "," + Fmt(Y(clast)) + " ";
  };
  for (std::size_t i = 0; i < ser.y.size() && i < t.size(); ++i) {
    if (!std::isfinite(ser.y[i])) continue;
    const int c = std::clamp(static_cast<int>(f.X(t[i])) - f.left, 0, f.plot_w - 1);
    if (c != col) {
      flush();
      col = c;
      cmin = cmax = cfirst = clast = ser.y[i];
    } else {
      cmin = std::min(cmin, ser.y[i]);
      cmax = std::max(cmax, ser.y[i]);
      clast = ser.y[i];
    }
  }
  flush();
  s += "<polyline fill=\"none\" stroke=\"" + std::string(color) + "\" stroke-width=\"1.5\"" +
       (ser.dashed ? " stroke-dasharray=\"6 4\"" : "") + " points=\"" + pts + "\"/>\n";
}

void LegendEntry(std::string& s, const Frame& f, int ly, const char* color, bool dashed, const std::string& label) {
  s += "<line x1=\"" + std::to_string(f.left + f.plot_w + 12) + "\" x2=\"" + std::to_string(f.left + f.plot_w + 32) +
       "\" y1=\"" + std::to_string(ly - 4) + "\" y2=\"" + std::to_string(ly - 4) + "\" stroke=\"" + color +
       "\" stroke-width=\"2\"" + (dashed ? " stroke-dasharray=\"4 3\"" : "") + "/><text x=\"" +
       std::to_string(f.left + f.plot_w + 36) + "\" y=\"" + std::to_string(ly) + "\">" + Escape(label) + "</text>\n";
}

void DrawAxes(std::string& s, const Frame& f, int y_top, int y_bot, double lo, double hi,
              const std::function<double(double)>& Y) {
  s += "<rect x=\"" + std::to_string(f.left) + "\" y=\"" + std::to_string(y_top) + "\" width=\"" +
       std::to_string(f.plot_w) + "\" height=\"" + std::to_string(y_bot - y_top) + "\" fill=\"none\" stroke=\"#888\"/>\n";
  const double ys = NiceStep(hi - lo, 5);
  for (double v = std::ceil(lo / ys) * ys; v <= hi; v += ys) {
    const std::string yy = Fmt(Y(v));
    s += "<line x1=\"" + std::to_string(f.left) + "\" x2=\"" + std::to_string(f.left + f.plot_w) + "\" y1=\"" + yy +
         "\" y2=\"" + yy + "\" stroke=\"#eee\"/>";
    s += "<text x=\"" + std::to_string(f.left - 6) + "\" y=\"" + yy + "\" text-anchor=\"end\" dy=\"4\">" +
         Tick(std::abs(v) < ys * 1e-9 ? 0 : v) + "</text>\n";
  }
  const double xs = NiceStep(f.t1 - f.t0, 8);
  for (double v = std::ceil(f.t0 / xs) * xs; v <= f.t1 + 1e-12; v += xs) {
    const std::string xx = Fmt(f.X(v));
    s += "<line x1=\"" + xx + "\" x2=\"" + xx + "\" y1=\"" + std::to_string(y_top) + "\" y2=\"" +
         std::to_string(y_bot) + "\" stroke=\"#eee\"/>";
    s += "<text x=\"" + xx + "\" y=\"" + std::to_string(y_bot + 14) + "\" text-anchor=\"middle\">" + Tick(v) +
         "</text>\n";
  }
}

// One panel: frame, ticks, markers, series and legend, from y_top; returns its height.
int DrawPanel(std::string& s, const Frame& f, const std::vector<double>& t, const PlotPanel& panel, int y_top,
              int min_height) {
  const int height = std::max(min_height, 28 + 16 * LegendRows(panel));
  const int y_bot = y_top + height - 14;
  double lo = INFINITY, hi = -INFINITY;
  for (const auto& ser : panel.series)
    for (double v : ser.y)
      if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  if (!std::isfinite(lo)) lo = -1, hi = 1;
  if (hi - lo < 1e-12 * std::max(1.0, std::abs(hi))) lo -= 0.5, hi += 0.5;
  const double pad = 0.05 * (hi - lo);
  lo -= pad;
  hi += pad;
  const std::function<double(double)> Y = [&](double v) { return y_bot - (v - lo) / (hi - lo) * (y_bot - y_top); };
  s += "<text x=\"" + std::to_string(f.left) + "\" y=\"" + std::to_string(y_top - 4) + "\" font-weight=\"bold\">" +
       Escape(panel.title) + "</text>\n";
  DrawAxes(s, f, y_top, y_bot, lo, hi, Y);
  for (const auto& m : panel.markers) {
    const std::string xx = Fmt(f.X(m.t));
    s += "<line class=\"event\" x1=\"" + xx + "\" x2=\"" + xx + "\" y1=\"" + std::to_string(y_top) + "\" y2=\"" +
         std::to_string(y_bot) + "\" stroke=\"#d00\" stroke-width=\"1\" stroke-dasharray=\"2 2\"><title>" +
         Escape(m.label) + "</title></line>\n";
  }
  int row = 0;
  std::string dashed_label;
  for (std::size_t k = 0; k < panel.series.size(); ++k) {
    const PlotSeries& ser = panel.series[k];
    const char* color = kColors[(ser.color >= 0 ? static_cast<std::size_t>(ser.color) : k) % 10];
    DrawSeries(s, f, t, ser, Y, color);
    if (ser.dashed) dashed_label = ser.label;
    else LegendEntry(s, f, y_top + 14 + 16 * row++, color, false, ser.label);
  }
  if (!dashed_label.empty()) LegendEntry(s, f, y_top + 14 + 16 * row++, "#444", true, dashed_label);
  if (!panel.markers.empty()) LegendEntry(s, f, y_top + 14 + 16 * row++, "#d00", true, "limit events");
  return height;
}

}  // namespace

std::string PlotSvg(const std::string& title, const std::vector<double>& t, const std::vector<PlotPanel>& panels,
                    int width, int panel_height, const std::vector<std::string>& notes) {
  Frame f;
  std::size_t longest = 0;  // legend column: ~7 px per character at font-size 12
  for (const auto& p : panels)
    for (const auto& ser : p.series) longest = std::max(longest, ser.label.size());
  f.right = std::max(150, 48 + 7 * static_cast<int>(longest));
  f.plot_w = std::max(200, width - f.left - f.right);
  width = f.left + f.plot_w + f.right;
  f.t0 = t.empty() ? 0 : t.front();
  f.t1 = t.empty() ? 1 : (t.back() > f.t0 ? t.back() : f.t0 + 1);
  const int top = 40 + 16 * static_cast<int>(notes.size()), gap = 40;
  int height = top + 10;
  for (const auto& p : panels) height += std::max(panel_height, 28 + 16 * LegendRows(p)) + gap;

  std::string s;
  s.reserve(64 * 1024);
  s += "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + std::to_string(width) + "\" height=\"" +
       std::to_string(height) + "\" viewBox=\"0 0 " + std::to_string(width) + " " + std::to_string(height) +
       "\" font-family=\"sans-serif\" font-size=\"12\">\n";
  s += "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  s += "<text x=\"" + std::to_string(f.left) + "\" y=\"22\" font-size=\"15\">" + Escape(title) + "</text>\n";
  for (std::size_t i = 0; i < notes.size(); ++i) {
    // ~7 px a character; cut before a UTF-8 continuation byte so no character is split
    std::size_t cut = std::min(notes[i].size(), static_cast<std::size_t>(std::max(20, width / 7)));
    while (cut > 0 && cut < notes[i].size() && (static_cast<unsigned char>(notes[i][cut]) & 0xC0) == 0x80) --cut;
    const std::string line = notes[i].substr(0, cut) + (cut < notes[i].size() ? "..." : "");
    s += "<text class=\"note\" x=\"" + std::to_string(f.left) + "\" y=\"" + std::to_string(40 + 16 * static_cast<int>(i)) +
         "\" fill=\"#b00\"><title>" + Escape(notes[i]) + "</title>" + Escape(line) + "</text>\n";
  }
  int y = top + 14;
  for (const auto& panel : panels) y += DrawPanel(s, f, t, panel, y, panel_height) + gap;
  s += "<text x=\"" + std::to_string(f.left + f.plot_w / 2) + "\" y=\"" + std::to_string(height - 2) +
       "\" text-anchor=\"middle\">t (s)</text>\n";
  s += "</svg>\n";
  return s;
}

}  // namespace chaindyn::api
