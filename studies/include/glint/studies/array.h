#pragma once
// The localisers' view of a scene (localizer/ never sees a scene): its sensor array, the
// sensors' normals, the best common gain of a position, the methods named on a command line.
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "glint/localizer/calibrated.h"
#include "glint/localizer/frame.h"
#include "glint/localizer/identifiability.h"
#include "glint/localizer/registry.h"
#include "glint/localizer/types.h"
#include "glint/scenes/scene_desc.h"

namespace glint::studies {

localizer::Array arrayOf(const scenes::SceneDesc& d);

// Where a planar array's localisers put estimates that are no position above the sensors:
// within 1e-6 of the array's diameter of its plane. They return |z| (a point and its mirror
// image read alike), so readings that fall off faster than the model allows (a Lambert ball
// under eq. 1) have their best point there, with status ok.
class ArrayPlane {
public:
  explicit ArrayPlane(const localizer::Array& a);
  bool holds(const Vec3& p) const;
  // p lies in the plane (holds) or on the side the sensors do not face, where no object can
  // be; false for a non-planar or collinear array, whose side is not defined.
  bool onOrBehind(const Vec3& p) const;

private:
  localizer::PlaneFrame m_frame;
  double m_tolerance;
};
// "WHAT: N of its OK estimates lie in the array's plane ..." (a warning's text).
std::string inPlaneSentence(const std::string& what, std::size_t inPlane, std::size_t ok);
// "WHAT: N of its OK estimates lie on a face of the calibrated box (...)" (a warning's text):
// the estimates localizer::CalibratedModel::onFace holds there; lo, hi: the box (m).
std::string boxFaceSentence(const std::string& what, const Vec3& lo, const Vec3& hi, std::size_t onFace, std::size_t ok);
std::vector<Vec3> sensorNormals(const scenes::SceneDesc& d);

// The best common gain of a position for an ideal model: least squares in ln P, i.e. the
// geometric mean of P / P_model over the pairs that see light (P_model = raytrace::idealPower,
// which carries the scene's gain: the result multiplies it). power(e, r) gives the readings.
// NaN when no pair sees light.
double bestCommonGain(const scenes::SceneDesc& d, optics::IdealModel model, const Vec3& p,
                      const std::function<double(std::size_t, std::size_t)>& power);

// Whether the scene's layout fixes positions from ideal readings (localizer/identifiability.h),
// with the gain unknown and known, under `model`: the exact symmetries of the layout, then the
// Jacobian at the study volume's positions (the [gap] sweep, else [positions]; at most 4096
// of them, evenly spaced through the sweep).
struct SceneIdentifiability {
  localizer::LayoutIdentifiability unknownGain, knownGain;
};
SceneIdentifiability identifiabilityOf(const scenes::SceneDesc& d, optics::IdealModel model = optics::IdealModel::Sum);
// "identifiable" or "NOT identifiable: REASON", for the lines of check and layout analyze.
std::string identifiabilityLine(const localizer::LayoutIdentifiability& li);

// The localisers named by a --methods list (names or "all", in the order given);
// InputError naming `flag` for an unknown name or an empty list.
std::vector<const localizer::Method*> chooseMethods(const std::string& flag, const std::vector<std::string>& names);

// Loads a calibrated model and checks it belongs to the scene's array (names, order,
// positions within 1 um): InputError naming the file otherwise.
localizer::CalibratedModel loadModelFor(const std::string& path, const localizer::Array& a);
// The same check of a model in memory; `label` names it in the message.
void checkModelFor(const localizer::CalibratedModel& m, const localizer::Array& a, const std::string& label);
// The sha256 of each of the scene's physics tables (scenes::SceneDesc::physicsTables) and,
// as "files", of the files it reads (sceneFilesFingerprint: meshes, BRDF tables, patterns, by
// their bytes): what glint calibrate records in the model (CalibratedModel::sceneTables).
std::map<std::string, std::string> physicsDigest(const scenes::SceneDesc& d);
// A model whose recorded scene differs from d in some physics table (an object, material,
// optics or board other than the calibration's; the sensors' places are checkModelFor's): a
// warning naming those tables, for the localiser assumes the calibration's light. Empty when
// every table agrees or the model has no record (a file of an older glint or another tool).
std::string modelSceneWarning(const localizer::CalibratedModel& m, const scenes::SceneDesc& d, const std::string& label);

// The warnings of a scene (with those of checkClearance when the loader put them there) and
// of building its object (the mesh's findings), in order.
std::vector<std::string> sceneWarnings(const scenes::SceneDesc& d);

// The check before any work on a scene: an object that cuts the sensor plane (and the board
// under it) at a sweep position is an InputError naming the scene file, the sweep, the
// deepest such position (index and coordinates in the scene's unit), how deep, and how many
// positions do; with allowOverlap the same sentences are returned as warnings instead.
std::vector<std::string> checkClearance(const scenes::SceneDesc& d, bool allowOverlap);

}  // namespace glint::studies
