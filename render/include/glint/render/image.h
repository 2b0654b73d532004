#pragma once
// 8-bit RGBA images (straight alpha, row 0 at the top) and their PNG files (libpng).
// PNG output is a pure function of the pixels: no time chunk, fixed zlib settings, so the
// same image gives the same bytes (the same command gives the same bytes).
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace glint::render {

struct Rgba {
  std::uint8_t r = 0, g = 0, b = 0, a = 255;
  bool operator==(const Rgba&) const = default;
};

struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgba;  // width * height * 4, row-major, row 0 at the top

  Image() = default;
  Image(int w, int h, Rgba fill = {255, 255, 255, 255});
  Rgba at(int x, int y) const;
  void set(int x, int y, Rgba c);
  // True when every pixel equals the first (a blank image).
  bool uniform() const;
  // Number of distinct colours (capped at `cap`): plots test that they are not blank.
  std::size_t distinctColours(std::size_t cap = 1u << 20) const;
};

// Box-filter down-sampling by an integer factor (supersampled anti-aliasing); the width and
// height must be multiples of `factor`. Rounds to nearest.
Image downsample(const Image& big, int factor);
// The same from a raw RGBA buffer (an OpenGL read-back): bottomUp when its row 0 is the
// bottom of the picture; opaque sets every alpha to 255.
Image downsample(const std::uint8_t* rgba, int width, int height, int factor, bool bottomUp, bool opaque);

// 8-bit grey when every pixel is opaque grey (r = g = b), RGB when every alpha is 255, RGBA
// otherwise. Throws std::runtime_error on failure.
// (Files are written by studies/files.h's checked, atomic writer.)
std::string pngBytes(const Image& img);
// Any 8-bit PNG (grey, grey+alpha, RGB, RGBA; palettes expanded), as RGBA.
Image readPng(const std::string& path);

}  // namespace glint::render
