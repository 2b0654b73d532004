// glint render SCENE --out FILE.png [--width W] [--height H] [--camera "eye=x,y,z target=x,y,z up=x,y,z fov=deg"]
//                    [--position I] [--supersample S] [--background C] [--show rays,spheroid,curves,estimates,glints|all]
//                    [--pair E,R] [--rays N] [--object-colour irradiance|detected] [--fov DEG] [--no-lobes] [--no-labels]
//                    [--no-axes] [--threads T]
// An off-screen OSMesa snapshot of the scene (docs/pictures.md): render/snapshot.h with the
// overlays of studies/pictures.h.
#include <algorithm>
#include <cstdio>
#include <iostream>

#include "cli.h"
#include "commands.h"
#include "glint/optics/error.h"
#include "glint/render/snapshot.h"
#include "glint/scenes/build.h"
#include "glint/studies/pictures.h"

namespace glint::app {

using namespace studies;

Action addRender(CLI::App& app) {
  auto* cmd = app.add_subcommand("render", "Draw an off-screen snapshot of the scene (OSMesa) to a PNG file");
  struct Opts {
    SceneArgs scene;
    std::string out, background = "white", pair, objectColour;
    double fov = 0;
    int width = 1600, height = 1200, supersample = 3, rays = 24, threads = 0;
    std::size_t position = 0;
    std::vector<std::string> camera, show;
    bool noLobes = false, noLabels = false, noAxes = false;
  };
  auto o = std::make_shared<Opts>();
  o->scene.add(*cmd);
  cmd->add_option("--out", o->out, "The PNG file to write")->required();
  cmd->add_option("--width", o->width, "Image width in pixels (default 1600)")->check(CLI::Range(16, 8192));
  cmd->add_option("--height", o->height, "Image height in pixels (default 1200)")->check(CLI::Range(16, 8192));
  cmd->add_option("--camera", o->camera,
                  "eye=x,y,z target=x,y,z up=x,y,z fov=deg (scene units; keys not given keep the default view)")
      ->expected(1, 4);
  cmd->add_option("--fov", o->fov, "Vertical field of view in degrees (the same as --camera fov=DEG; default 35)")
      ->check(CLI::Range(1.0, 170.0));
  cmd->add_option("--position", o->position, "Which sweep position to show (default 0)")->check(atLeast(0));
  cmd->add_option("--supersample", o->supersample, "Supersampling factor per axis (default 3; 1 = off)")->check(CLI::Range(1, 4));
  cmd->add_option("--background", o->background, "white, black, #rrggbb or r,g,b");
  cmd->add_option("--show", o->show, "Overlays: rays, spheroid, curves, estimates, glints (every measured pair's glint point), all (comma list)");
  cmd->add_option("--pair", o->pair, "The spheroid's pair: EMITTER,RECEIVER sensor names (default: first, second)");
  cmd->add_option("--rays", o->rays, "Ray paths per emitter with --show rays (default 24)")->check(CLI::Range(1, 100000));
  cmd->add_option("--object-colour", o->objectColour,
                  "irradiance: colour the object by the irradiance the --pair's emitter puts on it; detected: by where the light that reaches "
                  "the --pair's receiver last reflected (ray-traced, per area, log scale, colour bar); the pair's glint point marked");
  cmd->add_flag("--no-lobes", o->noLobes, "Do not draw the emitters' radiation patterns");
  cmd->add_flag("--no-labels", o->noLabels, "No sensor names and no legend");
  cmd->add_flag("--no-axes", o->noAxes, "No world axes and scale");
  addThreads(*cmd, o->threads);
  footer(*cmd, "glint render scenes/hand-left.toml --out hand.png --show rays,estimates", "docs/pictures.md");
  return [o]() {
    if (render::plotFormatOf(o->out) != render::PlotFormat::Png)
      throw InputError("--out " + o->out + ": snapshots are raster images written as .png");
    const scenes::SceneDesc d = o->scene.load();
    studies::checkSweepIndex("--position", o->position, d);
    if (std::max(o->width, o->height) * o->supersample > 16384)
      throw InputError("--supersample " + std::to_string(o->supersample) + ": the supersampled image (" +
                       std::to_string(o->width * o->supersample) + "x" + std::to_string(o->height * o->supersample) +
                       ") exceeds llvmpipe's 16384 pixels; lower --supersample or the size");
    if (!o->objectColour.empty() && o->objectColour != "irradiance" && o->objectColour != "detected")
      throw InputError("--object-colour " + o->objectColour + ": expected irradiance or detected");
    OverlayRequest req = parseShow(o->show);
    req.raysPerEmitter = o->rays;
    if (d.sensors.size() < 2) req.receiver = 0;
    defaultPair(d, req);
    if (!o->pair.empty()) parsePair(d, o->pair, req);
    render::SnapshotOptions so;
    so.width = o->width, so.height = o->height, so.supersample = o->supersample;
    so.background = parseColour("--background", o->background);
    so.lobes = !o->noLobes, so.labels = !o->noLabels, so.axes = !o->noAxes;
    const scenes::ObjectGeometry g = scenes::buildObject(d);
    printWarnings(g.warnings);
    const Vec3 pos = d.positions.at(o->position);
    if (o->fov > 0) {
      for (const auto& c : o->camera)
        if (c.rfind("fov=", 0) == 0) throw InputError("--fov and --camera fov=: give the field of view once");
      o->camera.push_back("fov=" + std::to_string(o->fov));
    }
    if (!o->camera.empty()) so.camera = parseCamera(o->camera, render::defaultCamera(d, g, pos, double(so.width) / so.height), d.units);
    render::Overlays ov;
    if (req.rays || req.spheroid || req.curves || req.estimates || req.glints)
      ov = makeOverlays(d, g, o->position, pos, readingsAt(d, o->position, pos, o->threads), req);
    if (!o->objectColour.empty())
      ov.objectColours = objectIrradiance(d, g, o->position, pos, std::size_t(req.emitter), o->threads,
                                          o->objectColour == "detected" ? std::optional<std::size_t>(std::size_t(req.receiver)) : std::nullopt);
    if (!o->objectColour.empty() && !req.glints)
      ov.glints = glintPoints(d, g, pos, std::make_pair(std::size_t(req.emitter), std::size_t(req.receiver)));
    const render::Image img = render::renderSnapshot(d, g, pos, so, ov);
    writeImage(o->out, img);
    std::cout << "render: " << o->out << " (" << img.width << "x" << img.height << ", position " << o->position;
    if (!ov.estimates.empty()) std::cout << ", " << ov.estimates.size() << " estimates";
    if (!ov.rays.empty()) std::cout << ", " << ov.rays.size() << " ray paths";
    if (!ov.curves.empty()) std::cout << ", " << ov.curves.size() << " curves";
    if (!ov.glints.empty()) std::cout << ", " << ov.glints.size() << " glint points";
    std::cout << ")\n";
    // How far the curves pass from the truth (0 for ideal readings: they meet there, 000 Section VIII).
    if (!ov.curves.empty()) std::printf("render: the intersection curves pass within %.3g m of the true position\n", curvesMiss(ov.curves, pos));
    return kExitOk;
  };
}

}  // namespace glint::app
