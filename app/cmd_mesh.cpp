// glint mesh SHAPE --out FILE: export a built-in shape (or convert a mesh file) through
// assimp's exporter; the format follows the extension of FILE (obj, stl, ply, glb, gltf).
#include <filesystem>
#include <iostream>

#include "commands.h"
#include "cli.h"
#include "glint/optics/error.h"
#include "glint/scenes/build.h"
#include "glint/scenes/mesh_io.h"
#include "glint/scenes/pose.h"
#include "glint/scenes/shapes.h"
#include "glint/studies/files.h"

namespace glint::app {

Action addMesh(CLI::App& app) {
  auto* cmd = app.add_subcommand("mesh", "Export a built-in shape or convert a mesh file (format from --out's extension)");
  struct Opts {
    std::string shape, out, pose;
    double radius = 1.0;
    int level = 4;
  };
  auto o = std::make_shared<Opts>();
  cmd->add_option("SHAPE", o->shape,
                  "sphere | disc | trapezoidal-icositetrahedron | pentagonal-icositetrahedron | hand:left | hand:right | "
                  "a mesh file")
      ->required();
  cmd->add_option("--out", o->out, "Output file: .obj, .stl, .ply, .glb or .gltf")->required();
  cmd->add_option("--radius", o->radius, "Radius (circumradius for the polyhedra), in the output's unit")
      ->capture_default_str()
      ->check(above(0));
  cmd->add_option("--level", o->level, "Icosphere subdivision level of the sphere")
      ->capture_default_str()
      ->check(CLI::Range(0, 8));
  cmd->add_option("--pose", o->pose,
                  "Pose a skinned mesh (hand:left, hand:right, or a file with a skin): open | fist | point | pinch | flat");
  footer(*cmd, "glint mesh hand:left --pose fist --out fist.obj", "docs/scene-format.md");
  return [o]() {
    scenes::TriangleMesh m;
    // A built-in shape by its scene-file name ("mesh" is not one here: SHAPE is then a file).
    const auto builtin = o->shape == "mesh" ? std::nullopt : scenes::shapeNamed(o->shape, o->radius);
    if (builtin && !o->pose.empty())
      throw InputError("--pose: " + o->shape + " has no skeleton (a pose needs a skinned mesh: hand:left, hand:right or a file)");
    if (builtin) m = scenes::tessellate(*builtin, o->level);
    else {
      const bool hand = o->shape == "hand:left" || o->shape == "hand:right";
      if (!hand && o->shape.rfind("hand:", 0) == 0 && !std::filesystem::exists(o->shape))
        throw InputError("SHAPE " + o->shape + ": an unknown built-in asset (built-ins: hand:left, hand:right)");
      const std::string path = hand ? scenes::builtinHandPath(o->shape.substr(5)) : o->shape;
      if (o->pose.empty()) {
        m = scenes::loadMesh(path, "SHAPE " + o->shape);
      } else {
        const scenes::SkinnedMesh skin = scenes::loadSkinnedMesh(path, "SHAPE " + o->shape);
        const auto p = scenes::namedPose(o->pose, &skin);
        if (!p) throw InputError("--pose: must be one of " + scenes::namedPoseList() + " (got \"" + o->pose + "\")");
        std::vector<std::string> moved;
        m = scenes::posedMesh(skin, *p, &moved);
        std::cout << "mesh: pose " << o->pose << ": " << moved.size() << " joints moved\n";
      }
    }
    // The file (and the files it refers to) through the checked writer, published together.
    studies::FileSet files;
    for (const auto& [name, bytes] : scenes::exportMeshFiles(m, o->out))
      files.write((std::filesystem::path(o->out).parent_path() / name).string(), bytes);
    files.commit();
    std::cout << "mesh: " << o->shape << ": " << m.vertices.size() << " vertices, " << m.triangles.size()
              << " triangles -> " << o->out << "\n";
    return kExitOk;
  };
}

}  // namespace glint::app
