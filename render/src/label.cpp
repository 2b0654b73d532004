#include "label.h"

#include <cairo.h>

#include <algorithm>

#include "cairo_image.h"

namespace glint::render {

void drawLabels(Image& img, const std::vector<Label>& labels, const std::vector<std::pair<std::string, Colour>>& legend,
                double font) {
  CairoImage ci(img);
  cairo_t* cr = ci.cr();
  cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_BOLD);
  for (const auto& l : labels) {
    cairo_set_font_size(cr, l.size);
    cairo_move_to(cr, l.x, l.y);
    cairo_text_path(cr, l.text.c_str());
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_set_line_width(cr, l.size / 5);
    cairo_stroke_preserve(cr);
    cairo_set_source_rgb(cr, l.colour[0], l.colour[1], l.colour[2]);
    cairo_fill(cr);
  }
  if (!legend.empty()) {
    cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, font);
    double w = 0;
    for (const auto& [t, c] : legend) {
      cairo_text_extents_t e;
      cairo_text_extents(cr, t.c_str(), &e);
      w = std::max(w, e.x_advance);
    }
    const double pad = font * 0.6, lh = font * 1.4;
    cairo_rectangle(cr, pad, pad, w + 3.5 * pad + font, lh * double(legend.size()) + pad);
    cairo_set_source_rgba(cr, 1, 1, 1, 0.85);
    cairo_fill_preserve(cr);
    cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
    cairo_set_line_width(cr, 1);
    cairo_stroke(cr);
    for (std::size_t k = 0; k < legend.size(); ++k) {
      const double y = pad + lh * (double(k) + 0.5) + pad / 2;
      cairo_set_source_rgb(cr, legend[k].second[0], legend[k].second[1], legend[k].second[2]);
      cairo_rectangle(cr, 2 * pad, y - font / 2, font, font);
      cairo_fill(cr);
      cairo_set_source_rgb(cr, 0.05, 0.05, 0.05);
      cairo_move_to(cr, 2.5 * pad + font, y + font * 0.35);
      cairo_show_text(cr, legend[k].first.c_str());
    }
  }
}

}  // namespace glint::render
