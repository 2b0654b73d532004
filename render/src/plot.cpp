#include "glint/render/plot.h"

#include <cairo-pdf.h>
#include <cairo-svg.h>
#include <cairo.h>

#include "cairo_image.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace glint::render {

// What a figure's axes share: its size, font, title and the record of drawing operations.
struct Axes::Shared {
  int w = 0, h = 0;
  double font = 12;
  std::string title;
  std::vector<std::unique_ptr<Axes>> axes;
  std::vector<std::function<void(cairo_t*)>> ops;
};

namespace {

// Text drawn while playing a record onto an SVG surface goes here instead of to cairo
// (cairo's SVG surface writes glyphs as paths): the start of the baseline in device
// pixels, the rotation, the size, the weight and the colour.
struct SvgText {
  double x, y, angle, size;
  bool bold;
  double r, g, b, a;
  std::string text;
};
const cairo_user_data_key_t kSvgTextKey{};
// Where Figure::textBoxes collects the boxes (set instead of the SVG sink).
const cairo_user_data_key_t kTextBoxKey{};

// The <text> element of t; numbers with 3 decimals (a thousandth of a pixel).
std::string svgTextElement(const SvgText& t) {
  char buf[512];
  auto c = [](double v) { return int(std::lround(std::clamp(v, 0.0, 1.0) * 255)); };
  std::snprintf(buf, sizeof buf, "<text x=\"%.3f\" y=\"%.3f\" font-family=\"DejaVu Sans, Verdana, sans-serif\" font-size=\"%.3f\"%s fill=\"rgb(%d,%d,%d)\"",
                t.x, t.y, t.size, t.bold ? " font-weight=\"bold\"" : "", c(t.r), c(t.g), c(t.b));
  std::string e = buf;
  if (t.a < 1) std::snprintf(buf, sizeof buf, " fill-opacity=\"%.3f\"", t.a), e += buf;
  if (t.angle != 0) std::snprintf(buf, sizeof buf, " transform=\"rotate(%.3f %.3f %.3f)\"", t.angle * 180 / kPi, t.x, t.y), e += buf;
  return e + " xml:space=\"preserve\">" + xmlEscaped(t.text) + "</text>\n";
}

void setColour(cairo_t* cr, const Colour& c, double a = 1.0) { cairo_set_source_rgba(cr, c[0], c[1], c[2], a); }

std::string tickLabel(double v, double step) {
  if (std::abs(v) < step * 1e-9) v = 0;
  char buf[32];
  const double a = std::max(std::abs(v), step);
  if (a >= 1e5 || a < 1e-3) {
    std::snprintf(buf, sizeof buf, "%.3g", v);
  } else {
    const int dec = std::max(0, int(std::ceil(-std::log10(step) - 1e-9)));
    std::snprintf(buf, sizeof buf, "%.*f", dec, v);
  }
  return buf;
}

void textAt(cairo_t* cr, const std::string& s, double x, double y, double ax, double ay, double angle = 0) {
  cairo_text_extents_t e;
  cairo_text_extents(cr, s.c_str(), &e);
  cairo_save(cr);
  cairo_translate(cr, x, y);
  cairo_rotate(cr, angle);
  if (auto* boxes = static_cast<std::vector<Figure::TextBox>*>(cairo_get_user_data(cr, &kTextBoxKey))) {
    cairo_font_extents_t fe;
    cairo_font_extents(cr, &fe);
    const double bx = -ax * e.x_advance, by = ay * e.height;
    Figure::TextBox b{s, 1e300, 1e300, -1e300, -1e300};
    for (const double cx : {bx, bx + e.x_advance})
      for (const double cy : {by - fe.ascent, by + fe.descent}) {
        double dx = cx, dy = cy;
        cairo_user_to_device(cr, &dx, &dy);
        b.x0 = std::min(b.x0, dx), b.x1 = std::max(b.x1, dx), b.y0 = std::min(b.y0, dy), b.y1 = std::max(b.y1, dy);
      }
    boxes->push_back(std::move(b));
  } else if (auto* sink = static_cast<std::vector<SvgText>*>(cairo_get_user_data(cr, &kSvgTextKey))) {
    SvgText t{-ax * e.x_advance, ay * e.height, angle, 0, false, 0, 0, 0, 1, s};
    cairo_user_to_device(cr, &t.x, &t.y);
    cairo_matrix_t fm;
    cairo_get_font_matrix(cr, &fm);
    t.size = fm.yy;
    t.bold = cairo_toy_font_face_get_weight(cairo_get_font_face(cr)) == CAIRO_FONT_WEIGHT_BOLD;
    cairo_pattern_get_rgba(cairo_get_source(cr), &t.r, &t.g, &t.b, &t.a);
    sink->push_back(std::move(t));
  } else {
    cairo_move_to(cr, -ax * e.x_advance, ay * e.height);
    cairo_show_text(cr, s.c_str());
  }
  cairo_restore(cr);
}

void markerPath(cairo_t* cr, Marker m, double x, double y, double s) {
  const double h = s / 2;
  switch (m) {
    case Marker::Circle: cairo_new_sub_path(cr), cairo_arc(cr, x, y, h, 0, 2 * kPi); break;
    case Marker::Dot: cairo_new_sub_path(cr), cairo_arc(cr, x, y, h / 2, 0, 2 * kPi); break;
    case Marker::Square: cairo_rectangle(cr, x - h, y - h, s, s); break;
    case Marker::Triangle:
      cairo_move_to(cr, x, y - h), cairo_line_to(cr, x + h, y + h), cairo_line_to(cr, x - h, y + h), cairo_close_path(cr);
      break;
    case Marker::Cross:
      cairo_move_to(cr, x - h, y - h), cairo_line_to(cr, x + h, y + h), cairo_move_to(cr, x - h, y + h), cairo_line_to(cr, x + h, y - h);
      break;
  }
}

void drawMarker(cairo_t* cr, Marker m, double x, double y, double s, const Colour& c) {
  markerPath(cr, m, x, y, s);
  if (m == Marker::Cross) {
    setColour(cr, c);
    cairo_set_line_width(cr, std::max(1.5, s / 5));
    cairo_stroke(cr);
  } else {
    setColour(cr, c);
    cairo_fill_preserve(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_line_width(cr, 0.8);
    cairo_stroke(cr);
  }
}

}  // namespace

std::vector<double> niceTicks(double lo, double hi, int target) {
  std::vector<double> t;
  if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi)) return t;
  const double raw = (hi - lo) / std::max(1, target);
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / p;
  const double step = (f < 1.5 ? 1 : f < 3.5 ? 2 : f < 7.5 ? 5 : 10) * p;
  // A range within a few thousand ulps of its ends has no step whose multiples the doubles
  // count (k + 1 == k beyond 2^53): one tick in the middle.
  if (!(step > 0) || std::max(std::abs(lo), std::abs(hi)) / step > 1e12) return {0.5 * lo + 0.5 * hi};
  for (double k = std::ceil(lo / step - 1e-9); k * step <= hi + step * 1e-9; k += 1) t.push_back(k * step);
  return t;
}

