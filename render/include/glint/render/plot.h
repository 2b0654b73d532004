#pragma once
// Scientific plots with cairo (issue 6): axes with ticks and labels, heat maps with colour
// bars, contour lines, lines, markers, arrows, histogram bars and legends, on a white PNG.
// Deterministic: no clock, no random numbers; fonts are DejaVu Sans (fonts-dejavu-core).
//
// Use: Figure f(w, h); Axes& a = f.axes(left, top, width, height); a.limits(...);
// then draw (data are clipped to the plot area); f.render() draws the decorations and
// returns the image. Positions of panels are fractions of the figure, top-left origin.
#include <memory>
#include <string>
#include <vector>

#include "glint/render/colormap.h"
#include "glint/render/image.h"

struct _cairo;  // cairo_t (cairo.h), kept out of the public header

namespace glint::render {

// Values on a regular grid of cell centres: cell (ix, iy) is centred at
// (x0 + (ix + 1/2)(x1 - x0)/nx, y0 + (iy + 1/2)(y1 - y0)/ny); v[iy * nx + ix]; NaN = no value.
struct Grid2 {
  int nx = 0, ny = 0;
  double x0 = 0, x1 = 1, y0 = 0, y1 = 1;
  std::vector<double> v;
  double at(int ix, int iy) const { return v[std::size_t(iy) * std::size_t(nx) + std::size_t(ix)]; }
  double xc(int ix) const { return x0 + (ix + 0.5) * (x1 - x0) / nx; }
  double yc(int iy) const { return y0 + (iy + 0.5) * (y1 - y0) / ny; }
};

// Line segments of the iso-line `level` of g (marching squares over the cell centres, linear
// interpolation along cell edges, saddles resolved by the mean of the four corners).
struct Segment {
  double xa, ya, xb, yb;
};
std::vector<Segment> contourSegments(const Grid2& g, double level);

// "Nice" tick positions (steps 1, 2 or 5 x 10^k) covering [lo, hi], about `target` of them.
std::vector<double> niceTicks(double lo, double hi, int target = 6);

enum class Marker { Circle, Square, Triangle, Cross, Dot };

class Figure;

class Axes {
public:
  // The data rectangle (equal = the same scale on both axes, the limits widened to fill).
  void limits(double x0, double x1, double y0, double y1, bool equal = false);
  void labels(const std::string& x, const std::string& y);
  void title(const std::string& t);
  // The heat map's colour bar is drawn right of the plot (reserved when the axes were made
  // with colourbar = true). logScale: colours by log10(v) between log10(vmin), log10(vmax).
  void heatmap(const Grid2& g, Colormap map, double vmin, double vmax, const std::string& colourbarLabel,
               bool logScale = false);
  // A colour bar without a heat map (markers coloured by value).
  void colourbar(Colormap map, double vmin, double vmax, const std::string& label, bool logScale = false);
  void contour(const Grid2& g, const std::vector<double>& levels, Colour c, double width = 1.2, bool dashed = false,
               const std::string& legend = "");
  void line(const std::vector<double>& x, const std::vector<double>& y, Colour c, double width = 1.5,
            const std::string& legend = "", bool dashed = false);
  void points(const std::vector<double>& x, const std::vector<double>& y, Marker m, Colour c, double size = 7,
              const std::string& legend = "");
  void arrows(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& dx,
              const std::vector<double>& dy, Colour c, double width = 1.2);
  // Histogram bars: counts[i] over [edges[i], edges[i+1]).
  void bars(const std::vector<double>& edges, const std::vector<double>& counts, Colour c, const std::string& legend = "");
  void text(double x, double y, const std::string& s, Colour c = {0, 0, 0});
  // Where the legend goes: 0 top right, 1 top left, 2 bottom right, 3 bottom left.
  void legendCorner(int corner) { m_legendCorner = corner; }

  double px(double x) const;  // data -> pixel
  double py(double y) const;

private:
  friend class Figure;
  Axes(Figure& f, double l, double t, double w, double h, bool colourbar);
  void require() const;
  // require(), then cairo_save and a clip to the plot area; the caller calls cairo_restore.
  ::_cairo* beginClipped() const;
  void decorate();
  struct LegendEntry {
    std::string text;
    Colour colour;
    int kind;  // 0 line, 1 marker, 2 patch
    Marker marker;
    bool dashed;
  };
  Figure& m_fig;
  double m_l, m_t, m_w, m_h;     // plot area, pixels
  bool m_colourbar;
  bool m_hasLimits = false;
  double m_x0 = 0, m_x1 = 1, m_y0 = 0, m_y1 = 1;
  std::string m_xlabel, m_ylabel, m_title;
  std::vector<LegendEntry> m_legend;
  int m_legendCorner = 0;
  bool m_hasBar = false;
  Colormap m_barMap = Colormap::Viridis;
  double m_barLo = 0, m_barHi = 1;
  bool m_barLog = false;
  std::string m_barLabel;
};

class Figure {
public:
  Figure(int width, int height);
  ~Figure();
  Figure(const Figure&) = delete;
  Figure& operator=(const Figure&) = delete;
  Axes& axes(double left, double top, double width, double height, bool colourbar = false);
  void title(const std::string& t);
  double fontSize() const { return m_font; }
  Image render();

private:
  friend class Axes;
  struct Impl;
  std::unique_ptr<Impl> m_impl;
  std::vector<std::unique_ptr<Axes>> m_axes;
  std::string m_title;
  int m_w, m_h;
  double m_font;
};

}  // namespace glint::render
