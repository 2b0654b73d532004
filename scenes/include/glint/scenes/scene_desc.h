#pragma once
// The plain description of a scene, as parsed from a scene file (docs/scene-format.md).
// Parsing is not building (../shared/STYLE.md): this holds numbers in SI units, already
// validated; meshes are loaded and transforms applied by build.h.
#include <array>
#include <memory>
#include <cstdint>
#include <optional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "glint/optics/brdf.h"
#include "glint/optics/emitter.h"
#include "glint/optics/ideal.h"
#include "glint/optics/noise.h"
#include "glint/optics/receiver.h"
#include "glint/optics/sobol.h"
#include "glint/optics/vec.h"
#include "glint/scenes/shape.h"

namespace glint::scenes {

enum class LengthUnit { Metre, Centimetre, Millimetre };
// Metres per unit, and the exact conversion value_in_unit -> metres (a division by 100 or
// 1000, which is correctly rounded, so "5 cm" becomes exactly the double nearest 0.05).
double toMetres(double value, LengthUnit unit);
const char* unitName(LengthUnit unit);
// A point given in metres, written in `unit` for a message: "(3, 2, 0) cm" (%.6g).
std::string pointIn(const Vec3& p_m, LengthUnit unit);
// "m", "cm" or "mm"; nullopt otherwise.
std::optional<LengthUnit> parseLengthUnit(const std::string& s);

// A [[sensors]] entry is an emitter and a receiver (Both); an [[emitters]] or [[receivers]]
// entry is one part alone, with both positions at its position.
enum class SensorPart { Both, Emitter, Receiver };

struct SensorDesc {
  std::string name;
  SensorPart part = SensorPart::Both;
  Vec3 position_m = Vec3::Zero();
  Vec3 normal = Vec3::UnitZ();          // unit; the common axis of emitter and receiver
  Vec3 emitterOffset_m = Vec3::Zero();  // world frame
  Vec3 receiverOffset_m = Vec3::Zero(); // world frame
  optics::EmitterModel emitter;
  optics::ReceiverModel receiver;
  int line = 0;  // where the [[sensors]] table starts in the scene file

