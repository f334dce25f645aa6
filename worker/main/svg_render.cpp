#include "svg_render.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace sprout::worker {
namespace {

// Distinct fills by body index (torso first); the palette repeats after 12 bodies.
constexpr const char* kPalette[] = {"#4a4a4a", "#1f77b4", "#2b8fd6", "#6baed6", "#ff7f0e", "#ffa94d",
                                    "#ffd08a", "#2ca02c", "#98df8a", "#9467bd", "#c5b0d5", "#8c564b"};

struct Bounds {
  double xmin = std::numeric_limits<double>::infinity(), xmax = -std::numeric_limits<double>::infinity();
  double zmin = 0.0, zmax = -std::numeric_limits<double>::infinity();
  void add(const envs::Shape& s) {
    for (const auto* p : {&s.a, &s.b}) {
      xmin = std::min(xmin, (*p)[0] - s.radius);
      xmax = std::max(xmax, (*p)[0] + s.radius);
      zmin = std::min(zmin, (*p)[2] - s.radius);
      zmax = std::max(zmax, (*p)[2] + s.radius);
    }
  }
  bool empty() const { return !(xmax >= xmin); }
};

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", v);
  return buf;
}

std::string escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '&') out += "&amp;";
    else if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else if (c == '"') out += "&quot;";
    else out += c;
  }
  return out;
}

// A 1, 2 or 5 times a power of ten, at least `raw`.
double nice_step(double raw) {
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * p >= raw) return m * p;
  return 10.0 * p;
}

// A view: world (x, z) -> picture pixels.
struct View {
  double left = 0, top = 0;   // pixel position of (x0, z1)
  double x0 = 0, z1 = 0;      // world x at the left edge, world z at the top edge
  double scale = 100;         // pixels per metre
  double X(double x) const { return left + (x - x0) * scale; }
  double Y(double z) const { return top + (z1 - z) * scale; }
};

// The shapes of one frame, far ones (larger y) first, each with a dark outline.
void draw_shapes(std::string& svg, const View& v, std::vector<envs::Shape> shapes, double opacity) {
  std::stable_sort(shapes.begin(), shapes.end(), [](const envs::Shape& p, const envs::Shape& q) {
    return p.a[1] + p.b[1] > q.a[1] + q.b[1];
  });
  svg += "<g opacity=\"" + num(opacity) + "\">\n";
  for (const auto& s : shapes) {
    const char* fill = kPalette[static_cast<std::size_t>(std::max(0, s.body)) % std::size(kPalette)];
    const double x1 = v.X(s.a[0]), y1 = v.Y(s.a[2]), x2 = v.X(s.b[0]), y2 = v.Y(s.b[2]);
    const double r = s.radius * v.scale;
    if (s.kind == envs::Shape::Kind::sphere || std::hypot(x2 - x1, y2 - y1) < 0.01) {
      svg += "<circle class=\"shape\" cx=\"" + num(x1) + "\" cy=\"" + num(y1) + "\" r=\"" + num(r) + "\" fill=\"" +
             fill + "\" stroke=\"#202020\" stroke-width=\"1\"/>\n";
      continue;
    }
    const std::string line = "x1=\"" + num(x1) + "\" y1=\"" + num(y1) + "\" x2=\"" + num(x2) + "\" y2=\"" + num(y2) +
                             "\" stroke-linecap=\"round\"";
    svg += "<g class=\"shape\"><line " + line + " stroke=\"#202020\" stroke-width=\"" + num(2 * r + 2) +
           "\"/><line " + line + " stroke=\"" + fill + "\" stroke-width=\"" + num(2 * r) + "\"/></g>\n";
  }
  svg += "</g>\n";
}

// The ground z = 0 from x = xa to xb: a line with a light band below.
void draw_ground(std::string& svg, const View& v, double xa, double xb, double depth_px) {
  svg += "<rect x=\"" + num(v.X(xa)) + "\" y=\"" + num(v.Y(0)) + "\" width=\"" + num((xb - xa) * v.scale) +
         "\" height=\"" + num(depth_px) + "\" fill=\"#e9e4d8\"/>\n";
  svg += "<line x1=\"" + num(v.X(xa)) + "\" y1=\"" + num(v.Y(0)) + "\" x2=\"" + num(v.X(xb)) + "\" y2=\"" +
         num(v.Y(0)) + "\" stroke=\"#6b5b3e\" stroke-width=\"1.5\"/>\n";
}

// Ticks every `step` metres between xa and xb, under the ground line, labelled in metres.
void draw_ticks(std::string& svg, const View& v, double xa, double xb, double step, double y, int font) {
  for (double t = std::ceil(xa / step) * step; t <= xb + 1e-9; t += step) {
    const double x = v.X(t);
    svg += "<line x1=\"" + num(x) + "\" y1=\"" + num(y) + "\" x2=\"" + num(x) + "\" y2=\"" + num(y + 5) +
           "\" stroke=\"#333\"/>\n";
    char label[32];
    std::snprintf(label, sizeof label, step < 0.1 ? "%.2f" : "%.1f", std::abs(t) < 1e-12 ? 0.0 : t);
    svg += "<text x=\"" + num(x) + "\" y=\"" + num(y + 6 + font) + "\" font-size=\"" + std::to_string(font) +
           "\" text-anchor=\"middle\">" + label + "</text>\n";
  }
}

