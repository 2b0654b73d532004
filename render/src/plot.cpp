#include "glint/render/plot.h"

#include <cairo.h>

#include "cairo_image.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace glint::render {

struct Figure::Impl {
  cairo_surface_t* surface = nullptr;
  cairo_t* cr = nullptr;
};

namespace {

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
  cairo_move_to(cr, -ax * e.x_advance, ay * e.height);
  cairo_show_text(cr, s.c_str());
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

Axes::Axes(Figure& f, double l, double t, double w, double h, bool colourbar) : m_fig(f), m_colourbar(colourbar) {
  const double fs = f.fontSize();
  m_l = l + 5.2 * fs;
  m_t = t + 2.2 * fs;
  m_w = w - 5.2 * fs - (colourbar ? 9.0 * fs : 1.2 * fs);
  m_h = h - 2.2 * fs - 3.4 * fs;
  if (m_w < 10 || m_h < 10) throw std::invalid_argument("plot: panel too small");
}

void Axes::require() const {
  if (!m_hasLimits) throw std::logic_error("plot: Axes::limits must be set before drawing");
}

cairo_t* Axes::beginClipped() const {
  require();
  cairo_t* cr = m_fig.m_impl->cr;
  cairo_save(cr);  // the caller restores
  cairo_rectangle(cr, m_l, m_t, m_w, m_h);
  cairo_clip(cr);
  return cr;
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

double Axes::px(double x) const { return m_l + (x - m_x0) / (m_x1 - m_x0) * m_w; }
double Axes::py(double y) const { return m_t + m_h - (y - m_y0) / (m_y1 - m_y0) * m_h; }

void Axes::labels(const std::string& x, const std::string& y) { m_xlabel = x, m_ylabel = y; }
void Axes::title(const std::string& t) { m_title = t; }

void Axes::heatmap(const Grid2& g, Colormap map, double vmin, double vmax, const std::string& label, bool logScale) {
  cairo_t* cr = beginClipped();
  const double lo = logScale ? std::log10(vmin) : vmin, hi = logScale ? std::log10(vmax) : vmax;
  for (int iy = 0; iy < g.ny; ++iy)
    for (int ix = 0; ix < g.nx; ++ix) {
      double v = g.at(ix, iy);
      const double xa = px(g.x0 + ix * (g.x1 - g.x0) / g.nx), xb = px(g.x0 + (ix + 1) * (g.x1 - g.x0) / g.nx);
      const double ya = py(g.y0 + iy * (g.y1 - g.y0) / g.ny), yb = py(g.y0 + (iy + 1) * (g.y1 - g.y0) / g.ny);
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
  cairo_restore(cr);
  colourbar(map, vmin, vmax, label, logScale);
}

void Axes::colourbar(Colormap map, double vmin, double vmax, const std::string& label, bool logScale) {
  m_hasBar = m_colourbar;
  m_barMap = map, m_barLo = vmin, m_barHi = vmax, m_barLog = logScale, m_barLabel = label;
}

void Axes::contour(const Grid2& g, const std::vector<double>& levels, Colour c, double width, bool dashed,
                   const std::string& legend) {
  cairo_t* cr = beginClipped();
  setColour(cr, c);
  cairo_set_line_width(cr, width);
  const double dash[2] = {6, 4};
  if (dashed) cairo_set_dash(cr, dash, 2, 0);
  for (double lv : levels)
    for (const auto& s : contourSegments(g, lv)) {
      cairo_move_to(cr, px(s.xa), py(s.ya));
      cairo_line_to(cr, px(s.xb), py(s.yb));
    }
  cairo_stroke(cr);
  cairo_restore(cr);
  if (!legend.empty()) m_legend.push_back({legend, c, 0, Marker::Dot, dashed});
}

void Axes::line(const std::vector<double>& x, const std::vector<double>& y, Colour c, double width,
                const std::string& legend, bool dashed) {
  cairo_t* cr = beginClipped();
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
      cairo_line_to(cr, px(x[i]), py(y[i]));
    } else {
      cairo_move_to(cr, px(x[i]), py(y[i]));
    }
    pen = true;
  }
  cairo_stroke(cr);
  cairo_restore(cr);
  if (!legend.empty()) m_legend.push_back({legend, c, 0, Marker::Dot, dashed});
}

void Axes::points(const std::vector<double>& x, const std::vector<double>& y, Marker m, Colour c, double size,
                  const std::string& legend) {
  require();
  cairo_t* cr = m_fig.m_impl->cr;
  cairo_save(cr);
  cairo_rectangle(cr, m_l - size, m_t - size, m_w + 2 * size, m_h + 2 * size);
  cairo_clip(cr);
  for (std::size_t i = 0; i < x.size() && i < y.size(); ++i)
    if (std::isfinite(x[i]) && std::isfinite(y[i])) drawMarker(cr, m, px(x[i]), py(y[i]), size, c);
  cairo_restore(cr);
  if (!legend.empty()) m_legend.push_back({legend, c, 1, m, false});
}

void Axes::arrows(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& dx,
                  const std::vector<double>& dy, Colour c, double width) {
  cairo_t* cr = beginClipped();
  setColour(cr, c);
  cairo_set_line_width(cr, width);
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double ax = px(x[i]), ay = py(y[i]), bx = px(x[i] + dx[i]), by = py(y[i] + dy[i]);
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
  cairo_restore(cr);
}

void Axes::bars(const std::vector<double>& edges, const std::vector<double>& counts, Colour c, const std::string& legend) {
  cairo_t* cr = beginClipped();
  for (std::size_t i = 0; i + 1 < edges.size() && i < counts.size(); ++i) {
    if (!(counts[i] > 0)) continue;
    const double xa = px(edges[i]), xb = px(edges[i + 1]), ya = py(std::max(m_y0, 0.0)), yb = py(counts[i]);
    cairo_rectangle(cr, xa, yb, xb - xa, ya - yb);
    setColour(cr, c, 0.75);
    cairo_fill_preserve(cr);
    setColour(cr, c);
    cairo_set_line_width(cr, 0.8);
    cairo_stroke(cr);
  }
  cairo_restore(cr);
  if (!legend.empty()) m_legend.push_back({legend, c, 2, Marker::Dot, false});
}

void Axes::text(double x, double y, const std::string& s, Colour c) {
  require();
  cairo_t* cr = m_fig.m_impl->cr;
  cairo_set_font_size(cr, m_fig.fontSize());
  setColour(cr, c);
  textAt(cr, s, px(x), py(y), 0, 0);
}

void Axes::decorate() {
  cairo_t* cr = m_fig.m_impl->cr;
  const double fs = m_fig.fontSize();
  cairo_set_font_size(cr, fs);
  if (!m_hasLimits) limits(0, 1, 0, 1);
  // Frame and ticks.
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, 1.0);
  cairo_rectangle(cr, m_l, m_t, m_w, m_h);
  cairo_stroke(cr);
  const auto xt = niceTicks(m_x0, m_x1, std::max(3, int(m_w / (6 * fs))));
  const auto yt = niceTicks(m_y0, m_y1, std::max(3, int(m_h / (3 * fs))));
  const double xstep = xt.size() > 1 ? xt[1] - xt[0] : 1, ystep = yt.size() > 1 ? yt[1] - yt[0] : 1;
  for (double t : xt) {
    const double x = px(t);
    cairo_move_to(cr, x, m_t + m_h), cairo_line_to(cr, x, m_t + m_h - 0.4 * fs);
    cairo_move_to(cr, x, m_t), cairo_line_to(cr, x, m_t + 0.4 * fs);
    textAt(cr, tickLabel(t, xstep), x, m_t + m_h + 1.3 * fs, 0.5, 0);
  }
  for (double t : yt) {
    const double y = py(t);
    cairo_move_to(cr, m_l, y), cairo_line_to(cr, m_l + 0.4 * fs, y);
    cairo_move_to(cr, m_l + m_w, y), cairo_line_to(cr, m_l + m_w - 0.4 * fs, y);
    textAt(cr, tickLabel(t, ystep), m_l - 0.4 * fs, y + 0.35 * fs, 1, 0);
  }
  cairo_stroke(cr);
  if (!m_xlabel.empty()) textAt(cr, m_xlabel, m_l + m_w / 2, m_t + m_h + 2.8 * fs, 0.5, 0);
  if (!m_ylabel.empty()) textAt(cr, m_ylabel, m_l - 4.2 * fs, m_t + m_h / 2, 0.5, 0, -kPi / 2);
  if (!m_title.empty()) {
    cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_BOLD);
    textAt(cr, m_title, m_l + m_w / 2, m_t - 0.6 * fs, 0.5, 0);
    cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  }
  // Colour bar.
  if (m_hasBar) {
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
    double labelWidth = 0;
    for (double t : bt) {
      const double y = m_t + m_h * (1 - (t - lo) / (hi - lo));
      cairo_move_to(cr, bx + bw, y), cairo_line_to(cr, bx + bw + 0.3 * fs, y);
      cairo_stroke(cr);
      char lb[32];
      std::snprintf(lb, sizeof lb, "%.3g", std::pow(10.0, t));
      const std::string text = m_barLog ? std::string(lb) : tickLabel(t, bstep);
      cairo_text_extents_t te;
      cairo_text_extents(cr, text.c_str(), &te);
      labelWidth = std::max(labelWidth, te.x_advance);
      textAt(cr, text, bx + bw + 0.5 * fs, y + 0.35 * fs, 0, 0);
    }
    if (!m_barLabel.empty()) textAt(cr, m_barLabel, bx + bw + 1.0 * fs + labelWidth + 0.9 * fs, m_t + m_h / 2, 0.5, 0, -kPi / 2);
  }
  // Legend.
  if (!m_legend.empty()) {
    double w = 0;
    for (const auto& e : m_legend) {
      cairo_text_extents_t te;
      cairo_text_extents(cr, e.text.c_str(), &te);
      w = std::max(w, te.x_advance);
    }
    const double lh = 1.35 * fs, bw = w + 3.6 * fs, bh = lh * double(m_legend.size()) + 0.6 * fs;
    const bool right = m_legendCorner == 0 || m_legendCorner == 2, top = m_legendCorner <= 1;
    const double x = right ? m_l + m_w - bw - 0.5 * fs : m_l + 0.5 * fs, y = top ? m_t + 0.5 * fs : m_t + m_h - bh - 0.5 * fs;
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
}

