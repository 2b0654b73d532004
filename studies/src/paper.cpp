#include <algorithm>
#include <array>
#include <chrono>
#include <cstdarg>
#include <cstdlib>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <Eigen/Eigenvalues>
#include <nlohmann/json.hpp>

#include "glint/studies/paper.h"

#include "glint/localizer/crlb.h"
#include "glint/localizer/hanebeck_classic.h"
#include "glint/localizer/layout.h"
#include "glint/localizer/triangle.h"
#include "glint/optics/noise.h"
#include "glint/optics/rng.h"
#include "glint/optics/streams.h"
#include "glint/raytrace/sweep.h"
#include "glint/render/plot.h"
#include "glint/scenes/scene_parser.h"
#include "glint/studies/files.h"
#include "glint/studies/layout_opt.h"
#include "glint/studies/pictures.h"
#include "glint/studies/sweep.h"

namespace glint::studies {

namespace {

using localizer::IntersectionCurve;
using localizer::Triangle;

// 000 Section V.B: F1..F4 in the xy plane (cm), the object at F5.
const Vec2 kF[4] = {{3, 2}, {9, 5}, {6, 10}, {2, 9}};
const Vec3 kF5(5, 4, 3);

Triangle paperTriangle(int i, int j, int k) {
  return *Triangle::make(kF[i], kF[j], kF[k], {i, j, k});
}

double rangeSum(int i, int j) {
  const Vec3 a(kF[i].x(), kF[i].y(), 0), b(kF[j].x(), kF[j].y(), 0);
  return (kF5 - a).norm() + (kF5 - b).norm();
}

// Table II's measurement vector (w1 = PQ, w2 = QS, w3 = PS) of a triangle.
Eigen::Vector3d tableIIw(const Triangle& t) {
  return Eigen::Vector3d(rangeSum(t.pqs[0], t.pqs[1]), rangeSum(t.pqs[1], t.pqs[2]), rangeSum(t.pqs[0], t.pqs[2]));
}

std::string mark(double computed, double printed, double tol) {
  return std::abs(computed - printed) <= tol ? "" : "  <-- differs from the print";
}

}  // namespace

void PaperOutput::printf(const char* fmt, ...) {
  va_list ap, ap2;
  va_start(ap, fmt);
  va_copy(ap2, ap);
  const int n = std::vsnprintf(nullptr, 0, fmt, ap);
  va_end(ap);
  if (n > 0) {
    std::string buf(std::size_t(n) + 1, '\0');
    std::vsnprintf(buf.data(), buf.size(), fmt, ap2);
    buf.resize(std::size_t(n));
    text += buf;
  }
  va_end(ap2);
}

PaperOutput paperTable1() {
  PaperOutput out;
  struct Printed { int i, j, k; const char* name; double theta, gamma, d1, d2; };
  const Printed rows[] = {{0, 1, 2, "F1F2F3", -1.9296, 2.2823, 1.8718, 0.79487},
                          {1, 2, 3, "F2F3F4", -0.51915, 1.4264, 2.82608, 0.75000},
                          {2, 3, 0, "F3F4F1", 1.2120, 1.6971, 2.5172, 1.8276},
                          {3, 0, 1, "F4F1F2", 2.6224, 2.7908, 1.4444, 0.66667}};
  out.printf("000 Table I recomputed from Definition 1 (P, Q, S counter-clockwise, Q at the largest angle)\n");
  out.printf("%-8s %-4s %12s %12s %12s %12s\n", "triangle", "PQS", "theta", "gamma", "d1", "d2");
  int differ = 0;
  for (const auto& r : rows) {
    const Triangle t = paperTriangle(r.i, r.j, r.k);
    std::string pqs;
    for (int v : t.pqs) pqs += std::to_string(v + 1);
    out.printf("%-8s F%s %12.6f %12.6f %12.6f %12.6f\n", r.name, pqs.c_str(), t.theta, t.gamma, t.d1, t.d2);
    out.printf("%-8s %-4s %12.5g %12.5g %12.6g %12.5g   (printed)\n", "", "", r.theta, r.gamma, r.d1, r.d2);
    for (auto [what, c, p] : {std::tuple{"theta", t.theta, r.theta}, std::tuple{"gamma", t.gamma, r.gamma},
                              std::tuple{"d1", t.d1, r.d1}, std::tuple{"d2", t.d2, r.d2}}) {
      // The print has 5 significant digits; 2.82608 is 65/23 = 2.826087 truncated.
      const double tol = 1e-4 * std::max(1.0, std::abs(p));
      if (std::abs(c - p) > tol) {
        out.printf("  %s %s: computed %.6g, printed %.6g%s\n", r.name, what, c, p, mark(c, p, tol).c_str());
        ++differ;
      }
    }
  }
  out.printf("Definition 1 as printed also asks (s x q)^T e_z > 0 with s = Q - P, q = P - S; for every\n"
              "counter-clockwise PQS this is -2 x area < 0, so the printed sign is reversed.\n");
  out.printf("%d value(s) differ from the print.\n", differ);
  return out;
}

PaperOutput paperFig5() {
  PaperOutput out;
  const Triangle t = paperTriangle(2, 3, 0);  // F3F4F1: P = F3, Q = F4, S = F1
  const Eigen::Vector3d w = tableIIw(t);
  const Vec3 f5p = t.toRestricted(kF5);
  out.printf("000 Fig. 5: triangle F3F4F1 (P = F3, Q = F4, S = F1), w = (F3F4, F1F4, F1F3) = (%.5g, %.5g, %.5g)\n",
              w[0], w[1], w[2]);
  out.printf("F5' = F5 in the restricted frame = (%.4g, %.4g, %.4g)   (printed (1.52, -0.690, 1.77))\n", f5p.x(),
              f5p.y(), f5p.z());
  out.printf("1/(2 gamma) = %.4g   (printed 0.295)\n", 1 / (2 * t.gamma));
  const double dw[3] = {-1.5, 0.0, 1.2};
  const char* printed[3] = {"[0.275; 0.560]", "[0.236; 0.854]", "[0.233; 2.14]"};
  auto interval = [&](int which, double delta) {
    Eigen::Vector3d wk = w;
    wk[which] += delta;
    const auto iu = localizer::spheroidCurve(t, wk).admissibleU();
    char b[64];
    if (iu) std::snprintf(b, sizeof b, "[%.3f; %.3f]", std::sqrt(iu->first), std::sqrt(iu->second));
    else std::snprintf(b, sizeof b, "none");
    return std::string(b);
  };
  out.printf("Admissible r-intervals (Lemma 4), as the caption says (w2 = F1F4, the QS pair, varied):\n");
  for (int k = 0; k < 3; ++k) out.printf("  w2 %+.1f: r in %s   printed %s\n", dw[k], interval(1, dw[k]).c_str(), printed[k]);
  out.printf("The printed intervals match varying w1 (= F3F4, the PQ pair) instead, in the reverse order:\n");
  const double dw1[3] = {1.2, 0.0, -1.5};
  for (int k = 0; k < 3; ++k) out.printf("  w1 %+.1f: r in %s   printed %s\n", dw1[k], interval(0, dw1[k]).c_str(), printed[k]);
  out.printf("Only the lower end 0.275 of the first interval is not reproduced (w1 + 1.2 gives 0.242; the lower\n"
              "end moves little with w1, from 0.236 at +0 to 0.244 at +1.5).\n");
  return out;
}

namespace {

// The figure of 000 Fig. 8 with first-order bounds. Derived here (the paper draws its
// boundaries without saying how): near w0, dp = J dw with J the 3x3 Jacobian of eq. 9's point
// (r fixed) in w, so sigma_min(J) |dw| <= |dp| <= sigma_max(J) |dw|. Beyond first order they
// are not strict (z = sqrt(z^2) is not Lipschitz where z -> 0); the share of points outside
// is printed.
void fig8Plot(const Triangle& t, const Eigen::Vector3d& w0, double u, const std::vector<std::int64_t>& hGrid,
              const std::vector<std::int64_t>& hNormal, std::size_t nb, double mMax, double pMax, const std::string& plotPath,
              PaperOutput& out) {
  auto pointOf = [&](const Eigen::Vector3d& w) {
    const IntersectionCurve c = localizer::spheroidCurve(t, w);
    return Vec3(c.x0 + c.x1 * u, c.y0 + c.y1 * u, std::sqrt(std::max(0.0, c.z2(u))));
  };
  Eigen::Matrix3d J;
  for (int k = 0; k < 3; ++k) {
    Eigen::Vector3d h = Eigen::Vector3d::Zero();
    h[k] = 1e-5;
    J.col(k) = (pointOf(w0 + h) - pointOf(w0 - h)) / 2e-5;
  }
  const Eigen::MatrixXd JtJ = J.transpose() * J;  // dynamic size: GCC 12 misreads the fixed-size SVD's storage
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(JtJ);
  const double smax = std::sqrt(es.eigenvalues()(2)), smin = std::sqrt(std::max(0.0, es.eigenvalues()(0)));
  auto outside = [&](const std::vector<std::int64_t>& h) {
    std::int64_t outsideCount = 0, all = 0;
    for (std::size_t i = 0; i < nb; ++i)
      for (std::size_t j = 0; j < nb; ++j) {
        const double meLo = mMax * double(i) / double(nb), meHi = mMax * double(i + 1) / double(nb);
        const double peLo = pMax * double(j) / double(nb), peHi = pMax * double(j + 1) / double(nb);
        all += h[i * nb + j];
        if (peLo > smax * meHi || peHi < smin * meLo) outsideCount += h[i * nb + j];
      }
    return all ? double(outsideCount) / double(all) : 0.0;
  };
  render::Figure f(1600, 760);
  for (int panel = 0; panel < 2; ++panel) {
    const auto& h = panel == 0 ? hGrid : hNormal;
    auto& a = f.axes(0.5 * panel, 0.06, 0.5, 0.94, true);
    render::Grid2 g;
    g.nx = g.ny = int(nb);
    g.x0 = 0, g.x1 = mMax, g.y0 = 0, g.y1 = pMax;
    double mx = 0;
    for (std::size_t j = 0; j < nb; ++j)
      for (std::size_t i = 0; i < nb; ++i) {
        g.v.push_back(double(h[i * nb + j]));
        mx = std::max(mx, double(h[i * nb + j]));
      }
    a.limits(0, mMax, 0, pMax);
    a.heatmap(g, render::Colormap::Greys, 0, std::max(1.0, mx), "count per bin (linear)");
    a.line({0, mMax}, {0, smax * mMax}, {0.85, 0.1, 0.1}, 1.8, "sigma_max(J) |dw|");
    a.line({0, mMax}, {0, smin * mMax}, {0.1, 0.3, 0.9}, 1.8, "sigma_min(J) |dw|", true);
    a.labels("measurement error |w - w0|", "position error |p - F5'| (restricted frame)");
    a.title(panel == 0 ? "equidistant grid +-8 (admissible only)" : "normal N(0, 2^2) draws (admissible only)");
    a.legendCorner(1);
    out.printf("fig8 %s: %.2f %% of the admissible points lie outside the first-order bounds\n",
                panel == 0 ? "grid" : "normal", 100 * outside(h));
  }
  out.printf("first-order bounds: sigma_min(J) = %.4g, sigma_max(J) = %.4g (position error per unit measurement error)\n",
              smin, smax);
  f.title("000 Fig. 8 redone: measurement error vs position error, triangle F3F4F1");
  out.files.push_back({plotPath, f.encode(plotFormatFor("--plot", plotPath))});
  out.figures.push_back(std::move(f));
  out.printf("plot -> %s\n", plotPath.c_str());
}

}  // namespace

PaperOutput paperFig8(const std::string& outDir, std::uint64_t seed, bool printedTruth, const std::string& plotPath) {
  if (!plotPath.empty()) plotFormatFor("--plot", plotPath);
  PaperOutput out;
  const Triangle t = paperTriangle(2, 3, 0);
  // The exact range sums, or the 5-digit values the paper prints (13.340, 10.681, 10.905).
  const Eigen::Vector3d w0 = printedTruth ? Eigen::Vector3d(13.340, 10.681, 10.905) : tableIIw(t);
  const double r = 1 / (2 * t.gamma), u = r * r;
  const Vec3 truth = t.toRestricted(kF5);
  const int steps = 121;
  const double half = 8.0;
  const std::size_t nb = 100;
  const double mMax = half * std::sqrt(3.0) * 1.0001;
  const double pMax = 12.0;
  std::vector<std::int64_t> hGrid(nb * nb, 0), hNormal(nb * nb, 0);
  auto bin = [&](std::vector<std::int64_t>& h, double me, double pe) {
    const auto i = std::min(nb - 1, static_cast<std::size_t>(me / mMax * double(nb)));
    const auto j = std::min(nb - 1, static_cast<std::size_t>(pe / pMax * double(nb)));
    h[i * nb + j] += 1;
  };
  // Evaluate eq. 9 for one measurement vector; true when z is real.
  auto eval = [&](const Eigen::Vector3d& w, std::vector<std::int64_t>& h) {
    const IntersectionCurve c = localizer::spheroidCurve(t, w);
    const double z2 = c.z2(u);
    if (!(z2 >= 0)) return false;
    const Vec3 p(c.x0 + c.x1 * u, c.y0 + c.y1 * u, std::sqrt(z2));
    bin(h, (w - w0).norm(), (p - truth).norm());
    return true;
  };
  const auto t0 = std::chrono::steady_clock::now();
  std::int64_t admGrid = 0;
  for (int a = 0; a < steps; ++a)
    for (int b = 0; b < steps; ++b)
      for (int c = 0; c < steps; ++c) {
        const Eigen::Vector3d d(-half + 2 * half * a / (steps - 1), -half + 2 * half * b / (steps - 1),
                                -half + 2 * half * c / (steps - 1));
        admGrid += eval(w0 + d, hGrid);
      }
  const double secGrid = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  optics::Rng rng(seed, 0, 0);
  auto gauss = [&]() { return optics::sampleStandardNormal(rng); };
  std::int64_t admNormal = 0;
  const std::int64_t total = std::int64_t(steps) * steps * steps;
  for (std::int64_t k = 0; k < total; ++k) {
    const Eigen::Vector3d d(2 * gauss(), 2 * gauss(), 2 * gauss());
    admNormal += eval(w0 + d, hNormal);
  }
  out.printf("000 Fig. 8: triangle F3F4F1, true measurement (%.15g, %.15g, %.15g)%s, r = 1/(2 gamma) = %.4g\n", w0[0],
              w0[1], w0[2], printedTruth ? " (as printed)" : " (exact)", r);
  out.printf("grid of 121^3 = %lld measurements, +-8 around the truth: %lld admissible (printed 311,405), "
              "%.3f s for the eq. 9 evaluations\n",
              static_cast<long long>(total), static_cast<long long>(admGrid), secGrid);
  out.printf("121^3 draws N(0, 2^2) per component (seed %llu): %lld admissible (printed 832,509)\n",
              static_cast<unsigned long long>(seed), static_cast<long long>(admNormal));
  if (!outDir.empty()) {
    namespace fs = std::filesystem;
    out.files.push_back({(fs::path(outDir) / "fig8_grid.npy").string(), npyBytes({nb, nb}, hGrid.data())});
    out.files.push_back({(fs::path(outDir) / "fig8_normal.npy").string(), npyBytes({nb, nb}, hNormal.data())});
    nlohmann::ordered_json j;
    j["description"] = "000 Fig. 8: 2-D histograms of counts; axis 0 = measurement error |w - w0|, axis 1 = position "
                       "error |p - F5'| (restricted frame, cm / gamma)";
    j["measurement_error_edges"] = {0.0, mMax, nb};
    j["position_error_edges"] = {0.0, pMax, nb};
    j["grid_admissible"] = admGrid;
    j["normal_admissible"] = admNormal;
    j["total"] = total;
    j["seed"] = seed;
    out.files.push_back({(fs::path(outDir) / "fig8.json").string(), j.dump(2) + "\n"});
    out.printf("histograms -> %s/fig8_grid.npy, fig8_normal.npy, fig8.json\n", outDir.c_str());
  }
  if (!plotPath.empty()) fig8Plot(t, w0, u, hGrid, hNormal, nb, mMax, pMax, plotPath, out);
  return out;
}

// 000 Fig. 11 redone with glint's physics: iso-intensity curves of eq. 1 (left) and of a
// cosine emitter and receiver at y = -1 and y = 1 (cm) with a reflecting disc of radius 1
// facing the sensor plane, ray-traced (right), over the plane x = 0. Each map is normalised
// to its largest value in the window and contoured at the same relative levels 2^-k/2.
PaperOutput paperFig11(const std::string& plotPath, int ny, int nz, std::int64_t samples, const std::string& material, int threads,
                       const ProgressFn& progress) {
  const render::PlotFormat format = plotFormatFor("--plot", plotPath);
  PaperOutput out;
  std::string mat = material == "mirror" ? "model = \"mirror\"\nreflectance = 1.0\n"
                  : material == "phong"  ? "model = \"phong\"\nreflectance = 1.0\nexponent = 20.0\n"
                                         : "model = \"lambert\"\nreflectance = 1.0\n";
  char grid[256];
  std::snprintf(grid, sizeof grid, "grid = { min = [0.0, -3.0, 0.25], max = [0.0, 3.0, 4.0], steps = [1, %d, %d] }\n", ny, nz);
  const std::string text = std::string("units = \"cm\"\n[emitter]\nintensity = 1.0\nexponent = 1.0\ncutoff_deg = 90.0\n") +
                           "[receiver]\narea = 0.01\nexponent = 1.0\ncutoff_deg = 90.0\nresponsivity = 1.0\n" +
                           "[[sensors]]\nname = \"E\"\nposition = [0.0, -1.0, 0.0]\n" +
                           "[[sensors]]\nname = \"R\"\nposition = [0.0, 1.0, 0.0]\n" +
                           // Scene files need three sensors; X is far off the figure's plane and
                           // only pair E -> R is drawn.
                           "[[sensors]]\nname = \"X\"\nposition = [30.0, 0.0, 0.0]\n" +
                           "[object]\nshape = \"disc\"\nradius = 1.0\nposition = [0.0, 0.0, 2.0]\n" + "[material]\n" + mat +
                           "[positions]\n" + grid + "[simulation]\nmodel = \"raytrace\"\nsamples = " +
                           std::to_string(samples) + "\nmax_bounces = 1\nseed = 1\n";
  const scenes::SceneDesc d = scenes::parseSceneString(text, "fig11 (built in)");
  const SweepPowers rt = tracePositions(d, d.positions, 0, samples, threads, progress);
  render::Grid2 simple, traced;
  for (auto* g : {&simple, &traced}) g->nx = ny, g->ny = nz, g->x0 = -3 - 3.0 / (ny - 1), g->x1 = 3 + 3.0 / (ny - 1),
                                     g->y0 = 0.25 - 1.875 / (nz - 1), g->y1 = 4 + 1.875 / (nz - 1);
  double ms = 0, mt = 0, relErr = 0;
  for (std::size_t i = 0; i < d.positions.size(); ++i) {
    const Vec3 p = d.positions.at(i);
    simple.v.push_back(raytrace::idealPower(d, optics::IdealModel::Sum, p, 0, 1));
    traced.v.push_back(rt.power(Eigen::Index(i), 1));  // emitter E (0) -> receiver R (1)
    ms = std::max(ms, simple.v.back()), mt = std::max(mt, traced.v.back());
    if (rt.power(Eigen::Index(i), 1) > 0) relErr = std::max(relErr, rt.stderr_(Eigen::Index(i), 1) / rt.power(Eigen::Index(i), 1));
  }
  for (double& v : simple.v) v = v > 0 ? std::log2(v / ms) : std::nan("");
  for (double& v : traced.v) v = v > 0 ? std::log2(v / mt) : std::nan("");
  std::vector<double> levels;
  for (int k = 1; k <= 16; ++k) levels.push_back(-0.5 * k);
  render::Figure f(1600, 720);
  for (int panel = 0; panel < 2; ++panel) {
    auto& a = f.axes(0.5 * panel, 0.07, 0.5, 0.93);
    a.limits(-3, 3, 0, 4.2, true);
    a.contour(panel == 0 ? simple : traced, levels, panel == 0 ? render::Colour{0.1, 0.3, 0.8} : render::Colour{0.8, 0.2, 0.1}, 1.5);
    a.points({-1}, {0}, render::Marker::Circle, render::kEmitterColour, 11, "emitter (0, -1)");
    a.points({1}, {0}, render::Marker::Square, render::kReceiverColour, 11, "receiver (0, 1)");
    a.labels("y (cm)", "height z of the disc centre (cm)");
    a.title(panel == 0 ? "simple model (eq. 1)" : "cos emitter and receiver, disc r = 1 (" + material + "), ray-traced");
    a.legendCorner(1);
  }
  f.title("000 Fig. 11 redone: iso-intensity curves, levels 2^(-k/2) of each map's maximum");
  out.files.push_back({plotPath, f.encode(format)});
  out.figures.push_back(std::move(f));
  out.printf("000 Fig. 11: %d x %d positions, %lld samples per emitter, %s disc; largest relative stderr %.3g\nplot -> %s\n",
              ny, nz, static_cast<long long>(samples), material.c_str(), relErr, plotPath.c_str());
  return out;
}

// 001 Section 4: five receivers, a point reflector at [500, 3000, 0], the source at the origin,
// S = k diag(100, 5, 5, 500, 5), errors uniform inside the ellipsoid Sigma^T S^-1 Sigma <= 1.
PaperOutput paperHanebeck(int trials, std::uint64_t seed) {
  PaperOutput out;
  Eigen::MatrixXd C(5, 2);
  C << -300, 300, -150, 200, 0, 300, 150, 200, 300, 300;
  const Eigen::Vector2d psi(500, 3000);
  Eigen::VectorXd R(5);
  for (int i = 0; i < 5; ++i) R(i) = psi.norm() + (psi - C.row(i).transpose()).norm();
  out.printf("001 Section 4: receivers C1..C5 = (-300,300) (-150,200) (0,300) (150,200) (300,300), reflector (500, 3000),\n"
              "%d trials per k, errors uniform in the ellipsoid S = k diag(100, 5, 5, 500, 5) (seed %llu)\n",
              trials, static_cast<unsigned long long>(seed));
  out.printf("%6s %16s %16s %14s %14s\n", "k", "unweighted RMS", "weighted RMS", "inside Omega", "d_point ok");
  for (double k : {0.5, 2.0, 10.0, 50.0}) {
    Eigen::MatrixXd S = Eigen::MatrixXd::Zero(5, 5);
    const double diag[5] = {100, 5, 5, 500, 5};
    for (int i = 0; i < 5; ++i) S(i, i) = k * diag[i];
    // Omega for perfect observations: centred on the truth, d_point = 1.
    const auto perfect = localizer::hanebeckPoint(C, R, S, true);
    const Eigen::Matrix2d SpsiInv = Eigen::Matrix2d(perfect.Spsi).inverse();
    optics::Rng rng(seed, static_cast<std::uint64_t>(k * double(optics::streams::kHanebeckTrialStride)), 0);
    auto gauss = [&]() { return optics::sampleStandardNormal(rng); };
    double sseU = 0, sseW = 0;
    int inside = 0, valid = 0, n = 0;
    for (int t = 0; t < trials; ++t) {
      Eigen::VectorXd x(5);
      for (int i = 0; i < 5; ++i) x(i) = gauss();
      x *= std::pow(rng.uniform(), 1.0 / 5) / x.norm();
      Eigen::VectorXd Rn = R;
      for (int i = 0; i < 5; ++i) Rn(i) += std::sqrt(S(i, i)) * x(i);
      const auto u = localizer::hanebeckPoint(C, Rn, S, false);
      const auto w = localizer::hanebeckPoint(C, Rn, S, true);
      if (!u.ok || !w.ok) continue;
      ++n;
      sseU += (Eigen::Vector2d(u.psi) - psi).squaredNorm();
      sseW += (Eigen::Vector2d(w.psi) - psi).squaredNorm();
      const Eigen::Vector2d dpsi = Eigen::Vector2d(w.psi) - psi;
      inside += dpsi.dot(SpsiInv * dpsi) <= 1.0;
      valid += w.d > 0 && w.d <= 1;
    }
    out.printf("%6.1f %16.4g %16.4g %13.2f%% %13.2f%%\n", k, std::sqrt(sseU / n), std::sqrt(sseW / n),
                100.0 * inside / n, 100.0 * valid / n);
  }
  return out;
}


// 000 Fig. 10 (Section IX.C): three layouts, their circumcentres, and at the point
// (4, 3.5, 2) cm the intersection curves' pairwise angles and the CRLB (sum model, gain
// unknown, 1 % noise). Layout 3 is glint's choice with a larger centre quadrilateral.
PaperOutput paperFig10(const std::string& outDir, const std::string& plotPath) {
  if (!plotPath.empty()) plotFormatFor("--plot", plotPath);
  PaperOutput out;
  struct Layout {
    const char* name;
    std::array<Vec2, 4> s;
  };
  const Layout layouts[] = {{"Fig. 3 layout", {Vec2(3, 2), Vec2(9, 5), Vec2(6, 10), Vec2(2, 9)}},
                            {"F2 moved to (9, 1)", {Vec2(3, 2), Vec2(9, 1), Vec2(6, 10), Vec2(2, 9)}},
                            {"glint's choice", {Vec2(2, 2), Vec2(10, 1), Vec2(8, 8), Vec2(0, 9)}}};
  const Vec3 p(0.04, 0.035, 0.02);
  nlohmann::ordered_json js = nlohmann::ordered_json::array();
  out.printf("000 Fig. 10 at (4, 3.5, 2) cm: circumcentres of the triangles (n-1, n, n+1), the angles between the four\n"
              "intersection curves, and the CRLB (sum model, gain unknown, 1 %% noise)\n");
  for (const auto& L : layouts) {
    std::array<Vec2, 4> sm;
    for (int n = 0; n < 4; ++n) sm[std::size_t(n)] = L.s[std::size_t(n)] / 100.0;
    const auto centres = *localizer::quadrilateralCentres(sm);
    double area = 0;
    for (int n = 0; n < 4; ++n) {
      const Vec2 &a = centres[std::size_t(n)], &b = centres[std::size_t((n + 1) % 4)];
      area += a.x() * b.y() - b.x() * a.y();
    }
    area = std::abs(area) / 2;
    std::vector<Vec3> tangents;
    for (int n = 0; n < 4; ++n) {
      auto at = [&](int k) { const Vec2& v = sm[std::size_t((k + 4) % 4)]; return Vec3(v.x(), v.y(), 0); };
      tangents.push_back(localizer::curveTangent(at(n - 1), at(n), at(n + 1), p));
    }
    std::vector<double> ang;
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j) ang.push_back(localizer::curveAngle(tangents[std::size_t(i)], tangents[std::size_t(j)]) * 180 / M_PI);
    localizer::Array a;
    for (int n = 0; n < 4; ++n) {
      a.names.push_back("F" + std::to_string(n + 1));
      a.emitters.emplace_back(sm[std::size_t(n)].x(), sm[std::size_t(n)].y(), 0);
      a.receivers.push_back(a.emitters.back());
    }
    localizer::NoiseModel noise;
    noise.rel = 0.01;
    const auto c = localizer::cramerRao(a, p, localizer::ForwardModel::Sum, 1.0, noise, true);
    const double mn = *std::min_element(ang.begin(), ang.end());
    double mean = 0;
    for (double v : ang) mean += v / double(ang.size());
    out.printf("\n%s: sensors", L.name);
    for (const auto& v : L.s) out.printf(" (%g, %g)", v.x(), v.y());
    out.printf("\n  centres (cm):");
    for (const auto& v : centres) out.printf(" (%.3f, %.3f)", 100 * v.x(), 100 * v.y());
    out.printf("\n  centre quadrilateral area %.4g cm^2, coincidence %.4g\n", area * 1e4,
                localizer::centreCoincidence({sm.begin(), sm.end()}));
    out.printf("  curve angles (deg):");
    for (double v : ang) out.printf(" %.3f", v);
    out.printf("\n  smallest %.3f, mean %.3f; CRLB sqrt(trace) %.4g mm (%s)\n", mn, mean, c.ok ? 1e3 * c.sqrtTrace : NAN,
                c.ok ? "ok" : "singular");
    js.push_back({{"layout", L.name},
                  {"sensors_cm", {{L.s[0].x(), L.s[0].y()}, {L.s[1].x(), L.s[1].y()}, {L.s[2].x(), L.s[2].y()}, {L.s[3].x(), L.s[3].y()}}},
                  {"centre_area_cm2", area * 1e4},
                  {"curve_angles_deg", ang},
                  {"min_curve_angle_deg", mn},
                  {"mean_curve_angle_deg", mean},
                  {"crlb_sqrt_trace_m", c.ok ? nlohmann::ordered_json(c.sqrtTrace) : nlohmann::ordered_json(nullptr)}});
  }
  if (!outDir.empty()) out.files.push_back({(std::filesystem::path(outDir) / "fig10.json").string(), js.dump(2) + "\n"});
  if (!plotPath.empty()) {
    std::vector<LayoutPanel> panels;
    for (const auto& L : layouts) {
      LayoutPanel lp;
      lp.title = L.name;
      for (int n = 0; n < 4; ++n) lp.sensors.push_back(L.s[std::size_t(n)] / 100.0), lp.names.push_back("F" + std::to_string(n + 1));
      lp.point = p;
      panels.push_back(lp);
    }
    render::Figure f = layoutPlot(panels, 0.01, "cm", 1800, 700);
    out.files.push_back({plotPath, f.encode(plotFormatFor("--plot", plotPath))});
    out.figures.push_back(std::move(f));
    out.printf("plot -> %s\n", plotPath.c_str());
  }
  return out;
}

