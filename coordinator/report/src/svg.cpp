// The SVG picture of a figure, drawn by hand: a plot area with "nice" ticks, per series a shaded quartile band
// and a median line, a dashed vertical line at each mean transfer episode, and a legend with n.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>

#include "sprout/report/figure.hpp"

namespace sprout::report {
namespace {

// The plot area is fixed; the legend goes below the x axis (never over the curves), one row per series.
constexpr double kWidth = 860, kPlotHeight = 520;
constexpr double kLeft = 84, kRight = 24, kTop = 62, kBottom = 58, kLegendRow = 19;
constexpr const char* kPalette[] = {"#2b5c9e", "#c8412f", "#2a9d5c", "#8e5bb5", "#d98b19", "#3aa6b9", "#6b6b6b",
                                    "#b5487f"};

std::string escape(const std::string& s) {
  std::string out;
  for (char ch : s) {
    switch (ch) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += ch;
    }
  }
  return out;
}

std::string fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

// A tick step of 1, 2 or 5 times a power of ten giving about `target` intervals over `span`.
double nice_step(double span, int target) {
  const double raw = span / target;
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (raw <= m * power) return m * power;
  return 10 * power;
}

std::string tick_text(double v, double step) {
  if (std::fabs(v) < step * 1e-9) v = 0;
  return step >= 1 ? fmt("%.0f", v) : fmt(step >= 0.1 ? "%.1f" : "%.2f", v);
}

const char* method_color(const std::string& method) {
  if (method == "none") return kPalette[0];
  if (method == "ewc") return kPalette[1];
  if (method == "initialization") return kPalette[2];
  return kPalette[3];
}

struct Frame {
  double x0 = 0, x1 = 1, y0 = 0, y1 = 1;
  double px(double x) const { return kLeft + (x - x0) / (x1 - x0) * (kWidth - kLeft - kRight); }
  double py(double y) const { return kPlotHeight - kBottom - (y - y0) / (y1 - y0) * (kPlotHeight - kTop - kBottom); }
};

Frame frame_of(const Figure& f) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  std::size_t episodes = 1;
  for (const Series& s : f.series) {
    const Band& b = s.aggregate.band;
    episodes = std::max(episodes, b.size());
    for (std::size_t e = 0; e < b.size(); ++e) {
      if (b.n[e] == 0) continue;
      lo = std::min({lo, b.q1[e], b.median[e]});
      hi = std::max({hi, b.q3[e], b.median[e]});
    }
  }
  if (!std::isfinite(lo)) lo = 0, hi = 1;
  if (hi - lo < 1e-9) lo -= 1, hi += 1;
  const double pad = (hi - lo) * 0.06;
  return {0.0, static_cast<double>(std::max<std::size_t>(episodes - 1, 1)), lo - pad, hi + pad};
}

void axes(std::string& out, const Frame& fr, const Figure& f) {
  const double left = kLeft, right = kWidth - kRight, top = kTop, bottom = kPlotHeight - kBottom;
  out += "<rect x=\"" + fmt("%.1f", left) + "\" y=\"" + fmt("%.1f", top) + "\" width=\"" +
         fmt("%.1f", right - left) + "\" height=\"" + fmt("%.1f", bottom - top) +
         "\" fill=\"#ffffff\" stroke=\"#444444\" stroke-width=\"1\"/>\n";
  const double ys = nice_step(fr.y1 - fr.y0, 6);
  for (double y = std::ceil(fr.y0 / ys) * ys; y <= fr.y1 + 1e-9; y += ys) {
    const std::string py = fmt("%.1f", fr.py(y));
    out += "<line class=\"grid\" x1=\"" + fmt("%.1f", left) + "\" y1=\"" + py + "\" x2=\"" + fmt("%.1f", right) +
           "\" y2=\"" + py + "\" stroke=\"#e4e4e4\" stroke-width=\"1\"/>\n";
    out += "<text x=\"" + fmt("%.1f", left - 8) + "\" y=\"" + py + "\" dy=\"4\" text-anchor=\"end\">" +
           tick_text(y, ys) + "</text>\n";
  }
  const double xs = nice_step(fr.x1 - fr.x0, 8);
  for (double x = 0; x <= fr.x1 + 1e-9; x += std::max(xs, 1.0)) {
    const std::string px = fmt("%.1f", fr.px(x));
    out += "<line x1=\"" + px + "\" y1=\"" + fmt("%.1f", bottom) + "\" x2=\"" + px + "\" y2=\"" +
           fmt("%.1f", bottom + 5) + "\" stroke=\"#444444\"/>\n";
    out += "<text x=\"" + px + "\" y=\"" + fmt("%.1f", bottom + 20) + "\" text-anchor=\"middle\">" +
           tick_text(x, std::max(xs, 1.0)) + "</text>\n";
  }
  out += "<text x=\"" + fmt("%.1f", (left + right) / 2) + "\" y=\"" + fmt("%.1f", kPlotHeight - 16) +
         "\" text-anchor=\"middle\">learning episode</text>\n";
  out += "<text transform=\"translate(18," + fmt("%.1f", (top + bottom) / 2) +
         ") rotate(-90)\" text-anchor=\"middle\">" + escape(metric_label(f.metric, f.returns)) + "</text>\n";
}

