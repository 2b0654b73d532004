// glint paper table1 | fig5 | fig8: 000's own numbers, recomputed from its equations, with
// the places where the computation disagrees with the print marked.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "common.h"
#include "glint/localizer/hanebeck_classic.h"
#include "glint/localizer/triangle.h"
#include "glint/optics/noise.h"
#include "glint/optics/rng.h"
#include "npy.h"

namespace glint::app {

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

int table1() {
  struct Printed { int i, j, k; const char* name; double theta, gamma, d1, d2; };
  const Printed rows[] = {{0, 1, 2, "F1F2F3", -1.9296, 2.2823, 1.8718, 0.79487},
                          {1, 2, 3, "F2F3F4", -0.51915, 1.4264, 2.82608, 0.75000},
                          {2, 3, 0, "F3F4F1", 1.2120, 1.6971, 2.5172, 1.8276},
                          {3, 0, 1, "F4F1F2", 2.6224, 2.7908, 1.4444, 0.66667}};
  std::printf("000 Table I recomputed from Definition 1 (P, Q, S counter-clockwise, Q at the largest angle)\n");
  std::printf("%-8s %-4s %12s %12s %12s %12s\n", "triangle", "PQS", "theta", "gamma", "d1", "d2");
  int differ = 0;
  for (const auto& r : rows) {
    const Triangle t = paperTriangle(r.i, r.j, r.k);
    std::string pqs;
    for (int v : t.pqs) pqs += std::to_string(v + 1);
    std::printf("%-8s F%s %12.6f %12.6f %12.6f %12.6f\n", r.name, pqs.c_str(), t.theta, t.gamma, t.d1, t.d2);
    std::printf("%-8s %-4s %12.5g %12.5g %12.6g %12.5g   (printed)\n", "", "", r.theta, r.gamma, r.d1, r.d2);
    for (auto [what, c, p] : {std::tuple{"theta", t.theta, r.theta}, std::tuple{"gamma", t.gamma, r.gamma},
                              std::tuple{"d1", t.d1, r.d1}, std::tuple{"d2", t.d2, r.d2}}) {
      // The print has 5 significant digits; 2.82608 is 65/23 = 2.826087 truncated.
      const double tol = 1e-4 * std::max(1.0, std::abs(p));
      if (std::abs(c - p) > tol) {
        std::printf("  %s %s: computed %.6g, printed %.6g%s\n", r.name, what, c, p, mark(c, p, tol).c_str());
        ++differ;
      }
    }
  }
  std::printf("Definition 1 as printed also asks (s x q)^T e_z > 0 with s = Q - P, q = P - S; for every\n"
              "counter-clockwise PQS this is -2 x area < 0, so the printed sign is reversed.\n");
  std::printf("%d value(s) differ from the print.\n", differ);
  return kExitOk;
}

int fig5() {
  const Triangle t = paperTriangle(2, 3, 0);  // F3F4F1: P = F3, Q = F4, S = F1
  const Eigen::Vector3d w = tableIIw(t);
  const Vec3 f5p = t.toRestricted(kF5);
  std::printf("000 Fig. 5: triangle F3F4F1 (P = F3, Q = F4, S = F1), w = (F3F4, F1F4, F1F3) = (%.5g, %.5g, %.5g)\n",
              w[0], w[1], w[2]);
  std::printf("F5' = F5 in the restricted frame = (%.4g, %.4g, %.4g)   (printed (1.52, -0.690, 1.77))\n", f5p.x(),
              f5p.y(), f5p.z());
  std::printf("1/(2 gamma) = %.4g   (printed 0.295)\n", 1 / (2 * t.gamma));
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
  std::printf("Admissible r-intervals (Lemma 4), as the caption says (w2 = F1F4, the QS pair, varied):\n");
  for (int k = 0; k < 3; ++k) std::printf("  w2 %+.1f: r in %s   printed %s\n", dw[k], interval(1, dw[k]).c_str(), printed[k]);
  std::printf("The printed intervals match varying w1 (= F3F4, the PQ pair) instead, in the reverse order:\n");
  const double dw1[3] = {1.2, 0.0, -1.5};
  for (int k = 0; k < 3; ++k) std::printf("  w1 %+.1f: r in %s   printed %s\n", dw1[k], interval(0, dw1[k]).c_str(), printed[k]);
  std::printf("Only the lower end 0.275 of the first interval is not reproduced (w1 + 1.2 gives 0.242; the lower\n"
              "end moves little with w1, from 0.236 at +0 to 0.244 at +1.5).\n");
  return kExitOk;
}

int fig8(const std::string& outDir, std::uint64_t seed, bool printedTruth) {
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
  std::printf("000 Fig. 8: triangle F3F4F1, true measurement (%.15g, %.15g, %.15g)%s, r = 1/(2 gamma) = %.4g\n", w0[0],
              w0[1], w0[2], printedTruth ? " (as printed)" : " (exact)", r);
  std::printf("grid of 121^3 = %lld measurements, +-8 around the truth: %lld admissible (printed 311,405), "
              "%.3f s for the eq. 9 evaluations\n",
              static_cast<long long>(total), static_cast<long long>(admGrid), secGrid);
  std::printf("121^3 draws N(0, 2^2) per component (seed %llu): %lld admissible (printed 832,509)\n",
              static_cast<unsigned long long>(seed), static_cast<long long>(admNormal));
  if (!outDir.empty()) {
    namespace fs = std::filesystem;
    fs::create_directories(outDir);
    writeFileAtomically((fs::path(outDir) / "fig8_grid.npy").string(),
                        [&](std::FILE* f) { writeNpy(f, {nb, nb}, hGrid.data()); });
    writeFileAtomically((fs::path(outDir) / "fig8_normal.npy").string(),
                        [&](std::FILE* f) { writeNpy(f, {nb, nb}, hNormal.data()); });
    nlohmann::ordered_json j;
    j["description"] = "000 Fig. 8: 2-D histograms of counts; axis 0 = measurement error |w - w0|, axis 1 = position "
                       "error |p - F5'| (restricted frame, cm / gamma)";
    j["measurement_error_edges"] = {0.0, mMax, nb};
    j["position_error_edges"] = {0.0, pMax, nb};
    j["grid_admissible"] = admGrid;
    j["normal_admissible"] = admNormal;
    j["total"] = total;
    j["seed"] = seed;
    const std::string s = j.dump(2) + "\n";
    writeFileAtomically((fs::path(outDir) / "fig8.json").string(), [&](std::FILE* f) { std::fputs(s.c_str(), f); });
    std::printf("histograms -> %s/fig8_grid.npy, fig8_normal.npy, fig8.json\n", outDir.c_str());
  }
  return kExitOk;
}

// 001 Section 4: five receivers, a point reflector at [500, 3000, 0], the source at the origin,
// S = k diag(100, 5, 5, 500, 5), errors uniform inside the ellipsoid Sigma^T S^-1 Sigma <= 1.
int hanebeckSection4(int trials, std::uint64_t seed) {
  Eigen::MatrixXd C(5, 2);
  C << -300, 300, -150, 200, 0, 300, 150, 200, 300, 300;
  const Eigen::Vector2d psi(500, 3000);
  Eigen::VectorXd R(5);
  for (int i = 0; i < 5; ++i) R(i) = psi.norm() + (psi - C.row(i).transpose()).norm();
  std::printf("001 Section 4: receivers C1..C5 = (-300,300) (-150,200) (0,300) (150,200) (300,300), reflector (500, 3000),\n"
              "%d trials per k, errors uniform in the ellipsoid S = k diag(100, 5, 5, 500, 5) (seed %llu)\n",
              trials, static_cast<unsigned long long>(seed));
  std::printf("%6s %16s %16s %14s %14s\n", "k", "unweighted RMS", "weighted RMS", "inside Omega", "d_point ok");
  for (double k : {0.5, 2.0, 10.0, 50.0}) {
    Eigen::MatrixXd S = Eigen::MatrixXd::Zero(5, 5);
    const double diag[5] = {100, 5, 5, 500, 5};
    for (int i = 0; i < 5; ++i) S(i, i) = k * diag[i];
    // Omega for perfect observations: centred on the truth, d_point = 1.
    const auto perfect = localizer::hanebeckPoint(C, R, S, true);
    const Eigen::Matrix2d SpsiInv = Eigen::Matrix2d(perfect.Spsi).inverse();
    optics::Rng rng(seed, static_cast<std::uint64_t>(k * 10), 0);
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
    std::printf("%6.1f %16.4g %16.4g %13.2f%% %13.2f%%\n", k, std::sqrt(sseU / n), std::sqrt(sseW / n),
                100.0 * inside / n, 100.0 * valid / n);
  }
  return kExitOk;
}

}  // namespace

