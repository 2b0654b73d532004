// Images and PNG files (render/image.h): round trip, stable bytes, SSAA box filter, colour maps.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include "glint/render/colormap.h"
#include "glint/render/image.h"

using namespace glint::render;
namespace fs = std::filesystem;

namespace {
std::string bytesOf(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}
}  // namespace

TEST(Image, PngRoundTripKeepsEveryPixelAndTheBytesAreStable) {
  Image img(37, 23);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) img.set(x, y, {std::uint8_t(x * 7), std::uint8_t(y * 11), std::uint8_t(x ^ y), 255});
  const fs::path a = fs::temp_directory_path() / "glint_test_image_a.png", b = fs::temp_directory_path() / "glint_test_image_b.png";
  std::ofstream(a.string(), std::ios::binary) << pngBytes(img);
  std::ofstream(b.string(), std::ios::binary) << pngBytes(img);
  EXPECT_EQ(bytesOf(a), bytesOf(b));
  const Image back = readPng(a.string());
  ASSERT_EQ(back.width, 37);
  ASSERT_EQ(back.height, 23);
  EXPECT_EQ(back.rgba, img.rgba);
  // A translucent pixel makes the file RGBA; it survives too.
  img.set(3, 4, {1, 2, 3, 100});
  std::ofstream(a.string(), std::ios::binary) << pngBytes(img);
  EXPECT_EQ(readPng(a.string()).at(3, 4), (Rgba{1, 2, 3, 100}));
}

TEST(Image, GreyImagesAreWrittenAsGreyPngs) {
  Image img(5, 4);
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 5; ++x) img.set(x, y, {std::uint8_t(40 * x + y), std::uint8_t(40 * x + y), std::uint8_t(40 * x + y), 255});
  const fs::path p = fs::temp_directory_path() / "glint_test_image_grey.png";
  std::ofstream(p.string(), std::ios::binary) << pngBytes(img);
  const std::string bytes = bytesOf(p);
  ASSERT_GT(bytes.size(), 26u);
  EXPECT_EQ(int(bytes[25]), 0);  // IHDR colour type 0: grey
  EXPECT_EQ(readPng(p.string()).rgba, img.rgba);
  img.set(0, 0, {1, 2, 3, 255});
  std::ofstream(p.string(), std::ios::binary) << pngBytes(img);
  EXPECT_EQ(int(bytesOf(p)[25]), 2);  // RGB
}

TEST(Image, DownsampleIsTheRoundedBoxMean) {
  Image big(4, 2, {0, 0, 0, 255});
  big.set(0, 0, {255, 0, 0, 255});
  big.set(1, 1, {0, 255, 1, 255});
  const Image s = downsample(big, 2);
  ASSERT_EQ(s.width, 2);
  ASSERT_EQ(s.height, 1);
  EXPECT_EQ(s.at(0, 0), (Rgba{64, 64, 0, 255}));  // (255 + 2) / 4 rounds to 64; 1/4 rounds to 0
  EXPECT_EQ(s.at(1, 0), (Rgba{0, 0, 0, 255}));
  EXPECT_THROW(downsample(Image(3, 2), 2), std::invalid_argument);
}

TEST(Image, UniformAndDistinctColours) {
  Image img(10, 10);
  EXPECT_TRUE(img.uniform());
  EXPECT_EQ(img.distinctColours(), 1u);
  img.set(9, 9, {0, 0, 0, 255});
  EXPECT_FALSE(img.uniform());
  EXPECT_EQ(img.distinctColours(), 2u);
}

TEST(Colormap, ViridisAndInfernoEndsMatchMatplotlib) {
  // matplotlib's tables: viridis(0) = (0.267, 0.005, 0.329), viridis(1) = (0.993, 0.906, 0.144),
  // inferno(0) = (0.001, 0.000, 0.014), inferno(1) = (0.988, 1.000, 0.645).
  const Colour v0 = colormap(Colormap::Viridis, 0), v1 = colormap(Colormap::Viridis, 1);
  const Colour i0 = colormap(Colormap::Inferno, 0), i1 = colormap(Colormap::Inferno, 1);
  const Colour ev0{0.267, 0.005, 0.329}, ev1{0.993, 0.906, 0.144}, ei0{0.001, 0.000, 0.014}, ei1{0.988, 1.000, 0.645};
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(v0[k], ev0[k], 0.015);
    EXPECT_NEAR(v1[k], ev1[k], 0.015);
    EXPECT_NEAR(i0[k], ei0[k], 0.025);
    EXPECT_NEAR(i1[k], ei1[k], 0.025);
  }
  // Viridis is monotone in lightness (here: in the channel sum, a proxy).
  double last = -1;
  for (int k = 0; k <= 20; ++k) {
    const Colour c = colormap(Colormap::Viridis, k / 20.0);
    const double l = 0.3 * c[0] + 0.59 * c[1] + 0.11 * c[2];
    EXPECT_GT(l, last);
    last = l;
  }
  EXPECT_EQ(colormap(Colormap::Greys, 0), (Colour{1, 1, 1}));
  EXPECT_EQ(colormap(Colormap::Greys, 2), (Colour{0, 0, 0}));  // clamped
}

TEST(Colormap, CoolWarmIsMorelandsDivergingMap) {
  // Moreland's published table (CoolWarmFloat33): t = 0, 0.25, 0.5, 0.75, 1.
  const std::pair<double, Colour> table[] = {{0.0, {0.2298, 0.2987, 0.7537}},
                                             {0.25, {0.5530, 0.6889, 0.9954}},
                                             {0.5, {0.8654, 0.8654, 0.8654}},
                                             {0.75, {0.9589, 0.6028, 0.4805}},
                                             {1.0, {0.7057, 0.0156, 0.1502}}};
  for (const auto& [t, want] : table) {
    const Colour c = colormap(Colormap::CoolWarm, t);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(c[k], want[k], 0.006) << "t = " << t << ", channel " << k;
  }
  // Diverging: the lightness (CIE L* of the sRGB colour) rises to the neutral middle and falls
  // again, symmetric about t = 1/2 within 2 L* units.
  auto lstar = [](const Colour& c) {
    auto lin = [](double v) { return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4); };
    const double Y = 0.2126 * lin(c[0]) + 0.7152 * lin(c[1]) + 0.0722 * lin(c[2]);
    return Y > 0.008856 ? 116 * std::cbrt(Y) - 16 : 903.3 * Y;
  };
  double last = -1;
  for (int k = 0; k <= 20; ++k) {
    const double L = lstar(colormap(Colormap::CoolWarm, k / 40.0));
    EXPECT_GT(L, last);
    last = L;
    EXPECT_NEAR(L, lstar(colormap(Colormap::CoolWarm, 1 - k / 40.0)), 2.0) << k;
  }
}
