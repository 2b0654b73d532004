#pragma once
// One visual vocabulary for every picture (snapshots, plots, the report): each localiser has
// one colour and one marker, looked up by its name, so that a method looks the same whatever
// subset of methods a picture shows and in whatever order. The colours are the Okabe-Ito
// palette (distinguishable with the common colour-vision deficiencies) plus a grey and a
// purple; the markers repeat after five methods, the colours after eight.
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

}  // namespace glint::render
