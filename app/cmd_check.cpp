// glint check SCENE: validate a scene (and its mesh) and print a summary.
#include <algorithm>
#include <cstdio>
#include <iostream>

#include "commands.h"
#include "cli.h"
#include "glint/scenes/build.h"
#include "glint/studies/array.h"

namespace glint::app {

namespace {
std::string vecStr(const Vec3& v) {
  char b[160];
  std::snprintf(b, sizeof b, "(%.6g, %.6g, %.6g)", v.x(), v.y(), v.z());
  return b;
}

// An object's shape, pose and material (with its mesh parts' materials), as `glint check` prints them.
void printObject(const std::string& label, const scenes::ObjectDesc& o, const scenes::MaterialDesc& material, const scenes::ObjectGeometry& g) {
    std::printf("%s: %s", label.c_str(), scenes::shapeName(o.shape));
    if (scenes::isMesh(o.shape)) std::printf(" \"%s\" (%s)", o.mesh.c_str(), o.meshPath.c_str());
    else std::printf(" radius %.6g m", o.radius_m());
    std::printf(", anchor %s, rotation %s deg\n", scenes::anchorName(o.anchor), vecStr(o.rotation_deg).c_str());
    if (o.posed()) {
      std::string moved;
      for (const auto& j : g.poseMoved) moved += (moved.empty() ? "" : ", ") + j;
      std::printf("pose: %s%s; %zu joints moved: %s\n", o.poseName.c_str(),
                  o.poseRotations_deg.empty() ? "" : (" + " + std::to_string(o.poseRotations_deg.size()) + " joint rotations").c_str(),
                  g.poseMoved.size(), moved.empty() ? "none" : moved.c_str());
    }
    const bool tabulated = material.model == scenes::MaterialModel::Measured || material.model == scenes::MaterialModel::Mixture;
    if (tabulated) std::printf("material: %s", scenes::describe(material).c_str());
    else std::printf("material: %s, reflectance %.6g", scenes::materialName(material.model), material.reflectance);
    if (!material.name.empty()) std::printf(" ([materials.%s])", material.name.c_str());
    if (material.model == scenes::MaterialModel::Phong) std::printf(", exponent %.6g", material.exponent);
    if (material.model == scenes::MaterialModel::Cone)
      std::printf(", half-angle %.6g deg%s", material.halfAngle_deg, material.halfAngleAuto ? " (auto)" : "");
    std::printf("\n");
    for (std::size_t k = 0; k < o.materialMap.size(); ++k) {
      const auto& [part, m] = o.materialMap[k];
      const auto count = std::count(g.triangleMaterial.begin(), g.triangleMaterial.end(), std::uint32_t(k + 1));
      std::printf("  part \"%s\" (%zd triangles): [materials.%s] %s\n", part.c_str(), std::ptrdiff_t(count), m.name.c_str(),
                  scenes::describe(m).c_str());
    }
}
}  // namespace

Action addCheck(CLI::App& app) {
  auto* cmd = app.add_subcommand("check", "Validate a scene file and print a summary");
  auto args = std::make_shared<SceneArgs>();
  args->add(*cmd);
  footer(*cmd, "glint check scenes/hand-left.toml --set object.position=[5.0,6.0,9.0]", "docs/scene-format.md");
  return [args]() {
    const scenes::SceneDesc d = args->load();
    const scenes::ObjectGeometry g = scenes::buildObject(d);
    printWarnings(g.warnings);
    std::printf("scene: %s (units %s)\n", d.path.c_str(), scenes::unitName(d.units));
    std::printf("sensors: %zu\n", d.sensors.size());
    // Names padded to the longest (at least 8), counted in UTF-8 code points, not bytes.
    auto width = [](const std::string& t) {
      return std::size_t(std::count_if(t.begin(), t.end(), [](char c) { return (static_cast<unsigned char>(c) & 0xC0) != 0x80; }));
    };
    std::size_t nameWidth = 8;
    for (const auto& s : d.sensors) nameWidth = std::max(nameWidth, width(s.name));
    for (const auto& s : d.sensors) {
      auto spec = [](const char* letter, double exponent, const optics::AngularPattern* p, const optics::AngularPattern* p90 = nullptr) {
        char b[96];
        if (p && p90) std::snprintf(b, sizeof b, "two-plane pattern of %zu and %zu rows", p->table().size(), p90->table().size());
        else if (p) std::snprintf(b, sizeof b, "pattern of %zu rows", p->table().size());
        else std::snprintf(b, sizeof b, "%s %.6g", letter, exponent);
        return std::string(b);
      };
      // The values that are not the defaults' (an emitting disc, a receiver cutoff, a responsivity).
      char disc[48] = "", rcut[48] = "", resp[48] = "";
      if (s.emitter.radius_m() > 0) std::snprintf(disc, sizeof disc, ", disc radius %.6g m", s.emitter.radius_m());
      if (radToDeg(s.receiver.cutoff_rad()) < 90 - 1e-9) std::snprintf(rcut, sizeof rcut, ", cutoff %.6g deg", radToDeg(s.receiver.cutoff_rad()));
      if (s.receiver.responsivity_A_W() != 1.0) std::snprintf(resp, sizeof resp, ", %.6g A/W", s.receiver.responsivity_A_W());
      char em[320] = "", re[320] = "";
      if (s.emits())
        std::snprintf(em, sizeof em, "emitter %s m (I0 %.6g W/sr, %s, cutoff %.6g deg%s)", vecStr(s.emitterPosition()).c_str(),
                      s.emitter.intensity_W_sr(), spec("m", s.emitter.exponent(), s.emitter.pattern(), s.emitter.pattern90()).c_str(),
                      radToDeg(s.emitter.cutoff_rad()), disc);
      if (s.receives())
        std::snprintf(re, sizeof re, "receiver %s m (A %.6g m2, %s%s%s)", vecStr(s.receiverPosition()).c_str(), s.receiver.area_m2(),
                      spec("n", s.receiver.exponent(), s.receiver.pattern(), s.receiver.pattern90()).c_str(), rcut, resp);
      const std::string name = s.name + std::string(nameWidth - width(s.name), ' ');
      std::printf("  %s %s%s%s\n", name.c_str(), em, s.emits() && s.receives() ? "  " : "", re);
    }
    if (d.separateParts() || !d.pairMask.empty())
      std::printf("pairs: %zu measured (%s)\n", d.pairCount(),
                  d.pairMask.empty() ? "every emitter with every receiver" : "the scene's pairs list");
    const auto& o = d.object;
    printObject(d.objectList ? "tracked object: objects[" + std::to_string(d.trackedIndex) + "]" : std::string("object"), o, d.material, g);
    std::printf("triangles: %zu%s\n", g.mesh.triangles.size(),
                scenes::isAnalyticSphere(o.shape) ? " (tessellation, level 4; the ray tracer uses the analytic sphere)" : "");
    const Vec3 p0 = d.positions.at(0);
    const scenes::TriangleMesh placed = g.placed(p0);
    std::printf("bounding box at position 0: min %s m, max %s m, size %s m\n", vecStr(placed.bboxMin()).c_str(),
                vecStr(placed.bboxMax()).c_str(), vecStr(placed.bboxMax() - placed.bboxMin()).c_str());
    for (const auto& f : g.fixed) {
      const scenes::FixedObjectDesc& fd = d.fixedObjects[f.index];
      printObject("fixed object: objects[" + std::to_string(fd.index) + "]", fd.object, fd.material, *f.geometry);
      std::printf("  at %s m: bounding box min %s m, max %s m\n", vecStr(f.position).c_str(), vecStr(f.mesh.bboxMin()).c_str(),
                  vecStr(f.mesh.bboxMax()).c_str());
    }
    if (d.positions.isGrid()) {
      const auto& st = d.positions.gridSteps();
      std::printf("positions: %zu (grid %lld x %lld x %lld from %s to %s m)\n", d.positions.size(),
                  static_cast<long long>(st[0]), static_cast<long long>(st[1]), static_cast<long long>(st[2]),
                  vecStr(d.positions.gridMin_m()).c_str(), vecStr(d.positions.gridMax_m()).c_str());
    } else {
      std::printf("positions: %zu (list; first %s m)\n", d.positions.size(), vecStr(p0).c_str());
    }
    std::printf("simulation: %s, gain %.6g, samples %lld, max_bounces %lld, seed %llu, sampler %s%s\n",
                scenes::simulationModelName(d.simulation.model), d.simulation.gain,
                static_cast<long long>(d.simulation.samples), static_cast<long long>(d.simulation.maxBounces),
                static_cast<unsigned long long>(d.simulation.seed), scenes::samplerName(d.simulation.sampler),
                d.simulation.bidirectional ? ", estimator bidirectional" : "");
    const studies::SceneIdentifiability id = studies::identifiabilityOf(d);
    std::printf("identifiability (sum model): gain unknown: %s\n", studies::identifiabilityLine(id.unknownGain).c_str());
    std::printf("identifiability (sum model): gain known: %s\n", studies::identifiabilityLine(id.knownGain).c_str());
    std::printf("ok\n");
    return kExitOk;
  };
}

}  // namespace glint::app
