// The transport against analytic references written in the tests.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>

#include <unistd.h>

#include "glint/optics/fresnel.h"
#include "glint/optics/measured.h"
#include "glint/raytrace/transport.h"
#include "glint/scenes/scene_parser.h"
#include "test_util.h"

using namespace glint;
using namespace glint::raytrace;

namespace {

std::string fmt(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}
std::string vec(const Vec3& v) { return "[" + fmt(v.x()) + ", " + fmt(v.y()) + ", " + fmt(v.z()) + "]"; }

struct Traced {
  scenes::SceneDesc desc;
  PositionPowers p;
};

// The scene's [simulation] estimator decides bidirectional; receiverOnly: its receiver side
// alone (TraceOptions::receiverSideOnly).
Traced run(const std::string& text, std::int64_t samples = 100000, std::uint64_t seed = 7, int threads = 0,
           optics::SampleStream::Kind sampler = optics::SampleStream::Kind::Sobol, bool receiverOnly = false) {
  Traced r{scenes::parseSceneString(text, "test.toml"), {}};
  const scenes::ObjectGeometry g = scenes::buildObject(r.desc, 0);
  TraceOptions o;
  o.samples = samples;
  o.seed = seed;
  o.maxBounces = 4;
  o.threads = threads;
  o.sampler = sampler;
  o.bidirectional = r.desc.simulation.bidirectional;
  o.receiverSideOnly = receiverOnly;
  const Transport t(r.desc, g, o);
  r.p = t.simulate(0, r.desc.positions.at(0));
  return r;
}

// max(3 sigma, 0.2 %) agreement.
::testing::AssertionResult agrees(const PairPower& p, double ref) {
  const double tol = std::max(3 * p.stderr_W, 2e-3 * std::abs(ref));
  if (std::abs(p.power - ref) <= tol) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "power " << p.power << " +- " << p.stderr_W << " vs reference " << ref
                                       << " (relative " << (p.power - ref) / ref << ", tolerance " << tol << ")";
}

const char* kFourSensors = R"(
[[sensors]]
name = "A"
position = [0.0, 0.0, 0.0]
[[sensors]]
name = "B"
position = [0.06, 0.01, 0.0]
[[sensors]]
name = "C"
position = [0.03, 0.07, 0.0]
[[sensors]]
name = "D"
position = [-0.02, 0.05, 0.0]
)";

// Appended to a scene: the bidirectional estimator (transport.h).
const char* kBidirectional = "\n[simulation]\nestimator = \"bidirectional\"\n";

// Three sensors 2 cm above a Lambert plate, facing it; the object far away.
const std::string kOverABoard = R"(
[[sensors]]
name = "A"
position = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, -1.0]
[[sensors]]
name = "B"
position = [0.03, 0.01, 0.0]
normal = [0.0, 0.0, -1.0]
[[sensors]]
name = "C"
position = [0.0, 0.04, 0.0]
normal = [0.0, 0.0, -1.0]
[object]
shape = "sphere"
radius = 0.001
position = [5.0, 5.0, 5.0]
[material]
model = "lambert"
[board]
size = [0.2, 0.16]
center = [0.01, 0.02, 0.0]
normal = [0.0, 0.0, 1.0]
depth = 0.02
material = { model = "lambert", reflectance = 0.5 }
)";

}  // namespace

TEST(Transport, DirectLink) {
  // An emitter facing a receiver across a gap, the object out of the way:
  // P = I0 cos^m(theta) A cos^n(phi) / d^2 (deterministic, 1e-6).
  const Vec3 e(0, 0, 0), y(0.1, 0.02, 0.03);
  const Vec3 ne = Vec3(1, 0.3, 0.1).normalized(), ny = Vec3(-1, 0.1, -0.5).normalized();
  const std::string text = std::string(R"(
[[sensors]]
name = "E"
position = [0.0, 0.0, 0.0]
normal = )") + vec(ne) + R"(
emitter = { intensity = 0.7, exponent = 3.0 }
receiver = { area = 2e-6, exponent = 2.0 }
[[sensors]]
name = "R"
position = )" + vec(y) + R"(
normal = )" + vec(ny) + R"(
receiver = { area = 2e-6, exponent = 2.0 }
[[sensors]]
name = "S"
position = [0.0, 0.2, 0.0]
[object]
shape = "sphere"
radius = 0.001
position = [0.0, -0.5, 0.5]
[material]
model = "lambert"
)";
  const Traced r = run(text, 1000);
  const Vec3 v = y - e;
  const double d = v.norm(), cosT = ne.dot(v / d), cosP = ny.dot(-v / d);
  const double ref = 0.7 * std::pow(cosT, 3.0) * 2e-6 * std::pow(cosP, 2.0) / (d * d);
  // The sphere also reflects a little: compare the direct part alone by moving it out of
  // every cone... its contribution is below 1e-9 relative here.
  EXPECT_TRUE(test::relNear(r.p.pairs[0 * 3 + 1].power, ref, 1e-6));
}

TEST(Transport, PlaneMirrorImageSource) {
  // A large mirror disc 4 cm above the sensors: eq. 1 of 000 with the cosine factors,
  // P = rho I0 cos^m(theta_e) A cos^n(phi) / |y - e'|^2, e' the emitter mirrored in the plane.
  const double h = 0.04, rho = 0.8;
  const std::string text = std::string(kFourSensors) + R"(
[emitter]
exponent = 2.0
[receiver]
area = 1e-6
[object]
shape = "disc"
radius = 1.0
position = [0.02, 0.03, 0.04]
[material]
model = "mirror"
reflectance = 0.8
)";
  const Traced r = run(text);
  const auto& s = r.desc.sensors;
  for (std::size_t k = 0; k < 4; ++k)
    for (std::size_t j = 0; j < 4; ++j) {
      const Vec3 e = s[k].position_m, y = s[j].position_m;
      const Vec3 ei(e.x(), e.y(), 2 * h - e.z());
      const Vec3 v = y - ei;
      const double L = v.norm();
      const double cosT = std::abs(v.z()) / L;  // the ray leaves e upwards at the same angle
      const double ref = rho * std::pow(cosT, 2.0) * 1e-6 * cosT / (L * L);
      EXPECT_TRUE(agrees(r.p.pairs[k * 4 + j], ref)) << k << j;
    }
}

namespace {
// Independent reference for the mirror sphere: Fermat's principle for the glint (the point of
// the sphere with the shortest path e -> g -> y among the visible ones, by nested golden
// sections in spherical angles, then the spreading from numerically differentiating the
// reflected-ray map: E = rho I / |det d(position on the receiver's normal plane)/d(omega)|.
struct MirrorRef {
  double En;    // normal irradiance at y
  Vec3 g;
};

Vec3 reflectRay(const Vec3& c, double R, const Vec3& e, const Vec3& w, Vec3* hitOut) {
  const Vec3 oc = e - c;
  const double b = oc.dot(w), cc = oc.squaredNorm() - R * R;
  const double t = -b - std::sqrt(b * b - cc);
  const Vec3 x = e + t * w;
  const Vec3 n = (x - c) / R;
  if (hitOut) *hitOut = x;
  return w - 2 * w.dot(n) * n;
}

MirrorRef mirrorReference(const Vec3& c, double R, const Vec3& e, const Vec3& y, double rho, double I) {
  // Fermat: minimise |e - g| + |g - y| over the sphere near the bisector.
  auto path = [&](const Vec3& n) {
    const Vec3 g = c + R * n;
    return (g - e).norm() + (y - g).norm();
  };
  // Newton on the tangent-plane angles (a, b) with a finite-difference gradient and Hessian.
  Vec3 n = ((e - c).normalized() + (y - c).normalized()).normalized();
  for (int it = 0; it < 20; ++it) {
    const optics::Frame f(n);
    auto F = [&](double a, double b) { return path(f.toWorld(Vec3(a, b, 1)).normalized()); };
    const double h = 1e-5;
    const double f0 = F(0, 0);
    const double ga = (F(h, 0) - F(-h, 0)) / (2 * h), gb = (F(0, h) - F(0, -h)) / (2 * h);
    const double haa = (F(h, 0) - 2 * f0 + F(-h, 0)) / (h * h), hbb = (F(0, h) - 2 * f0 + F(0, -h)) / (h * h);
    const double hab = (F(h, h) - F(h, -h) - F(-h, h) + F(-h, -h)) / (4 * h * h);
    const double det = haa * hbb - hab * hab;
    const double da = -(hbb * ga - hab * gb) / det, db = -(haa * gb - hab * ga) / det;
    n = f.toWorld(Vec3(da, db, 1)).normalized();
    if (std::hypot(da, db) < 1e-14) break;
  }
  const Vec3 g = c + R * n;
  // The central ray from e towards g and the plane through y normal to its reflection.
  const Vec3 w0 = (g - e).normalized();
  const Vec3 r0 = reflectRay(c, R, e, w0, nullptr);
  const optics::Frame fw(w0), fr(r0);
  auto landing = [&](double a, double b) {
    const Vec3 w = fw.toWorld(Vec3(a, b, 1)).normalized();
    Vec3 x;
    const Vec3 rr = reflectRay(c, R, e, w, &x);
    const double t = (y - x).dot(r0) / rr.dot(r0);
    const Vec3 q = x + t * rr - y;
    return Vec2(q.dot(fr.toWorld(Vec3(1, 0, 0))), q.dot(fr.toWorld(Vec3(0, 1, 0))));
  };
  const double h = 1e-6;
  const Vec2 da = (landing(h, 0) - landing(-h, 0)) / (2 * h), db = (landing(0, h) - landing(0, -h)) / (2 * h);
  const double detJ = std::abs(da.x() * db.y() - da.y() * db.x());  // m^2 per sr (a, b are tangent-plane angles)
  return {rho * I / detJ, g};
}
}  // namespace

TEST(Transport, MirrorSphereGlint) {
  for (double R : {0.002, 0.005, 0.012})
    for (const Vec3& pos : {Vec3(0.02, 0.03, 0.03), Vec3(0.05, -0.01, 0.06), Vec3(-0.01, 0.06, 0.025)}) {
      const std::string text = std::string(kFourSensors) + R"(
[emitter]
exponent = 1.5
[object]
shape = "sphere"
radius = )" + fmt(R) + R"(
position = )" + vec(pos) + R"(
[material]
model = "mirror"
reflectance = 0.9
)";
      const Traced r = run(text);
      const auto& s = r.desc.sensors;
      for (std::size_t k = 0; k < 4; ++k)
        for (std::size_t j = 0; j < 4; ++j) {
          const Vec3 e = s[k].position_m, y = s[j].position_m;
          const auto g = sphereGlintPoint(pos, R, e, y);
          ASSERT_TRUE(g);
          const double I = std::pow(Vec3::UnitZ().dot((*g - e).normalized()), 1.5);
          const MirrorRef ref = mirrorReference(pos, R, e, y, 0.9, I);
          EXPECT_LT((ref.g - *g).norm(), 1e-7 * R) << "glint point";
          // The astigmatic formula, written here independently of the transport code.
          const double d1 = (*g - e).norm(), d2 = (y - *g).norm();
          const double cosi = ((*g - pos) / R).dot((e - *g) / d1);
          const double dt = 1 / (1 / d1 + 2 / (R * cosi)), ds = 1 / (1 / d1 + 2 * cosi / R);
          const double En = 0.9 * I / (d1 * d1) * dt * ds / ((dt + d2) * (ds + d2));
          EXPECT_TRUE(test::relNear(En, ref.En, 1e-4)) << "ray tube vs numerical differentiation, R=" << R;
          const double cosPhi = Vec3::UnitZ().dot((*g - y).normalized());
          const double P = 1e-6 * En * cosPhi;
          EXPECT_TRUE(agrees(r.p.pairs[k * 4 + j], P)) << "R=" << R << " pair " << k << j;
        }
    }
}

