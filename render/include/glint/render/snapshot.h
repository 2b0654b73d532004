#pragma once
// Off-screen scene snapshots (`glint render`): OSMesa (Mesa's llvmpipe, an OpenGL
// 3.3 core-profile context, no display, no GPU) draws the board, the sensors' glyphs, the
// emitters' radiation patterns, the object and the requested overlays; the picture is
// rendered at `supersample` times the size and box-filtered down (SSAA); names are written
// with cairo on the final image.
//
// Contract of the picture (tests check it by projecting points with projectionOf):
// - emitters: red discs (kEmitterColour) of radius 0.45 glyphSize(scene) lying in the sensor
//   plane at the emitter positions; receivers: blue squares (kReceiverColour) of half-side
//   0.75 glyphSize(scene) at the receiver positions, drawn beneath the discs (a co-located
//   receiver shows as a blue frame around the red disc), axes u, v of glyphFrame(normal).
// - the object: gold (kObjectColour), lit, smooth-shaded where the mesh has vertex normals
//   and flat otherwise.
// - the board: green (a [board]) or grey (no board: scenes::sensorPlaneRect), just below
//   the sensor plane.
// - lobes: each emitter's intensity pattern r(theta) = L I(theta) / I0 for theta up to the
//   cutoff (L = lobeLength(scene)) as a translucent outline (meridians every 30 degrees,
//   parallels at 1/4, 1/2, 3/4 and 1 of the cutoff), and the cutoff cone's generators and rim
//   when the cutoff is below 90 degrees; no outline within 1.1 glyph sizes of its emitter.
//   Nothing translucent (lobes, the spheroid) covers a glyph: the glyphs are drawn again
//   after them wherever no opaque surface is nearer; the labels are written above it all.
// - glint points (Overlays::glints): cyan markers (kGlintColour) of radius min(0.4 glyph
//   sizes, 8 % of half the diagonal of the placed object's bounding box).
// - the same inputs give the same pixels (llvmpipe rasterises deterministically; no clock,
//   no threads in the shading).
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "glint/optics/vec.h"
#include "glint/render/image.h"
#include "glint/scenes/build.h"
#include "glint/scenes/scene_desc.h"

namespace glint::render {

using Colour = std::array<double, 3>;  // linear 0..1 RGB as written to the image
inline constexpr Colour kEmitterColour{0.86, 0.10, 0.10};
inline constexpr Colour kReceiverColour{0.10, 0.25, 0.90};
inline constexpr Colour kObjectColour{0.90, 0.68, 0.22};
inline constexpr Colour kFixedObjectColour{0.62, 0.66, 0.72};  // fixed objects: a cool grey
inline constexpr Colour kGlintColour{0.00, 0.85, 0.95};

// A pinhole camera, metres. fov is the vertical field of view.
struct Camera {
  Vec3 eye = Vec3(0, -1, 1), target = Vec3::Zero(), up = Vec3::UnitZ();
  double fov_deg = 35.0;
};

// The points a snapshot should frame: sensors, the sensor-plane rectangle, the object at
// `objectPosition` (bounding sphere) and every sweep position.
struct SceneExtent {
  Vec3 lo = Vec3::Zero(), hi = Vec3::Zero();  // the box
  Vec3 centre = Vec3::Zero();
  double radius = 0;
};
SceneExtent sceneExtent(const scenes::SceneDesc& scene, const scenes::ObjectGeometry& geometry, const Vec3& objectPosition);

// The default view: three-quarter, from azimuth -60 degrees (seen from the front left of the
// board's u axis) and 35 degrees above the sensor plane, the extent's sphere filling the
// vertical field of view (35 degrees), then moved in until the extent's box fills 90 % of the
// frame of the given aspect ratio (width / height).
Camera defaultCamera(const scenes::SceneDesc& scene, const scenes::ObjectGeometry& geometry, const Vec3& objectPosition,
                     double aspect = 4.0 / 3.0);

// World -> pixel for a width x height image: pixel coordinates with (0, 0) the top-left
// corner of the top-left pixel (pixel (i, j) covers [i, i+1) x [j, j+1)); nullopt behind the
// camera.
struct Projection {
  Eigen::Matrix4d view = Eigen::Matrix4d::Identity(), proj = Eigen::Matrix4d::Identity();
  int width = 0, height = 0;
  double near_m = 0, far_m = 0;
  std::optional<Vec2> pixel(const Vec3& world) const;
};
Projection projectionOf(const Camera& camera, const SceneExtent& extent, int width, int height);

double glyphSize(const scenes::SceneDesc& scene);   // metres: 6 % of the layout diameter (>= 1 mm)
double lobeLength(const scenes::SceneDesc& scene);  // metres
// The glyphs' in-plane axes (u, v) for a sensor normal (the optics::Frame axes).
std::array<Vec3, 2> glyphFrame(const Vec3& normal);

// What --show adds. Lengths in metres; powers in W.
struct Overlays {
  struct Path {
    std::vector<Vec3> points;  // emitter, bounce points, end
    double power = 0;          // carried power (colour, log scale over the shown paths)
  };
  std::vector<Path> rays;
  struct Spheroid {
    Vec3 focus1, focus2;
    double rangeSum = 0;  // |p - f1| + |p - f2| on the surface
  };
  std::optional<Spheroid> spheroid;
  std::vector<std::vector<Vec3>> curves;  // intersection curves (Lemma 11 half circles)
  std::optional<Vec3> truth;
  struct Estimate {
    std::string method;
    Vec3 position;
  };
  std::vector<Estimate> estimates;
  // Glint points: where the ideal model's spheroid of a pair first touches the object
  // (scenes::SurfaceQuery::glintPoint), e.g. every measured pair's; `pair` names it "E -> R".
  struct GlintPoint {
    std::string pair;
    Vec3 position;
  };
  std::vector<GlintPoint> glints;
  // Colours the object by a value per triangle of the drawn mesh (geometry.placed, in its
  // order) instead of gold: Inferno on a log scale from lo to hi (values at or below zero, or
  // NaN, grey), with a colour bar labelled `label` at the right edge of the picture.
  struct ObjectColours {
    std::vector<double> perTriangle;
    double lo = 0, hi = 0;
    std::string label;
  };
  std::optional<ObjectColours> objectColours;
};

struct SnapshotOptions {
  int width = 1600, height = 1200;
  int supersample = 3;              // SSAA factor per axis (1 = off)
  std::optional<Camera> camera;     // default: defaultCamera
  Colour background{1.0, 1.0, 1.0};
  bool lobes = true, labels = true, sweepBox = true;
  // World axes at the sensor-plane rectangle's origin corner: x, y, z of one length, a round
  // number of the scene's unit near a quarter of the rectangle's width, labelled with it (the
  // scale bar); with labels, "sweep positions" names the box of a grid sweep.
  bool axes = true;
};

// Renders the scene with the object's reference point at `objectPosition`. Throws
// std::runtime_error when no OSMesa context can be made.
Image renderSnapshot(const scenes::SceneDesc& scene, const scenes::ObjectGeometry& geometry, const Vec3& objectPosition,
                     const SnapshotOptions& options, const Overlays& overlays = {});

// "Mesa 22.3.6 ... | llvmpipe ..." of a throw-away context (for `glint check`, bench notes).
std::string glInfo();

}  // namespace glint::render