std::vector<Segment> contourSegments(const Grid2& g, double level) {
  std::vector<Segment> out;
  for (int iy = 0; iy + 1 < g.ny; ++iy)
    for (int ix = 0; ix + 1 < g.nx; ++ix) {
      // Corners counter-clockwise: 0 (ix, iy), 1 (ix+1, iy), 2 (ix+1, iy+1), 3 (ix, iy+1).
      const double v[4] = {g.at(ix, iy), g.at(ix + 1, iy), g.at(ix + 1, iy + 1), g.at(ix, iy + 1)};
      if (!(std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]) && std::isfinite(v[3]))) continue;
      const double x[4] = {g.xc(ix), g.xc(ix + 1), g.xc(ix + 1), g.xc(ix)};
      const double y[4] = {g.yc(iy), g.yc(iy), g.yc(iy + 1), g.yc(iy + 1)};
      int code = 0;
      for (int k = 0; k < 4; ++k) code |= (v[k] >= level ? 1 : 0) << k;
      if (code == 0 || code == 15) continue;
      // Crossing point on edge k (corner k to k+1).
      auto cross = [&](int k, double& cx, double& cy) {
        const int a = k, b = (k + 1) % 4;
        const double t = (level - v[a]) / (v[b] - v[a]);
        cx = x[a] + t * (x[b] - x[a]), cy = y[a] + t * (y[b] - y[a]);
      };
      std::vector<int> edges;
      for (int k = 0; k < 4; ++k) {
        const bool a = (code >> k) & 1, b = (code >> ((k + 1) % 4)) & 1;
        if (a != b) edges.push_back(k);
      }
      auto seg = [&](int e1, int e2) {
        Segment s{};
        cross(e1, s.xa, s.ya), cross(e2, s.xb, s.yb);
        out.push_back(s);
      };
      if (edges.size() == 2) {
        seg(edges[0], edges[1]);
      } else if (edges.size() == 4) {
        // Saddle: corners 0 and 2 on one side. Join so that the centre's side decides.
        const bool centreHigh = 0.25 * (v[0] + v[1] + v[2] + v[3]) >= level;
        const bool c0High = (code & 1) != 0;
        if (centreHigh == c0High) {
          seg(0, 1), seg(2, 3);  // corner 0 and 2 regions connect through the centre
        } else {
          seg(3, 0), seg(1, 2);
        }
      }
    }
  return out;
}