namespace {

// P = int over a convex sphere of f(wi, wo) I0 cos(theta_e) cos(i) / d1^2 * cos(o) A cos(phi) / d2^2 dA
// (single scattering only: a convex object), f in the local frame of the surface, by
// midpoint quadrature in (theta, phi). Emitter and receiver exponents 1, A = 1e-6 m^2.
double convexSphereQuadrature(const Vec3& c, double R, const Vec3& e, const Vec3& y,
                              const std::function<double(const Vec3&, const Vec3&)>& f, int nt = 600, int np = 1200) {
  double P = 0;
  for (int a = 0; a < nt; ++a)
    for (int b = 0; b < np; ++b) {
      const double th = (a + 0.5) * kPi / nt, ph = (b + 0.5) * 2 * kPi / np;
      const Vec3 n(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
      const Vec3 x = c + R * n;
      const Vec3 v1 = e - x, v2 = y - x;
      const double d1 = v1.norm(), d2 = v2.norm();
      const double ci = n.dot(v1) / d1, co = n.dot(v2) / d2;
      if (ci <= 0 || co <= 0) continue;
      const double ct = Vec3::UnitZ().dot(-v1 / d1), cp = Vec3::UnitZ().dot(-v2 / d2);
      if (ct <= 0 || cp <= 0) continue;
      const optics::Frame fr(n);
      const double dA = R * R * std::sin(th) * (kPi / nt) * (2 * kPi / np);
      P += f(fr.toLocal(v1 / d1), fr.toLocal(v2 / d2)) * ct * ci / (d1 * d1) * co * 1e-6 * cp / (d2 * d2) * dA;
    }
  return P;
}

std::string sphereWithMaterial(const Vec3& c, const std::string& material) {
  return std::string(kFourSensors) + R"(
[emitter]
exponent = 1.0
[receiver]
exponent = 1.0
area = 1e-6
[object]
shape = "sphere"
radius = 0.008
position = )" + vec(c) + "\n" + material;
}

std::string tempPath(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("glint-transport-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

}  // namespace

TEST(Transport, LambertSphereQuadrature) {
  // P = int over the sphere of (rho/pi) I(theta_e) cos(i) / d1^2 * cos(o) * A cos^n(phi) / d2^2 dA
  // (a convex Lambert sphere: single scattering), by midpoint quadrature in (theta, phi).
  const Vec3 c(0.025, 0.03, 0.035);
  const double R = 0.008, rho = 0.7;
  const Traced r = run(sphereWithMaterial(c, "[material]\nmodel = \"lambert\"\nreflectance = 0.7\n"), 200000);
  const auto& s = r.desc.sensors;
  for (std::size_t k = 0; k < 4; ++k)
    for (std::size_t j : {std::size_t(0), std::size_t(2)}) {
      const double P = convexSphereQuadrature(c, R, s[k].position_m, s[j].position_m,
                                              [&](const Vec3& wi, const Vec3& wo) { return wi.z() > 0 && wo.z() > 0 ? rho / kPi : 0.0; });
      EXPECT_TRUE(agrees(r.p.pairs[k * 4 + j], P)) << "pair " << k << j;
    }
}

namespace {

// Over 100 seeds x the pairs, the fraction of 95 % intervals (1.96 sigma, the reference's own
// error included) that cover the reference.
double coverage(const std::string& text, const Traced& ref, std::int64_t samples, optics::SampleStream::Kind sampler,
                bool receiverOnly = false) {
  int covered = 0, total = 0;
  for (std::uint64_t seed = 1; seed <= 100; ++seed) {
    const Traced r = run(text, samples, seed, 0, sampler, receiverOnly);
    for (std::size_t i = 0; i < r.p.pairs.size(); ++i) {
      if (!(ref.p.pairs[i].stderr_W > 0)) continue;  // a deterministic pair
      const double ci = 1.96 * std::hypot(r.p.pairs[i].stderr_W, ref.p.pairs[i].stderr_W);
      covered += std::abs(r.p.pairs[i].power - ref.p.pairs[i].power) <= ci;
      ++total;
    }
  }
  return total > 0 ? double(covered) / total : 0.0;
}

const std::string kCoverageSphere = std::string(kFourSensors) + R"(
[object]
shape = "sphere"
radius = 0.008
position = [0.025, 0.03, 0.035]
[material]
model = "lambert"
reflectance = 0.7
)";

// Sobol' points, 100 seeds of `samples` per emitter against a run of 25 times as many: the 95 %
// intervals cover the reference 93-97 % of the time.
void expectHonestIntervals(const char* name, const std::string& text, std::int64_t samples, bool receiverOnly = false) {
  const Traced ref = run(text, samples * 25, 999);
  const double frac = coverage(text, ref, samples, optics::SampleStream::Kind::Sobol, receiverOnly);
  std::cout << name << ": 95 % intervals covering the reference: " << 100 * frac << " %\n";
  EXPECT_GE(frac, 0.93) << name;
  EXPECT_LE(frac, 0.97) << name;
}

// A mirror sphere over 000's layout with 1 cm^2 apertures (its light under a window reaches the
// receivers only by hitting them).
const std::string kMirrorSphereWideApertures = std::string(kFourSensors) + R"(
[receiver]
area = 1e-4
[object]
shape = "sphere"
radius = 0.01
position = [0.02, 0.03, 0.04]
[material]
model = "mirror"
reflectance = 0.9
)";

}  // namespace

TEST(Transport, StandardErrorsAreHonest) {
  // Over 100 seeds x 16 pairs, the 95 % interval (1.96 sigma) covers the reference 93-97 % of
  // the time (1600 intervals: the binomial spread is 0.5 %), for independent draws (errors
  // from the samples) and for scrambled Sobol' points (errors from 32 batch means: a 1.96-sigma
  // interval of a t distribution with 31 degrees of freedom covers 94.1 %).
  // Reference: a long run (the quadrature test checks the estimator's mean).
  const Traced ref = run(kCoverageSphere, 400000, 999);
  for (const auto kind : {optics::SampleStream::Kind::Independent, optics::SampleStream::Kind::Sobol}) {
    const double frac = coverage(kCoverageSphere, ref, 2000, kind);
    const char* name = kind == optics::SampleStream::Kind::Sobol ? "sobol" : "independent";
    std::cout << name << ": 95 % intervals covering the reference: " << 100 * frac << " %\n";
    EXPECT_GE(frac, 0.93) << name;
    EXPECT_LE(frac, 0.97) << name;
  }
}

TEST(Transport, StandardErrorsAreHonestWithInterreflectionsAndEmitterDiscs) {
  // The path tracer's multi-bounce paths (a Lambert sphere low over a Lambert board: light
  // goes back and forth between them) and the mirror sphere's glint averaged over an emitter
  // disc (its own Monte Carlo): Sobol' points, 100 seeds, 93-97 % coverage each.
  const std::string board = kCoverageSphere + "[board]\nsize = [0.2, 0.2]\ncenter = [0.02, 0.03, -0.001]\n"
                                              "material = { model = \"lambert\", reflectance = 0.5 }\n";
  const std::string disc = std::string(kFourSensors) + R"(
[emitter]
radius = 0.004
[object]
shape = "sphere"
radius = 0.008
position = [0.025, 0.03, 0.035]
[material]
model = "mirror"
reflectance = 0.9
)";
  expectHonestIntervals("board", board, 800);
  expectHonestIntervals("emitter disc glint", disc, 1000);
}

TEST(Transport, StandardErrorsAreHonestThroughAWindowAndOnAGlossyLobe) {
  // The estimators the two tests above leave out: refracted next-event connections through a
  // window (with Fresnel window vertices), the light a mirror sends through a window counted on
  // the apertures, and a glossy Phong lobe, where the aperture connections and the
  // BRDF-sampled aperture hits share the estimate by MIS. Sobol' points, 100 seeds, 93-97 %.
  // The last two are rare-event estimators (a path must meet a 1 cm^2 aperture), skewed at small
  // counts: their intervals reach 95 % from a few thousand samples per emitter (at 3200, 83 % and
  // 91 %). Under the window the emitter's cone must allow for the window's sideways shift
  // (coneRadius): without it the window's intervals cover 65 % at 640 samples.
  const std::string window = kCoverageSphere + "[cover]\nelevation = 0.004\nthickness = 0.003\nindex = 1.5\n";
  const std::string mirror = kMirrorSphereWideApertures + "[cover]\nelevation = 0.005\nthickness = 0.002\nindex = 1.5\n";
  const std::string glossy = std::string(kFourSensors) + R"(
[receiver]
area = 1e-4
[object]
shape = "sphere"
radius = 0.008
position = [0.025, 0.03, 0.035]
[material]
model = "phong"
reflectance = 0.7
exponent = 50
)";
  expectHonestIntervals("window", window, 640);
  expectHonestIntervals("mirror under a window", mirror, 32000);
  expectHonestIntervals("glossy", glossy, 6400);
}

TEST(Transport, SobolPointsAreCloserToTheQuadratureThanIndependentDraws) {
  // The same budget on the Lambert sphere of LambertSphereQuadrature: the scrambled Sobol'
  // points' errors against the quadrature are smaller, and so are their standard errors.
  const Vec3 c(0.025, 0.03, 0.035);
  const std::string text = sphereWithMaterial(c, "[material]\nmodel = \"lambert\"\nreflectance = 0.7\n");
  const Traced q = run(text, 20000, 3, 0, optics::SampleStream::Kind::Sobol);
  const Traced m = run(text, 20000, 3, 0, optics::SampleStream::Kind::Independent);
  double errQ = 0, errM = 0, seQ = 0, seM = 0;
  for (std::size_t k = 0; k < 4; ++k)
    for (std::size_t j = 0; j < 4; ++j) {
      const double P = convexSphereQuadrature(c, 0.008, q.desc.sensors[k].position_m, q.desc.sensors[j].position_m,
                                              [](const Vec3& wi, const Vec3& wo) { return wi.z() > 0 && wo.z() > 0 ? 0.7 / kPi : 0.0; });
      const auto& a = q.p.pairs[k * 4 + j];
      const auto& b = m.p.pairs[k * 4 + j];
      EXPECT_TRUE(agrees(a, P)) << k << j;
      errQ += std::pow((a.power - P) / P, 2), errM += std::pow((b.power - P) / P, 2);
      seQ += std::pow(a.stderr_W / P, 2), seM += std::pow(b.stderr_W / P, 2);
    }
  std::cout << "rms relative error: sobol " << std::sqrt(errQ / 16) << ", independent " << std::sqrt(errM / 16)
            << "; rms relative standard error: sobol " << std::sqrt(seQ / 16) << ", independent " << std::sqrt(seM / 16) << "\n";
  EXPECT_LT(errQ, errM);
  EXPECT_LT(seQ, seM / 25);  // five times smaller standard errors at least
}

TEST(Transport, GlintPointObeysTheReflectionLaw) {
  const Vec3 c(0, 0, 0.05);
  const auto g = sphereGlintPoint(c, 0.01, Vec3(0, 0, 0), Vec3(0.04, 0.01, 0));
  ASSERT_TRUE(g);
  const Vec3 n = (*g - c).normalized();
  const Vec3 a = (Vec3(0, 0, 0) - *g).normalized(), b = (Vec3(0.04, 0.01, 0) - *g).normalized();
  EXPECT_NEAR(n.dot(a), n.dot(b), 1e-12);
  EXPECT_NEAR((a + b).normalized().cross(n).norm(), 0.0, 1e-10);
}

namespace {
// kOverABoard's plate light for emitter point e and receiver point y: P = int (rho/pi) I0
// I(theta_e) cos(i) / d1^2 * cos(o) * A R(phi) / d2^2 dA by midpoint quadrature, with
// intensity(cos, x - e) and response(cos, x - y) the parts' angular factors for the cosine to
// their axis and the direction to x (the sensors face the plate: cos(theta_e) = cos(i)).
template <class Intensity, class Response>
double boardQuadrature(const Vec3& e, const Vec3& y, Intensity&& intensity, Response&& response) {
  const int nx = 800, ny = 640;
  double P = 0;
  const double dx = 0.2 / nx, dy = 0.16 / ny;
  for (int a = 0; a < nx; ++a)
    for (int b = 0; b < ny; ++b) {
      const Vec3 x(0.01 - 0.1 + (a + 0.5) * dx, 0.02 - 0.08 + (b + 0.5) * dy, -0.02);
      const Vec3 v1 = e - x, v2 = y - x;
      const double d1 = v1.norm(), d2 = v2.norm();
      const double ci = v1.z() / d1, co = v2.z() / d2;  // board normal +z; sensors face -z
      P += 0.5 / kPi * intensity(ci, x - e) * ci / (d1 * d1) * co * 1e-6 * response(co, x - y) / (d2 * d2) * dx * dy;
    }
  return P;
}
// Both parts cos^1.
double lambertBoardQuadrature(const Vec3& e, const Vec3& y) {
  auto cosine = [](double c, const Vec3&) { return c; };
  return boardQuadrature(e, y, cosine, cosine);
}
}  // namespace

TEST(Transport, LambertBoardQuadrature) {
  // Sensors 2 cm above a Lambert plate, facing it; the object far away.
  const Traced r = run(kOverABoard, 400000);
  const auto& s = r.desc.sensors;
  for (std::size_t k = 0; k < 3; ++k)
    for (std::size_t j = 0; j < 3; ++j)
      EXPECT_TRUE(agrees(r.p.pairs[k * 3 + j], lambertBoardQuadrature(s[k].position_m, s[j].position_m))) << "pair " << k << j;
}

