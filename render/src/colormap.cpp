#include "glint/render/colormap.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace glint::render {

namespace {
Colour poly(const double (&c)[7][3], double t) {
  Colour out{};
  for (int k = 0; k < 3; ++k) {
    double v = c[6][k];
    for (int i = 5; i >= 0; --i) v = v * t + c[i][k];
    out[std::size_t(k)] = std::clamp(v, 0.0, 1.0);
  }
  return out;
}
constexpr double kViridis[7][3] = {{0.2777273272234177, 0.005407344544966578, 0.3340998053353061},
                                   {0.1050930431085774, 1.404613529898575, 1.384590162594685},
                                   {-0.3308618287255563, 0.214847559468213, 0.09509516302823659},
                                   {-4.634230498983486, -5.799100973351585, -19.33244095627987},
                                   {6.228269936347081, 14.17993336680509, 56.69055260068105},
                                   {4.776384997670288, -13.74514537774601, -65.35303263337234},
                                   {-5.435455855934631, 4.645852612178535, 26.3124352495832}};
constexpr double kInferno[7][3] = {{0.0002189403691192265, 0.001651004631001012, -0.01948089843709184},
                                   {0.1065134194856116, 0.5639564367884091, 3.932712388889277},
                                   {11.60249308247187, -3.972853965665698, -15.9423941062914},
                                   {-41.70399613139459, 17.43639888205313, 44.35414519872813},
                                   {77.162935699427, -33.40235894210092, -81.80730925738993},
                                   {-71.31942824499214, 32.62606426397723, 73.20951985803202},
                                   {25.13112622477341, -12.24266895238567, -23.07032500287172}};

// Moreland's diverging "cool to warm" map (K. Moreland, "Diverging Color Maps for Scientific
// Visualization", ISVC 2009): the two ends interpolated in his Msh space (polar CIELAB: M the
// distance from black, s the angle from the grey axis, h the hue), through a neutral grey
// of M = 88 at the middle, with his hue adjustment near the unsaturated midpoint. sRGB with
// the D65 white.
using Msh = std::array<double, 3>;
constexpr double kXn = 0.95047, kYn = 1.0, kZn = 1.08883;

Msh mshOf(const Colour& c) {
  auto lin = [](double v) { return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4); };
  const double r = lin(c[0]), g = lin(c[1]), b = lin(c[2]);
  const double X = 0.4124 * r + 0.3576 * g + 0.1805 * b, Y = 0.2126 * r + 0.7152 * g + 0.0722 * b,
               Z = 0.0193 * r + 0.1192 * g + 0.9505 * b;
  auto f = [](double t) { return t > 0.008856 ? std::cbrt(t) : 7.787 * t + 16.0 / 116; };
  const double L = 116 * f(Y / kYn) - 16, A = 500 * (f(X / kXn) - f(Y / kYn)), B = 200 * (f(Y / kYn) - f(Z / kZn));
  const double M = std::sqrt(L * L + A * A + B * B);
  return {M, M > 0 ? std::acos(std::clamp(L / M, -1.0, 1.0)) : 0, std::atan2(B, A)};
}

Colour colourOf(const Msh& m) {
  const double L = m[0] * std::cos(m[1]), A = m[0] * std::sin(m[1]) * std::cos(m[2]), B = m[0] * std::sin(m[1]) * std::sin(m[2]);
  auto finv = [](double t) { return t > 0.206893 ? t * t * t : (t - 16.0 / 116) / 7.787; };
  const double fy = (L + 16) / 116, X = kXn * finv(fy + A / 500), Y = kYn * finv(fy), Z = kZn * finv(fy - B / 200);
  const double r = 3.2406 * X - 1.5372 * Y - 0.4986 * Z, g = -0.9689 * X + 1.8758 * Y + 0.0415 * Z,
               b = 0.0557 * X - 0.2040 * Y + 1.0570 * Z;
  auto enc = [](double v) {
    v = std::clamp(v, 0.0, 1.0);
    return v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1 / 2.4) - 0.055;
  };
  return {enc(r), enc(g), enc(b)};
}

// The hue of the unsaturated end, turned away from the saturated one's (Moreland, Sec. 3.3).
double adjustHue(const Msh& sat, double mUnsat) {
  if (sat[0] >= mUnsat) return sat[2];
  const double spin = sat[1] * std::sqrt(mUnsat * mUnsat - sat[0] * sat[0]) / (sat[0] * std::sin(sat[1]));
  return sat[2] > -kPi / 3 ? sat[2] + spin : sat[2] - spin;
}

Colour coolWarm(double t) {
  static const Msh cool = mshOf({59 / 255.0, 76 / 255.0, 192 / 255.0}), warm = mshOf({180 / 255.0, 4 / 255.0, 38 / 255.0});
  Msh a = cool, b = warm;
  const double mid = std::max({a[0], b[0], 88.0});
  if (t < 0.5) {
    b = {mid, 0, 0}, t *= 2;
  } else {
    a = {mid, 0, 0}, t = 2 * t - 1;
  }
  if (a[1] < 0.05 && b[1] > 0.05) a[2] = adjustHue(b, a[0]);
  if (b[1] < 0.05 && a[1] > 0.05) b[2] = adjustHue(a, b[0]);
  return colourOf({(1 - t) * a[0] + t * b[0], (1 - t) * a[1] + t * b[1], (1 - t) * a[2] + t * b[2]});
}

}  // namespace

Colour colormap(Colormap map, double t) {
  t = std::clamp(t, 0.0, 1.0);
  switch (map) {
    case Colormap::Viridis: return poly(kViridis, t);
    case Colormap::Inferno: return poly(kInferno, t);
    case Colormap::Greys: return {1.0 - t, 1.0 - t, 1.0 - t};
    case Colormap::CoolWarm: return coolWarm(t);
  }
  return {0, 0, 0};
}

}  // namespace glint::render