double centre_x(const Frame& f) {
  double sum = 0;
  for (const auto& s : f.shapes) sum += 0.5 * (s.a[0] + s.b[0]);
  return f.shapes.empty() ? 0.0 : sum / f.shapes.size();
}

}  // namespace

std::string render_svg(const Picture& picture) {
  Bounds all;
  double panel_half = 0.3;  // half the widest frame's extent about its centre, m
  for (const auto& f : picture.frames) {
    const double c = centre_x(f);
    for (const auto& s : f.shapes) {
      all.add(s);
      for (const auto* p : {&s.a, &s.b}) panel_half = std::max(panel_half, std::abs((*p)[0] - c) + s.radius);
    }
  }
  if (all.empty()) all = Bounds{-1.0, 1.0, 0.0, 1.0};
  const double margin = 0.15;
  const double xa = all.xmin - margin, xb = all.xmax + margin;
  const double zt = all.zmax + margin, zb = std::min(0.0, all.zmin) - 0.05;
  const double scale = std::clamp(1400.0 / (xb - xa), 60.0, 320.0);
  const double plot_w = (xb - xa) * scale;
  const double width = std::max(760.0, plot_w + 80.0);
  const double top = 80;

  View main{40 + (width - 80 - plot_w) / 2, top, xa, zt, scale};
  const double ground_y = main.Y(0);
  const double axis_y = std::max(ground_y, main.Y(zb)) + 12;

  // The strip: one panel per frame, all at one scale, centred on the frame.
  const double panel_w_m = 2 * panel_half + 0.2, panel_h_m = zt - zb + 0.05;
  const double panel_scale = std::min(scale, 200.0 / panel_w_m);
  const double pw = panel_w_m * panel_scale, ph = panel_h_m * panel_scale + 40;
  const int per_row = std::max(1, static_cast<int>((width - 40) / (pw + 10)));
  const int n = static_cast<int>(picture.frames.size());
  const int rows = (n + per_row - 1) / per_row;
  const double strip_top = axis_y + 60;
  const double height = strip_top + rows * (ph + 12) + 10;

  std::string svg;
  svg += "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  svg += "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + num(width) + "\" height=\"" + num(height) +
         "\" viewBox=\"0 0 " + num(width) + " " + num(height) + "\" font-family=\"sans-serif\">\n";
  svg += "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  svg += "<text x=\"20\" y=\"28\" font-size=\"18\" font-weight=\"bold\">" + escape(picture.title) + "</text>\n";
  svg += "<text x=\"20\" y=\"50\" font-size=\"13\" fill=\"#444\">" + escape(picture.subtitle) + "</text>\n";

  draw_ground(svg, main, xa, xb, axis_y - ground_y);
  double last_label = -1e9;  // frame labels (step numbers) above the overview, where they do not collide
  for (int i = 0; i < n; ++i) {
    const double x = main.X(centre_x(picture.frames[i]));
    if (picture.frames[i].shapes.empty() || std::abs(x - last_label) < 36) continue;
    last_label = x;
    svg += "<text x=\"" + num(x) + "\" y=\"" + num(top - 4) + "\" font-size=\"11\" fill=\"#555\" text-anchor=\"middle\">" +
           std::to_string(picture.frames[i].step) + "</text>\n";
  }
  for (int i = 0; i < n; ++i) {
    const double opacity = n == 1 ? 1.0 : 0.2 + 0.8 * i / (n - 1);
    svg += "<g class=\"frame\" data-step=\"" + std::to_string(picture.frames[i].step) + "\">\n";
    draw_shapes(svg, main, picture.frames[i].shapes, opacity);
    svg += "</g>\n";
  }
  svg += "<line x1=\"" + num(main.X(xa)) + "\" y1=\"" + num(axis_y) + "\" x2=\"" + num(main.X(xb)) + "\" y2=\"" +
         num(axis_y) + "\" stroke=\"#333\"/>\n";
  draw_ticks(svg, main, xa, xb, nice_step((xb - xa) / 8), axis_y, 12);
  svg += "<text x=\"" + num(main.X(xb)) + "\" y=\"" + num(axis_y + 36) +
         "\" font-size=\"12\" text-anchor=\"end\">x (m); faint = earlier, solid = last frame; numbers = steps</text>\n";

  for (int i = 0; i < n; ++i) {
    const Frame& f = picture.frames[i];
    const double px = 20 + (i % per_row) * (pw + 10), py = strip_top + (i / per_row) * (ph + 12);
    const double c = centre_x(f);
    const View v{px, py + 20, c - panel_w_m / 2, zt, panel_scale};
    svg += "<g class=\"panel\">\n<rect x=\"" + num(px) + "\" y=\"" + num(py) + "\" width=\"" + num(pw) +
           "\" height=\"" + num(ph) + "\" fill=\"none\" stroke=\"#bbb\"/>\n";
    svg += "<text x=\"" + num(px + 5) + "\" y=\"" + num(py + 14) + "\" font-size=\"12\">step " +
           std::to_string(f.step) + "</text>\n";
    draw_ground(svg, v, v.x0, v.x0 + panel_w_m, -zb * panel_scale);
    draw_shapes(svg, v, f.shapes, 1.0);
    const double tick = nice_step(panel_w_m / 5);
    draw_ticks(svg, v, v.x0 + 0.4 * tick, v.x0 + panel_w_m - 0.4 * tick, tick, py + ph - 22, 10);
    svg += "</g>\n";
  }
  svg += "</svg>\n";
  return svg;
}

}  // namespace sprout::worker