// Two-plane patterns (optics/pattern.h) on the emitters and receivers over the Lambert plate:
// tables of cos^1 (plane 0) and cos^8 (plane 90) for the emitters, cos^1 and cos^4 for the
// receivers, each exact at its table's nodes and between them; the reference composes the
// planes by azimuth itself, v = v0 cos^2 phi + v90 sin^2 phi, with phi measured from the world
// x axis (the local x axis of the parts' frame for a -z normal).
namespace {
// A datasheet table of cos^m every 2 degrees from 0 to 88.
std::string cosineTable(double m) {
  std::string t = "[";
  for (int a = 0; a <= 88; a += 2) t += (a ? ", [" : "[") + fmt(a) + ", " + fmt(std::pow(std::cos(degToRad(a)), m)) + "]";
  return t + "]";
}
// The two-plane pattern cos^m0 (plane 0, the world x axis) and cos^m90 at the cosine c and
// the direction v from the part: v0 cos^2 phi + v90 sin^2 phi.
double twoPlanes(double c, const Vec3& v, double m0, double m90) {
  const double r2 = v.x() * v.x() + v.y() * v.y(), c2 = r2 > 0 ? v.x() * v.x() / r2 : 0.5;
  return std::pow(c, m0) * c2 + std::pow(c, m90) * (1 - c2);
}
}  // namespace

TEST(Transport, TwoPlanePatternsOverALambertBoardQuadrature) {
  auto table = cosineTable;
  const std::string text = "[emitter]\npattern = " + table(1) + "\npattern_90 = " + table(8) + "\n[receiver]\npattern = " + table(1) +
                           "\npattern_90 = " + table(4) + "\n" + kOverABoard;
  const Traced r = run(text, 400000);
  ASSERT_TRUE(r.desc.sensors[0].emitter.asymmetric() && r.desc.sensors[0].receiver.asymmetric());
  const auto& s = r.desc.sensors;
  double asymmetry = 0;
  for (std::size_t k = 0; k < 3; ++k)
    for (std::size_t j = 0; j < 3; ++j) {
      const Vec3 e = s[k].position_m, y = s[j].position_m;
      const double P = boardQuadrature(e, y, [](double c, const Vec3& v) { return twoPlanes(c, v, 1, 8); },
                                       [](double c, const Vec3& v) { return twoPlanes(c, v, 1, 4); });
      EXPECT_TRUE(agrees(r.p.pairs[k * 3 + j], P)) << "pair " << k << j;
      asymmetry = std::max(asymmetry, std::abs(P / lambertBoardQuadrature(e, y) - 1));
    }
  EXPECT_GT(asymmetry, 0.2);  // the planes matter: a test a symmetric pattern would fail
}

TEST(Transport, BlackBoardChangesNothing) {
  // A board of reflectance 0 under 000's layout: the Lambert sphere's powers are unchanged
  // (the mixture sampling differs; the estimates agree within their errors).
  const std::string base = std::string(kFourSensors) + R"(
[object]
shape = "sphere"
radius = 0.008
position = [0.025, 0.03, 0.035]
[material]
model = "lambert"
reflectance = 0.7
)";
  const Traced a = run(base, 200000);
  const Traced b = run(base + "[board]\nsize = [0.3, 0.3]\nmaterial = { model = \"lambert\", reflectance = 0.0 }\n", 400000);
  for (std::size_t i = 0; i < 16; ++i) {
    const double se = std::hypot(a.p.pairs[i].stderr_W, b.p.pairs[i].stderr_W);
    EXPECT_NEAR(a.p.pairs[i].power, b.p.pairs[i].power, 4 * se) << i;
  }
}

TEST(Transport, ALoneSphereQueriesOnlyItsPrimaryRays) {
  // Nothing but an analytic sphere: a connection or a bounce leaves it from outside into the
  // outer half-space of the tangent plane, where a convex body has nothing (Placed::loneConvex),
  // so a path traces one ray, its primary ray, and that without Embree (Scene::intersectSphere),
  // which the benchmark records as the rtcIntersect1 query it stands for and replays on
  // Embree's own sphere primitive. Beside a board every segment is an Embree query.
  // (The values are checked by LambertSphereQuadrature and BlackBoardChangesNothing.)
  const std::int64_t n = 20000;
  const std::string board = "[board]\nsize = [0.3, 0.3]\nmaterial = { model = \"lambert\", reflectance = 0.0 }\n";
  QueryReplay q[2];
  PositionPowers p[2];
  for (int i = 0; i < 2; ++i) {
    const scenes::SceneDesc d = scenes::parseSceneString(kCoverageSphere + (i ? board : ""), "t.toml");
    TraceOptions o;
    o.samples = n;
    o.threads = 1;
    o.replay = &q[i];
    p[i] = Transport(d, scenes::buildObject(d, 0), o).simulate(0, d.positions.at(0));
  }
  EXPECT_GE(p[0].rays, 4 * n);
  EXPECT_LE(p[0].rays, 4 * n + 64);
  EXPECT_EQ(q[0].queries, std::size_t(p[0].rays));
  EXPECT_EQ(q[0].occlusionQueries, 0u);
  EXPECT_GT(p[1].rays, 2 * 4 * n);
  EXPECT_EQ(q[1].queries, std::size_t(p[1].rays));
  // Embree's float sphere decides as glint's double one did, but for rays within float
  // rounding of its tangent; every primary ray is aimed at the sphere, so nearly all hit.
  for (const QueryReplay& r : q) {
    EXPECT_LE(r.mismatches, r.queries / 10000) << r.mismatches << " of " << r.queries;
    EXPECT_GT(r.replaySeconds, 0.0);
  }
  EXPECT_GE(q[0].hits, q[0].queries * 9 / 10);
}

TEST(Transport, CornerReflectorTwoBounceChain) {
  // A 90-degree dihedral mirror (edge along x at height H, faces opening downwards): the
  // two-bounce path returns through the edge's point reflection e'' = (x, -y, 2H - z),
  // P = rho^2 I(theta_0) resp A cos^n(phi) / |y - e''|^2 (hit counting on the 1 cm^2
  // aperture), on top of the one-bounce image sources of each face.
  const double H = 0.05, L = 0.05, X = 0.05, rho = 0.9;
  const std::string obj = (std::filesystem::temp_directory_path() / "glint_dihedral.obj").string();
  {
    std::ofstream f(obj);
    // face 1: (x, s, H - s), s in [0, L]; face 2: (x, -s, H - s). Wound to face the inside.
    f << "v " << -X << " 0 " << H << "\nv " << X << " 0 " << H << "\nv " << X << " " << L << " " << H - L << "\nv " << -X
      << " " << L << " " << H - L << "\nv " << X << " " << -L << " " << H - L << "\nv " << -X << " " << -L << " " << H - L
      << "\n";
    f << "f 1 4 3\nf 1 3 2\nf 1 2 5\nf 1 5 6\n";
  }
  const std::string text = R"(
[[sensors]]
name = "E"
position = [0.0, 0.01, 0.0]
receiver = { area = 1e-4 }
[[sensors]]
name = "R"
position = [0.0, -0.01, 0.0]
receiver = { area = 1e-4 }
[[sensors]]
name = "S"
position = [0.08, 0.08, 0.0]
[object]
shape = "mesh"
mesh = ")" + obj + R"("
anchor = "origin"
position = [0.0, 0.0, 0.0]
[material]
model = "mirror"
reflectance = 0.9
)";
  const Traced r = run(text, 1000000);
  const Vec3 e(0, 0.01, 0), y(0, -0.01, 0), z = Vec3::UnitZ();
  // One-bounce image sources of both faces (plane through the edge, inside-facing normals).
  double single = 0;
  const Vec3 p0(0, 0, H);
  for (const Vec3& n : {Vec3(0, -1, -1).normalized(), Vec3(0, 1, -1).normalized()}) {
    const Vec3 ei = e - 2 * (e - p0).dot(n) * n;
    const double s = (p0 - ei).dot(n) / (y - ei).dot(n);
    const Vec3 g = ei + s * (y - ei);
    const double along = std::abs(g.y());  // distance from the edge along the face, as y = +-s
    if (std::abs(g.x()) > X || along > L || (g.y() > 0) != (n.y() < 0)) continue;
    const double Ld = (y - ei).norm();
    single += rho * z.dot((g - e).normalized()) * 1e-4 * z.dot((g - y).normalized()) / (Ld * Ld);
  }
  const Vec3 e2(e.x(), -e.y(), 2 * H - e.z());
  const double L2 = (y - e2).norm();
  const Vec3 d0 = Vec3(0, -(y - e2).y(), -(y - e2).z()) / L2;  // the rotation by 180 degrees about the edge
  const double dbl = rho * rho * z.dot(d0) * 1e-4 * z.dot(-(y - e2) / L2) / (L2 * L2);
  const PairPower& p = r.p.pairs[0 * 3 + 1];
  std::cout << "corner reflector: single " << single << ", double " << dbl << ", glint " << p.power << " +- " << p.stderr_W << "\n";
  EXPECT_GT(p.stderr_W, 0.0);  // the two-bounce part is Monte Carlo
  // The aperture averages the irradiance over 1 cm^2 at 10 cm: allow 1 % for that.
  EXPECT_NEAR(p.power, single + dbl, std::max(3 * p.stderr_W, 0.01 * dbl));
}

namespace {
// Independent of slabPath: shoot rays through the slab with Snell's law, find the one that
// lands on the end point by Newton, and differentiate the landing point numerically.
// Start point at height -a below the near face z = 0 (going up), glass up to z = tg... for
// internal reflections the glass is unfolded: tg of glass in total.
double slabReferenceG(double a, double b, double tg, double D, double n, double* thetaOut = nullptr) {
  auto land = [&](double th, double ph) {
    // Direction in air (theta from the normal), then in glass (Snell), then in air again.
    const Vec3 w(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
    const auto g = optics::refractDirection(Vec3(w.x(), w.y(), -w.z()), Vec3(0, 0, 1), 1.0, n);  // into the glass
    const Vec3 wg(g->x(), g->y(), -g->z());
    Vec3 p = Vec3(0, 0, 0) + (a / w.z()) * w;  // on the near face
    p += (tg / wg.z()) * wg;                   // through the glass
    p += (b / w.z()) * w;                      // to the end plane (parallel faces: w again)
    return Vec2(p.x(), p.y());
  };
  double th = std::atan2(D, a + b + tg / n);
  for (int it = 0; it < 60; ++it) {
    const double h = 1e-9, f = land(th, 0).x() - D, df = (land(th + h, 0).x() - land(th - h, 0).x()) / (2 * h);
    th -= f / df;
    if (std::abs(f) < 1e-15) break;
  }
  const double h = 1e-6;
  const Vec2 dth = (land(th + h, 0) - land(th - h, 0)) / (2 * h), dph = (land(th, h) - land(th, -h)) / (2 * h);
  const double dA = std::abs(dth.x() * dph.y() - dth.y() * dph.x());  // plane area per (dtheta dphi)
  if (thetaOut) *thetaOut = th;
  const double gPlane = std::sin(th) / dA;                             // dOmega / dA on the end plane
  return gPlane / std::cos(th);                                        // per area normal to the ray
}
}  // namespace

TEST(Transport, SlabPathAgainstRayShooting) {
  for (double n : {1.0, 1.49, 1.8})
    for (double D : {0.0005, 0.01, 0.04, 0.12}) {
      const SlabPath sp = slabPath(0.004, 0.03, 0.003, D, n);
      const double ref = slabReferenceG(0.004, 0.03, 0.003, D, n);
      EXPECT_TRUE(test::relNear(sp.g, ref, 1e-5)) << "n=" << n << " D=" << D;
    }
  // No glass: 1/d^2.
  const SlabPath s0 = slabPath(0.01, 0.02, 0.0, 0.04, 1.5);
  EXPECT_TRUE(test::relNear(s0.g, 1.0 / (0.03 * 0.03 + 0.04 * 0.04), 1e-12));
}

TEST(Transport, CoverCrosstalk) {
  // Emitter and receivers 5 mm under a 2 mm window of index 1.5, nothing else in view: the
  // receivers see the bottom face's Fresnel reflection (an image source) and the top face's
  // from inside (one round trip through the glass, T = (1-R)^2 R; the next orders add R^2 each).
  const std::string text = std::string(kFourSensors) + R"(
[object]
shape = "sphere"
radius = 0.001
position = [5.0, 5.0, 5.0]
[material]
model = "lambert"
[cover]
elevation = 0.005
thickness = 0.002
index = 1.5
size = [1.0, 1.0]
)";
  const Traced r = run(text, 1000);
  const auto& s = r.desc.sensors;
  for (std::size_t k = 0; k < 4; ++k)
    for (std::size_t j = 0; j < 4; ++j) {
      const Vec3 e = s[k].position_m, y = s[j].position_m;
      const double D = std::max((y - e).norm(), 1e-7);  // self pairs: the limit, numerically
      // Bottom face: image source at height 2 * 5 mm.
      const double L = std::hypot(D, 0.01), cosT = 0.01 / L;
      double ref = optics::fresnelDielectric(cosT, 1.0, 1.5) * cosT * 1e-6 * cosT / (L * L);
      // Top face from inside, k = 0..2 round trips.
      for (int m = 0; m < 3; ++m) {
        const double g = slabReferenceG(0.005, 0.005, 2.0 * (m + 1) * 0.002, D, 1.5);
        // The angle of that path: from the same Newton solve (recomputed here via slabPath's theta).
        const double th = slabPath(0.005, 0.005, 2.0 * (m + 1) * 0.002, D, 1.5).theta;
        const double R = optics::fresnelDielectric(std::cos(th), 1.0, 1.5);
        ref += std::cos(th) * (1 - R) * (1 - R) * std::pow(R, 2 * m + 1) * g * 1e-6 * std::cos(th);
      }
      EXPECT_TRUE(test::relNear(r.p.pairs[k * 4 + j].power, ref, 1e-5)) << k << j;
    }
}

