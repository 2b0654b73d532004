#pragma once
// Measured isotropic BRDFs: a table of f (1/sr) read from a file, evaluated by interpolation
// and importance-sampled by tabulated CDFs.
//
// Two file formats, chosen by the extension:
//  .binary  The MERL format (Matusik, Pfister, Brand & McMillan 2003, "A data-driven
//           reflectance model"; MERL's BRDFRead.cpp): three int32 dimensions 90, 90, 180,
//           then the red, green and blue tables of 90*90*180 doubles each, indexed
//           phi_d + 180 (theta_d + 90 theta_h) over the half/difference angles of
//           Rusinkiewicz (1998): theta_h = (i/90)^2 pi/2, theta_d = j pi/180, phi_d = k pi/180
//           at the lattice points, values scaled by 1/1500 (red), 1.15/1500 (green),
//           1.66/1500 (blue). glint reads the red channel, the near-infrared stand-in
//           closest to an IR LED's 850-950 nm. Negative values are MERL's "not measured"
//           (directions below the horizon): such lattice points are left out of the
//           interpolation. f(phi_d + pi) = f(phi_d) (reciprocity of an isotropic BRDF).
//  .csv     A header naming the columns theta_in, theta_out, phi_diff, brdf (any order),
//           angles in degrees, theta in [0, 90], phi_diff in [0, 180] (|phi_out - phi_in|
//           folded by the symmetry of an isotropic BRDF), brdf in 1/sr, >= 0; the rows form
//           a full grid (every combination of the distinct values of the three angle
//           columns, each exactly once, in any order). Outside the grid's range an angle
//           is clamped to the nearest grid value.
// Both are interpolated multilinearly: the CSV in (theta_in, theta_out, phi_diff), MERL in
// its index coordinates (90 sqrt(theta_h / (pi/2)), 180 theta_d / pi, 180 phi_d / pi).
//
// Sampling: for a band of incidence angles (24 bands of theta_in), a piecewise-constant
// density over (cos theta_out, phi_out - phi_in) cells (32 x 64), each cell weighted by the
// largest f cos(theta_out) the table takes at its corners and centre for the band's edge and
// middle incidence, mixed with a cosine lobe (weight 0.1) so that the density is positive
// wherever f can be: the estimator stays unbiased for any table, and the density is exactly
// what pdf() returns.
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "glint/optics/vec.h"

namespace glint::optics {

struct BrdfSample;

class MeasuredTable {
public:
  // Reads `path` by its extension (.binary or .csv); InputError naming the file (and the CSV
  // row) on anything malformed.
  static std::shared_ptr<const MeasuredTable> load(const std::string& path);
  static std::shared_ptr<const MeasuredTable> readMerl(const std::string& path);
  static std::shared_ptr<const MeasuredTable> readCsv(const std::string& path);

  double eval(const Vec3& wi, const Vec3& wo) const;  // 1/sr; 0 when either is below the horizon
  double pdf(const Vec3& wi, const Vec3& wo) const;   // solid-angle density of sample()
  std::optional<BrdfSample> sample(const Vec3& wi, double u1, double u2) const;

  const std::string& path() const { return m_path; }
  const char* format() const { return m_merl ? "merl" : "csv"; }
  // Directional albedo int f cos(theta_o) dwo at normal incidence, and its largest value over
  // the incidence angles 0, 5, ..., 85 degrees (by quadrature).
  double albedoNormal() const { return m_albedoNormal; }
  double albedoMax() const { return m_albedoMax; }
  std::size_t bytes() const;

  // One band of incidence angles: the table part of the sampling density over the
  // (cos theta_out, phi_out - phi_in) cells.
  struct Band {
    double eps = 1.0;             // weight of the cosine lobe (1 when the table is zero here)
    std::vector<double> rowCdf;   // kRows + 1
    std::vector<double> colCdf;   // kRows x (kCols + 1)
    std::vector<double> cellPdf;  // kRows x kCols: density per unit (cos theta, phi)
  };
  static constexpr int kBands = 24, kRows = 32, kCols = 64;
  static constexpr double kCosineMix = 0.1;

private:
  MeasuredTable() = default;
  double evalMerl(const Vec3& wi, const Vec3& wo) const;
  double evalGrid(double thetaIn, double thetaOut, double phiDiff) const;
  void buildSampler();
  void computeAlbedo();
  const Band& bandOf(const Vec3& wi) const;

  std::string m_path;
  bool m_merl = false;
  std::vector<float> m_merlRed;  // 90 * 90 * 180, scaled; < 0: not measured
  std::vector<double> m_axes[3];  // CSV: theta_in, theta_out, phi_diff (radians), ascending
  std::vector<double> m_grid;     // CSV: f at (i, j, k), index (i * n1 + j) * n2 + k
  std::vector<Band> m_bands;
  double m_albedoNormal = 0.0, m_albedoMax = 0.0;
};

// Writes f (the red channel; green and blue the same value, each divided by its MERL scale)
// at every MERL lattice point as a .binary file; -1 ("not measured") where the lattice
// direction pair has a direction below the horizon. For tests and for converting an analytic
// model to the measured path. Throws std::runtime_error naming the path when writing fails.
void writeMerl(const std::string& path, const std::function<double(const Vec3& wi, const Vec3& wo)>& f);

// The MERL lattice's direction pair (wi, wo) in the local frame (normal +z) for
// theta_h, theta_d, phi_d (radians), with the half vector in the x-z plane.
void merlDirections(double thetaH, double thetaD, double phiD, Vec3& wi, Vec3& wo);
// Half/difference angles of (wi, wo) (Rusinkiewicz 1998), phi_d in (-pi, pi].
void halfDiffAngles(const Vec3& wi, const Vec3& wo, double& thetaH, double& thetaD, double& phiD);

}  // namespace glint::optics