Action addPaper(CLI::App& app) {
  auto* cmd = app.add_subcommand("paper", "Recompute the papers' own numbers");
  cmd->require_subcommand(1);
  auto* t1 = cmd->add_subcommand("table1", "000 Table I: theta, gamma, d1, d2 of the four triangles");
  auto* f5 = cmd->add_subcommand("fig5", "000 Fig. 5: admissible r-intervals and F5'");
  auto* f8 = cmd->add_subcommand("fig8", "000 Fig. 8: admissible counts and the two 2-D histograms (NPY)");
  auto out = std::make_shared<std::string>();
  auto seed = std::make_shared<std::uint64_t>(1);
  f8->add_option("--out", *out, "Folder for fig8_grid.npy, fig8_normal.npy, fig8.json");
  f8->add_option("--seed", *seed, "Seed of the normal draws")->capture_default_str();
  auto* hb = cmd->add_subcommand("hanebeck", "001 Section 4: unweighted vs weighted RMS error and the fraction inside Omega");
  auto trials = std::make_shared<int>(10000);
  hb->add_option("--trials", *trials, "Trials per noise level")->capture_default_str()->check(CLI::PositiveNumber);
  hb->add_option("--seed", *seed, "Seed")->capture_default_str();
  auto exact = std::make_shared<bool>(false);
  f8->add_flag("--exact", *exact,
               "Centre on the exact range sums of F5 instead of the printed (13.340, 10.681, 10.905)");
  return [t1, f5, f8, hb, trials, out, seed, exact]() {
    if (hb->parsed()) return hanebeckSection4(*trials, *seed);
    if (t1->parsed()) return table1();
    if (f5->parsed()) return fig5();
    if (f8->parsed()) return fig8(*out, *seed, !*exact);
    return kExitInput;
  };
}

}  // namespace glint::app