// Appends a path command and its point ("L12.3,45.6").
void point(std::string& path, char command, double x, double y) {
  char buf[48];
  const int n = std::snprintf(buf, sizeof buf, "%c%.1f,%.1f", command, x, y);
  path.append(buf, static_cast<std::size_t>(n));
}

// The band between q1 and q3 and the median line over the episodes with runs (a subpath per contiguous span).
void curves(std::string& out, const Frame& fr, const Series& s, const char* color) {
  const Band& b = s.aggregate.band;
  std::string band, median;
  std::size_t e = 0;
  while (e < b.size()) {
    if (b.n[e] == 0) { ++e; continue; }
    std::size_t end = e;
    while (end < b.size() && b.n[end] > 0) ++end;
    for (std::size_t i = e; i < end; ++i) {
      const double x = fr.px(static_cast<double>(i));
      point(band, i == e ? 'M' : 'L', x, fr.py(b.q3[i]));
      point(median, i == e ? 'M' : 'L', x, fr.py(b.median[i]));
    }
    for (std::size_t i = end; i-- > e;) point(band, 'L', fr.px(static_cast<double>(i)), fr.py(b.q1[i]));
    band += "Z";
    e = end;
  }
  const std::string id = "data-configuration=\"" + s.config.id + "\"";
  out += "<path class=\"band\" " + id + " d=\"" + band + "\" fill=\"" + color +
         "\" fill-opacity=\"0.18\" stroke=\"none\"/>\n";
  out += "<path class=\"median\" " + id + " d=\"" + median + "\" fill=\"none\" stroke=\"" + color +
         "\" stroke-width=\"1.8\" stroke-linejoin=\"round\"/>\n";
}

// A dashed vertical line at each mean transfer episode; its label ("T1", "T2", ...) goes to `labels`.
struct TransferLabel {
  double x;
  std::string text;
  const char* color;
};
void transfer_lines(std::string& out, const Frame& fr, const Series& s, const char* color,
                    std::vector<TransferLabel>& labels) {
  for (const TransferMoment& t : s.aggregate.transfers) {
    if (t.mean < fr.x0 || t.mean > fr.x1) continue;
    const std::string x = fmt("%.1f", fr.px(t.mean));
    out += "<line class=\"transfer\" data-configuration=\"" + s.config.id + "\" x1=\"" + x + "\" y1=\"" +
           fmt("%.1f", kTop) + "\" x2=\"" + x + "\" y2=\"" + fmt("%.1f", kPlotHeight - kBottom) + "\" stroke=\"" +
           color + "\" stroke-width=\"1.3\" stroke-dasharray=\"6 4\"/>\n";
    labels.push_back({fr.px(t.mean), "T" + std::to_string(t.transfer), color});
  }
}

// The transfer labels above the plot, left to right; a label closer than its width to the one before it in a row
// goes down a row (into the plot's top margin), so close transfer means stay readable.
void transfer_labels(std::string& out, std::vector<TransferLabel> labels) {
  constexpr double kLabelWidth = 22, kRowHeight = 13;
  std::stable_sort(labels.begin(), labels.end(), [](const auto& a, const auto& b) { return a.x < b.x; });
  std::vector<double> row_end;  // the x where each row's last label ends
  for (const TransferLabel& l : labels) {
    std::size_t row = 0;
    while (row < row_end.size() && l.x - kLabelWidth / 2 < row_end[row]) ++row;
    if (row == row_end.size()) row_end.push_back(0);
    row_end[row] = l.x + kLabelWidth / 2;
    const double y = row == 0 ? kTop - 4 : kTop + kRowHeight * static_cast<double>(row);
    out += "<text x=\"" + fmt("%.1f", l.x) + "\" y=\"" + fmt("%.1f", y) +
           "\" text-anchor=\"middle\" font-size=\"11\" fill=\"" + l.color + "\">" + l.text + "</text>\n";
  }
}