Axes::Axes(Shared& f, double l, double t, double w, double h, bool colourbar) : m_fig(f), m_colourbar(colourbar) {
  const double fs = f.font;
  m_l = l + 5.2 * fs;
  m_t = t + 2.2 * fs;
  m_w = w - 5.2 * fs - (colourbar ? 9.0 * fs : 1.2 * fs);
  m_h = h - 2.2 * fs - 3.4 * fs;
  if (m_w < 10 || m_h < 10) throw std::invalid_argument("plot: panel too small");
}

Axes::Transform Axes::require() const {
  if (!m_hasLimits) throw std::logic_error("plot: Axes::limits must be set before drawing");
  return {m_l, m_t, m_w, m_h, m_x0, m_x1, m_y0, m_y1};
}

void Axes::record(std::function<void(cairo_t*)> op, double margin) {
  const double l = m_l - margin, t = m_t - margin, w = m_w + 2 * margin, h = m_h + 2 * margin;
  m_fig.ops.push_back([l, t, w, h, op = std::move(op)](cairo_t* cr) {
    cairo_save(cr);
    cairo_rectangle(cr, l, t, w, h);
    cairo_clip(cr);
    op(cr);
    cairo_restore(cr);
  });
}

void Axes::limits(double x0, double x1, double y0, double y1, bool equal) {
  if (!(x1 > x0) || !(y1 > y0) || !std::isfinite(x0 + x1 + y0 + y1)) {
    // Degenerate data: widen around the value so that the plot is still drawn.
    if (!(x1 > x0)) x0 -= 0.5 * std::max(1e-12, std::abs(x0)), x1 = x0 + std::max(1e-12, 2 * std::abs(x0));
    if (!(y1 > y0)) y0 -= 0.5 * std::max(1e-12, std::abs(y0)), y1 = y0 + std::max(1e-12, 2 * std::abs(y0));
    if (!std::isfinite(x0 + x1 + y0 + y1)) x0 = y0 = 0, x1 = y1 = 1;
  }
  if (equal) {
    const double sx = (x1 - x0) / m_w, sy = (y1 - y0) / m_h, s = std::max(sx, sy);
    const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
    x0 = cx - 0.5 * s * m_w, x1 = cx + 0.5 * s * m_w;
    y0 = cy - 0.5 * s * m_h, y1 = cy + 0.5 * s * m_h;
  }
  m_x0 = x0, m_x1 = x1, m_y0 = y0, m_y1 = y1;
  m_hasLimits = true;
}

double Axes::fontSize() const { return m_fig.font; }
double Axes::px(double x) const { return m_l + (x - m_x0) / (m_x1 - m_x0) * m_w; }
double Axes::py(double y) const { return m_t + m_h - (y - m_y0) / (m_y1 - m_y0) * m_h; }

void Axes::labels(const std::string& x, const std::string& y) { m_xlabel = x, m_ylabel = y; }
void Axes::title(const std::string& t) { m_title = t; }