TEST(Transport, IndexMatchedCoverChangesNothing) {
  // A window of index 1 neither reflects nor bends: the Lambert sphere above it is unchanged.
  const std::string base = std::string(kFourSensors) + R"(
[object]
shape = "sphere"
radius = 0.008
position = [0.025, 0.03, 0.035]
[material]
model = "lambert"
reflectance = 0.7
)";
  const Traced a = run(base, 200000);
  const Traced b = run(base + "[cover]\nelevation = 0.004\nthickness = 0.003\nindex = 1.0\n", 200000);
  for (std::size_t i = 0; i < 16; ++i) {
    const double se = std::hypot(a.p.pairs[i].stderr_W, b.p.pairs[i].stderr_W);
    EXPECT_NEAR(a.p.pairs[i].power, b.p.pairs[i].power, 4 * se) << i;
  }
}

TEST(Transport, GlassCoverAttenuatesAndAddsCrosstalk) {
  // Index 1.5: the sphere's light crosses the window twice (about (1 - 0.04)^4 = 0.85 at
  // normal incidence, less at oblique angles), and the window adds crosstalk to every pair.
  const std::string base = std::string(kFourSensors) + R"(
[object]
shape = "sphere"
radius = 0.008
position = [0.025, 0.03, 0.035]
[material]
model = "lambert"
reflectance = 0.7
)";
  const Traced a = run(base, 200000);
  const std::string cover = "[cover]\nelevation = 0.004\nthickness = 0.003\nindex = 1.5\nsize = [0.3, 0.3]\n";
  const Traced b = run(base + cover, 200000);
  const Traced far = run(std::string(kFourSensors) + "[object]\nshape = \"sphere\"\nradius = 0.001\nposition = [5.0, 5.0, 5.0]\n"
                                                      "[material]\nmodel = \"lambert\"\n" + cover, 1000);
  for (std::size_t i = 0; i < 16; ++i) {
    const double sphereThrough = b.p.pairs[i].power - far.p.pairs[i].power;  // the crosstalk is deterministic
    const double ratio = sphereThrough / a.p.pairs[i].power;
    EXPECT_GT(ratio, 0.55) << i;
    EXPECT_LT(ratio, 0.90) << i;
    EXPECT_GT(far.p.pairs[i].power, 0.0) << i;
  }
}

TEST(Transport, LambertSphereThroughAWindowQuadrature) {
  // Both legs through a 3 mm window of index 1.5 (single pass each way, T = (1 - R)^2 per
  // crossing pair; the R^2 orders are below 0.2 %... they are included in the code and add
  // <0.3 %, so the tolerance here is 0.5 %): quadrature over the sphere with the ray-shooting
  // reference of the slab connection.
  const Vec3 c(0.025, 0.03, 0.035);
  const double R = 0.008, rho = 0.7, elev = 0.004, th = 0.003, nidx = 1.5;
  const std::string text = std::string(kFourSensors) + R"(
[object]
shape = "sphere"
radius = 0.008
position = )" + vec(c) + R"(
[material]
model = "lambert"
reflectance = 0.7
[cover]
elevation = 0.004
thickness = 0.003
index = 1.5
)";
  const Traced r = run(text, 400000);
  const Traced far = run(std::string(kFourSensors) + "[object]\nshape = \"sphere\"\nradius = 0.001\nposition = [5.0, 5.0, 5.0]\n"
                                                      "[material]\nmodel = \"lambert\"\n[cover]\nelevation = 0.004\nthickness = 0.003\nindex = 1.5\n", 1000);
  const auto& s = r.desc.sensors;
  const int nt = 200, np = 400;
  const double top = elev + th;
  for (std::size_t k : {std::size_t(0), std::size_t(2)})
    for (std::size_t j : {std::size_t(1), std::size_t(3)}) {
      const Vec3 e = s[k].position_m, y = s[j].position_m;
      double P = 0;
      for (int ia = 0; ia < nt; ++ia)
        for (int ib = 0; ib < np; ++ib) {
          const double t = (ia + 0.5) * kPi / nt, ph = (ib + 0.5) * 2 * kPi / np;
          const Vec3 nrm(std::sin(t) * std::cos(ph), std::sin(t) * std::sin(ph), std::cos(t));
          const Vec3 x = c + R * nrm;
          if (x.z() <= top) continue;
          auto leg = [&](const Vec3& lowPt, double& cosAtX, double& cosLow) {
            const Vec3 dxy(x.x() - lowPt.x(), x.y() - lowPt.y(), 0);
            double theta = 0;
            const double D = std::max(dxy.norm(), 1e-9);
            const double g = slabReferenceG(elev - lowPt.z(), x.z() - top, th, D, nidx, &theta);
            const Vec3 dir = (std::sin(theta) * dxy / D + Vec3(0, 0, std::cos(theta))).normalized();  // from lowPt upwards
            cosAtX = nrm.dot(-dir);
            cosLow = std::cos(theta);
            const double Rf = optics::fresnelDielectric(std::cos(theta), 1.0, nidx);
            return g * (1 - Rf) * (1 - Rf);
          };
          double ci, ce, co, cr;
          const double gin = leg(e, ci, ce), gout = leg(y, co, cr);
          if (ci <= 0 || co <= 0) continue;
          const double dA = R * R * std::sin(t) * (kPi / nt) * (2 * kPi / np);
          // E at x = I(theta_e) T g_in cos(i); radiance rho/pi E; back through the window.
          P += rho / kPi * (ce * gin * ci) * co * gout * 1e-6 * cr * dA;
        }
      const double mc = r.p.pairs[k * 4 + j].power - far.p.pairs[k * 4 + j].power;
      const double tol = std::max(3 * r.p.pairs[k * 4 + j].stderr_W, 5e-3 * P);
      EXPECT_NEAR(mc, P, tol) << "pair " << k << j << " relative " << (mc - P) / P;
    }
}

// A Lambert polyhedron (a mesh of 48 triangles), turned about every axis.
constexpr const char* kTurnedPolyhedron = R"(
[object]
shape = "pentagonal-icositetrahedron"
radius = 0.01
position = [0.02, 0.03, 0.03]
rotation_deg = [10.0, 20.0, 30.0]
[material]
model = "lambert"
)";

TEST(Transport, InstancingMatchesRebuilding) {
  // The same rays through an instanced prototype or a rebuilt mesh: the same powers (hits are
  // refined in double on the same triangles).
  const std::string text = std::string(kFourSensors) + kTurnedPolyhedron;
  scenes::SceneDesc d = scenes::parseSceneString(text, "t.toml");
  const scenes::ObjectGeometry g = scenes::buildObject(d, 0);
  PositionPowers res[2];
  for (int k = 0; k < 2; ++k) {
    TraceOptions o;
    o.samples = 20000;
    o.instancing = k ? TraceOptions::Instancing::On : TraceOptions::Instancing::Off;
    const Transport t(d, g, o);
    res[k] = t.simulate(0, d.positions.at(0));
  }
  for (std::size_t i = 0; i < 16; ++i) EXPECT_TRUE(test::relNear(res[1].pairs[i].power, res[0].pairs[i].power, 1e-6)) << i;
}

TEST(Transport, InstancingFollowsItsCostModel) {
  // The model: instance when beta(T) T >= phi S E (transport.h, InstancingCost). Its
  // crossover moves with the triangles and the samples, and the compact build (cheaper per
  // triangle) moves it down.
  using C = InstancingCost;
  auto crossover = [](std::size_t T, std::size_t E) {
    const double beta = T >= C::kCompactTriangles ? C::kCompactBuildSecondsPerTriangle : C::kBuildSecondsPerTriangle;
    return beta * double(T) / (C::kInstanceSecondsPerEmitterSample * double(E));
  };
  for (const std::size_t T : {48ul, 2314ul, 20480ul, 199999ul, 200000ul, 1310720ul})
    for (const std::size_t E : {1ul, 4ul}) {
      const double s = crossover(T, E);
      EXPECT_TRUE(instancingPays(T, std::int64_t(std::floor(0.99 * s)), E)) << T << " " << E;
      EXPECT_FALSE(instancingPays(T, std::int64_t(std::ceil(1.01 * s)), E)) << T << " " << E;
    }
  // The hand (2314 triangles, four emitters; measured crossover 5000-8600 samples per emitter).
  EXPECT_TRUE(instancingPays(2314, 5000, 4));
  EXPECT_FALSE(instancingPays(2314, 20000, 4));
  // 1.3 M triangles: instanced at every sample count a study uses.
  EXPECT_TRUE(instancingPays(1310720, 200000, 4));
  // Auto traces exactly as the mode the model picks.
  const std::string text = std::string(kFourSensors) + kTurnedPolyhedron;
  scenes::SceneDesc d = scenes::parseSceneString(text, "t.toml");
  const scenes::ObjectGeometry g = scenes::buildObject(d, 0);
  for (const std::int64_t samples : {200, 20000}) {
    const bool pays = instancingPays(g.mesh.triangles.size(), samples, 4);
    EXPECT_EQ(pays, samples == 200);
    PositionPowers res[2];
    for (int k = 0; k < 2; ++k) {
      TraceOptions o;
      o.samples = samples;
      o.instancing = k ? TraceOptions::Instancing::Auto : (pays ? TraceOptions::Instancing::On : TraceOptions::Instancing::Off);
      res[k] = Transport(d, g, o).simulate(0, d.positions.at(0));
    }
    for (std::size_t i = 0; i < 16; ++i) EXPECT_EQ(res[1].pairs[i].power, res[0].pairs[i].power) << samples << " " << i;
  }
}

TEST(Transport, NonFiniteSamplesAreCountedPerEmitterAndDropped) {
  // Every 4th sample's launch throughput is NaN (fault injection): each emitter counts
  // ceil(N / 4) of them, nothing non-finite reaches a power, a standard error or the energy
  // budget, and the self pairs (no direct link: all Monte Carlo) keep 3/4 of the clean
  // run's power, the poisoned samples counting as dark ones.
  const std::string text = std::string(kFourSensors) + R"(
[object]
shape = "sphere"
radius = 0.01
position = [0.02, 0.03, 0.03]
[material]
model = "lambert"
reflectance = 0.6
)";
  const scenes::SceneDesc d = scenes::parseSceneString(text, "t.toml");
  const scenes::ObjectGeometry g = scenes::buildObject(d, 0);
  // The bidirectional estimator's receiver side is poisoned the same way: each sensor then
  // counts its emitter's and its receiver's poisoned samples.
  for (const bool bidirectional : {false, true}) {
    TraceOptions o;
    o.samples = 40001;
    o.bidirectional = bidirectional;
    const PositionPowers clean = Transport(d, g, o).simulate(0, d.positions.at(0));
    EXPECT_EQ(clean.budget.nonFiniteTotal(), 0);
    o.faultNonFiniteEvery = 4;
    const PositionPowers bad = Transport(d, g, o).simulate(0, d.positions.at(0));
    ASSERT_EQ(bad.budget.nonFinite.size(), 4u);
    for (std::size_t k = 0; k < 4; ++k) EXPECT_EQ(bad.budget.nonFinite[k], bidirectional ? 20002 : 10001) << k;
    for (const auto& p : bad.pairs) {
      EXPECT_TRUE(std::isfinite(p.power) && std::isfinite(p.stderr_W));
    }
    for (const double v : {bad.budget.emitted, bad.budget.absorbed, bad.budget.escaped, bad.budget.detected}) {
      EXPECT_TRUE(std::isfinite(v));
    }
    for (std::size_t k = 0; k < 4; ++k) {
      const PairPower &c = clean.pairs[k * 5], &b = bad.pairs[k * 5];
      ASSERT_GT(c.power, 0);
      EXPECT_NEAR(b.power, 0.75 * c.power, 5 * std::hypot(b.stderr_W, 0.75 * c.stderr_W)) << k << " " << bidirectional;
    }
  }
}

