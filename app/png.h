#pragma once
// 8-bit grey-scale PNG through libpng (previews of the irradiance maps).
#include <cstdint>
#include <string>
#include <vector>

namespace glint::app {

// `pixels` row-major, row 0 at the top of the image.
void writeGreyPng(const std::string& path, int width, int height, const std::vector<std::uint8_t>& pixels);

}  // namespace glint::app