void Axes::heatmap(const Grid2& g, Colormap map, double vmin, double vmax, const std::string& label, bool logScale) {
  const Transform f = require();
  record([f, g, map, vmin, vmax, logScale](cairo_t* cr) {
    const double lo = logScale ? std::log10(vmin) : vmin, hi = logScale ? std::log10(vmax) : vmax;
    for (int iy = 0; iy < g.ny; ++iy)
      for (int ix = 0; ix < g.nx; ++ix) {
        double v = g.at(ix, iy);
        const double xa = f.px(g.x0 + ix * (g.x1 - g.x0) / g.nx), xb = f.px(g.x0 + (ix + 1) * (g.x1 - g.x0) / g.nx);
        const double ya = f.py(g.y0 + iy * (g.y1 - g.y0) / g.ny), yb = f.py(g.y0 + (iy + 1) * (g.y1 - g.y0) / g.ny);
        Colour c{0.85, 0.85, 0.85};  // no value
        if (std::isfinite(v) && (!logScale || v > 0)) {
          if (logScale) v = std::log10(v);
          c = colormap(map, hi > lo ? (v - lo) / (hi - lo) : 0.5);
        }
        setColour(cr, c);
        // Cells snapped outwards by a fraction of a pixel so that neighbours leave no seams.
        cairo_rectangle(cr, std::min(xa, xb) - 0.25, std::min(ya, yb) - 0.25, std::abs(xb - xa) + 0.5, std::abs(yb - ya) + 0.5);
        cairo_fill(cr);
      }
  });
  colourbar(map, vmin, vmax, label, logScale);
}

void Axes::colourbar(Colormap map, double vmin, double vmax, const std::string& label, bool logScale) {
  m_hasBar = m_colourbar;
  m_barMap = map, m_barLo = vmin, m_barHi = vmax, m_barLog = logScale, m_barLabel = label;
}

void Axes::contour(const Grid2& g, const std::vector<double>& levels, Colour c, double width, bool dashed,
                   const std::string& legend) {
  const Transform f = require();
  std::vector<Segment> segs;
  for (double lv : levels)
    for (const auto& s : contourSegments(g, lv)) segs.push_back(s);
  record([f, segs = std::move(segs), c, width, dashed](cairo_t* cr) {
    setColour(cr, c);
    cairo_set_line_width(cr, width);
    const double dash[2] = {6, 4};
    if (dashed) cairo_set_dash(cr, dash, 2, 0);
    for (const auto& s : segs) {
      cairo_move_to(cr, f.px(s.xa), f.py(s.ya));
      cairo_line_to(cr, f.px(s.xb), f.py(s.yb));
    }
    cairo_stroke(cr);
  });
  if (!legend.empty()) m_legend.push_back({legend, c, 0, Marker::Dot, dashed});
}

void Axes::line(const std::vector<double>& x, const std::vector<double>& y, Colour c, double width,
                const std::string& legend, bool dashed) {
  const Transform f = require();
  record([f, x, y, c, width, dashed](cairo_t* cr) {
    setColour(cr, c);
    cairo_set_line_width(cr, width);
    const double dash[2] = {6, 4};
    if (dashed) cairo_set_dash(cr, dash, 2, 0);
    bool pen = false;
    for (std::size_t i = 0; i < x.size() && i < y.size(); ++i) {
      if (!std::isfinite(x[i]) || !std::isfinite(y[i])) {
        pen = false;
        continue;
      }
      if (pen) {
        cairo_line_to(cr, f.px(x[i]), f.py(y[i]));
      } else {
        cairo_move_to(cr, f.px(x[i]), f.py(y[i]));
      }
      pen = true;
    }
    cairo_stroke(cr);
  });
  if (!legend.empty()) m_legend.push_back({legend, c, 0, Marker::Dot, dashed});
}

void Axes::points(const std::vector<double>& x, const std::vector<double>& y, Marker m, Colour c, double size,
                  const std::string& legend) {
  const Transform f = require();
  record(
      [f, x, y, m, c, size](cairo_t* cr) {
        for (std::size_t i = 0; i < x.size() && i < y.size(); ++i)
          if (std::isfinite(x[i]) && std::isfinite(y[i])) drawMarker(cr, m, f.px(x[i]), f.py(y[i]), size, c);
      },
      size);
  for (std::size_t i = 0; i < x.size() && i < y.size(); ++i)
    if (std::isfinite(x[i]) && std::isfinite(y[i])) m_markers.push_back({f.px(x[i]), f.py(y[i]), size / 2});
  if (!legend.empty()) m_legend.push_back({legend, c, 1, m, false});
}

