#pragma once
// One visual vocabulary for every picture (snapshots, plots, the report): each localiser has
// one colour and one marker, looked up by its name, so that a method looks the same whatever
// subset of methods a picture shows and in whatever order. The colours are the Okabe-Ito
// palette (distinguishable with the common colour-vision deficiencies) plus a grey and a
// purple; the markers repeat after five methods, the colours after eight. The models have
// one line style each (modelStyle), the colour maps are in colormap.h (Viridis and Inferno,
// perceptually uniform, for magnitudes; CoolWarm, diverging, for signed ratios).
#include <string>

#include "glint/render/snapshot.h"

namespace glint::render {

enum class Marker { Circle, Square, Triangle, Cross, Dot };

struct MethodStyle {
  Colour colour;
  Marker marker;
};

// The style of a localiser by the name it has in localizer::methods() (spheroid, sphere,
// hanebeck, trilateration, selig, ml) or "calibrated"; any other name gets a style from a
// hash of the name (the same name, the same style).
MethodStyle methodStyle(const std::string& method);

// The line style of an assumed intensity law, by its name (optics::IdealModel names):
// "sum", the papers' (|p-e| + |p-r|)^-2, solid; "product", (|p-e| |p-r|)^-1, dashed;
// "calibrated" (the fitted law) and any other name solid. A picture that draws several
// models shows each with its style and a method with its colour.
struct ModelStyle {
  bool dashed;
  double width;  // pixels
};
ModelStyle modelStyle(const std::string& model);

}  // namespace glint::render
