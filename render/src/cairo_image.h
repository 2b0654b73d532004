#pragma once
// A cairo image surface over an Image: ARGB32 (premultiplied, native-endian) copied in on
// construction and back on destruction. Private to render/.
#include <cairo.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <stdexcept>

#include "glint/render/image.h"

namespace glint::render {

// The pixels of an ARGB32 image surface as an Image (alpha un-premultiplied).
inline Image imageOf(cairo_surface_t* surface) {
  cairo_surface_flush(surface);
  Image img(cairo_image_surface_get_width(surface), cairo_image_surface_get_height(surface));
  const unsigned char* d = cairo_image_surface_get_data(surface);
  const int stride = cairo_image_surface_get_stride(surface);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      std::uint32_t px;
      std::memcpy(&px, d + std::size_t(y) * std::size_t(stride) + std::size_t(x) * 4, 4);
      const std::uint32_t a = px >> 24;
      auto un = [&](std::uint32_t v) { return std::uint8_t(a ? std::min<std::uint32_t>(255, (v * 255 + a / 2) / a) : 0); };
      img.set(x, y, {un((px >> 16) & 255), un((px >> 8) & 255), un(px & 255), std::uint8_t(a)});
    }
  return img;
}

class CairoImage {
public:
  explicit CairoImage(Image& img) : m_img(img) {
    m_surface = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, img.width, img.height);
    if (cairo_surface_status(m_surface) != CAIRO_STATUS_SUCCESS) throw std::runtime_error("cairo: cannot make a surface");
    cairo_surface_flush(m_surface);
    unsigned char* d = cairo_image_surface_get_data(m_surface);
    const int stride = cairo_image_surface_get_stride(m_surface);
    for (int y = 0; y < img.height; ++y)
      for (int x = 0; x < img.width; ++x) {
        const Rgba c = img.at(x, y);
        const std::uint32_t a = c.a;
        const std::uint32_t px = a << 24 | ((c.r * a + 127) / 255) << 16 | ((c.g * a + 127) / 255) << 8 | ((c.b * a + 127) / 255);
        std::memcpy(d + std::size_t(y) * std::size_t(stride) + std::size_t(x) * 4, &px, 4);
      }
    cairo_surface_mark_dirty(m_surface);
    m_cr = cairo_create(m_surface);
  }
  ~CairoImage() {
    cairo_destroy(m_cr);
    m_img = imageOf(m_surface);
    cairo_surface_destroy(m_surface);
  }
  CairoImage(const CairoImage&) = delete;
  CairoImage& operator=(const CairoImage&) = delete;
  cairo_t* cr() const { return m_cr; }

private:
  Image& m_img;
  cairo_surface_t* m_surface = nullptr;
  cairo_t* m_cr = nullptr;
};

}  // namespace glint::render
