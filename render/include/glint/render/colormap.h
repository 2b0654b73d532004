#pragma once
// Colour maps for heat maps and ray colours. Viridis and inferno are the matplotlib maps
// (perceptually uniform, readable in grey), as sixth-order polynomial fits (max error about
// 0.01 per channel); Greys runs white (0) to black (1), the paper's "dark means many" (000
// Fig. 8). CoolWarm is Moreland's diverging map (blue, neutral grey at 0.5, red), for signed
// quantities and ratios centred on a reference value.
#include "glint/render/snapshot.h"

namespace glint::render {

enum class Colormap { Viridis, Inferno, Greys, CoolWarm };
// t is clamped to [0, 1].
Colour colormap(Colormap map, double t);

}  // namespace glint::render
