#pragma once
// Text on a finished snapshot (cairo's toy text API, DejaVu Sans): sensor names and the
// overlay legend. Private to render/.
#include <string>
#include <utility>
#include <vector>

#include "glint/render/image.h"
#include "glint/render/snapshot.h"

namespace glint::render {

struct Label {
  std::string text;
  double x = 0, y = 0;  // baseline start, pixels
  double size = 12;
  Colour colour{0, 0, 0};
};

// Draws labels (with a white halo) and, when not empty, a legend box in the top-left corner.
void drawLabels(Image& img, const std::vector<Label>& labels, const std::vector<std::pair<std::string, Colour>>& legend,
                double font);

}  // namespace glint::render