Figure::Figure(int width, int height) : m_impl(std::make_unique<Impl>()), m_w(width), m_h(height) {
  if (width < 50 || height < 50 || width > 16384 || height > 16384) throw std::invalid_argument("plot: bad figure size");
  m_font = std::clamp(std::min(width, height) / 45.0, 10.0, 28.0);
  m_impl->surface = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, width, height);
  m_impl->cr = cairo_create(m_impl->surface);
  cairo_set_source_rgb(m_impl->cr, 1, 1, 1);
  cairo_paint(m_impl->cr);
  cairo_select_font_face(m_impl->cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(m_impl->cr, m_font);
}

Figure::~Figure() {
  cairo_destroy(m_impl->cr);
  cairo_surface_destroy(m_impl->surface);
}

Axes& Figure::axes(double left, double top, double width, double height, bool colourbar) {
  m_axes.push_back(std::unique_ptr<Axes>(new Axes(*this, left * m_w, top * m_h, width * m_w, height * m_h, colourbar)));
  return *m_axes.back();
}

void Figure::title(const std::string& t) { m_title = t; }

Image Figure::render() {
  cairo_t* cr = m_impl->cr;
  for (auto& a : m_axes) a->decorate();
  if (!m_title.empty()) {
    cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_BOLD);
    cairo_set_font_size(cr, m_font * 1.2);
    cairo_set_source_rgb(cr, 0, 0, 0);
    textAt(cr, m_title, m_w / 2.0, m_font * 1.5, 0.5, 0);
  }
  return imageOf(m_impl->surface);  // opaque: the figure was painted white first
}

}  // namespace glint::render