TEST(Transport, NonFiniteDeterministicTermsAreCountedPerEmitterAndDropped) {
  // Every deterministic term is NaN (fault injection). A mirror sphere's pairs are its glints
  // alone: each emitter drops one term per receiver and every power is 0, not NaN. Under a
  // window a Lambert sphere's pairs are the crosstalk (deterministic) plus the Monte Carlo:
  // the crosstalk is dropped and counted, the Monte Carlo part stays as it was, bit for bit.
  const std::string mirror = sphereWithMaterial(Vec3(0.02, 0.03, 0.03), "[material]\nmodel = \"mirror\"\nreflectance = 0.9\n");
  const std::string window = kCoverageSphere + "[cover]\nelevation = 0.004\nthickness = 0.003\nindex = 1.5\n";
  for (const bool lambert : {false, true}) {
    const std::string& text = lambert ? window : mirror;
    const scenes::SceneDesc d = scenes::parseSceneString(text, "t.toml");
    const scenes::ObjectGeometry g = scenes::buildObject(d, 0);
    TraceOptions o;
    o.samples = 4096;
    const PositionPowers clean = Transport(d, g, o).simulate(0, d.positions.at(0));
    EXPECT_EQ(clean.budget.nonFiniteTotal(), 0);
    o.faultNonFiniteTerms = true;
    const PositionPowers bad = Transport(d, g, o).simulate(0, d.positions.at(0));
    ASSERT_EQ(bad.budget.nonFinite.size(), 4u) << lambert;
    for (std::size_t k = 0; k < 4; ++k) {
      if (lambert) EXPECT_GE(bad.budget.nonFinite[k], 4) << k;  // a crosstalk term per receiver at least
      else EXPECT_EQ(bad.budget.nonFinite[k], 4) << k;
    }
    for (std::size_t i = 0; i < 16; ++i) {
      const PairPower &c = clean.pairs[i], &b = bad.pairs[i];
      ASSERT_TRUE(std::isfinite(b.power) && std::isfinite(b.stderr_W)) << lambert << " " << i;
      if (!lambert) {
        EXPECT_GT(c.power, 0) << i;
        EXPECT_EQ(b.power, 0.0) << i;
      } else {
        EXPECT_EQ(b.stderr_W, c.stderr_W) << i;  // the same Monte Carlo
        EXPECT_LT(b.power, c.power) << i;        // less the crosstalk
        EXPECT_GT(b.power, 0) << i;
      }
    }
  }
}

TEST(Transport, NarrowPhongLobeQuadrature) {
  // A glossy sphere (Phong k = 1000, lobe ~2.6 degrees): next-event connections to the
  // aperture and BRDF-sampled hits, combined by MIS, against quadrature over a patch around
  // each pair's glint (the lobe is negligible outside it).
  const Vec3 c(0.025, 0.03, 0.035);
  const double R = 0.008, rho = 0.8, k = 1000;
  const std::string text = std::string(kFourSensors) + R"(
[receiver]
area = 4e-6
[object]
shape = "sphere"
radius = 0.008
position = )" + vec(c) + R"(
[material]
model = "phong"
reflectance = 0.8
exponent = 1000.0
)";
  const Traced r = run(text, 400000);
  const auto& s = r.desc.sensors;
  for (std::size_t ke : {std::size_t(0), std::size_t(1)})
    for (std::size_t j : {std::size_t(0), std::size_t(2), std::size_t(3)}) {
      const Vec3 e = s[ke].position_m, y = s[j].position_m;
      const auto g = sphereGlintPoint(c, R, e, y);
      ASSERT_TRUE(g);
      const optics::Frame fg(((*g) - c).normalized());
      const int m = 500;
      const double L = 0.12;
      double P = 0;
      for (int ia = 0; ia < m; ++ia)
        for (int ib = 0; ib < m; ++ib) {
          const double a = -L + (ia + 0.5) * 2 * L / m, b = -L + (ib + 0.5) * 2 * L / m;
          const Vec3 n = fg.toWorld(Vec3(a, b, 1)).normalized();
          const double dOmega = (2 * L / m) * (2 * L / m) / std::pow(1 + a * a + b * b, 1.5);
          const Vec3 x = c + R * n;
          const Vec3 v1 = e - x, v2 = y - x;
          const double d1 = v1.norm(), d2 = v2.norm();
          const Vec3 wi = v1 / d1, wo = v2 / d2;
          const double ci = n.dot(wi), co = n.dot(wo);
          if (ci <= 0 || co <= 0) continue;
          const double ca = wo.dot(2 * ci * n - wi);
          if (ca <= 0) continue;
          const double f = rho * (k + 2) / (2 * kPi) * std::pow(ca, k);
          const double ct = Vec3::UnitZ().dot(-wi), cp = Vec3::UnitZ().dot(-wo);
          P += f * ct * ci / (d1 * d1) * co * 4e-6 * cp / (d2 * d2) * R * R * dOmega;
        }
      const PairPower& p = r.p.pairs[ke * 4 + j];
      const double tol = std::max(3 * p.stderr_W, 5e-3 * P);
      std::cout << "phong pair " << ke << j << ": " << p.power << " +- " << p.stderr_W << " vs " << P << "\n";
      EXPECT_NEAR(p.power, P, tol) << "pair " << ke << j;
    }
}

TEST(Transport, MirrorSphereUnderAWindowByApertureHits) {
  // Under a window a mirror's light is counted on the apertures. With an index-1 window the
  // result must be the deterministic glint's (the aperture average differs from its centre
  // value by about (r/d)^2 ~ 1 % here).
  const std::string& base = kMirrorSphereWideApertures;
  const Traced det = run(base, 1000);
  const Traced mc = run(base + "[cover]\nelevation = 0.005\nthickness = 0.002\nindex = 1.0\n", 2000000);
  for (std::size_t i = 0; i < 16; ++i) {
    const PairPower& p = mc.p.pairs[i];
    EXPECT_GT(p.stderr_W, 0.0);
    EXPECT_NEAR(p.power, det.p.pairs[i].power, 3 * p.stderr_W + 0.02 * det.p.pairs[i].power) << i;
  }
}

// The object map (TraceOptions::objectMaps): on a Lambert sphere alone the flux arriving at a
// cell of the lit cap, over the cell's area, is the mean of the emitter's irradiance
// I(theta_e) cos(i) / d^2 over the cell (2-D midpoint quadrature written here), within 3
// sigma at five cells; the cells' sum equals what the object absorbed and reflected (to
// 1e-9); turning the map on changes no power.
TEST(Transport, ObjectMapIsTheIrradianceOnALambertSphere) {
  const Vec3 c(0.025, 0.03, 0.035);
  const double R = 0.008;
  const std::string text = std::string(kFourSensors) + R"(
[emitter]
exponent = 1.0
[object]
shape = "sphere"
radius = 0.008
position = )" + vec(c) + R"(
[material]
model = "lambert"
reflectance = 0.7
)";
  const scenes::SceneDesc d = scenes::parseSceneString(text, "t.toml");
  const scenes::ObjectGeometry g = scenes::buildObject(d, 0);
  TraceOptions o;
  o.samples = 400000;
  o.seed = 3;
  const PositionPowers plain = Transport(d, g, o).simulate(0, c);
  o.objectMaps = true;
  const PositionPowers p = Transport(d, g, o).simulate(0, c);
  for (std::size_t i = 0; i < 16; ++i) EXPECT_EQ(p.pairs[i].power, plain.pairs[i].power) << i;
  const ObjectCells cells = ObjectCells::of(g);
  ASSERT_TRUE(cells.sphere);
  ASSERT_EQ(p.objectMaps.size(), 4u);
  for (std::size_t k = 0; k < 4; ++k) {
    const ObjectMap& m = p.objectMaps[k];
    ASSERT_EQ(m.incident.size(), cells.count);
    double sum = 0;
    for (double v : m.incident) sum += v;
    EXPECT_GT(sum, 0);
    EXPECT_TRUE(test::relNear(sum, m.absorbed + m.reflected, 1e-9)) << sum << " vs " << m.absorbed + m.reflected;
    EXPECT_TRUE(test::relNear(m.reflected, 0.7 * sum, 1e-9));  // Lambert weight = reflectance
  }
  // Emitter A at the origin: the five cells nearest the sub-emitter point and around it.
  const Vec3 e = d.sensors[0].emitterPosition();
  const Vec3 toE = (e - c).normalized();
  const ObjectMap& m = p.objectMaps[0];
  int checked = 0;
  for (const double tilt : {0.0, 0.5, 0.9}) {
    for (const double turn : tilt == 0.0 ? std::vector<double>{0.0} : std::vector<double>{0.0, kPi}) {
      const optics::Frame f(toE);
      const Vec3 dir = f.toWorld(Vec3(std::sin(tilt) * std::cos(turn), std::sin(tilt) * std::sin(turn), std::cos(tilt)));
      const std::size_t cell = cells.cellOf(dir);
      const int i = int(cell / std::size_t(cells.nPhi)), j = int(cell % std::size_t(cells.nPhi));
      const int q = 40;
      double E = 0, A = 0;
      for (int a = 0; a < q; ++a)
        for (int b = 0; b < q; ++b) {
          const double th = kPi * (i + (a + 0.5) / q) / cells.nTheta, ph = 2 * kPi * (j + (b + 0.5) / q) / cells.nPhi;
          const Vec3 n(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
          const Vec3 v = e - (c + R * n);
          const double dd = v.norm(), ci = n.dot(v) / dd;
          const double dA = R * R * std::sin(th) * (kPi / cells.nTheta / q) * (2 * kPi / cells.nPhi / q);
          if (ci > 0) E += d.sensors[0].emitterIntensity(-v / dd) * ci / (dd * dd) * dA;
          A += dA;
        }
      const double area = cells.area(cell, R, g.mesh);
      EXPECT_TRUE(test::relNear(area, A, 1e-3)) << area << " vs " << A;
      const double mean = m.incident[cell], sigma = std::sqrt((m.incident2[cell] - mean * mean) / double(m.samples - 1));
      EXPECT_NEAR(mean, E, 3 * sigma) << "cell " << cell << ": " << mean / area << " W/m^2 vs " << E / area << " (sigma "
                                      << sigma / mean << " relative)";
      EXPECT_LT(sigma, 0.05 * mean);
      ++checked;
    }
  }
  EXPECT_EQ(checked, 5);
}

// On a Lambert mesh with a Lambert board the accumulator still conserves energy per emitter:
// arrivals on the triangles (direct, from the board and from the object itself) = absorbed +
// reflected by the object.
TEST(Transport, ObjectMapConservesEnergyOnAMeshOverABoard) {
  const std::string text = std::string(kFourSensors) + R"(
[object]
shape = "pentagonal-icositetrahedron"
radius = 0.01
position = [0.02, 0.03, 0.02]
rotation_deg = [10.0, 20.0, 30.0]
[material]
model = "lambert"
reflectance = 0.6
[board]
size = [0.2, 0.16]
center = [0.02, 0.03, 0.0]
normal = [0.0, 0.0, 1.0]
material = { model = "lambert", reflectance = 0.5 }
)";
  const scenes::SceneDesc d = scenes::parseSceneString(text, "t.toml");
  const scenes::ObjectGeometry g = scenes::buildObject(d, 0);
  TraceOptions o;
  o.samples = 20000;
  o.objectMaps = true;
  const PositionPowers p = Transport(d, g, o).simulate(0, d.positions.at(0));
  const ObjectCells cells = ObjectCells::of(g);
  EXPECT_FALSE(cells.sphere);
  EXPECT_EQ(cells.count, g.mesh.triangles.size());
  for (const auto& m : p.objectMaps) {
    ASSERT_EQ(m.incident.size(), g.mesh.triangles.size());
    double sum = 0;
    std::size_t lit = 0;
    for (double v : m.incident) sum += v, lit += v > 0;
    EXPECT_GT(lit, 10u);
    EXPECT_TRUE(test::relNear(sum, m.absorbed + m.reflected, 1e-9)) << sum << " vs " << m.absorbed + m.reflected;
  }
}

// Where the detected light last reflected (ObjectMap::detected): on a Lambert sphere alone
// (no board, no window; the sensors face up in one plane, so no direct link) every pair's
// power is light whose last reflection was on the ball, so the cells' sum is the pair's power
// (to 1e-9); the cells that send light to a receiver are ones the emitter lights.
TEST(Transport, ObjectMapOfDetectedLightSumsToThePairsPower) {
  const std::string text = std::string(kFourSensors) + R"(
[object]
shape = "sphere"
radius = 0.008
position = [0.025, 0.03, 0.035]
[material]
model = "lambert"
reflectance = 0.7
)";
  const scenes::SceneDesc d = scenes::parseSceneString(text, "t.toml");
  const scenes::ObjectGeometry g = scenes::buildObject(d, 0);
  TraceOptions o;
  o.samples = 20000;
  o.objectMaps = true;
  const PositionPowers p = Transport(d, g, o).simulate(0, d.positions.at(0));
  for (std::size_t k = 0; k < 4; ++k)
    for (std::size_t j = 0; j < 4; ++j) {
      const auto& det = p.objectMaps[k].detected.at(j);
      double sum = 0;
      for (std::size_t c = 0; c < det.size(); ++c) {
        sum += det[c];
        if (det[c] > 0) {
          EXPECT_GT(p.objectMaps[k].incident[c], 0) << k << j << " cell " << c;
        }
      }
      EXPECT_GT(sum, 0);
      EXPECT_TRUE(test::relNear(sum, p.pairs[k * 4 + j].power, 1e-9)) << k << j << ": " << sum << " vs " << p.pairs[k * 4 + j].power;
    }
}