  bool emits() const { return part != SensorPart::Receiver; }
  bool receives() const { return part != SensorPart::Emitter; }
  // The emitter's intensity (W/sr) towards the unit world direction w, and the receiver's
  // response to light arriving from the unit world direction w (pointing to the source); the
  // parts' frame is optics::Frame(normal), whose x axis is plane 0 of a two-plane pattern.
  double emitterIntensity(const Vec3& w) const {
    return emitter.asymmetric() ? emitter.intensityLocal(optics::Frame(normal).toLocal(w)) : emitter.intensity(normal.dot(w));
  }
  double emitterPdf(const Vec3& w) const {
    return emitter.asymmetric() ? emitter.pdfDirectionLocal(optics::Frame(normal).toLocal(w)) : emitter.pdfDirection(normal.dot(w));
  }
  double receiverResponse(const Vec3& w) const {
    return receiver.asymmetric() ? receiver.responseLocal(optics::Frame(normal).toLocal(w)) : receiver.response(normal.dot(w));
  }
  Vec3 emitterPosition() const { return position_m + emitterOffset_m; }
  Vec3 receiverPosition() const { return position_m + receiverOffset_m; }
};


enum class Anchor { Centroid, Origin, BBoxCenter };
const char* anchorName(Anchor a);

enum class MaterialModel { Lambert, Mirror, Phong, Cone, Measured, Mixture };
const char* materialName(MaterialModel m);
struct MaterialDesc;
// One line for reports: "phong (reflectance 0.8, exponent 20)", "measured (csv PATH, albedo
// 0.6 at normal incidence, up to 0.61)", "mixture of 0.6 x lambert (reflectance 0.7) + ...".
std::string describe(const MaterialDesc& m);

struct MaterialDesc {
  MaterialModel model = MaterialModel::Mirror;
  double reflectance = 1.0;     // measured: the table's albedo at normal incidence
  double exponent = 50.0;       // phong
  double halfAngle_deg = 0.0;   // cone (resolved when "auto")
  bool halfAngleAuto = false;
  std::string file;             // measured: as written in the scene
  std::string filePath;         // measured: resolved against the scene's folder
  std::shared_ptr<const optics::MeasuredTable> table;  // measured: loaded by the parser
  std::vector<MaterialDesc> components;  // mixture: the lobes (not mirror, not mixture)
  std::vector<double> weights;           // mixture: w_c > 0, one per component
  std::string name;             // the [materials.NAME] it came from ("" for [material])
  optics::Brdf brdf() const;
};

struct ObjectDesc {
  Shape shape = Sphere{};           // with its radius (scale applied); MeshShape: the file below
  double radius_m() const { return radiusOf(shape); }
  std::string mesh;                 // as written in the file ("hand:left" or a path)
  std::string meshPath;             // resolved file path (relative paths against the scene's folder)
  std::string meshWhere;            // "scene.toml:L:C: object.mesh", for errors found when loading
  // object.pose (meshes with a skin, e.g. hand:left): a named pose ("open" = the rest pose,
  // nothing posed) or per-joint rotations over a named `base`; resolved against the skeleton
  // when the mesh is built (pose.h).
  std::string poseName = "open";
  std::vector<std::pair<std::string, Vec3>> poseRotations_deg;
  std::string poseWhere;            // "scene.toml:L:C: object.", for errors found when posing
  bool posed() const { return poseName != "open" || !poseRotations_deg.empty(); }
  // object.material_map (meshes): the file's material parts by name -> [materials.NAME].
  // Empty: the whole mesh has the object's material.
  std::vector<std::pair<std::string, MaterialDesc>> materialMap;
  std::string materialMapWhere;     // "scene.toml:L:C: object.material_map"
  double meshUnit_m = 1.0;          // metres per mesh-file unit
  double scale = 1.0;
  Vec3 position_m = Vec3::Zero();   // object.position
  Vec3 rotation_deg = Vec3::Zero(); // intrinsic X, then Y, then Z
  Anchor anchor = Anchor::Centroid;
};

// An [[objects]] entry that is not tracked: its placement (position, rotation_deg, anchor) is
// where it stands for the whole sweep.
struct FixedObjectDesc {
  ObjectDesc object;
  MaterialDesc material;
  std::size_t index = 0;  // in [[objects]]
  std::string where;      // "scene.toml:L:C: objects[i]." for errors found when building
};

// [board]: the sensor plane as a finite rectangular plate. Its top surface lies
// `depth` below the sensors' plane (components stand on the board), centred under `center`,
// facing `normal` (default: the first sensor's normal), with its own material.
struct BoardDesc {
  double width_m = 0, height_m = 0;
  Vec3 center_m = Vec3::Zero();
  Vec3 normal = Vec3::UnitZ();
  double depth_m = 1e-4;
  MaterialDesc material;
  // The rectangle's four corners, counter-clockwise seen from the side it faces.
  std::array<Vec3, 4> corners() const;
};

// [cover]: an IR window, a clear plane-parallel slab of refractive index `index`, whose bottom
// surface lies `elevation` above the sensors' plane, `thickness` thick, a `width` x `length`
// rectangle centred over `center`.
struct CoverDesc {
  double elevation_m = 0, thickness_m = 0, index = 1.5;
  double width_m = 1.0, length_m = 1.0;
  Vec3 center_m = Vec3::Zero();
  Vec3 normal = Vec3::UnitZ();
};

enum class SimulationModel { IdealSum, IdealProduct, Raytrace };
const char* simulationModelName(SimulationModel m);
std::optional<SimulationModel> parseSimulationModel(const std::string& s);
// The ideal law of ideal-sum / ideal-product (optics/ideal.h); nullopt for raytrace.
std::optional<optics::IdealModel> idealModelOf(SimulationModel m);

struct SimulationDesc {
  SimulationModel model = SimulationModel::IdealSum;
  double gain = 1.0;  // W m^2 (ideal-sum), W m^4 (ideal-product)
  std::int64_t samples = 100000;
  std::int64_t maxBounces = 4;
  std::uint64_t seed = 1;
  // raytrace: the Monte Carlo draws (raytrace::TraceOptions::sampler): "sobol" or "independent".
  optics::SampleStream::Kind sampler = optics::SampleStream::Kind::Sobol;
  // raytrace: "emitter" (paths from the emitters) or "bidirectional" (also paths from the
  // receivers' apertures, combined by multiple importance sampling; raytrace/transport.h).
  bool bidirectional = false;
  std::string estimatorWhere;  // "scene.toml:L:C: simulation.estimator" when the key is given
  bool gainGiven = false;      // simulation.gain is in the file (or --set); else gain is the default 1
};
const char* samplerName(optics::SampleStream::Kind k);
const char* estimatorName(bool bidirectional);

// The sweep: a list, or a grid with x varying fastest, then y, then z
// (index = ix + nx (iy + ny iz)). A step count of 1 on an axis places that axis at min.
class PositionSet {
public:
  static PositionSet fromList(std::vector<Vec3> list);
  // min and max in the scene file's unit; at() returns metres.
  static PositionSet fromGrid(const Vec3& min, const Vec3& max, const std::array<std::int64_t, 3>& steps,
                              LengthUnit unit);
  std::size_t size() const;
  Vec3 at(std::size_t i) const;
  bool isGrid() const { return m_isGrid; }
  Vec3 gridMin_m() const;
  Vec3 gridMax_m() const;
  const std::array<std::int64_t, 3>& gridSteps() const { return m_steps; }

private:
  bool m_isGrid = false;
  std::vector<Vec3> m_list;
  Vec3 m_min = Vec3::Zero(), m_max = Vec3::Zero();
  std::array<std::int64_t, 3> m_steps{1, 1, 1};
  LengthUnit m_unit = LengthUnit::Metre;
};

struct SceneDesc {
  std::string path;                   // the scene file as given (a label for scenes parsed from text)
  std::string source;                 // the scene file's bytes, as parsed (before overrides)
  // The light's physics as the file gives it, after the overrides: each top-level key but the
  // ones that do not change a pair's power ([positions], [gap], [calibration], [noise],
  // [readout]; of [simulation] only the bounce limit counts, as parsed), as its canonical TOML
  // text (keys sorted). Equal texts: the same sensors, parts, materials, board, cover and
  // bounce limit (files are named by their paths here; a default written out differs).
  std::map<std::string, std::string> physicsTables;
  LengthUnit units = LengthUnit::Metre;
  // The elements: [[sensors]] first, then [[emitters]], then [[receivers]], in file order.
  std::vector<SensorDesc> sensors;
  // The pairs the electronics measure (scene key `pairs`), row-major (emitter, receiver) over
  // `sensors`; empty: every emitter with every receiver.
  std::vector<unsigned char> pairMask;
  bool measured(std::size_t e, std::size_t r) const {
    return sensors[e].emits() && sensors[r].receives() && (pairMask.empty() || pairMask[e * sensors.size() + r] != 0);
  }
  std::size_t pairCount() const;
  bool separateParts() const;  // some element is a lone emitter or receiver
  // The tracked object: the one the sweep moves and the localisers estimate ([object], or the
  // [[objects]] entry with tracked = true, default the first), and its material.
  ObjectDesc object;
  MaterialDesc material;
  // The other [[objects]] entries, fixed in the world at their object.position, in file order.
  std::vector<FixedObjectDesc> fixedObjects;
  std::size_t trackedIndex = 0;   // the tracked object's index in [[objects]] (0 for [object])
  bool objectList = false;        // the scene uses [[objects]]
  PositionSet positions;
  SimulationDesc simulation;
  std::optional<optics::NoiseModel> noise;  // [noise]: adds the measured column
  // [readout]: the readings of a measurement file are ADC counts (docs/measurements.md):
  // power = (counts - offset) * watts_per_count; counts at or above saturation are left out.
  struct Readout {
    double offsetCounts = 0;
    double wattsPerCount = 1;
    std::optional<double> saturationCounts;
  };
  std::optional<Readout> readout;
  std::optional<BoardDesc> board;           // [board]
  std::optional<CoverDesc> cover;           // [cover]
  // [gap] and [calibration]: the sweeps of `glint gap` and `glint calibrate`; when
  // absent both use `positions`. calibrationSamples overrides simulation.samples for calibrate.
  std::optional<PositionSet> gapPositions;
  std::optional<PositionSet> calibrationPositions;
  std::optional<std::int64_t> calibrationSamples;
  const PositionSet& gapSweep() const { return gapPositions ? *gapPositions : positions; }
  const PositionSet& calibrationSweep() const { return calibrationPositions ? *calibrationPositions : positions; }
  // The sweeps by name ("positions", "gap", "calibration"), each set once (a study without
  // its own sweep uses [positions], which is then listed only as "positions").
  std::vector<std::pair<const char*, const PositionSet*>> distinctSweeps() const;
  std::vector<std::string> overrides;  // the --set arguments applied, in order
  std::vector<std::string> warnings;   // non-fatal findings, each naming file and key
};

// Why the bidirectional estimator cannot trace this scene ("" when it can): its receiver-side
// paths need reciprocal, non-delta reflection everywhere (lambert, phong, or mixtures of
// them: a path traced backwards meets the same BRDF), no window and no fixed objects (whose
// launch mixtures it does not weigh).
std::string bidirectionalObstacle(const SceneDesc& d);

// The normal of the sensors' plane: the plane through the sensor positions (least squares),
// on the side the sensors' normals face on average (towards world +z, then +x, when they
// face along it). Exactly the first sensor's normal when the positions lie in the plane
// normal to it (within 1e-9 of their spread): the common board of sensors facing one way.
// Positions that fix no plane (fewer than three, or collinear) give the mean of the normals.
// A tilted sensor tilts its own axis, not the board: this is the default normal of [board]
// and [cover] and the plane of sensorPlaneRect without a board.
Vec3 sensorPlaneNormal(const std::vector<SensorDesc>& sensors);

// The rectangle of the sensor plane that maps and pictures show: the board's top face lifted
// to the sensors' plane, or without a board the sensors' bounding rectangle with half its size
// added on every side (at least 2 cm across). Axis-aligned (u = x) when the plane is the xy
// plane. A point is origin + a u + b v with a in [0, width], b in [0, height].
struct PlaneRect {
  Vec3 origin = Vec3::Zero(), u = Vec3::UnitX(), v = Vec3::UnitY(), normal = Vec3::UnitZ();
  double width = 0, height = 0;
};
PlaneRect sensorPlaneRect(const SceneDesc& scene);

}  // namespace glint::scenes
