// glint simulate SCENE [--out DIR] [--model M] [--set KEY=VALUE ...]
// Writes DIR/measurements.csv (docs/measurements.md) and DIR/meta.json.
#include <chrono>
#include <functional>
#include <unistd.h>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "npy.h"
#include "pictures.h"
#include "parallel.h"
#include "sweep_driver.h"
#include "common.h"
#include "glint/optics/error.h"
#include "glint/raytrace/sweep.h"
#include "glint/raytrace/transport.h"
#include "glint/scenes/build.h"

namespace glint::app {


Action addSimulate(CLI::App& app) {
  auto* cmd = app.add_subcommand("simulate", "Simulate the measurements of every sweep position");
  struct Opts {
    SceneArgs scene;
    std::string out = "out";
    std::string model;
    int threads = 0;
    double targetRelError = 0.0;
    bool quiet = false, resume = false;
    int maps = 0;
  };
  auto o = std::make_shared<Opts>();
  o->scene.add(*cmd);
  cmd->add_option("--out", o->out, "Output folder (created if missing)")->capture_default_str();
  cmd->add_option("--model", o->model, "Override simulation.model: ideal-sum | ideal-product | raytrace")
      ->check(CLI::IsMember({"ideal-sum", "ideal-product", "raytrace"}));
  cmd->add_option("--threads", o->threads, "Threads for the ray tracer (0: all); the output does not depend on it")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--quiet", o->quiet, "No progress bar");
  cmd->add_flag("--resume", o->resume,
                "Continue a killed run from its journal (DIR/measurements.csv.journal); the result is the same bytes");
  cmd->add_option("--maps", o->maps,
                  "Raytrace: also write the reflected irradiance over the sensor plane, RES x RES per position and "
                  "emitter, to DIR/maps (NPY float64 W/m^2, JSON sidecar, grey PNG preview)")
      ->check(CLI::Range(1, 4096));
  cmd->add_option("--target-rel-error", o->targetRelError,
                  "Raytrace: add batches of 4096 samples until every receiver's relative standard error is at most this "
                  "(or simulation.samples is spent)")
      ->check(CLI::NonNegativeNumber);
  return [o]() {
    scenes::SceneDesc d = o->scene.load();
    if (!o->model.empty()) d.simulation.model = *scenes::parseSimulationModel(o->model);
    // Building the object validates the mesh even though the ideal models ignore it.
    const scenes::ObjectGeometry g = scenes::buildObject(d, 0);
    printWarnings(g.warnings);
    namespace fs = std::filesystem;
    std::error_code ec;
    fs::create_directories(o->out, ec);
    if (ec) throw InputError("--out " + o->out + ": cannot create folder (" + ec.message() + ")");

    const std::string csv = (fs::path(o->out) / "measurements.csv").string();
    std::size_t rows = 0;
    const bool rt = d.simulation.model == scenes::SimulationModel::Raytrace;
    raytrace::TraceOptions topt;
    topt.samples = d.simulation.samples;
    topt.maxBounces = int(d.simulation.maxBounces);
    topt.seed = d.simulation.seed;
    topt.threads = o->threads;
    topt.targetRelError = o->targetRelError;
    topt.mapResolution = rt ? o->maps : 0;
    if (o->maps > 0 && !rt) throw InputError("--maps needs --model raytrace (or simulation.model = \"raytrace\")");
    const raytrace::MapGrid grid = raytrace::MapGrid::of(d, o->maps);
    const fs::path mapDir = fs::path(o->out) / "maps";
    if (o->maps > 0) fs::create_directories(mapDir);
    auto writeMaps = [&](std::size_t pos, const raytrace::PositionPowers& pp) {
      for (std::size_t e = 0; e < pp.maps.size(); ++e) {
        const std::string stem = "pos" + std::to_string(pos) + "_" + d.sensors[e].name;
        const auto& m = pp.maps[e];
        const std::size_t r = std::size_t(o->maps);
        writeFileAtomically((mapDir / (stem + ".npy")).string(), [&](std::FILE* f) { writeNpy(f, {r, r}, m.data()); });
        double mx = 0;
        for (double v : m) mx = std::max(mx, v);
        render::Image px(static_cast<int>(r), static_cast<int>(r));
        // Row 0 of the PNG is the top (largest v); grey sqrt(E / max) (an 8-bit grey PNG).
        for (std::size_t i = 0; i < r; ++i)
          for (std::size_t j = 0; j < r; ++j) {
            const auto g = std::uint8_t(mx > 0 ? std::lround(255.0 * std::sqrt(m[i * r + j] / mx)) : 0);
            px.set(int(j), int(r - 1 - i), {g, g, g, 255});
          }
        writeImage((mapDir / (stem + ".png")).string(), px);
        nlohmann::ordered_json j;
        j["array"] = stem + ".npy";
        j["quantity"] = "reflected irradiance on the sensor plane";
        j["units"] = "W/m^2";
        j["dtype"] = "float64";
        j["shape"] = {r, r};
        j["layout"] = "row i along v, column j along u; pixel (i, j) centred at origin + (j + 1/2)/res width u + (i + 1/2)/res height v";
        j["origin_m"] = {grid.origin.x(), grid.origin.y(), grid.origin.z()};
        j["u"] = {grid.u.x(), grid.u.y(), grid.u.z()};
        j["v"] = {grid.v.x(), grid.v.y(), grid.v.z()};
        j["width_m"] = grid.width;
        j["height_m"] = grid.height;
        j["position"] = pos;
        const Vec3 p = d.positions.at(pos);
        j["object_position_m"] = {p.x(), p.y(), p.z()};
        j["emitter"] = d.sensors[e].name;
        j["png_scale"] = "sqrt(E / max), max = " + std::to_string(mx) + " W/m^2";
        const std::string js = j.dump(2) + "\n";
        writeFileAtomically((mapDir / (stem + ".json")).string(), [&](std::FILE* f) { std::fputs(js.c_str(), f); });
      }
    };
    const auto t0 = std::chrono::steady_clock::now();
    // The sweep: journalled blocks, here or on the MPI ranks (sweep_driver.h).
    SweepFile sf;
    sf.path = csv;
    sf.header = raytrace::measurementHeader(d);
    sf.resume = o->resume;
    sf.fingerprint = "scene " + sha256File(d.path) + " overrides";
    for (const auto& ov : d.overrides) sf.fingerprint += " " + ov;
    sf.fingerprint += " model " + std::string(scenes::simulationModelName(d.simulation.model)) + " samples " +
                      std::to_string(d.simulation.samples) + " seed " + std::to_string(d.simulation.seed) + " bounces " +
                      std::to_string(d.simulation.maxBounces) + " target " + std::to_string(o->targetRelError) + " maps " +
                      std::to_string(o->maps) + " glint " + glintVersion();
    const std::size_t total = d.positions.size(), n = d.sensors.size();
    raytrace::EnergyBudget budget;
    const ProgressFn progress = o->quiet || !isRoot() ? ProgressFn{} : progressBar();
    if (rt) {
      const raytrace::Transport t(d, g, topt);
      const std::function<void(std::size_t, const raytrace::PositionPowers&)> onPos =
          o->maps > 0 ? std::function<void(std::size_t, const raytrace::PositionPowers&)>(writeMaps)
                      : std::function<void(std::size_t, const raytrace::PositionPowers&)>{};
      budget = runSweepToFile(sf, total, raytrace::kRaytraceBlock, [&](std::size_t first, std::size_t count) {
        BlockRows r;
        r.text = raytrace::raytraceRows(t, d, first, count, &r.budget, onPos);
        return r;
      }, progress);
    } else {
      budget = runSweepToFile(sf, total, 4096, [&](std::size_t first, std::size_t count) {
        return BlockRows{raytrace::idealRows(d, d.simulation.model, first, count), {}};
      }, progress);
    }
    rows = total * n * n;
    if (!isRoot()) return kExitOk;  // rank 0 writes meta.json and reports
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

    nlohmann::ordered_json meta;
    meta["scene"] = d.path;
    meta["scene_sha256"] = sha256File(d.path);
    meta["overrides"] = d.overrides;
    meta["model"] = scenes::simulationModelName(d.simulation.model);
    meta["gain"] = d.simulation.gain;
    meta["seed"] = d.simulation.seed;
    if (rt) {
      meta["samples"] = d.simulation.samples;
      meta["target_rel_error"] = o->targetRelError;
      if (budget.valid) {
        meta["energy_budget"] = {{"scope", "Monte Carlo paths (diffuse materials), all positions and emitters"},
                                 {"emitted_W", budget.emitted},
                                 {"absorbed_W", budget.absorbed},
                                 {"escaped_W", budget.escaped},
                                 {"detected_W", budget.detected},
                                 {"relative_closure", budget.closure()}};
      } else {
        meta["energy_budget"] = nullptr;  // deterministic (mirror) estimators
      }
      meta["max_bounces"] = d.simulation.maxBounces;
    }
    meta["positions"] = d.positions.size();
    meta["sensors"] = d.sensors.size();
    meta["rows"] = rows;
    meta["glint_version"] = glintVersion();
    meta["date"] = utcNowIso8601();
    const std::string metaPath = (fs::path(o->out) / "meta.json").string();
    const std::string text = meta.dump(2) + "\n";
    writeFileAtomically(metaPath, [&](std::FILE* f) { std::fputs(text.c_str(), f); });

    std::cout << "simulate: " << scenes::simulationModelName(d.simulation.model) << ", " << d.positions.size()
              << " positions x " << d.sensors.size() * d.sensors.size() << " pairs = " << rows << " rows -> " << csv
              << "\n";
    if (rt) std::cout << "simulate: " << secs << " s, " << double(d.positions.size()) / secs << " positions/s\n";
    return kExitOk;
  };
}

}  // namespace glint::app
