#include "glint/render/image.h"

#include <png.h>

#include <algorithm>
#include <memory>
#include <stdexcept>
#include <unordered_set>

#include "glint/optics/error.h"

namespace glint::render {

Image::Image(int w, int h, Rgba fill) : width(w), height(h), rgba(std::size_t(w) * std::size_t(h) * 4) {
  if (w < 0 || h < 0) throw std::invalid_argument("Image: negative size");
  for (std::size_t i = 0; i < rgba.size(); i += 4) {
    rgba[i] = fill.r, rgba[i + 1] = fill.g, rgba[i + 2] = fill.b, rgba[i + 3] = fill.a;
  }
}

Rgba Image::at(int x, int y) const {
  const std::size_t i = (std::size_t(y) * std::size_t(width) + std::size_t(x)) * 4;
  return {rgba[i], rgba[i + 1], rgba[i + 2], rgba[i + 3]};
}

void Image::set(int x, int y, Rgba c) {
  const std::size_t i = (std::size_t(y) * std::size_t(width) + std::size_t(x)) * 4;
  rgba[i] = c.r, rgba[i + 1] = c.g, rgba[i + 2] = c.b, rgba[i + 3] = c.a;
}

bool Image::uniform() const {
  for (std::size_t i = 4; i < rgba.size(); i += 4)
    for (int k = 0; k < 4; ++k)
      if (rgba[i + std::size_t(k)] != rgba[std::size_t(k)]) return false;
  return true;
}

std::size_t Image::distinctColours(std::size_t cap) const {
  std::unordered_set<std::uint32_t> seen;
  for (std::size_t i = 0; i < rgba.size() && seen.size() < cap; i += 4)
    seen.insert(std::uint32_t(rgba[i]) | std::uint32_t(rgba[i + 1]) << 8 | std::uint32_t(rgba[i + 2]) << 16 |
                std::uint32_t(rgba[i + 3]) << 24);
  return seen.size();
}

Image downsample(const Image& big, int factor) {
  if (factor <= 1) return big;
  return downsample(big.rgba.data(), big.width, big.height, factor, false, false);
}

Image downsample(const std::uint8_t* rgba, int width, int height, int factor, bool bottomUp, bool opaque) {
  if (factor < 1 || width % factor || height % factor) throw std::invalid_argument("downsample: size not a multiple");
  Image out(width / factor, height / factor);
  const unsigned n = unsigned(factor * factor);
  std::vector<unsigned> acc(std::size_t(out.width) * 4);
  for (int y = 0; y < out.height; ++y) {
    std::fill(acc.begin(), acc.end(), 0u);
    for (int j = 0; j < factor; ++j) {
      const int row = y * factor + j;
      const std::uint8_t* src = rgba + std::size_t(bottomUp ? height - 1 - row : row) * std::size_t(width) * 4;
      for (int x = 0; x < width; ++x) {
        unsigned* a = &acc[std::size_t(x / factor) * 4];
        for (int k = 0; k < 4; ++k) a[k] += src[4 * x + k];
      }
    }
    std::uint8_t* dst = &out.rgba[std::size_t(y) * std::size_t(out.width) * 4];
    for (std::size_t i = 0; i < acc.size(); ++i) dst[i] = std::uint8_t((acc[i] + n / 2) / n);
    if (opaque)
      for (int x = 0; x < out.width; ++x) dst[4 * x + 3] = 255;
  }
  return out;
}

namespace {
void appendBytes(png_structp png, png_bytep data, png_size_t length) {
  static_cast<std::string*>(png_get_io_ptr(png))->append(reinterpret_cast<const char*>(data), length);
}
void noFlush(png_structp) {}
}  // namespace

std::string pngBytes(const Image& img) {
  std::string out;
  bool op = true, gr = true;
  for (std::size_t i = 0; i < img.rgba.size() && (op || gr); i += 4) {
    op = op && img.rgba[i + 3] == 255;
    gr = gr && img.rgba[i] == img.rgba[i + 1] && img.rgba[i] == img.rgba[i + 2];
  }
  const volatile bool opaque = op, grey = op && gr;  // live across setjmp
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  std::vector<std::uint8_t> row(std::size_t(img.width) * 4);
  if (!png || !info || setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    throw std::runtime_error("PNG write failed");
  }
  png_set_write_fn(png, &out, appendBytes, noFlush);
  png_set_compression_level(png, 6);
  png_set_IHDR(png, info, png_uint_32(img.width), png_uint_32(img.height), 8,
               grey ? PNG_COLOR_TYPE_GRAY : opaque ? PNG_COLOR_TYPE_RGB : PNG_COLOR_TYPE_RGBA, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  for (int y = 0; y < img.height; ++y) {
    const std::uint8_t* src = &img.rgba[std::size_t(y) * std::size_t(img.width) * 4];
    if (grey) {
      for (int x = 0; x < img.width; ++x) row[std::size_t(x)] = src[std::size_t(x) * 4];
      png_write_row(png, row.data());
    } else if (opaque) {
      for (int x = 0; x < img.width; ++x)
        for (int k = 0; k < 3; ++k) row[std::size_t(x) * 3 + std::size_t(k)] = src[std::size_t(x) * 4 + std::size_t(k)];
      png_write_row(png, row.data());
    } else {
      png_write_row(png, src);
    }
  }
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return out;
}

Image readPng(const std::string& path) {
  refuseFolderAsInput(path, "PNG file");
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw std::runtime_error(path + ": cannot open");
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  Image img;
  std::vector<png_bytep> rows;
  if (!png || !info || setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    std::fclose(f);
    throw std::runtime_error(path + ": not a readable PNG");
  }
  png_init_io(png, f);
  png_read_info(png, info);
  png_set_expand(png);
  png_set_strip_16(png);
  png_set_gray_to_rgb(png);
  png_set_add_alpha(png, 0xff, PNG_FILLER_AFTER);
  png_read_update_info(png, info);
  img = Image(int(png_get_image_width(png, info)), int(png_get_image_height(png, info)));
  rows.resize(std::size_t(img.height));
  for (int y = 0; y < img.height; ++y) rows[std::size_t(y)] = &img.rgba[std::size_t(y) * std::size_t(img.width) * 4];
  png_read_image(png, rows.data());
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  std::fclose(f);
  return img;
}

}  // namespace glint::render