// Time to precision: seconds x (stderr / power)^2 per pair; the median over the self pairs,
// the worst pair by name; deterministic pairs (stderr 0) and dark ones left out.
TEST(Transport, PrecisionCostIsTimeTimesRelativeVariance) {
  scenes::SceneDesc d;  // precisionCost reads the sensors' names only
  d.sensors.resize(3);
  d.sensors[0].name = "A", d.sensors[1].name = "B", d.sensors[2].name = "C";
  raytrace::PositionPowers pp;
  pp.pairs.assign(9, raytrace::PairPower{});
  auto set = [&](std::size_t e, std::size_t r, double p, double se) { pp.pairs[e * 3 + r] = {p, se}; };
  set(0, 0, 2.0, 0.02);   // rel 1e-2 -> cost 2 * 1e-4
  set(1, 1, 1.0, 0.03);   // rel 3e-2 -> 2 * 9e-4
  set(2, 2, 4.0, 0.0);    // deterministic: left out
  set(0, 1, 1.0, 0.1);    // rel 0.1 -> 2 * 1e-2: the worst
  set(1, 0, 0.0, 0.0);    // dark: left out
  const raytrace::PrecisionCost c = raytrace::precisionCost(d, pp, 2.0);
  EXPECT_EQ(c.pairs, 3u);
  EXPECT_EQ(c.selfPairs, 2u);
  EXPECT_NEAR(c.medianSelfCost, 0.5 * (2e-4 + 18e-4), 1e-15);
  EXPECT_NEAR(c.worstCost, 2e-2, 1e-15);
  EXPECT_EQ(c.worstPair, "A -> B");
}


TEST(Transport, BatchPlansAndStudentFactor) {
  TraceOptions o;
  o.samples = 100000, o.batchSize = 4096;
  BatchPlan p = BatchPlan::of(o);  // Sobol': 32 batches of 3125
  EXPECT_EQ(p.count, 32);
  std::int64_t n = 0;
  for (std::uint64_t b = 0; b < std::uint64_t(p.count); ++b) {
    EXPECT_EQ(p.size(b, n), 3125);
    n += p.size(b, n);
  }
  EXPECT_EQ(n, 100000);
  o.samples = 1000003;  // batches of at most 4096, sizes within one sample of each other
  p = BatchPlan::of(o);
  n = 0;
  std::int64_t lo = o.samples, hi = 0;
  for (std::uint64_t b = 0; b < std::uint64_t(p.count); ++b) {
    const std::int64_t m = p.size(b, n);
    lo = std::min(lo, m), hi = std::max(hi, m), n += m;
  }
  EXPECT_EQ(n, o.samples);
  EXPECT_LE(hi, 4096);
  EXPECT_LE(hi - lo, 1);
  o.samples = 10;  // fewer samples than kMinBatches: one per batch
  p = BatchPlan::of(o);
  EXPECT_EQ(p.count, 10);
  EXPECT_EQ(p.size(3, 3), 1);
  o.sampler = optics::SampleStream::Kind::Independent, o.samples = 10000;  // batchSize, the last partial
  p = BatchPlan::of(o);
  EXPECT_EQ(p.size(0, 0), 4096);
  EXPECT_EQ(p.size(2, 8192), 10000 - 8192);
  // Student's t_(nu, 0.975) (tables: 2.042 at 30, 2.021 at 40, 2.000 at 60, 1.980 at 120).
  const double z = 1.959963984540054;
  EXPECT_NEAR(studentFactor95(30) * z, 2.042, 1e-3);
  EXPECT_NEAR(studentFactor95(31) * z, 2.0395, 1e-3);
  EXPECT_NEAR(studentFactor95(40) * z, 2.021, 1e-3);
  EXPECT_NEAR(studentFactor95(60) * z, 2.000, 1e-3);
  EXPECT_NEAR(studentFactor95(120) * z, 1.980, 1e-3);
  EXPECT_NEAR(studentFactor95(1000000), 1.0, 1e-5);
}

TEST(Transport, RelativeErrorTargetStopsAfterTheFirstBatchesThatReachIt) {
  // Sobol' points: the target is checked from the 32nd batch on; a loose target stops there,
  // a target a third of the error reached there stops later, before the budget, and the
  // errors are at or below their targets.
  const std::string text = sphereWithMaterial(Vec3(0.025, 0.03, 0.035), "[material]\nmodel = \"lambert\"\nreflectance = 0.7\n");
  Traced r{scenes::parseSceneString(text, "test.toml"), {}};
  const scenes::ObjectGeometry g = scenes::buildObject(r.desc, 0);  // the transport keeps a reference
  auto traced = [&](double target) {
    TraceOptions o;
    o.samples = 1024 * 4000, o.batchSize = 1024, o.targetRelError = target;
    return Transport(r.desc, g, o).simulate(0, r.desc.positions.at(0));
  };
  double worst = 0;
  double target = 1e-2;
  for (int pass = 0; pass < 2; ++pass) {
    const PositionPowers p = traced(target);
    for (std::size_t k = 0; k < 4; ++k) {
      const std::int64_t used = p.samplesUsed[k];
      EXPECT_EQ(used % 1024, 0) << used;
      if (pass == 0) EXPECT_EQ(used, 32 * 1024) << k;
      else EXPECT_GT(used, 32 * 1024) << k;
      EXPECT_LT(used, 1024 * 4000) << k;
      for (std::size_t j = 0; j < 4; ++j) {
        const auto& pp = p.pairs[k * 4 + j];
        EXPECT_LE(pp.stderr_W, target * pp.power) << k << j;
        if (pass == 0) worst = std::max(worst, pp.stderr_W / pp.power);
      }
    }
    target = worst / 3;
  }
}

TEST(Transport, MeasuredMerlBrdfGivesTheAnalyticPowers) {
  // A MERL file written from Lambert, and one from Phong, traced on a sphere: the powers of
  // the analytic BRDF (quadrature of that BRDF), within max(3 sigma, 0.2 %).
  const Vec3 c(0.025, 0.03, 0.035);
  const optics::Brdf lambert = optics::LambertBrdf{0.7}, phong = optics::PhongBrdf{0.8, 20.0};
  for (const auto& [name, analytic] : {std::pair{"lambert", lambert}, std::pair{"phong", phong}}) {
    const std::string file = tempPath(std::string(name) + ".binary");
    optics::writeMerl(file, [&](const Vec3& wi, const Vec3& wo) { return optics::eval(analytic, wi, wo); });
    const Traced r = run(sphereWithMaterial(c, "[material]\nmodel = \"measured\"\nfile = \"" + file + "\"\n"), 200000);
    ASSERT_EQ(r.desc.material.model, scenes::MaterialModel::Measured);
    const auto& s = r.desc.sensors;
    for (std::size_t k = 0; k < 4; ++k)
      for (std::size_t j : {std::size_t(0), std::size_t(2)}) {
        const double P = convexSphereQuadrature(c, 0.008, s[k].position_m, s[j].position_m,
                                                [&](const Vec3& wi, const Vec3& wo) { return optics::eval(analytic, wi, wo); });
        const PairPower& p = r.p.pairs[k * 4 + j];
        std::cout << name << " merl pair " << k << j << ": " << p.power << " +- " << p.stderr_W << " vs " << P << " ("
                  << (p.power - P) / p.stderr_W << " sigma)\n";
        EXPECT_TRUE(agrees(p, P)) << name << " pair " << k << j;
      }
  }
}

TEST(Transport, MixtureMaterialQuadrature) {
  // Diffuse + glossy: 0.6 x Lambert 0.7 + 0.4 x Phong (0.8, k = 20), against the quadrature
  // of that sum; with the emitter estimator and the bidirectional one (the mixture's pdf in
  // both sides' weights).
  const Vec3 c(0.025, 0.03, 0.035);
  const std::string text = sphereWithMaterial(c, R"([material]
model = "mixture"
components = [ { model = "lambert", reflectance = 0.7, weight = 0.6 },
               { model = "phong", reflectance = 0.8, exponent = 20.0, weight = 0.4 } ]
)");
  const optics::PhongBrdf phong{0.8, 20.0};
  for (const std::string& extra : {std::string(), std::string(kBidirectional)}) {
    const Traced r = run(text + extra, 200000);
    const auto& s = r.desc.sensors;
    for (std::size_t k = 0; k < 4; ++k)
      for (std::size_t j : {std::size_t(0), std::size_t(3)}) {
        const double P = convexSphereQuadrature(c, 0.008, s[k].position_m, s[j].position_m, [&](const Vec3& wi, const Vec3& wo) {
          return 0.6 * (wi.z() > 0 && wo.z() > 0 ? 0.7 / kPi : 0.0) + 0.4 * phong.eval(wi, wo);
        });
        const PairPower& p = r.p.pairs[k * 4 + j];
        std::cout << scenes::estimatorName(r.desc.simulation.bidirectional) << " mixture pair " << k << j << ": " << p.power << " +- "
                  << p.stderr_W << " vs " << P << " (" << (p.power - P) / p.stderr_W << " sigma)\n";
        EXPECT_TRUE(agrees(p, P)) << scenes::estimatorName(r.desc.simulation.bidirectional) << " pair " << k << j;
      }
  }
}

TEST(Transport, TwoMaterialMeshIsTheSumOfItsParts) {
  // An OBJ/MTL cube, three faces "shiny" and three "matt", mapped by object.material_map to a
  // mirror and a Lambert material: on a convex object every path meets one face, so the
  // powers are those of the mirror faces alone (matt black) plus those of the matt faces alone
  // (shiny black), pair by pair.
  const std::string dir = tempPath("cube");
  std::filesystem::create_directories(dir);
  std::ofstream(dir + "/cube.mtl") << "newmtl shiny\nKd 0.8 0.8 0.8\nnewmtl matt\nKd 0.5 0.5 0.5\n";
  std::ofstream(dir + "/cube.obj") << "mtllib cube.mtl\n"
                                      "v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nv -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1\n"
                                      "usemtl shiny\nf 1 4 3 2\nf 2 3 7 6\nf 3 4 8 7\n"
                                      "usemtl matt\nf 5 6 7 8\nf 1 2 6 5\nf 1 5 8 4\n";
  auto scene = [&](const char* shiny, const char* matt) {
    return std::string(kFourSensors) + R"(
[object]
shape = "mesh"
mesh = ")" + dir + R"(/cube.obj"
scale = 0.02
rotation_deg = [10.0, 15.0, 5.0]
position = [0.03, 0.035, 0.055]
material_map = { shiny = ")" + shiny + R"(", matt = ")" + matt + R"(" }
[materials.mirror]
model = "mirror"
reflectance = 0.9
[materials.lambert]
model = "lambert"
reflectance = 0.7
[materials.black]
model = "lambert"
reflectance = 0.0
)";
  };
  const Traced both = run(scene("mirror", "lambert"), 100000);
  const Traced mirrorOnly = run(scene("mirror", "black"), 100000);
  const Traced lambertOnly = run(scene("black", "lambert"), 100000);
  int mirrorLit = 0, mattLit = 0;
  for (std::size_t i = 0; i < 16; ++i) {
    const PairPower &a = both.p.pairs[i], &m = mirrorOnly.p.pairs[i], &l = lambertOnly.p.pairs[i];
    mirrorLit += m.power > 0, mattLit += l.power > 0;
    const double sigma = std::sqrt(a.stderr_W * a.stderr_W + m.stderr_W * m.stderr_W + l.stderr_W * l.stderr_W);
    EXPECT_NEAR(a.power, m.power + l.power, std::max(3 * sigma, 1e-9 * a.power)) << "pair " << i;
    if (a.power > 0) std::cout << "pair " << i << ": " << (a.power - m.power - l.power) / std::max(sigma, 1e-300) << " sigma\n";
  }
  std::cout << "two-material cube: " << mirrorLit << " of 16 pairs see a mirror face's glint, " << mattLit
            << " the matt faces; pair 0: " << both.p.pairs[0].power
            << " = " << mirrorOnly.p.pairs[0].power << " + " << lambertOnly.p.pairs[0].power << "\n";
  EXPECT_GT(mirrorLit, 0);
  EXPECT_GT(mattLit, 0);
}