// 004 Section III: three receivers in the triangle V1 V2 V3 minimising the largest
// uncertainty area S (eq. 6, pairs AB and BC, Delta t = 1) over the triangle's interior, by
// the layout optimiser; 004 proves the corners optimal.
PaperOutput paperEbrahimian(std::uint64_t seed, int restarts, int N) {
  PaperOutput out;
  const Polygon tri{{Vec2(0, 0), Vec2(10, 0), Vec2(4, 8)}};
  std::vector<Vec2> pts;
  // Interior points at barycentric steps of 1/N (the corners and edges themselves excluded).
  for (int i = 1; i < N; ++i)
    for (int j = 1; i + j < N; ++j) pts.push_back(tri.v[0] + double(i) / N * (tri.v[1] - tri.v[0]) + double(j) / N * (tri.v[2] - tri.v[0]));
  const LayoutObjectiveFn worstS = [&](const std::vector<Vec2>& s) {
    double w = 0;
    for (const auto& x : pts) w = std::max(w, std::min(localizer::tdoaUncertaintyArea(s[0], s[1], s[2], x), 1e12));
    return w;
  };
  // The optimiser sees ln(worst S): the same minimiser, without the spikes of S along the
  // baseline extensions (where S is unbounded) swamping the steps.
  const LayoutObjectiveFn logWorstS = [&](const std::vector<Vec2>& s) { return std::log(worstS(s)); };
  OptimizeOptions o;
  o.seed = seed;
  o.restarts = restarts;
  o.maxEvaluations = 2000;
  o.globalEvaluations = 20000;
  o.minSpacing = 0.1;
  // Start: the three points halfway between the centroid and the corners.
  const Vec2 g = (tri.v[0] + tri.v[1] + tri.v[2]) / 3;
  const std::vector<Vec2> start = {0.5 * (g + tri.v[0]), 0.5 * (g + tri.v[1]), 0.5 * (g + tri.v[2])};
  OptimizeResult r = optimizeLayout(start, tri, logWorstS, o);
  r.objective = std::exp(r.objective), r.initialObjective = std::exp(r.initialObjective);
  std::vector<Vec2> corners = tri.v;
  const double atCorners = std::min({worstS({corners[0], corners[1], corners[2]}), worstS({corners[1], corners[0], corners[2]}),
                                     worstS({corners[0], corners[2], corners[1]})});
  out.printf("004 Section III: three receivers in the triangle (0, 0), (10, 0), (4, 8); criterion: the largest uncertainty\n"
              "area S of eq. 6 over %zu interior points (steps of 1/N of the edges); NLopt ISRES, then COBYLA from it, from a central layout\n"
              "and from %d random ones (seed %llu)\n",
              pts.size(), restarts, static_cast<unsigned long long>(seed));
  out.printf("start  worst S %.6g\noptimum worst S %.6g (receivers at the corners: %.6g)\n", r.initialObjective, r.objective, atCorners);
  for (int k = 0; k < 3; ++k) {
    double best = 1e300;
    int which = 0;
    for (int c = 0; c < 3; ++c)
      if ((r.best[std::size_t(k)] - corners[std::size_t(c)]).norm() < best) best = (r.best[std::size_t(k)] - corners[std::size_t(c)]).norm(), which = c;
    out.printf("receiver %c at (%.5f, %.5f): nearest corner V%d at distance %.3g (%.3g grid steps)\n", 'A' + k, r.best[std::size_t(k)].x(),
                r.best[std::size_t(k)].y(), which + 1, best, best / (10.0 / N));
  }
  return out;
}
}  // namespace glint::studies