void Axes::arrows(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& dx,
                  const std::vector<double>& dy, Colour c, double width) {
  const Transform f = require();
  record([f, x, y, dx, dy, c, width](cairo_t* cr) {
    setColour(cr, c);
    cairo_set_line_width(cr, width);
    for (std::size_t i = 0; i < x.size(); ++i) {
      const double ax = f.px(x[i]), ay = f.py(y[i]), bx = f.px(x[i] + dx[i]), by = f.py(y[i] + dy[i]);
      if (!std::isfinite(ax + ay + bx + by)) continue;
      const double L = std::hypot(bx - ax, by - ay);
      cairo_move_to(cr, ax, ay);
      cairo_line_to(cr, bx, by);
      cairo_stroke(cr);
      if (L > 1) {
        const double h = std::min(0.35 * L, 3.5 * width + 3), ux = (bx - ax) / L, uy = (by - ay) / L;
        cairo_move_to(cr, bx, by);
        cairo_line_to(cr, bx - h * ux + 0.5 * h * uy, by - h * uy - 0.5 * h * ux);
        cairo_line_to(cr, bx - h * ux - 0.5 * h * uy, by - h * uy + 0.5 * h * ux);
        cairo_close_path(cr);
        cairo_fill(cr);
      }
    }
  });
}

void Axes::bars(const std::vector<double>& edges, const std::vector<double>& counts, Colour c, const std::string& legend) {
  const Transform f = require();
  record([f, edges, counts, c](cairo_t* cr) {
    for (std::size_t i = 0; i + 1 < edges.size() && i < counts.size(); ++i) {
      if (!(counts[i] > 0)) continue;
      const double xa = f.px(edges[i]), xb = f.px(edges[i + 1]), ya = f.py(std::max(f.y0, 0.0)), yb = f.py(counts[i]);
      cairo_rectangle(cr, xa, yb, xb - xa, ya - yb);
      setColour(cr, c, 0.75);
      cairo_fill_preserve(cr);
      setColour(cr, c);
      cairo_set_line_width(cr, 0.8);
      cairo_stroke(cr);
    }
  });
  if (!legend.empty()) m_legend.push_back({legend, c, 2, Marker::Dot, false});
}

void Axes::text(double x, double y, const std::string& s, Colour c) {
  const Transform f = require();
  const double fs = m_fig.font;
  m_notes.push_back({f.px(x), f.py(y), s});
  m_fig.ops.push_back([f, x, y, s, c, fs](cairo_t* cr) {
    cairo_set_font_size(cr, fs);
    setColour(cr, c);
    textAt(cr, s, f.px(x), f.py(y), 0, 0);
  });
}

void Axes::decorate(cairo_t* cr) const {
  const double fs = m_fig.font;
  cairo_set_font_size(cr, fs);
  // Axes that were never given limits show [0, 1] x [0, 1].
  const Transform f = m_hasLimits ? require() : Transform{m_l, m_t, m_w, m_h, 0, 1, 0, 1};
  // Frame and ticks.
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, 1.0);
  cairo_rectangle(cr, m_l, m_t, m_w, m_h);
  cairo_stroke(cr);
  const auto xt = niceTicks(f.x0, f.x1, std::max(3, int(m_w / (6 * fs))));
  const auto yt = niceTicks(f.y0, f.y1, std::max(3, int(m_h / (3 * fs))));
  const double xstep = xt.size() > 1 ? xt[1] - xt[0] : 1, ystep = yt.size() > 1 ? yt[1] - yt[0] : 1;
  for (double t : xt) {
    const double x = f.px(t);
    cairo_move_to(cr, x, m_t + m_h), cairo_line_to(cr, x, m_t + m_h - 0.4 * fs);
    cairo_move_to(cr, x, m_t), cairo_line_to(cr, x, m_t + 0.4 * fs);
    textAt(cr, tickLabel(t, xstep), x, m_t + m_h + 1.3 * fs, 0.5, 0);
  }
  // A y tick label that would collide with the x tick labels (at the corner below the axis'
  // origin) is left out; its tick stays.
  cairo_font_extents_t tfe;
  cairo_font_extents(cr, &tfe);
  double xTickLeft = 1e300, xTickTop = m_t + m_h + 1.3 * fs - tfe.ascent;
  for (double t : xt) {
    cairo_text_extents_t te;
    const std::string s = tickLabel(t, xstep);
    cairo_text_extents(cr, s.c_str(), &te);
    xTickLeft = std::min(xTickLeft, f.px(t) - 0.5 * te.x_advance);
  }
  for (double t : yt) {
    const double y = f.py(t);
    cairo_move_to(cr, m_l, y), cairo_line_to(cr, m_l + 0.4 * fs, y);
    cairo_move_to(cr, m_l + m_w, y), cairo_line_to(cr, m_l + m_w - 0.4 * fs, y);
    const bool collides = y + 0.35 * fs + tfe.descent > xTickTop && m_l - 0.4 * fs > xTickLeft;
    if (!collides) textAt(cr, tickLabel(t, ystep), m_l - 0.4 * fs, y + 0.35 * fs, 1, 0);
  }
  cairo_stroke(cr);
  if (!m_xlabel.empty()) textAt(cr, m_xlabel, m_l + m_w / 2, m_t + m_h + 2.8 * fs, 0.5, 0);
  if (!m_ylabel.empty()) textAt(cr, m_ylabel, m_l - 4.2 * fs, m_t + m_h / 2, 0.5, 0, -kPi / 2);
  if (!m_title.empty()) {
    cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_BOLD);
    textAt(cr, m_title, m_l + m_w / 2, m_t - 0.6 * fs, 0.5, 0);
    cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  }
  decorateColourBar(cr);
  decorateLegend(cr);
}