namespace {

// Two objects: a Lambert sphere (tracked) and a fixed Lambert plate beside it, facing it. No
// sensor's line to either object passes the other (checked by the reference), so the only
// coupling is their interreflection.
constexpr double kBallR = 0.01, kBallRho = 0.6, kPlateRho = 0.5;
const Vec3 kBallC(0, 0, 0.05);
constexpr double kPlateX = 0.025, kPlateY0 = -0.02, kPlateY1 = 0.02, kPlateZ0 = 0.03, kPlateZ1 = 0.07;

std::string ballAndPlate(const std::string& plateObj, std::int64_t seed) {
  return R"(
[[sensors]]
name = "A"
position = [0.0, 0.0, 0.0]
[[sensors]]
name = "B"
position = [0.015, -0.005, 0.0]
[[sensors]]
name = "C"
position = [0.005, 0.015, 0.0]
[emitter]
exponent = 1.0
[receiver]
exponent = 1.0
area = 1e-6
[materials.ball]
model = "lambert"
reflectance = 0.6
[materials.plate]
model = "lambert"
reflectance = 0.5
[[objects]]
shape = "sphere"
radius = 0.01
material = "ball"
[[objects]]
shape = "mesh"
mesh = ")" + plateObj + R"("
anchor = "origin"
position = [0.0, 0.0, 0.0]
material = "plate"
[positions]
list = [)" + vec(kBallC) + R"(]
[simulation]
seed = )" + std::to_string(seed) + "\n";
}

// The reference, from first principles: Lambert surfaces exchange light as radiosity does,
// M_i = rho_i (E0_i + sum_j M_j cos_i cos_j / (pi r_ij^2) A_j) (M the exitance, E0 the
// emitter's irradiance I0 cos(theta_e) cos_i / d^2), and receiver j sees
// P = sum_i M_i / pi * cos_o A_i * A cos(phi) / d^2. The single-scattering part (M = rho E0)
// by fine midpoint quadrature; the interreflection (every order: the radiosity system solved
// by iteration) on coarser patches, sphere (theta, phi) x plate (y, z). The sphere cannot see
// itself and the plane cannot see itself, so only sphere <-> plate couples.
struct BallPlateReference {
  struct Patch {
    Vec3 x, n;
    double A, rho;
  };
  std::vector<Patch> ball, plate;
  static std::vector<Patch> ballPatches(int nt, int np) {
    std::vector<Patch> out;
    for (int a = 0; a < nt; ++a)
      for (int b = 0; b < np; ++b) {
        const double th = (a + 0.5) * kPi / nt, ph = (b + 0.5) * 2 * kPi / np;
        const Vec3 n(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
        out.push_back({kBallC + kBallR * n, n, kBallR * kBallR * std::sin(th) * (kPi / nt) * (2 * kPi / np), kBallRho});
      }
    return out;
  }
  static std::vector<Patch> platePatches(int ny, int nz) {
    std::vector<Patch> out;
    const double dy = (kPlateY1 - kPlateY0) / ny, dz = (kPlateZ1 - kPlateZ0) / nz;
    for (int a = 0; a < ny; ++a)
      for (int b = 0; b < nz; ++b)
        out.push_back({Vec3(kPlateX, kPlateY0 + (a + 0.5) * dy, kPlateZ0 + (b + 0.5) * dz), Vec3(-1, 0, 0), dy * dz, kPlateRho});
    return out;
  }
  // Does the open segment p -> q pass through the ball?
  static bool throughBall(const Vec3& p, const Vec3& q) {
    const Vec3 d = q - p;
    const double t = std::clamp((kBallC - p).dot(d) / d.squaredNorm(), 0.0, 1.0);
    return (p + t * d - kBallC).norm() < kBallR * (1 - 1e-9);
  }
  // The emitter's irradiance at a patch (sensor normals +z, I0 = 1 W/sr, exponent 1).
  static double E0(const Patch& p, const Vec3& e, bool onBall) {
    const Vec3 v = e - p.x;
    const double d = v.norm(), ci = p.n.dot(v) / d, ct = -v.z() / d;
    if (ci <= 0 || ct <= 0) return 0;
    if (!onBall && throughBall(e, p.x)) ADD_FAILURE() << "the ball shadows the plate: the geometry is not the intended one";
    return ct * ci / (d * d);
  }
  // The receiver's power per unit exitance of a patch (A = 1e-6 m^2, exponent 1).
  static double G(const Patch& p, const Vec3& y) {
    const Vec3 v = y - p.x;
    const double d = v.norm(), co = p.n.dot(v) / d, cp = -v.z() / d;
    if (co <= 0 || cp <= 0) return 0;
    return co * p.A / kPi * 1e-6 * cp / (d * d);
  }
  static double single(const std::vector<Patch>& ps, const Vec3& e, const Vec3& y, bool onBall) {
    double P = 0;
    for (const auto& p : ps) P += p.rho * E0(p, e, onBall) * G(p, y);
    return P;
  }
  // K[i * np + j]: cos_i cos_j / (pi r^2) between ball patch i and plate patch j (0 where they
  // do not see each other: behind the ball's tangent plane or the plate's back).
  std::vector<double> k;
  void couple() {
    const std::size_t np = plate.size();
    k.assign(ball.size() * np, 0.0);
    for (std::size_t i = 0; i < ball.size(); ++i)
      for (std::size_t j = 0; j < np; ++j) {
        const Vec3 v = plate[j].x - ball[i].x;
        const double r2 = v.squaredNorm(), r = std::sqrt(r2);
        const double ci = ball[i].n.dot(v) / r, cj = -plate[j].n.dot(v) / r;
        if (ci > 0 && cj > 0) k[i * np + j] = ci * cj / (kPi * r2);
      }
  }
  // The interreflected part: every order (the iteration converges geometrically, by about
  // rho_b rho_p F_bp F_pb < 1e-2 per round, so 12 rounds leave < 1e-20), on the coarse patches.
  double multiple(const Vec3& e, const Vec3& y) const {
    const std::size_t nb = ball.size(), np = plate.size();
    std::vector<double> Mb(nb), Mp(np), E0b(nb), E0p(np);
    for (std::size_t i = 0; i < nb; ++i) E0b[i] = E0(ball[i], e, true), Mb[i] = kBallRho * E0b[i];
    for (std::size_t j = 0; j < np; ++j) E0p[j] = E0(plate[j], e, false), Mp[j] = kPlateRho * E0p[j];
    for (int it = 0; it < 12; ++it) {
      std::vector<double> nb2(nb), np2(np);
      for (std::size_t i = 0; i < nb; ++i) {
        double s = 0;
        for (std::size_t j = 0; j < np; ++j) s += k[i * np + j] * Mp[j] * plate[j].A;
        nb2[i] = kBallRho * (E0b[i] + s);
      }
      for (std::size_t j = 0; j < np; ++j) {
        double s = 0;
        for (std::size_t i = 0; i < nb; ++i) s += k[i * np + j] * Mb[i] * ball[i].A;
        np2[j] = kPlateRho * (E0p[j] + s);
      }
      Mb.swap(nb2), Mp.swap(np2);
    }
    double P = 0;
    for (std::size_t i = 0; i < nb; ++i) P += (Mb[i] - kBallRho * E0b[i]) * G(ball[i], y);
    for (std::size_t j = 0; j < np; ++j) P += (Mp[j] - kPlateRho * E0p[j]) * G(plate[j], y);
    return P;
  }
};

std::string plateObj() {
  const std::string path = tempPath("plate.obj");
  std::ofstream(path) << "v " << kPlateX << " " << kPlateY0 << " " << kPlateZ0 << "\nv " << kPlateX << " " << kPlateY1 << " "
                      << kPlateZ0 << "\nv " << kPlateX << " " << kPlateY1 << " " << kPlateZ1 << "\nv " << kPlateX << " " << kPlateY0
                      << " " << kPlateZ1 << "\nf 1 2 3\nf 1 3 4\n";
  return path;
}

}  // namespace

TEST(Transport, SphereAndFixedPlateWithTheirInterreflectionQuadrature) {
  const Traced r = run(ballAndPlate(plateObj(), 3), 1000000);
  BallPlateReference ref;
  ref.ball = BallPlateReference::ballPatches(40, 80);
  ref.plate = BallPlateReference::platePatches(40, 40);
  ref.couple();
  const auto fineBall = BallPlateReference::ballPatches(600, 1200), finePlate = BallPlateReference::platePatches(500, 500);
  const auto& s = r.desc.sensors;
  ASSERT_EQ(r.desc.fixedObjects.size(), 1u);
  for (std::size_t k = 0; k < 3; ++k)
    for (std::size_t j = 0; j < 3; ++j) {
      const Vec3 e = s[k].position_m, y = s[j].position_m;
      const double ball = BallPlateReference::single(fineBall, e, y, true), plate = BallPlateReference::single(finePlate, e, y, false);
      const double inter = ref.multiple(e, y);
      const double P = ball + plate + inter;
      const PairPower& pp = r.p.pairs[k * 3 + j];
      const double tol = std::max(3 * pp.stderr_W, 3e-3 * P);
      EXPECT_NEAR(pp.power, P, tol) << "pair " << k << j << ": ball " << ball << ", plate " << plate << ", interreflection " << inter;
      // The interreflection is resolved: leaving it out would fail.
      EXPECT_GT(inter, 2 * tol) << "pair " << k << j;
      if (k == j) {
        std::cout << "pair " << k << j << ": traced " << pp.power << " +- " << pp.stderr_W << ", reference " << P << " (ball " << ball
                  << ", plate " << plate << ", interreflection " << inter << "), " << (pp.power - P) / P * 100 << " %\n";
      }
    }
}

TEST(Transport, AFixedObjectShadowsTheDirectLinkExactly) {
  // Three LEDs in the plane, a photodiode 2 cm above the origin facing down: the direct links
  // are I0 cos(theta_e) A cos(phi) / d^2. A black fixed ball 2 mm in radius beside the link
  // L1 -> PD, its centre 1.9 mm (blocks) or 2.1 mm (clear) from the line: L1's power is 0 or
  // the direct value exactly; L2 and L3 are never touched. Everything black, so the powers
  // are the deterministic direct terms alone.
  auto scene = [](double offset_mm, const std::string& blocker) {
    const double s = offset_mm / 10 / std::sqrt(2.0);
    const Vec3 c(1 + s, 0, 1 + s);  // cm: the midpoint of the link moved along (1, 0, 1)
    return R"(
units = "cm"
pairs = "all"
[emitter]
exponent = 1.0
[receiver]
area = 0.01
exponent = 1.0
[[receivers]]
name = "PD"
position = [0.0, 0.0, 2.0]
normal = [0.0, 0.0, -1.0]
[[emitters]]
name = "L1"
position = [2.0, 0.0, 0.0]
[[emitters]]
name = "L2"
position = [-1.0, 1.7320508075688772, 0.0]
[[emitters]]
name = "L3"
position = [-1.0, -1.7320508075688772, 0.0]
[materials.black]
model = "lambert"
reflectance = 0.0
[[objects]]
shape = "sphere"
radius = 0.5
position = [0.0, 6.0, 6.0]
material = "black"
[[objects]]
)" + blocker + "\nposition = " + vec(c) + R"(
material = "black"
)";
  };
  auto direct = [](const Vec3& e, const Vec3& y) {
    const Vec3 v = y - e;
    const double d = v.norm();
    return (v.z() / d) * 1e-6 * (v.z() / d) / (d * d);  // I0 = 1 W/sr, A = 0.01 cm^2, both exponents 1
  };
  const Vec3 y(0, 0, 0.02);
  const Vec3 leds[] = {Vec3(0.02, 0, 0), Vec3(-0.01, 0.017320508075688772, 0), Vec3(-0.01, -0.017320508075688772, 0)};
  for (const std::string& blocker : {std::string("shape = \"sphere\"\nradius = 0.2"),
                                    std::string("shape = \"trapezoidal-icositetrahedron\"\nradius = 0.2")}) {
    for (const double offset : {1.9, 2.1, 30.0}) {
      const Traced r = run(scene(offset, blocker), 1000);
      ASSERT_EQ(r.desc.fixedObjects.size(), 1u);
      const std::size_t pd = 3;  // the elements: [[emitters]] L1..L3, then [[receivers]] PD
      for (std::size_t k = 1; k <= 3; ++k) {
        const PairPower& p = r.p.pairs[(k - 1) * 4 + pd];
        // The icositetrahedron's circumradius is 2 mm: its inradius is smaller, so at 1.9 mm it
        // may or may not block; the ball's answer is exact either way.
        const bool ball = blocker.find("\"sphere\"") != std::string::npos;
        const double want = (k == 1 && offset < 2) ? 0.0 : direct(leds[k - 1], y);
        if (k == 1 && offset < 2 && !ball) continue;
        EXPECT_NEAR(p.power, want, 1e-12 * direct(leds[k - 1], y)) << blocker << ", offset " << offset << " mm, L" << k;
        EXPECT_EQ(p.stderr_W, 0.0);
      }
    }
  }
}