// The legend entry: the series' legend and its mean transfer episodes.
std::string legend_text(const Series& s) {
  std::string text = s.legend;
  const auto& t = s.aggregate.transfers;
  for (std::size_t k = 0; k < t.size(); ++k)
    text += (k ? ", T" : "; T") + std::to_string(t[k].transfer) + " at " + fmt("%.0f", t[k].mean) +
            (t[k].reached < s.aggregate.runs.used ? " (" + std::to_string(t[k].reached) + " runs)" : "");
  return text;
}

void legend(std::string& out, const Figure& f, const std::vector<const char*>& colors) {
  const double x = kLeft, y = kPlotHeight;
  for (std::size_t i = 0; i < f.series.size(); ++i) {
    const double cy = y + kLegendRow * static_cast<double>(i) + 8;
    out += "<rect x=\"" + fmt("%.1f", x) + "\" y=\"" + fmt("%.1f", cy - 6) + "\" width=\"26\" height=\"11\" fill=\"" +
           colors[i] + "\" fill-opacity=\"0.18\"/>\n";
    out += "<line x1=\"" + fmt("%.1f", x) + "\" y1=\"" + fmt("%.1f", cy - 0.5) + "\" x2=\"" + fmt("%.1f", x + 26) +
           "\" y2=\"" + fmt("%.1f", cy - 0.5) + "\" stroke=\"" + colors[i] + "\" stroke-width=\"2\"/>\n";
    out += "<text class=\"legend\" x=\"" + fmt("%.1f", x + 34) + "\" y=\"" + fmt("%.1f", cy + 4) + "\">" +
           escape(legend_text(f.series[i])) + "</text>\n";
  }
}

const char* kSubtitle = "median and quartiles over runs; dashed (T1, T2, ...): mean transfer episodes";

// What the figure leaves out or carries, as a line under the legend ("" when nothing): kept off the subtitle,
// whose width is fixed.
std::string note(const Figure& f) {
  int left_out = 0, diverged = 0;
  for (const Series& s : f.series) {
    left_out += s.aggregate.runs.running + s.aggregate.runs.pending;
    diverged += s.aggregate.runs.diverged;
  }
  std::string text;
  if (diverged) text += std::to_string(diverged) + " diverged run(s) keep their last value";
  if (left_out) text += (text.empty() ? "" : "; ") + std::to_string(left_out) + " unfinished run(s) left out";
  return text;
}

}  // namespace

std::string figure_svg(const Figure& f) {
  const Frame fr = frame_of(f);
  const std::string notes = note(f);
  const double rows = static_cast<double>(f.series.size()) + (notes.empty() ? 0 : 1);
  const double height = kPlotHeight + kLegendRow * rows + 10;
  std::vector<const char*> colors;
  std::map<std::string, int> methods;
  for (const Series& s : f.series) ++methods[s.config.method];
  const bool by_method = std::all_of(methods.begin(), methods.end(), [](const auto& m) { return m.second == 1; });
  for (std::size_t i = 0; i < f.series.size(); ++i)
    colors.push_back(by_method ? method_color(f.series[i].config.method) : kPalette[i % std::size(kPalette)]);

  std::string out = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  out += "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"" + fmt("%.0f", kWidth) +
         "\" height=\"" + fmt("%.0f", height) + "\" viewBox=\"0 0 " + fmt("%.0f", kWidth) + " " +
         fmt("%.0f", height) + "\" font-family=\"DejaVu Sans, Helvetica, Arial, sans-serif\" font-size=\"13\">\n";
  out += "<title>" + escape(f.title) + "</title>\n";
  out += "<rect width=\"100%\" height=\"100%\" fill=\"#ffffff\"/>\n";
  out += "<text x=\"" + fmt("%.1f", kLeft) + "\" y=\"24\" font-size=\"17\" font-weight=\"bold\">" + escape(f.title) +
         "</text>\n";
  out += "<text x=\"" + fmt("%.1f", kLeft) + "\" y=\"44\" font-size=\"12\" fill=\"#555555\">" + kSubtitle +
         "</text>\n";
  axes(out, fr, f);
  for (std::size_t i = 0; i < f.series.size(); ++i) curves(out, fr, f.series[i], colors[i]);
  std::vector<TransferLabel> labels;
  for (std::size_t i = 0; i < f.series.size(); ++i) transfer_lines(out, fr, f.series[i], colors[i], labels);
  transfer_labels(out, std::move(labels));
  legend(out, f, colors);
  if (!notes.empty())
    out += "<text class=\"note\" x=\"" + fmt("%.1f", kLeft) + "\" y=\"" +
           fmt("%.1f", kPlotHeight + kLegendRow * static_cast<double>(f.series.size()) + 12) +
           "\" font-size=\"12\" fill=\"#555555\">" + escape(notes) + "</text>\n";
  out += "</svg>\n";
  return out;
}

}  // namespace sprout::report
