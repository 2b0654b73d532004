#include "glint/optics/measured.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "glint/optics/brdf.h"
#include "glint/optics/error.h"
#include "glint/optics/sampling.h"

namespace glint::optics {

namespace {

constexpr int kTh = 90, kTd = 90, kPd = 180;
constexpr std::size_t kMerlCount = std::size_t(kTh) * kTd * kPd;
constexpr double kMerlScale[3] = {1.0 / 1500.0, 1.15 / 1500.0, 1.66 / 1500.0};

Vec3 rotateZ(const Vec3& v, double a) {
  const double c = std::cos(a), s = std::sin(a);
  return Vec3(v.x() * c - v.y() * s, v.x() * s + v.y() * c, v.z());
}
Vec3 rotateY(const Vec3& v, double a) {
  const double c = std::cos(a), s = std::sin(a);
  return Vec3(v.x() * c + v.z() * s, v.y(), v.z() * c - v.x() * s);
}
double clampedAcos(double c) { return std::acos(std::clamp(c, -1.0, 1.0)); }

// Azimuth of wo relative to wi's, in [0, 2 pi).
double relativeAzimuth(const Vec3& wi, const Vec3& wo) {
  double d = std::atan2(wo.y(), wo.x()) - std::atan2(wi.y(), wi.x());
  if (d < 0) d += 2 * kPi;
  if (d >= 2 * kPi) d -= 2 * kPi;
  return d;
}

// The bracketing index i (a[i] <= x <= a[i+1]) and the fraction t of x between them, x
// clamped to the axis' range.
void bracket(const std::vector<double>& a, double x, std::size_t& i, double& t) {
  if (a.size() == 1 || x <= a.front()) {
    i = 0, t = 0.0;
    return;
  }
  if (x >= a.back()) {
    i = a.size() - 2, t = 1.0;
    return;
  }
  i = std::size_t(std::upper_bound(a.begin(), a.end(), x) - a.begin()) - 1;
  t = (x - a[i]) / (a[i + 1] - a[i]);
}

// Index coordinate u in [0, n-1] clamped: lower lattice index and fraction.
void latticeClamped(double u, int n, int& i, double& t) {
  u = std::clamp(u, 0.0, double(n - 1));
  i = std::min(int(u), n - 2);
  t = u - i;
}

[[noreturn]] void fail(const std::string& path, const std::string& what) { throw InputError(path + ": " + what); }

std::string lower(std::string s) {
  for (auto& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

void merlDirections(double thetaH, double thetaD, double phiD, Vec3& wi, Vec3& wo) {
  const Vec3 d(std::sin(thetaD) * std::cos(phiD), std::sin(thetaD) * std::sin(phiD), std::cos(thetaD));
  wi = rotateY(d, thetaH);
  const Vec3 h(std::sin(thetaH), 0.0, std::cos(thetaH));
  wo = 2.0 * wi.dot(h) * h - wi;
}

void halfDiffAngles(const Vec3& wi, const Vec3& wo, double& thetaH, double& thetaD, double& phiD) {
  const Vec3 h = (wi + wo).normalized();
  thetaH = clampedAcos(h.z());
  const double phiH = std::atan2(h.y(), h.x());
  const Vec3 d = rotateY(rotateZ(wi, -phiH), -thetaH);
  thetaD = clampedAcos(d.z());
  phiD = std::atan2(d.y(), d.x());
}

std::shared_ptr<const MeasuredTable> MeasuredTable::load(const std::string& path) {
  const std::string ext = lower(std::filesystem::path(path).extension().string());
  if (ext == ".binary") return readMerl(path);
  if (ext == ".csv") return readCsv(path);
  fail(path, "a measured BRDF must be a MERL .binary file or a .csv table (got extension \"" + ext + "\")");
}

std::shared_ptr<const MeasuredTable> MeasuredTable::readMerl(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, std::string("cannot open (") + std::strerror(errno) + ")");
  std::int32_t dims[3] = {0, 0, 0};
  in.read(reinterpret_cast<char*>(dims), sizeof dims);
  if (!in) fail(path, "not a MERL .binary BRDF: shorter than its 12-byte header");
  if (dims[0] != kTh || dims[1] != kTd || dims[2] != kPd) {
    fail(path, "not a MERL .binary BRDF: dimensions " + std::to_string(dims[0]) + " x " + std::to_string(dims[1]) +
                   " x " + std::to_string(dims[2]) + " (expected 90 x 90 x 180)");
  }
  const auto size = std::filesystem::file_size(path);
  const auto expected = sizeof dims + 3 * kMerlCount * sizeof(double);
  if (size != expected) {
    fail(path, "not a MERL .binary BRDF: " + std::to_string(size) + " bytes (expected " + std::to_string(expected) +
                   " for three 90 x 90 x 180 tables of doubles)");
  }
  std::vector<double> red(kMerlCount);
  in.read(reinterpret_cast<char*>(red.data()), std::streamsize(kMerlCount * sizeof(double)));
  if (!in) fail(path, "read failed");
  auto t = std::shared_ptr<MeasuredTable>(new MeasuredTable());
  t->m_path = path;
  t->m_merl = true;
  t->m_merlRed.resize(kMerlCount);
  for (std::size_t k = 0; k < kMerlCount; ++k) {
    if (!std::isfinite(red[k])) {
      fail(path, "red value " + std::to_string(k) + " (theta_h index " + std::to_string(k / (kTd * kPd)) +
                     ", theta_d " + std::to_string(k / kPd % kTd) + ", phi_d " + std::to_string(k % kPd) +
                     ") is not finite");
    }
    t->m_merlRed[k] = red[k] < 0 ? -1.0f : float(red[k] * kMerlScale[0]);
  }
  t->computeAlbedo();
  t->buildSampler();
  return t;
}

std::shared_ptr<const MeasuredTable> MeasuredTable::readCsv(const std::string& path) {
  std::ifstream in(path);
  if (!in) fail(path, std::string("cannot open (") + std::strerror(errno) + ")");
  std::string line;
  int row = 0;
  std::array<int, 4> col{-1, -1, -1, -1};  // theta_in, theta_out, phi_diff, brdf
  static const char* kNames[4] = {"theta_in", "theta_out", "phi_diff", "brdf"};
  while (std::getline(in, line)) {
    ++row;
    if (line.empty() || line[0] == '#') continue;
    std::stringstream ss(line);
    std::string name;
    for (int c = 0; std::getline(ss, name, ','); ++c) {
      name.erase(0, name.find_first_not_of(" \t\r"));
      name.erase(name.find_last_not_of(" \t\r") + 1);
      for (int k = 0; k < 4; ++k)
        if (name == kNames[k]) col[std::size_t(k)] = c;
    }
    break;
  }
  for (int k = 0; k < 4; ++k)
    if (col[std::size_t(k)] < 0) fail(path + ":" + std::to_string(row), std::string("the header has no column \"") + kNames[k] + "\" (needs theta_in, theta_out, phi_diff, brdf)");
  const int ncol = 1 + *std::max_element(col.begin(), col.end());
  struct Row { double v[4]; int line; };
  std::vector<Row> rows;
  while (std::getline(in, line)) {
    ++row;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    std::vector<double> f;
    const char* p = line.data();
    const char* end = p + line.size();
    while (true) {
      while (p < end && (*p == ' ' || *p == '\t')) ++p;
      double v = 0;
      const auto r = std::from_chars(p, end, v);
      if (r.ec != std::errc()) fail(path + ":" + std::to_string(row), "field " + std::to_string(f.size() + 1) + " is not a number");
      f.push_back(v);
      p = r.ptr;
      while (p < end && (*p == ' ' || *p == '\t')) ++p;
      if (p == end) break;
      if (*p != ',') fail(path + ":" + std::to_string(row), "field " + std::to_string(f.size()) + " is not a number");
      ++p;
    }
    if (int(f.size()) < ncol) fail(path + ":" + std::to_string(row), "has " + std::to_string(f.size()) + " fields (the header needs " + std::to_string(ncol) + ")");
    Row r{{}, row};
    for (int k = 0; k < 4; ++k) {
      const double v = f[std::size_t(col[std::size_t(k)])];
      const double hi = k < 2 ? 90.0 : 180.0;
      const bool ok = std::isfinite(v) && v >= 0.0 && (k == 3 || v <= hi);
      if (!ok) {
        fail(path + ":" + std::to_string(row), std::string(kNames[k]) + (k == 3 ? " must be finite and >= 0" : " must be in [0, " + std::to_string(int(hi)) + "] degrees") + " (got " + std::to_string(v) + ")");
      }
      r.v[k] = k < 3 ? degToRad(v) : v;
    }
    rows.push_back(r);
  }
  if (rows.empty()) fail(path, "has no data rows");
  auto t = std::shared_ptr<MeasuredTable>(new MeasuredTable());
  t->m_path = path;
  for (int k = 0; k < 3; ++k) {
    auto& a = t->m_axes[k];
    for (const Row& r : rows) a.push_back(r.v[k]);
    std::sort(a.begin(), a.end());
    a.erase(std::unique(a.begin(), a.end()), a.end());
  }
  const std::size_t n0 = t->m_axes[0].size(), n1 = t->m_axes[1].size(), n2 = t->m_axes[2].size();
  if (n0 * n1 * n2 != rows.size()) {
    fail(path, std::to_string(rows.size()) + " rows do not form a full grid: " + std::to_string(n0) + " theta_in x " +
                   std::to_string(n1) + " theta_out x " + std::to_string(n2) + " phi_diff values need " +
                   std::to_string(n0 * n1 * n2));
  }
  t->m_grid.assign(rows.size(), -1.0);
  auto index = [](const std::vector<double>& a, double x) {
    return std::size_t(std::lower_bound(a.begin(), a.end(), x) - a.begin());
  };
  for (const Row& r : rows) {
    const std::size_t k = (index(t->m_axes[0], r.v[0]) * n1 + index(t->m_axes[1], r.v[1])) * n2 + index(t->m_axes[2], r.v[2]);
    if (t->m_grid[k] >= 0) fail(path + ":" + std::to_string(r.line), "repeats a (theta_in, theta_out, phi_diff) of an earlier row");
    t->m_grid[k] = r.v[3];
  }
  t->computeAlbedo();
  t->buildSampler();
  return t;
}

std::size_t MeasuredTable::bytes() const {
  std::size_t b = m_merlRed.size() * sizeof(float) + m_grid.size() * sizeof(double);
  for (const Band& band : m_bands) b += (band.rowCdf.size() + band.colCdf.size() + band.cellPdf.size()) * sizeof(double);
  return b;
}

double MeasuredTable::evalGrid(double ti, double to, double pd) const {
  std::size_t i[3];
  double t[3];
  bracket(m_axes[0], ti, i[0], t[0]);
  bracket(m_axes[1], to, i[1], t[1]);
  bracket(m_axes[2], pd, i[2], t[2]);
  const std::size_t n1 = m_axes[1].size(), n2 = m_axes[2].size();
  double f = 0.0;
  for (int c = 0; c < 8; ++c) {
    std::size_t k[3];
    double w = 1.0;
    for (int a = 0; a < 3; ++a) {
      const bool up = (c >> a) & 1;
      const std::size_t n = m_axes[a].size();
      k[a] = std::min(i[a] + (up ? 1 : 0), n - 1);
      w *= up ? t[a] : 1.0 - t[a];
    }
    if (w != 0.0) f += w * m_grid[(k[0] * n1 + k[1]) * n2 + k[2]];
  }
  return f;
}

double MeasuredTable::evalMerl(const Vec3& wi, const Vec3& wo) const {
  double th, td, pd;
  halfDiffAngles(wi, wo, th, td, pd);
  if (pd < 0) pd += kPi;  // reciprocity: f(phi_d + pi) = f(phi_d)
  int ih, id;
  double tH, tD;
  latticeClamped(std::sqrt(th / (kPi / 2)) * kTh, kTh, ih, tH);
  latticeClamped(td / (kPi / 2) * kTd, kTd, id, tD);
  const double up = std::min(pd / kPi * kPd, std::nextafter(double(kPd), 0.0));
  const int ip = int(up);
  const double tP = up - ip;
  double f = 0.0, wsum = 0.0;
  for (int c = 0; c < 8; ++c) {
    const int h = ih + (c & 1), d = id + ((c >> 1) & 1), p = (ip + ((c >> 2) & 1)) % kPd;
    const double w = ((c & 1) ? tH : 1 - tH) * (((c >> 1) & 1) ? tD : 1 - tD) * (((c >> 2) & 1) ? tP : 1 - tP);
    const float v = m_merlRed[std::size_t(p + kPd * (d + kTd * h))];
    if (v < 0 || w == 0.0) continue;
    f += w * v, wsum += w;
  }
  return wsum > 0 ? f / wsum : 0.0;
}

double MeasuredTable::eval(const Vec3& wi, const Vec3& wo) const {
  if (wi.z() <= 0.0 || wo.z() <= 0.0) return 0.0;
  if (m_merl) return evalMerl(wi, wo);
  double pd = std::abs(std::atan2(wo.y(), wo.x()) - std::atan2(wi.y(), wi.x()));
  if (pd > kPi) pd = 2 * kPi - pd;
  return evalGrid(clampedAcos(wi.z()), clampedAcos(wo.z()), pd);
}

void MeasuredTable::computeAlbedo() {
  constexpr int nc = 64, np = 128;
  auto albedo = [&](double thetaIn) {
    const Vec3 wi(std::sin(thetaIn), 0.0, std::cos(thetaIn));
    double s = 0.0;
    for (int a = 0; a < nc; ++a)
      for (int b = 0; b < np; ++b) {
        const double c = (a + 0.5) / nc;
        const Vec3 wo = sphericalDirection(c, (b + 0.5) * 2 * kPi / np);
        s += eval(wi, wo) * c;
      }
    return s * (1.0 / nc) * (2 * kPi / np);
  };
  m_albedoNormal = albedo(0.0);
  m_albedoMax = m_albedoNormal;
  for (int d = 5; d < 90; d += 5) m_albedoMax = std::max(m_albedoMax, albedo(degToRad(d)));
}

void MeasuredTable::buildSampler() {
  m_bands.assign(kBands, Band{});
  const double dc = 1.0 / kRows, dp = 2 * kPi / kCols;
  std::vector<double> corner(std::size_t(kRows + 1) * (kCols + 1)), centre(std::size_t(kRows) * kCols);
  for (int b = 0; b < kBands; ++b) {
    Band& band = m_bands[std::size_t(b)];
    std::vector<double> w(std::size_t(kRows) * kCols, 0.0);
    for (double frac : {0.0, 0.5, 1.0}) {
      const double thetaIn = std::min((b + frac) * (kPi / 2) / kBands, kPi / 2 - 1e-6);
      const Vec3 wi(std::sin(thetaIn), 0.0, std::cos(thetaIn));
      for (int r = 0; r <= kRows; ++r)
        for (int c = 0; c <= kCols; ++c) {
          const double ct = std::max(r * dc, 1e-6);
          corner[std::size_t(r) * (kCols + 1) + std::size_t(c)] = eval(wi, sphericalDirection(ct, c * dp)) * ct;
        }
      for (int r = 0; r < kRows; ++r)
        for (int c = 0; c < kCols; ++c) {
          const double ct = (r + 0.5) * dc;
          double m = eval(wi, sphericalDirection(ct, (c + 0.5) * dp)) * ct;
          for (int q = 0; q < 4; ++q) m = std::max(m, corner[std::size_t(r + (q & 1)) * (kCols + 1) + std::size_t(c + (q >> 1))]);
          double& cell = w[std::size_t(r) * kCols + std::size_t(c)];
          cell = std::max(cell, m);
        }
    }
    band.rowCdf.assign(kRows + 1, 0.0);
    band.colCdf.assign(std::size_t(kRows) * (kCols + 1), 0.0);
    band.cellPdf.assign(std::size_t(kRows) * kCols, 0.0);
    double total = 0.0;
    for (int r = 0; r < kRows; ++r) {
      double* cdf = &band.colCdf[std::size_t(r) * (kCols + 1)];
      for (int c = 0; c < kCols; ++c) cdf[c + 1] = cdf[c] + w[std::size_t(r) * kCols + std::size_t(c)];
      band.rowCdf[std::size_t(r) + 1] = band.rowCdf[std::size_t(r)] + cdf[kCols];
      total += cdf[kCols];
    }
    if (!(total > 0.0) || !std::isfinite(total)) continue;  // eps stays 1: the cosine lobe only
    band.eps = kCosineMix;
    for (int r = 0; r < kRows; ++r)
      for (int c = 0; c < kCols; ++c)
        band.cellPdf[std::size_t(r) * kCols + std::size_t(c)] = w[std::size_t(r) * kCols + std::size_t(c)] / total / (dc * dp);
  }
}

const MeasuredTable::Band& MeasuredTable::bandOf(const Vec3& wi) const {
  const double thetaIn = clampedAcos(wi.z());
  return m_bands[std::size_t(std::min(int(thetaIn / (kPi / 2) * kBands), kBands - 1))];
}

double MeasuredTable::pdf(const Vec3& wi, const Vec3& wo) const {
  if (wi.z() <= 0.0 || wo.z() <= 0.0) return 0.0;
  const Band& band = bandOf(wi);
  double p = band.eps * wo.z() * kInvPi;
  if (band.eps < 1.0) {
    const int r = std::min(int(wo.z() * kRows), kRows - 1);
    const int c = std::min(int(relativeAzimuth(wi, wo) / (2 * kPi) * kCols), kCols - 1);
    p += (1.0 - band.eps) * band.cellPdf[std::size_t(r) * kCols + std::size_t(c)];
  }
  return p;
}

std::optional<BrdfSample> MeasuredTable::sample(const Vec3& wi, double u1, double u2) const {
  if (wi.z() <= 0.0) return std::nullopt;
  const Band& band = bandOf(wi);
  Vec3 wo;
  if (u1 < band.eps) {
    wo = sampleCosineHemisphere(u1 / band.eps, u2);
  } else {
    const double v = std::min((u1 - band.eps) / (1.0 - band.eps), std::nextafter(1.0, 0.0));
    // The row by its marginal, then the column by the row's conditional CDF; uniform inside.
    const double total = band.rowCdf.back();
    const double x = v * total;
    const int r = std::clamp(int(std::upper_bound(band.rowCdf.begin(), band.rowCdf.end(), x) - band.rowCdf.begin()) - 1, 0, kRows - 1);
    const double rowMass = band.rowCdf[std::size_t(r) + 1] - band.rowCdf[std::size_t(r)];
    const double tr = rowMass > 0 ? std::clamp((x - band.rowCdf[std::size_t(r)]) / rowMass, 0.0, 1.0) : 0.5;
    const double* cdf = &band.colCdf[std::size_t(r) * (kCols + 1)];
    const double y = std::min(u2, std::nextafter(1.0, 0.0)) * cdf[kCols];
    const int c = std::clamp(int(std::upper_bound(cdf, cdf + kCols + 1, y) - cdf) - 1, 0, kCols - 1);
    const double cellMass = cdf[c + 1] - cdf[c];
    const double tc = cellMass > 0 ? std::clamp((y - cdf[c]) / cellMass, 0.0, 1.0) : 0.5;
    const double ct = (r + tr) / kRows;
    wo = sphericalDirection(ct, std::atan2(wi.y(), wi.x()) + (c + tc) * (2 * kPi / kCols));
  }
  if (wo.z() <= 0.0) return std::nullopt;
  const double p = pdf(wi, wo);
  if (!(p > 0.0)) return std::nullopt;
  return BrdfSample{wo, p, eval(wi, wo) * wo.z() / p, false};
}

void writeMerl(const std::string& path, const std::function<double(const Vec3&, const Vec3&)>& f) {
  std::vector<double> red(kMerlCount);
  for (int h = 0; h < kTh; ++h)
    for (int d = 0; d < kTd; ++d)
      for (int p = 0; p < kPd; ++p) {
        const double th = double(h) * h / (kTh * kTh) * (kPi / 2), td = d * (kPi / 2) / kTd, pd = p * kPi / kPd;
        Vec3 wi, wo;
        merlDirections(th, td, pd, wi, wo);
        red[std::size_t(p + kPd * (d + kTd * h))] = (wi.z() > 0 && wo.z() > 0) ? f(wi, wo) : -1.0;
      }
  const std::string tmp = path + ".part";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    const std::int32_t dims[3] = {kTh, kTd, kPd};
    out.write(reinterpret_cast<const char*>(dims), sizeof dims);
    std::vector<double> ch(kMerlCount);
    for (int c = 0; c < 3; ++c) {
      for (std::size_t k = 0; k < kMerlCount; ++k) ch[k] = red[k] < 0 ? -1.0 : red[k] / kMerlScale[c];
      out.write(reinterpret_cast<const char*>(ch.data()), std::streamsize(kMerlCount * sizeof(double)));
    }
    out.flush();
    if (!out) throw std::runtime_error(tmp + ": write failed (" + std::strerror(errno) + ")");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw std::runtime_error(path + ": rename failed (" + ec.message() + ")");
}

}  // namespace glint::optics