// ---- The bidirectional estimator (transport.h): receiver-side paths weighted against the
// emitter side's by the balance heuristic. Each reference below is the same analytic
// quadrature the emitter side is held to; the receiver side alone (receiverSideOnly) must meet
// it by itself, so that neither side's error can hide behind a small weight.

TEST(Transport, BidirectionalLambertSphereQuadrature) {
  // Every pair of the four sensors under a convex Lambert sphere: single scattering.
  const Vec3 c(0.025, 0.03, 0.035);
  const std::string text = sphereWithMaterial(c, "[material]\nmodel = \"lambert\"\nreflectance = 0.7\n") + kBidirectional;
  const scenes::SceneDesc d = scenes::parseSceneString(text, "test.toml");
  std::vector<double> ref;
  for (std::size_t k = 0; k < 4; ++k)
    for (std::size_t j = 0; j < 4; ++j)
      ref.push_back(convexSphereQuadrature(c, 0.008, d.sensors[k].position_m, d.sensors[j].position_m,
                                           [](const Vec3& wi, const Vec3& wo) { return wi.z() > 0 && wo.z() > 0 ? 0.7 / kPi : 0.0; }));
  for (const bool receiverOnly : {false, true}) {
    const Traced r = run(text, 200000, 7, 0, optics::SampleStream::Kind::Sobol, receiverOnly);
    ASSERT_TRUE(r.desc.simulation.bidirectional);
    for (std::size_t i = 0; i < 16; ++i)
      EXPECT_TRUE(agrees(r.p.pairs[i], ref[i])) << (receiverOnly ? "receiver side" : "both sides") << ", pair " << i / 4 << i % 4;
    EXPECT_EQ(r.p.receiverSamplesUsed, std::vector<std::int64_t>(4, 200000));
  }
}

TEST(Transport, BidirectionalPhongSphereQuadrature) {
  // A glossy sphere (normalised Phong, k = 20): three strategies share each path (the
  // emitter's connection, its BRDF-sampled aperture hit, the receiver's connection).
  const Vec3 c(0.025, 0.03, 0.035);
  const double rho = 0.8, k = 20;
  const std::string text = std::string(kFourSensors) + "[receiver]\narea = 4e-6\n[object]\nshape = \"sphere\"\nradius = 0.008\nposition = " +
                           vec(c) + "\n[material]\nmodel = \"phong\"\nreflectance = 0.8\nexponent = 20.0\n" + kBidirectional;
  auto phong = [&](const Vec3& wi, const Vec3& wo) {
    const double ca = wo.dot(Vec3(-wi.x(), -wi.y(), wi.z()));
    return wi.z() > 0 && wo.z() > 0 && ca > 0 ? rho * (k + 2) / (2 * kPi) * std::pow(ca, k) : 0.0;
  };
  const scenes::SceneDesc d = scenes::parseSceneString(text, "test.toml");
  std::vector<double> ref;
  for (std::size_t e = 0; e < 4; ++e)
    for (std::size_t j = 0; j < 4; ++j)  // A = 4e-6
      ref.push_back(4.0 * convexSphereQuadrature(c, 0.008, d.sensors[e].position_m, d.sensors[j].position_m, phong, 900, 1800));
  for (const bool receiverOnly : {false, true}) {
    const Traced r = run(text, 200000, 7, 0, optics::SampleStream::Kind::Sobol, receiverOnly);
    for (std::size_t i = 0; i < 16; ++i)
      EXPECT_TRUE(agrees(r.p.pairs[i], ref[i])) << (receiverOnly ? "receiver side" : "both sides") << ", pair " << i / 4 << i % 4;
  }
}

TEST(Transport, BidirectionalLambertBoardQuadrature) {
  // The plate under the sensors: the emitter side's launch is the mixture of the cone towards
  // the object and the emitter's own distribution (the weights must use it), the receiver
  // side's paths start on apertures facing the plate.
  const std::string text = kOverABoard + kBidirectional;
  for (const bool receiverOnly : {false, true}) {
    const Traced r = run(text, 200000, 7, 0, optics::SampleStream::Kind::Sobol, receiverOnly);
    const auto& s = r.desc.sensors;
    for (std::size_t k = 0; k < 3; ++k)
      for (std::size_t j = 0; j < 3; ++j)
        EXPECT_TRUE(agrees(r.p.pairs[k * 3 + j], lambertBoardQuadrature(s[k].position_m, s[j].position_m)))
            << (receiverOnly ? "receiver side" : "both sides") << ", pair " << k << j;
  }
}

TEST(Transport, BidirectionalTwoPlaneReceiversAreSampledByTheirResponse) {
  // Receivers with a cos^1 / cos^6 two-plane datasheet over the plate: the receiver side draws
  // its directions in proportion to that response (optics::responseAsSource), and the weights
  // use its pdf; the reference composes the planes by azimuth (from the world x axis).
  const std::string text = "[receiver]\npattern = " + cosineTable(1) + "\npattern_90 = " + cosineTable(6) + "\n" + kOverABoard + kBidirectional;
  for (const bool receiverOnly : {false, true}) {
    const Traced r = run(text, 200000, 7, 0, optics::SampleStream::Kind::Sobol, receiverOnly);
    ASSERT_TRUE(r.desc.sensors[0].receiver.asymmetric());
    const auto& s = r.desc.sensors;
    for (std::size_t k = 0; k < 3; k += 2)
      for (std::size_t j = 0; j < 3; ++j) {
        const double P = boardQuadrature(s[k].position_m, s[j].position_m, [](double c, const Vec3&) { return c; },
                                         [](double c, const Vec3& v) { return twoPlanes(c, v, 1, 6); });
        EXPECT_TRUE(agrees(r.p.pairs[k * 3 + j], P)) << (receiverOnly ? "receiver side" : "both sides") << ", pair " << k << j;
      }
  }
}

TEST(Transport, BidirectionalStandardErrorsAreHonest) {
  // Sobol' points, 100 seeds, 93-97 % coverage, for both sides combined and for the receiver
  // side alone: the convex sphere, and the sphere low over a Lambert board lit by emitter discs
  // (multi-bounce paths between them, the launch mixture, the emitter point sampled by both).
  const std::string sphere = kCoverageSphere + kBidirectional;
  const std::string board = kCoverageSphere + "[emitter]\nradius = 0.003\n[board]\nsize = [0.2, 0.2]\ncenter = [0.02, 0.03, -0.001]\n"
                                              "material = { model = \"lambert\", reflectance = 0.5 }\n" + kBidirectional;
  expectHonestIntervals("bidirectional sphere", sphere, 2000);
  expectHonestIntervals("bidirectional board", board, 800);
  // Alone, the receiver side is a rarer-event estimator (a cosine-distributed direction from an
  // aperture meets the sphere ~10 % of the time): it needs more samples for its batch means to
  // be normal (at 2000 and 800 samples, 92.5 % and 87 %; at 8000 on the sphere, 93.7 %).
  expectHonestIntervals("receiver side, sphere", sphere, 16000, true);
  expectHonestIntervals("receiver side, board", board, 6400, true);
}

TEST(Transport, BidirectionalAgreesWithTheEmitterSideOnAMeshOverABoard) {
  // Interreflections on a many-faced Lambert polyhedron over a Lambert board (up to the
  // roulette): the two estimators, each unbiased, agree within 4 combined sigma on every pair,
  // and the bidirectional one gives the same bytes for 1 and 2 threads.
  const std::string text = std::string(kFourSensors) + R"(
[object]
shape = "trapezoidal-icositetrahedron"
radius = 0.012
position = [0.02, 0.03, 0.02]
[material]
model = "lambert"
reflectance = 0.8
[board]
size = [0.2, 0.2]
center = [0.02, 0.03, -0.001]
material = { model = "lambert", reflectance = 0.6 }
)";
  const Traced a = run(text, 100000);
  const Traced b = run(text + kBidirectional, 100000, 7, 1);
  const Traced b2 = run(text + kBidirectional, 100000, 7, 2);
  for (std::size_t i = 0; i < 16; ++i) {
    const PairPower &p = a.p.pairs[i], &q = b.p.pairs[i];
    EXPECT_NEAR(p.power, q.power, 4 * std::hypot(p.stderr_W, q.stderr_W)) << i;
    EXPECT_EQ(q.power, b2.p.pairs[i].power) << i;
    EXPECT_EQ(q.stderr_W, b2.p.pairs[i].stderr_W) << i;
  }
  EXPECT_LT(b.p.budget.closure(), 1e-12);
  EXPECT_GT(b.p.rays, a.p.rays);  // the receiver side's queries are counted
}

// A Lambert ball, a glossy fixed ball, a board and a window over four sensors: the scene's
// lengths times f, moved by o (metres), its apertures' areas times f^2.
std::string ballsBoardAndWindow(const Vec3& o, double f) {
  auto at = [&](double x, double y, double z) { return vec(f * Vec3(x, y, z) + o); };
  auto len = [&](double x) { return fmt(f * x); };
  return "[receiver]\narea = " + fmt(1e-6 * f * f) + "\n[[sensors]]\nname = \"A\"\nposition = " + at(0, 0, 0) +
         "\n[[sensors]]\nname = \"B\"\nposition = " + at(0.06, 0.01, 0) + "\n[[sensors]]\nname = \"C\"\nposition = " +
         at(0.03, 0.07, 0) + "\n[[sensors]]\nname = \"D\"\nposition = " + at(-0.02, 0.05, 0) + R"(
[materials.matt]
model = "lambert"
reflectance = 0.6
[materials.gloss]
model = "phong"
reflectance = 0.5
exponent = 20.0
[[objects]]
shape = "sphere"
material = "matt"
radius = )" + len(0.008) + "\nposition = " + at(0.02, 0.03, 0.03) + R"(
[[objects]]
shape = "sphere"
material = "gloss"
radius = )" + len(0.006) + "\nposition = " + at(0.05, 0.05, 0.02) + R"(
[board]
material = { model = "lambert", reflectance = 0.3 }
size = )" + "[" + len(0.2) + ", " + len(0.2) + "]\ndepth = " + len(1e-4) + "\ncenter = " + at(0.02, 0.03, 0) + R"(
[cover]
elevation = )" + len(0.004) + "\nthickness = " + len(0.002) + "\ncenter = " + at(0.02, 0.03, 0) + "\n";
}

// Powers do not depend on where the scene stands: moved 1 km (every position of the file:
// sensors, board, window, the tracked object and a fixed one), a scene with a Lambert ball, a
// glossy fixed ball, a board and a window gives the powers it gives at the origin, to a tenth
// of their standard errors. Embree intersects in float; traced where it stands, the moved
// scene's hits and ray offsets were 6e-5 m coarse and its powers off by 20 standard errors.
TEST(Transport, PowersDoNotDependOnWhereTheSceneStands) {
  auto scene = [](const Vec3& o) { return ballsBoardAndWindow(o, 1.0); };
  const Traced here = run(scene(Vec3::Zero()), 20000), there = run(scene(Vec3(1000.0, -700.0, 300.0)), 20000);
  ASSERT_EQ(here.p.pairs.size(), there.p.pairs.size());
  for (std::size_t i = 0; i < here.p.pairs.size(); ++i) {
    const PairPower &a = here.p.pairs[i], &b = there.p.pairs[i];
    ASSERT_GT(a.stderr_W, 0.0) << i;
    EXPECT_LE(std::abs(a.power - b.power), 0.1 * a.stderr_W) << "pair " << i << ": " << a.power << " here, " << b.power << " 1 km away";
    EXPECT_NEAR(a.stderr_W, b.stderr_W, 0.01 * a.stderr_W) << i;
  }
  EXPECT_NEAR(here.p.budget.detected, there.p.budget.detected, 1e-6 * here.p.budget.detected);
}

// Light transport has no length scale: every length of the scene times f, and the apertures'
// areas times f^2, give the same powers (each path's solid angles are the same). The ray
// offsets had a floor of 2e-10 m (2e-7 of 1 mm): at 1e-4 of this scene (a ball of 0.8 um)
// that was 1e-5 of its radius, and the powers moved by 1e-4.
TEST(Transport, PowersDoNotDependOnTheScenesSize) {
  auto scene = [](double f) { return ballsBoardAndWindow(Vec3::Zero(), f); };
  const Traced one = run(scene(1.0), 20000);
  for (const double f : {1e-4, 1e3}) {
    const Traced other = run(scene(f), 20000);
    ASSERT_EQ(one.p.pairs.size(), other.p.pairs.size());
    for (std::size_t i = 0; i < one.p.pairs.size(); ++i) {
      const PairPower &a = one.p.pairs[i], &b = other.p.pairs[i];
      ASSERT_GT(a.stderr_W, 0.0) << i;
      EXPECT_NEAR(b.power / a.power, 1.0, 1e-9) << "pair " << i << " at size " << f;
      EXPECT_NEAR(b.stderr_W / a.stderr_W, 1.0, 1e-6) << "pair " << i << " at size " << f;
    }
  }
}
