#pragma once
// What the pictures show (docs/pictures.md), computed from the modules render/ may not call
// (raytrace, localizer): the readings of one position, the overlays of `glint render`, and
// the data of each plot. The drawing itself is render/'s (snapshot.h, plot.h).
#include <optional>
#include <string>
#include <vector>

#include "glint/localizer/types.h"
#include "glint/render/plot.h"
#include "glint/render/snapshot.h"
#include "glint/scenes/build.h"
#include "glint/scenes/scene_desc.h"
#include "glint/studies/localize.h"

namespace glint::studies {

struct GapResult;
struct GapPairs;

// Powers of every pair with the object at `position` (sweep index `index`, whose random
// streams a ray-traced scene uses), by the scene's [simulation] model.
localizer::Measurements readingsAt(const scenes::SceneDesc& d, std::size_t index, const Vec3& position, int threads);

// The best common gain of eq. 1 for these readings: the geometric mean of P s^2 over the
// pairs that see light (s the range sum through `position`).
double commonGain(const scenes::SceneDesc& d, const localizer::Measurements& m, const Vec3& position);

struct OverlayRequest {
  bool rays = false, spheroid = false, curves = false, estimates = false, glints = false;
  int emitter = 0, receiver = 1;  // the spheroid's pair (sensor indices)
  int raysPerEmitter = 24;
};
// Parses a --show list ("rays,spheroid,curves,estimates,glints" or "all"); InputError otherwise.
OverlayRequest parseShow(const std::vector<std::string>& items);
// Parses --pair "E,R" (sensor names) into the request.
// InputError also for a pair the scene does not measure.
void parsePair(const scenes::SceneDesc& d, const std::string& text, OverlayRequest& r);
// The default pair: the first two sensors when that pair is measured, else the first measured
// pair (emitter-major order).
void defaultPair(const scenes::SceneDesc& d, OverlayRequest& r);

// The overlays: ray paths (raytrace/paths.h); the spheroid of the pair with range sum
// sqrt(g / P) (g = commonGain: the spheroid through the true point for ideal readings);
// the intersection curve of every sensor triangle (000 Lemma 11, from the cross-pair
// readings); the truth and each ok estimate of every method with the gain unknown; the
// glint point of every measured pair.
render::Overlays makeOverlays(const scenes::SceneDesc& d, const scenes::ObjectGeometry& g, std::size_t index,
                              const Vec3& position, const localizer::Measurements& m, const OverlayRequest& r);

// A close-up of the object from below its reference point: the eye at 15 % of the object's
// height above the sensor plane, on the default view's azimuth, looking at the object's box
// centre, the field of view holding its bounding sphere; shows the side that faces the
// sensors (where their light reflects).
render::Camera objectCloseUp(const scenes::SceneDesc& d, const scenes::ObjectGeometry& g, const Vec3& position);

// The glint points (scenes::SurfaceQuery::glintPoint: the surface point of least range sum)
// of the object at `position` for every measured pair, or for the one pair given.
std::vector<render::Overlays::GlintPoint> glintPoints(const scenes::SceneDesc& d, const scenes::ObjectGeometry& g, const Vec3& position,
                                                      std::optional<std::pair<std::size_t, std::size_t>> pair = std::nullopt);

// The largest distance from `point` to the nearest segment of each polyline (how far the
// intersection curves pass from the true position).
double curvesMiss(const std::vector<std::vector<Vec3>>& curves, const Vec3& point);

// InputError "FLAG I: the scene has N sweep positions (0..N-1)" unless index < the sweep's size.
void checkSweepIndex(const std::string& flag, std::size_t index, const scenes::SceneDesc& d);

// Parses --camera tokens "eye=x,y,z target=x,y,z up=x,y,z fov=deg" (lengths in the scene's
// unit; keys not given keep the default camera's values); errors name `flag`.
render::Camera parseCamera(const std::vector<std::string>& tokens, const render::Camera& base, scenes::LengthUnit unit,
                           const std::string& flag = "--camera");
// "x,y,z" in the scene's unit, as metres; InputError naming `flag` otherwise.
Vec3 parsePoint(const std::string& flag, const std::string& text, scenes::LengthUnit unit);
// "white", "black", "#rrggbb" or "r,g,b" (0..1).
render::Colour parseColour(const std::string& flag, const std::string& text);

// Plot builders (each returns the finished figure: render() for pixels, encode() for a file).
// A pair's power over a plane slice (axis 'x', 'y' or 'z' held at `level` metres) of the
// scene's sweep box, n x n cells, log colour scale, sensors marked.
struct Slice {
  char axis = 'z';
  double level = 0;
  int n = 41;
  // The cells' extent in the slice's two free axes (metres, the box's other axis ignored);
  // unset: the sensor plane's rectangle across, 0.15x to 1.5x the sweep's height up.
  std::optional<std::pair<Vec3, Vec3>> within;
};
std::optional<Slice> parseSlice(const std::string& text, scenes::LengthUnit unit);  // "z=3" in scene units
Slice defaultSlice(const scenes::SceneDesc& d);
render::Figure intensityMapPlot(const scenes::SceneDesc& d, int emitter, int receiver, const Slice& s, int threads, int width,
                               int height);
// The maps of several (emitter, receiver) pairs on one slice, each the figure intensityMapPlot
// draws; a ray-traced scene's cells are traced once for all of them.
std::vector<render::Figure> intensityMapPlots(const scenes::SceneDesc& d, const std::vector<std::pair<int, int>>& pairs, const Slice& s,
                                              int threads, int width, int height);
// The Cramer-Rao bound (sqrt of the trace, metres) and GDOP (localizer/crlb.h) at the cells
// of the slice the intensity map uses; NaN where the Fisher matrix (or the range sums'
// Jacobian) is singular.
struct CrlbMaps {
  render::Grid2 sqrtTrace, gdop;
  // Why a map has no value at any cell (the library's note at the first cell, e.g. "singular
  // Fisher matrix: 3 pairs for 4 unknowns"); empty when some cell has one.
  std::string sqrtTraceNote, gdopNote;
};
// Against a calibrated model, a slice without its own extent spans the model's box and the
// sensors across and the box's heights up (where the bound is known), a tenth wider each way.
CrlbMaps crlbMaps(const scenes::SceneDesc& d, const Slice& s, const CrlbOptions& o);
// Both maps side by side, log colour scales, sensors marked.
// A panel with no value at any cell says why across it, and the sentence is appended to
// `warnings` when given.
render::Figure crlbMapPlot(const scenes::SceneDesc& d, const Slice& s, const CrlbOptions& o, int width, int height,
                           std::vector<std::string>* warnings = nullptr);
// The irradiance (W/m^2) that `emitter` puts on each triangle of the drawn object mesh at a
// sweep position, from the ray tracer's object map (raytrace::ObjectMap: direct light, light
// from the board and the window, and interreflections), for render::Overlays::objectColours
// (three decades below the largest value). A sphere's triangles take the value of the
// latitude-longitude cell of their centroid. InputError for a mirror material (its estimators
// are deterministic and keep no map) or an element that does not emit.
// With `receiver`: instead, the part of the pair's power whose last reflection was on each
// triangle (raytrace::ObjectMap::detected), per area: where the light that reaches the
// receiver leaves the object.
render::Overlays::ObjectColours objectIrradiance(const scenes::SceneDesc& d, const scenes::ObjectGeometry& drawn, std::size_t index,
                                                 const Vec3& position, std::size_t emitter, int threads,
                                                 std::optional<std::size_t> receiver = std::nullopt);
// The sensor-plane irradiance maps of the ray tracer (reflected light, one panel per emitter)
// with the object at sweep position `index`.
render::Figure irradianceMapPlot(const scenes::SceneDesc& d, std::size_t index, int res, int threads, int width, int height);
// Sensors, their triangles and circumcentres, and the projected intersection curves through
// `point` (000 Fig. 6 and Fig. 10), in the sensor plane (metres shown in the scene's unit).
struct LayoutPanel {
  std::string title;
  std::vector<Vec2> sensors;  // plane coordinates, metres
  std::vector<std::string> names;
  Vec3 point = Vec3::Zero();  // the point the curves pass through (plane coords + height)
  // Separate parts (scenes::SensorPart): what each sensor is, and the measured pairs (emitter,
  // receiver) drawn as lines instead of 000's triangles, circumcentres and curves. Empty: co-located.
  std::vector<scenes::SensorPart> parts;
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
};
// The scene's sensors as one panel (plane coordinates = world x, y).
LayoutPanel layoutPanelOf(const scenes::SceneDesc& d, const Vec3& point, const std::string& title);
render::Figure layoutPlot(const std::vector<LayoutPanel>& panels, double unitMetres, const std::string& unitName, int width,
                         int height);
// The gap study's plots (file stem, figure): the error of each method over the sweep (a
// slice at the middle height, gap-map), the error histograms (gap-hist), the bias arrows
// (gap-bias), the 3-D error vectors (gap-vectors) of `model`, and the cumulative error of
// every method under every assumed model (gap-cdf: colour the method, line style the
// model). `input` falls back to raytrace, then ideal, when the study has
// no such input; InputError when it has no rows for the input and model.
std::vector<std::pair<std::string, render::Figure>> gapPlots(const GapResult& gap, const std::string& input,
                                                             const std::string& model, double unitMetres,
                                                             const std::string& unitName);

// The intensity gap per pair from a gap folder's pairs.csv: pairs-ratio (P_rt / (g P_model)
// over the middle layer of the sweep, one panel per pair, diverging log colour scale centred
// on 1) and pairs-exponent (ln P against ln s with the fitted exponent and the ideal slope
// -2). InputError when pairs.csv has no columns for `model`.
std::vector<std::pair<std::string, render::Figure>> pairPlots(const GapPairs& pairs, const std::string& model, double unitMetres,
                                                              const std::string& unitName);

void writeImage(const std::string& path, const render::Image& img);  // a PNG, written atomically
// The format a plot's output path names (.png, .svg, .pdf); InputError naming `flag` otherwise.
render::PlotFormat plotFormatFor(const std::string& flag, const std::string& path);
// "png", "svg" or "pdf" (a --format value); InputError naming `flag` otherwise.
render::PlotFormat plotFormatNamed(const std::string& flag, const std::string& name);
const char* plotExtension(render::PlotFormat f);  // ".png", ".svg", ".pdf"
// The figure in the format of the path's extension, written atomically.
void writePlot(const std::string& path, const render::Figure& f);

}  // namespace glint::studies