// The colour bar right of the plot area, its ticks and its label (inside the room the
// panel reserved).
void Axes::decorateColourBar(cairo_t* cr) const {
  if (!m_hasBar) return;
  const double fs = m_fig.font;
  const double bx = m_l + m_w + 1.2 * fs, bw = 1.2 * fs;
  const int steps = 256;
  for (int k = 0; k < steps; ++k) {
    setColour(cr, colormap(m_barMap, (k + 0.5) / steps));
    cairo_rectangle(cr, bx, m_t + m_h * (1 - double(k + 1) / steps), bw, m_h / steps + 0.5);
    cairo_fill(cr);
  }
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_rectangle(cr, bx, m_t, bw, m_h);
  cairo_stroke(cr);
  const double lo = m_barLog ? std::log10(m_barLo) : m_barLo, hi = m_barLog ? std::log10(m_barHi) : m_barHi;
  const auto bt = niceTicks(lo, hi, std::max(3, int(m_h / (3 * fs))));
  const double bstep = bt.size() > 1 ? bt[1] - bt[0] : 1;
  std::vector<std::string> texts;
  double labelWidth = 0;
  for (double t : bt) {
    char lb[32];
    std::snprintf(lb, sizeof lb, "%.3g", std::pow(10.0, t));
    texts.push_back(m_barLog ? std::string(lb) : tickLabel(t, bstep));
    cairo_text_extents_t te;
    cairo_text_extents(cr, texts.back().c_str(), &te);
    labelWidth = std::max(labelWidth, te.x_advance);
  }
  // The bar's label (rotated: it spans ascent left and descent right of its baseline) stays
  // inside the space the panel reserved; when long tick labels leave too little room, they
  // shrink to fit (never below 0.6 of the font).
  cairo_font_extents_t fe;
  cairo_font_extents(cr, &fe);
  const double right = m_l + m_w + 9.0 * fs, room = right - (bx + bw);
  const double need = 1.0 * fs + labelWidth + 0.9 * fs + fe.descent;
  const double scale = m_barLabel.empty() || need <= room ? 1.0
                                                          : std::max(0.6, (room - 1.0 * fs - fe.ascent - fe.descent - 0.2 * fs) / labelWidth);
  cairo_set_font_size(cr, fs * scale);
  for (std::size_t k = 0; k < bt.size(); ++k) {
    const double y = m_t + m_h * (1 - (bt[k] - lo) / (hi - lo));
    cairo_move_to(cr, bx + bw, y), cairo_line_to(cr, bx + bw + 0.3 * fs, y);
    cairo_stroke(cr);
    textAt(cr, texts[k], bx + bw + 0.5 * fs, y + 0.35 * fs * scale, 0, 0);
  }
  cairo_set_font_size(cr, fs);
  const double lx = std::min(bx + bw + 1.0 * fs + labelWidth + 0.9 * fs, right - fe.descent);
  if (!m_barLabel.empty()) textAt(cr, m_barLabel, lx, m_t + m_h / 2, 0.5, 0, -kPi / 2);
}

