#pragma once
// Scientific plots with cairo: axes with ticks and labels, heat maps with colour bars,
// contour lines, lines, markers, arrows, histogram bars and legends, on a white page.
// Deterministic: no clock, no random numbers; fonts are DejaVu Sans (fonts-dejavu-core).
//
// Use: Figure f(w, h); Axes& a = f.axes(left, top, width, height); a.limits(...);
// then draw (data are clipped to the plot area). Drawing records; f.render() plays the
// record onto a raster image, f.encode(format) onto a PNG, SVG or PDF document (one record,
// so the three show the same picture). Positions of panels are fractions of the figure,
// top-left origin; lengths are pixels (SVG user units, PDF points).
//
// SVG: cairo's SVG surface with the document unit px; text is written as <text> elements
// (font-family DejaVu Sans, the same positions and sizes as the raster), drawn above the
// graphics. PDF: cairo's PDF surface, fonts embedded as subsets, a fixed creation date so
// that the same figure gives the same bytes.
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "glint/render/colormap.h"
#include "glint/render/image.h"
#include "glint/render/style.h"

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

// s with &, <, > and " written as XML entities (the SVG's text, the report's HTML).
std::string xmlEscaped(const std::string& s);

enum class PlotFormat { Png, Svg, Pdf };
// The format an output path names by its extension (.png, .svg, .pdf, any case); nullopt
// for any other extension or none.
std::optional<PlotFormat> plotFormatOf(const std::string& path);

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
  // Where the legend goes: 0 top right, 1 top left, 2 bottom right, 3 bottom left. The
  // corner is a preference: when the legend there would cover markers or text of the plot
  // and another corner covers fewer, the legend goes there (ties: the preferred corner, then
  // 0, 1, 2, 3).
  void legendCorner(int corner) { m_legendCorner = corner; }

  double fontSize() const;    // the figure's font, pixels
  double px(double x) const;  // data -> pixel
  double py(double y) const;

  // The data-to-pixel map at the time of a drawing call (recorded with it).
  struct Transform {
    double l, t, w, h, x0, x1, y0, y1;
    double px(double x) const { return l + (x - x0) / (x1 - x0) * w; }
    double py(double y) const { return t + h - (y - y0) / (y1 - y0) * h; }
  };

private:
  friend class Figure;
  struct Shared;
  Axes(Shared& f, double l, double t, double w, double h, bool colourbar);
  // Checks that limits were set and returns the current map.
  Transform require() const;
  // Records a drawing operation clipped to the plot area (grown by `margin` pixels).
  void record(std::function<void(::_cairo*)> op, double margin = 0);
  void decorate(::_cairo* cr) const;
  void decorateColourBar(::_cairo* cr) const;
  void decorateLegend(::_cairo* cr) const;
  struct LegendEntry {
    std::string text;
    Colour colour;
    int kind;  // 0 line, 1 marker, 2 patch
    Marker marker;
    bool dashed;
  };
  Shared& m_fig;
  double m_l, m_t, m_w, m_h;     // plot area, pixels
  bool m_colourbar;
  bool m_hasLimits = false;
  double m_x0 = 0, m_x1 = 1, m_y0 = 0, m_y1 = 1;
  std::string m_xlabel, m_ylabel, m_title;
  std::vector<LegendEntry> m_legend;
  int m_legendCorner = 0;
  // What the legend should not cover: markers (pixel centre, half size) and texts (anchor, string).
  struct Spot {
    double x, y, half;
  };
  std::vector<Spot> m_markers;
  struct Note {
    double x, y;
    std::string text;
  };
  std::vector<Note> m_notes;
  bool m_hasBar = false;
  Colormap m_barMap = Colormap::Viridis;
  double m_barLo = 0, m_barHi = 1;
  bool m_barLog = false;
  std::string m_barLabel;
};

class Figure {
public:
  // The font size (pixels) is min(width, height) / 45, clamped to [10, 28], unless given.
  Figure(int width, int height, double fontSize = 0);
  ~Figure();
  Figure(Figure&&) noexcept;
  Figure& operator=(Figure&&) noexcept;
  Figure(const Figure&) = delete;
  Figure& operator=(const Figure&) = delete;
  Axes& axes(double left, double top, double width, double height, bool colourbar = false);
  void title(const std::string& t);
  double fontSize() const;
  int width() const;
  int height() const;
  // The figure as a raster image (the record played onto a white ARGB surface).
  Image render() const;
  // The figure as a file's bytes: PNG (pngBytes(render())), SVG or PDF. Throws
  // std::runtime_error when cairo fails.
  std::string encode(PlotFormat format) const;
  // The device-space bounding box of every string the figure draws (advance width by the
  // font's ascent and descent, rotated text boxed after rotation), in drawing order: what a
  // layout test checks for overlaps and for text outside the figure.
  struct TextBox {
    std::string text;
    double x0, y0, x1, y1;
  };
  std::vector<TextBox> textBoxes() const;

private:
  std::unique_ptr<Axes::Shared> m_impl;
  void play(::_cairo* cr) const;
};

}  // namespace glint::render