// The legend, in the preferred corner unless another covers fewer markers and texts.
void Axes::decorateLegend(cairo_t* cr) const {
  if (m_legend.empty()) return;
  const double fs = m_fig.font;
  double w = 0;
  for (const auto& e : m_legend) {
    cairo_text_extents_t te;
    cairo_text_extents(cr, e.text.c_str(), &te);
    w = std::max(w, te.x_advance);
  }
  const double lh = 1.35 * fs, bw = w + 3.6 * fs, bh = lh * double(m_legend.size()) + 0.6 * fs;
  auto boxAt = [&](int corner) {
    const bool right = corner == 0 || corner == 2, top = corner <= 1;
    return std::pair{right ? m_l + m_w - bw - 0.5 * fs : m_l + 0.5 * fs, top ? m_t + 0.5 * fs : m_t + m_h - bh - 0.5 * fs};
  };
  // How many markers and texts the legend would cover at a corner.
  auto covered = [&](int corner) {
    const auto [bx0, by0] = boxAt(corner);
    const double bx1 = bx0 + bw, by1 = by0 + bh;
    int n = 0;
    for (const auto& m : m_markers) n += m.x + m.half > bx0 && m.x - m.half < bx1 && m.y + m.half > by0 && m.y - m.half < by1;
    cairo_font_extents_t fe;
    cairo_font_extents(cr, &fe);
    for (const auto& t : m_notes) {
      cairo_text_extents_t te;
      cairo_text_extents(cr, t.text.c_str(), &te);
      n += t.x + te.x_advance > bx0 && t.x < bx1 && t.y + fe.descent > by0 && t.y - fe.ascent < by1;
    }
    return n;
  };
  int corner = m_legendCorner, least = covered(corner);
  for (int c = 0; c < 4 && least > 0; ++c)
    if (const int n = covered(c); n < least) corner = c, least = n;
  const auto [x, y] = boxAt(corner);
  cairo_rectangle(cr, x, y, bw, bh);
  cairo_set_source_rgba(cr, 1, 1, 1, 0.88);
  cairo_fill_preserve(cr);
  cairo_set_source_rgb(cr, 0.4, 0.4, 0.4);
  cairo_set_line_width(cr, 0.8);
  cairo_stroke(cr);
  for (std::size_t k = 0; k < m_legend.size(); ++k) {
    const auto& e = m_legend[k];
    const double cy = y + 0.3 * fs + lh * (double(k) + 0.5);
    if (e.kind == 0) {
      setColour(cr, e.colour);
      cairo_set_line_width(cr, 2);
      const double dash[2] = {6, 4};
      if (e.dashed) cairo_set_dash(cr, dash, 2, 0);
      cairo_move_to(cr, x + 0.4 * fs, cy), cairo_line_to(cr, x + 2.4 * fs, cy);
      cairo_stroke(cr);
      cairo_set_dash(cr, nullptr, 0, 0);
    } else if (e.kind == 1) {
      drawMarker(cr, e.marker, x + 1.4 * fs, cy, 0.8 * fs, e.colour);
    } else {
      setColour(cr, e.colour, 0.75);
      cairo_rectangle(cr, x + 0.6 * fs, cy - 0.4 * fs, 1.6 * fs, 0.8 * fs);
      cairo_fill(cr);
    }
    cairo_set_source_rgb(cr, 0, 0, 0);
    textAt(cr, e.text, x + 2.9 * fs, cy + 0.35 * fs, 0, 0);
  }
}


std::optional<PlotFormat> plotFormatOf(const std::string& path) {
  const auto slash = path.find_last_of('/');
  const auto dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return std::nullopt;
  std::string ext = path.substr(dot + 1);
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  if (ext == "png") return PlotFormat::Png;
  if (ext == "svg") return PlotFormat::Svg;
  if (ext == "pdf") return PlotFormat::Pdf;
  return std::nullopt;
}

Figure::Figure(int width, int height, double fontSize) : m_impl(std::make_unique<Axes::Shared>()) {
  if (width < 50 || height < 50 || width > 16384 || height > 16384) throw std::invalid_argument("plot: bad figure size");
  m_impl->w = width, m_impl->h = height;
  m_impl->font = fontSize > 0 ? fontSize : std::clamp(std::min(width, height) / 45.0, 10.0, 28.0);
}

Figure::~Figure() = default;
Figure::Figure(Figure&&) noexcept = default;
Figure& Figure::operator=(Figure&&) noexcept = default;

double Figure::fontSize() const { return m_impl->font; }
int Figure::width() const { return m_impl->w; }
int Figure::height() const { return m_impl->h; }

Axes& Figure::axes(double left, double top, double width, double height, bool colourbar) {
  auto& s = *m_impl;
  s.axes.push_back(std::unique_ptr<Axes>(new Axes(s, left * s.w, top * s.h, width * s.w, height * s.h, colourbar)));
  return *s.axes.back();
}

void Figure::title(const std::string& t) { m_impl->title = t; }

void Figure::play(cairo_t* cr) const {
  const auto& s = *m_impl;
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, s.font);
  for (const auto& op : s.ops) op(cr);
  for (const auto& a : s.axes) a->decorate(cr);
  if (!s.title.empty()) {
    cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_BOLD);
    cairo_set_font_size(cr, s.font * 1.2);
    cairo_set_source_rgb(cr, 0, 0, 0);
    textAt(cr, s.title, s.w / 2.0, s.font * 1.5, 0.5, 0);
  }
}

Image Figure::render() const {
  cairo_surface_t* surface = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, m_impl->w, m_impl->h);
  cairo_t* cr = cairo_create(surface);
  play(cr);
  const cairo_status_t st = cairo_status(cr);
  cairo_destroy(cr);
  Image img = imageOf(surface);  // opaque: the record paints white first
  cairo_surface_destroy(surface);
  if (st != CAIRO_STATUS_SUCCESS) throw std::runtime_error(std::string("cairo: ") + cairo_status_to_string(st));
  return img;
}

std::vector<Figure::TextBox> Figure::textBoxes() const {
  std::vector<TextBox> boxes;
  cairo_surface_t* surface = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, 1, 1);
  cairo_t* cr = cairo_create(surface);
  cairo_set_user_data(cr, &kTextBoxKey, &boxes, nullptr);
  play(cr);
  cairo_destroy(cr);
  cairo_surface_destroy(surface);
  return boxes;
}

namespace {

cairo_status_t appendBytes(void* closure, const unsigned char* data, unsigned int length) {
  static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
  return CAIRO_STATUS_SUCCESS;
}

}  // namespace

std::string Figure::encode(PlotFormat format) const {
  if (format == PlotFormat::Png) return pngBytes(render());
  std::string bytes;
  std::vector<SvgText> texts;
  cairo_surface_t* surface = nullptr;
  if (format == PlotFormat::Svg) {
    surface = cairo_svg_surface_create_for_stream(appendBytes, &bytes, m_impl->w, m_impl->h);
    cairo_svg_surface_restrict_to_version(surface, CAIRO_SVG_VERSION_1_1);
    cairo_svg_surface_set_document_unit(surface, CAIRO_SVG_UNIT_PX);
  } else {
    surface = cairo_pdf_surface_create_for_stream(appendBytes, &bytes, m_impl->w, m_impl->h);
    cairo_pdf_surface_set_metadata(surface, CAIRO_PDF_METADATA_CREATOR, "glint");
    cairo_pdf_surface_set_metadata(surface, CAIRO_PDF_METADATA_CREATE_DATE, "2000-01-01T00:00:00Z");
    if (!m_impl->title.empty()) cairo_pdf_surface_set_metadata(surface, CAIRO_PDF_METADATA_TITLE, m_impl->title.c_str());
  }
  cairo_t* cr = cairo_create(surface);
  if (format == PlotFormat::Svg) cairo_set_user_data(cr, &kSvgTextKey, &texts, nullptr);
  play(cr);
  cairo_status_t st = cairo_status(cr);
  cairo_destroy(cr);
  cairo_surface_finish(surface);
  if (st == CAIRO_STATUS_SUCCESS) st = cairo_surface_status(surface);
  cairo_surface_destroy(surface);
  if (st != CAIRO_STATUS_SUCCESS) throw std::runtime_error(std::string("cairo: ") + cairo_status_to_string(st));
  if (format == PlotFormat::Svg) {
    // cairo names the page group after a process-wide surface counter: give it a fixed name so
    // that the same figure gives the same bytes wherever in a process it is drawn.
    if (const auto g = bytes.find("<g id=\"surface"); g != std::string::npos) {
      const auto q = bytes.find('"', g + 7);
      if (q != std::string::npos) bytes.replace(g + 7, q - (g + 7), "figure");
    }
    const auto end = bytes.rfind("</svg>");
    if (end == std::string::npos) throw std::runtime_error("cairo: an SVG document without </svg>");
    std::string text = "<g id=\"text\">\n";
    for (const auto& t : texts) text += svgTextElement(t);
    bytes.insert(end, text + "</g>\n");
  }
  return bytes;
}

std::string xmlEscaped(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      default: o += c;
    }
  }
  return o;
}


}  // namespace glint::render
