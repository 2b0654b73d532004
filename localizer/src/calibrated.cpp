#include "glint/localizer/calibrated.h"
#include "glint/localizer/identifiability.h"
#include "glint/localizer/lm.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "glint/optics/error.h"
#include "glint/optics/special.h"

namespace glint::localizer {

namespace {

// Catmull-Rom weights of the nodes -1, 0, 1, 2 at t in [0, 1], and their derivatives.
void catmullRom(double t, double w[4], double dw[4]) {
  const double t2 = t * t, t3 = t2 * t;
  w[0] = 0.5 * (-t3 + 2 * t2 - t);
  w[1] = 0.5 * (3 * t3 - 5 * t2 + 2);
  w[2] = 0.5 * (-3 * t3 + 4 * t2 + t);
  w[3] = 0.5 * (t3 - t2);
  dw[0] = 0.5 * (-3 * t2 + 4 * t - 1);
  dw[1] = 0.5 * (9 * t2 - 10 * t);
  dw[2] = 0.5 * (-9 * t2 + 8 * t + 1);
  dw[3] = 0.5 * (3 * t2 - 2 * t);
}

double cosAt(const Vec3& p, const Vec3& s, const Vec3& n, Vec3* grad) {
  const Vec3 d = p - s;
  const double L = d.norm(), c = n.dot(d) / L;
  if (grad) *grad = (n - c * d / L) / L;
  return c;
}

}  // namespace

bool CalibratedModel::usable(std::size_t pair) const {
  if (form == Form::Table) return pair < table.size() && !table[pair].empty();
  return pair < constant.size() && std::isfinite(constant[pair]);
}

Vec3 CalibratedModel::clamp(const Vec3& p) const { return p.cwiseMax(lo).cwiseMin(hi); }

bool CalibratedModel::onFace(const Vec3& p) const {
  const double tol = 1e-9 * (hi - lo).norm();
  for (int a = 0; a < 3; ++a)
    if (hi[a] > lo[a] && (std::abs(p[a] - lo[a]) <= tol || std::abs(p[a] - hi[a]) <= tol)) return true;
  return false;
}

double CalibratedModel::parametricLogPower(std::size_t pair, const Vec3& p, Vec3* grad) const {
  const std::size_t n = size();
  {
    const std::size_t e = pair / n, r = pair % n;
    Vec3 gce, gcr;
    const double ce = cosAt(p, emitters[e], normals[e], grad ? &gce : nullptr);
    const double cr = cosAt(p, receivers[r], normals[r], grad ? &gcr : nullptr);
    const Vec3 ve = p - emitters[e], vr = p - receivers[r];
    const double de = ve.norm(), dr = vr.norm();
    const double cc = std::max(ce, 1e-6), crr = std::max(cr, 1e-6);
    const Vec3 ue = ve / de, ur = vr / dr;
    // Phase factor (1 + cos alpha) / 2, alpha the angle at p between the directions to e and r.
    const double ca = ue.dot(ur), ph = std::max(0.5 * (1 + ca), 1e-12);
    const double L = constant[pair] + aE * std::log(cc) + aR * std::log(crr) - kSum * std::log(de + dr) -
                     kProd * (std::log(de) + std::log(dr)) + bPhase * std::log(ph);
    if (grad) {
      // d(ue . ur)/dp = (ur - ca ue) / de + (ue - ca ur) / dr
      const Vec3 dca = (ur - ca * ue) / de + (ue - ca * ur) / dr;
      *grad = (ce > 1e-6 ? Vec3(aE / ce * gce) : Vec3::Zero()) + (cr > 1e-6 ? Vec3(aR / cr * gcr) : Vec3::Zero()) -
              kSum / (de + dr) * (ue + ur) - kProd * (ue / de + ur / dr) + (bPhase * 0.5 / ph) * dca;
    }
    return L;
  }
}

double CalibratedModel::logPower(std::size_t pair, const Vec3& p0, Vec3* grad) const {
  const Vec3 p = clamp(p0);
  if (form == Form::Parametric) return parametricLogPower(pair, p, grad);
  Vec3 gBase = Vec3::Zero();
  const double base = parametricLogPower(pair, p, grad ? &gBase : nullptr);
  // Table: tensor Catmull-Rom on the node residuals, ghost nodes by linear extrapolation.
  const std::vector<double>& f = table[pair];
  int i0[3];
  double w[3][4], dw[3][4], h[3];
  for (int a = 0; a < 3; ++a) {
    const int s = steps[std::size_t(a)];
    if (s == 1) {
      i0[a] = 0;
      for (int k = 0; k < 4; ++k) w[a][k] = dw[a][k] = 0;
      w[a][1] = 1;
      h[a] = 1;
      continue;
    }
    h[a] = (hi[a] - lo[a]) / (s - 1);
    const double u = (p[a] - lo[a]) / h[a];
    int i = int(std::floor(u));
    i = std::clamp(i, 0, s - 2);
    i0[a] = i;
    catmullRom(std::clamp(u - i, 0.0, 1.0), w[a], dw[a]);
  }
  auto node = [&](int ix, int iy, int iz) {
    // Value at a node index that may be one beyond the grid (ghost): 2 f(edge) - f(inner).
    auto one = [&](int idx[3]) {
      return f[std::size_t(idx[0]) + std::size_t(steps[0]) * (std::size_t(idx[1]) + std::size_t(steps[1]) * std::size_t(idx[2]))];
    };
    int idx[3] = {ix, iy, iz};
    // Resolve ghosts axis by axis (linear in each axis, so the order does not matter).
    double coef[8];
    int idxs[8][3];
    int count = 1;
    idxs[0][0] = idx[0], idxs[0][1] = idx[1], idxs[0][2] = idx[2];
    coef[0] = 1;
    for (int a = 0; a < 3; ++a) {
      const int s = steps[std::size_t(a)];
      const int cur = count;
      for (int c = 0; c < cur; ++c) {
        int& v = idxs[c][a];
        if (s == 1) {
          v = 0;
          continue;
        }
        if (v < 0 || v > s - 1) {
          const int edge = v < 0 ? 0 : s - 1, inner = v < 0 ? 1 : s - 2;
          v = edge;
          idxs[count][0] = idxs[c][0], idxs[count][1] = idxs[c][1], idxs[count][2] = idxs[c][2];
          idxs[count][a] = inner;
          coef[count] = -coef[c];
          coef[c] *= 2;
          ++count;
        }
      }
    }
    double sum = 0;
    for (int c = 0; c < count; ++c) sum += coef[c] * one(idxs[c]);
    return sum;
  };
  double L = 0;
  Vec3 g = Vec3::Zero();
  for (int kz = 0; kz < 4; ++kz) {
    if (w[2][kz] == 0 && dw[2][kz] == 0) continue;
    for (int ky = 0; ky < 4; ++ky) {
      if (w[1][ky] == 0 && dw[1][ky] == 0) continue;
      for (int kx = 0; kx < 4; ++kx) {
        if (w[0][kx] == 0 && dw[0][kx] == 0) continue;
        const double v = node(i0[0] + kx - 1, i0[1] + ky - 1, i0[2] + kz - 1);
        L += w[0][kx] * w[1][ky] * w[2][kz] * v;
        if (grad) {
          g.x() += dw[0][kx] / h[0] * w[1][ky] * w[2][kz] * v;
          g.y() += w[0][kx] * dw[1][ky] / h[1] * w[2][kz] * v;
          g.z() += w[0][kx] * w[1][ky] * dw[2][kz] / h[2] * v;
        }
      }
    }
  }
  if (grad) *grad = g + gBase;
  return L + base;
}

namespace {

CalibratedModel base(const Array& a, const std::vector<Vec3>& normals) {
  GLINT_CHECK(normals.size() == a.size(), "normals " << normals.size() << " for " << a.size() << " sensors");
  CalibratedModel m;
  m.names = a.names;
  m.emitters = a.emitters;
  m.receivers = a.receivers;
  m.normals = normals;
  return m;
}

// RMS relative standard error of a pair's positive calibration powers, and whether the pair
// is usable: positive at half the positions or more (a cone-lobe polyhedron leaves some
// pairs dark at some positions; the table stands those in with a floor, below).
std::pair<double, bool> pairQuality(const CalibrationData& d, Eigen::Index col) {
  double s2 = 0;
  std::size_t pos = 0;
  for (Eigen::Index i = 0; i < d.power.rows(); ++i) {
    const double p = d.power(i, col), s = d.stderr_(i, col);
    if (!(p > 0) || !std::isfinite(p)) continue;
    ++pos;
    if (std::isfinite(s)) s2 += (s / p) * (s / p);
  }
  const bool ok = pos > 0 && 2 * pos >= std::size_t(d.power.rows());
  return {std::sqrt(s2 / std::max<double>(1, double(pos))), ok};
}

}  // namespace

CalibratedModel fitCalibratedTable(const Array& a, const std::vector<Vec3>& normals, const CalibrationData& d,
                                   const Vec3& lo, const Vec3& hi, const std::array<int, 3>& steps) {
  const std::size_t nodes = std::size_t(steps[0]) * std::size_t(steps[1]) * std::size_t(steps[2]);
  GLINT_CHECK(std::size_t(d.power.rows()) == nodes && d.positions.size() == nodes,
              "table calibration needs the grid's " << nodes << " positions, got " << d.power.rows());
  // The parametric law carries the steep part of ln P; the table holds the (smooth) rest.
  CalibratedModel m = fitCalibratedParametric(a, normals, d);
  m.form = CalibratedModel::Form::Table;
  m.lo = lo, m.hi = hi, m.steps = steps;
  const std::size_t pairs = a.size() * a.size();
  m.table.assign(pairs, {});
  for (std::size_t k = 0; k < pairs; ++k) {
    if (!std::isfinite(m.constant[k])) continue;
    // Nodes where the pair saw nothing hold a floor, a tenth of the pair's smallest positive
    // power, so the model predicts "dark" there and a bright reading pushes the estimate away.
    double minPositive = INFINITY;
    for (std::size_t i = 0; i < nodes; ++i) {
      const double P = d.power(Eigen::Index(i), Eigen::Index(k));
      if (P > 0 && std::isfinite(P)) minPositive = std::min(minPositive, P);
    }
    const double floor = 0.1 * minPositive;
    m.table[k].resize(nodes);
    for (std::size_t i = 0; i < nodes; ++i) {
      const double P = d.power(Eigen::Index(i), Eigen::Index(k));
      m.table[k][i] = std::log(P > 0 && std::isfinite(P) ? P : floor) - m.parametricLogPower(k, d.positions[i], nullptr);
    }
  }
  return m;
}

CalibratedModel fitCalibratedParametric(const Array& a, const std::vector<Vec3>& normals, const CalibrationData& d) {
  CalibratedModel m = base(a, normals);
  m.form = CalibratedModel::Form::Parametric;
  const std::size_t n = a.size(), pairs = n * n;
  m.lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  m.hi = -m.lo;
  for (const Vec3& p : d.positions) m.lo = m.lo.cwiseMin(p), m.hi = m.hi.cwiseMax(p);
  m.constant.assign(pairs, std::nan(""));
  m.relError.assign(pairs, 0.0);
  // Unknowns: one constant per usable pair, then aE, aR, kSum, kProd.
  std::vector<int> col(pairs, -1);
  int nc = 0;
  for (std::size_t k = 0; k < pairs; ++k) {
    const auto [rel, ok] = pairQuality(d, Eigen::Index(k));
    m.relError[k] = rel;
    if (ok) col[k] = nc++;
  }
  const int nu = nc + 5;
  Eigen::MatrixXd AtA = Eigen::MatrixXd::Zero(nu, nu);
  Eigen::VectorXd Atb = Eigen::VectorXd::Zero(nu);
  for (std::size_t i = 0; i < d.positions.size(); ++i) {
    const Vec3& p = d.positions[i];
    for (std::size_t k = 0; k < pairs; ++k) {
      if (col[k] < 0) continue;
      const std::size_t e = k / n, r = k % n;
      const double ce = cosAt(p, a.emitters[e], normals[e], nullptr), cr = cosAt(p, a.receivers[r], normals[r], nullptr);
      if (!(ce > 1e-6) || !(cr > 1e-6)) continue;
      const double de = (p - a.emitters[e]).norm(), dr = (p - a.receivers[r]).norm();
      const double P = d.power(Eigen::Index(i), Eigen::Index(k)), s = d.stderr_(Eigen::Index(i), Eigen::Index(k));
      if (!(P > 0) || !std::isfinite(P)) continue;
      const double rel = std::max(std::isfinite(s) ? s / P : 0.0, 1e-3);
      const double wgt = 1.0 / (rel * rel);
      Eigen::VectorXd row = Eigen::VectorXd::Zero(nu);
      row(col[k]) = 1;
      row(nc) = std::log(ce);
      row(nc + 1) = std::log(cr);
      row(nc + 2) = -std::log(de + dr);
      row(nc + 3) = -(std::log(de) + std::log(dr));
      const double ca = (p - a.emitters[e]).dot(p - a.receivers[r]) / (de * dr);
      row(nc + 4) = std::log(std::max(0.5 * (1 + ca), 1e-12));
      AtA.noalias() += wgt * row * row.transpose();
      Atb.noalias() += wgt * std::log(P) * row;
    }
  }
  // A tiny ridge keeps the fit defined when a sweep cannot tell two factors apart.
  for (int k = 0; k < nu; ++k) AtA(k, k) += 1e-12 * std::max(AtA(k, k), 1.0);
  const Eigen::VectorXd x = AtA.ldlt().solve(Atb);
  for (std::size_t k = 0; k < pairs; ++k)
    if (col[k] >= 0) m.constant[k] = x(col[k]);
  m.aE = x(nc), m.aR = x(nc + 1), m.kSum = x(nc + 2), m.kProd = x(nc + 3), m.bPhase = x(nc + 4);
  return m;
}

std::vector<Vec3> heldOutPositions(const Vec3& lo, const Vec3& hi, std::size_t count) {
  const double phi = 1.2207440846057596;  // x^4 = x + 1
  const double a[3] = {1 / phi, 1 / (phi * phi), 1 / (phi * phi * phi)};
  std::vector<Vec3> out;
  out.reserve(count);
  for (std::size_t i = 1; i <= count; ++i) {
    Vec3 p;
    for (int ax = 0; ax < 3; ++ax) {
      const double u = std::fmod(0.5 + double(i) * a[ax], 1.0);
      p[ax] = hi[ax] > lo[ax] ? lo[ax] + u * (hi[ax] - lo[ax]) : lo[ax];
    }
    out.push_back(p);
  }
  return out;
}

void setModelError(CalibratedModel& m, const CalibrationData& d, bool inSample, std::size_t fitted) {
  const std::size_t pairs = m.size() * m.size();
  m.modelError.assign(pairs, 0.0);
  std::vector<double> res2(pairs, 0.0), mc2(pairs, 0.0);
  std::vector<std::size_t> cnt(pairs, 0);
  std::size_t observations = 0;
  for (std::size_t k = 0; k < pairs; ++k) {
    if (!m.usable(k)) continue;
    for (std::size_t i = 0; i < d.positions.size(); ++i) {
      const double P = d.power(Eigen::Index(i), Eigen::Index(k)), s = d.stderr_(Eigen::Index(i), Eigen::Index(k));
      if (!(P > 0) || !std::isfinite(P)) continue;
      const double r = m.logPower(k, d.positions[i]) - std::log(P);
      if (!std::isfinite(r)) continue;
      res2[k] += r * r, ++cnt[k];
      if (std::isfinite(s) && s > 0) mc2[k] += (s / P) * (s / P);
    }
    observations += cnt[k];
  }
  const double dof = inSample && observations > fitted ? double(observations) / double(observations - fitted) : 1.0;
  for (std::size_t k = 0; k < pairs; ++k) {
    if (cnt[k] == 0) continue;
    const double c = double(cnt[k]);
    const double cal = inSample ? 0.0 : m.relErrorOf(k);
    m.modelError[k] = std::sqrt(std::max(0.0, dof * res2[k] / c - mc2[k] / c - cal * cal));
  }
}

// ---- file format ----

std::string calibratedModelJson(const CalibratedModel& m) {
  using nlohmann::ordered_json;
  ordered_json j;
  j["format"] = "glint-calibrated-model";
  j["version"] = 1;
  j["form"] = m.form == CalibratedModel::Form::Table ? "table" : "parametric";
  j["provenance"] = m.provenance;
  if (!m.sceneTables.empty()) j["scene_tables_sha256"] = m.sceneTables;
  j["gain"] = m.gainKnown ? "known" : "unknown";
  j["quantity"] = "ln of the power (W) of each emitter/receiver pair";
  auto v3 = [](const Vec3& v) { return ordered_json::array({v.x(), v.y(), v.z()}); };
  j["sensors"] = ordered_json::array();
  for (std::size_t i = 0; i < m.size(); ++i)
    j["sensors"].push_back({{"name", m.names[i]}, {"emitter_m", v3(m.emitters[i])}, {"receiver_m", v3(m.receivers[i])},
                            {"normal", v3(m.normals[i])}});
  j["box_min_m"] = v3(m.lo);
  j["box_max_m"] = v3(m.hi);
  if (m.form == CalibratedModel::Form::Table) j["steps"] = {m.steps[0], m.steps[1], m.steps[2]};
  j["parametric"] = {{"a_emitter", m.aE}, {"a_receiver", m.aR}, {"k_sum", m.kSum}, {"k_product", m.kProd}, {"b_phase", m.bPhase}};
  j["pairs"] = ordered_json::array();
  const std::size_t n = m.size();
  for (std::size_t k = 0; k < n * n; ++k) {
    ordered_json p = {{"emitter", m.names[k / n]}, {"receiver", m.names[k % n]}, {"usable", m.usable(k)},
                      {"rel_stderr", m.relErrorOf(k)},
                      {"rel_model_error", m.modelErrorOf(k)}};
    if (m.usable(k)) {
      p["constant"] = m.constant[k];
      if (m.form == CalibratedModel::Form::Table) p["log_power_residual"] = m.table[k];
    }
    j["pairs"].push_back(p);
  }
  return j.dump(1) + "\n";
}

CalibratedModel loadCalibratedModel(const std::string& path) {
  refuseFolderAsInput(path, "calibrated model file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open calibrated model");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path + ": not a JSON file (" + std::string(e.what()) + ")");
  }
  auto fail = [&](const std::string& key, const std::string& what) -> void { throw InputError(path + ": " + key + " " + what); };
  auto num = [&](const nlohmann::json& v, const std::string& key) {
    if (!v.is_number()) fail(key, "must be a number");
    const double x = v.get<double>();
    if (!std::isfinite(x)) fail(key, "must be finite");
    return x;
  };
  auto vec = [&](const nlohmann::json& v, const std::string& key) {
    if (!v.is_array() || v.size() != 3) fail(key, "must be an array of 3 numbers");
    return Vec3(num(v[0], key), num(v[1], key), num(v[2], key));
  };
  auto get = [&](const nlohmann::json& o, const std::string& key) -> const nlohmann::json& {
    if (!o.is_object() || !o.contains(key)) fail(key, "is required");
    return o.at(key);
  };
  if (!j.is_object() || !j.contains("format") || j["format"] != "glint-calibrated-model")
    throw InputError(path + ": format: not a glint calibrated model (expected \"glint-calibrated-model\")");
  if (get(j, "version") != 1) fail("version", "must be 1");
  CalibratedModel m;
  const auto& form = get(j, "form");
  if (form == "table") m.form = CalibratedModel::Form::Table;
  else if (form == "parametric") m.form = CalibratedModel::Form::Parametric;
  else fail("form", "must be \"table\" or \"parametric\"");
  if (j.contains("provenance") && j["provenance"].is_string()) m.provenance = j["provenance"];
  if (j.contains("scene_tables_sha256")) {
    const auto& t = j["scene_tables_sha256"];
    if (!t.is_object()) fail("scene_tables_sha256", "must be an object of table names and sha256 texts");
    for (const auto& [k, v] : t.items()) {
      if (!v.is_string()) fail("scene_tables_sha256." + k, "must be a sha256 text");
      m.sceneTables[k] = v.get<std::string>();
    }
  }
  if (j.contains("gain")) {
    if (j["gain"] == "known") m.gainKnown = true;
    else if (j["gain"] != "unknown") fail("gain", "must be \"known\" or \"unknown\"");
  }
  const auto& sensors = get(j, "sensors");
  if (!sensors.is_array() || sensors.size() < 3) fail("sensors", "must list at least 3 sensors");
  for (std::size_t i = 0; i < sensors.size(); ++i) {
    const std::string k = "sensors[" + std::to_string(i) + "]";
    const auto& s = sensors[i];
    const auto& nm = get(s, "name");
    if (!nm.is_string()) fail(k + ".name", "must be a string");
    m.names.push_back(nm.get<std::string>());
    m.emitters.push_back(vec(get(s, "emitter_m"), k + ".emitter_m"));
    m.receivers.push_back(vec(get(s, "receiver_m"), k + ".receiver_m"));
    const Vec3 nv = vec(get(s, "normal"), k + ".normal");
    if (!(nv.norm() > 0)) fail(k + ".normal", "must not be zero");
    m.normals.push_back(nv.normalized());
  }
  m.lo = vec(get(j, "box_min_m"), "box_min_m");
  m.hi = vec(get(j, "box_max_m"), "box_max_m");
  for (int a = 0; a < 3; ++a)
    if (m.hi[a] < m.lo[a]) fail("box_max_m", "must be >= box_min_m on every axis");
  const std::size_t n = m.size();
  std::size_t nodes = 0;
  if (m.form == CalibratedModel::Form::Table) {
    const auto& st = get(j, "steps");
    if (!st.is_array() || st.size() != 3) fail("steps", "must be an array of 3 integers");
    for (int a = 0; a < 3; ++a) {
      if (!st[std::size_t(a)].is_number_integer() || st[std::size_t(a)].get<long long>() < 1 ||
          st[std::size_t(a)].get<long long>() > 100000)
        fail("steps", "must hold integers in 1..100000");
      m.steps[std::size_t(a)] = st[std::size_t(a)].get<int>();
      if (m.steps[std::size_t(a)] > 1 && !(m.hi[a] > m.lo[a])) fail("box_max_m", "must be > box_min_m on an axis with steps > 1");
    }
    nodes = std::size_t(m.steps[0]) * std::size_t(m.steps[1]) * std::size_t(m.steps[2]);
    m.table.assign(n * n, {});
  }
  {
    const auto& pm = get(j, "parametric");
    m.aE = num(get(pm, "a_emitter"), "parametric.a_emitter");
    m.aR = num(get(pm, "a_receiver"), "parametric.a_receiver");
    m.kSum = num(get(pm, "k_sum"), "parametric.k_sum");
    m.kProd = num(get(pm, "k_product"), "parametric.k_product");
    m.bPhase = num(get(pm, "b_phase"), "parametric.b_phase");
    m.constant.assign(n * n, std::nan(""));
  }
  const auto& pairs = get(j, "pairs");
  if (!pairs.is_array() || pairs.size() != n * n) fail("pairs", "must hold n^2 = " + std::to_string(n * n) + " pairs");
  m.relError.assign(n * n, 0.0);
  m.modelError.assign(n * n, 0.0);
  std::size_t usable = 0;
  for (std::size_t k = 0; k < n * n; ++k) {
    const std::string key = "pairs[" + std::to_string(k) + "]";
    const auto& p = pairs[k];
    if (get(p, "emitter") != m.names[k / n] || get(p, "receiver") != m.names[k % n])
      fail(key, "must be the pair " + m.names[k / n] + "->" + m.names[k % n] + " (emitters outer, receivers inner)");
    if (p.contains("rel_stderr")) m.relError[k] = num(p["rel_stderr"], key + ".rel_stderr");
    if (p.contains("rel_model_error")) {
      m.modelError[k] = num(p["rel_model_error"], key + ".rel_model_error");
      if (m.modelError[k] < 0) fail(key + ".rel_model_error", "must be >= 0");
    }
    const auto& u = get(p, "usable");
    if (!u.is_boolean()) fail(key + ".usable", "must be true or false");
    if (!u.get<bool>()) continue;
    ++usable;
    m.constant[k] = num(get(p, "constant"), key + ".constant");
    if (m.form == CalibratedModel::Form::Table) {
      const auto& lp = get(p, "log_power_residual");
      if (!lp.is_array() || lp.size() != nodes)
        fail(key + ".log_power_residual", "must hold " + std::to_string(nodes) + " numbers");
      m.table[k].reserve(nodes);
      for (const auto& v : lp) m.table[k].push_back(num(v, key + ".log_power_residual"));
    }
  }
  // The unknowns: the position, and the gain unless the model was calibrated with it known.
  const std::size_t need = m.gainKnown ? 3 : 4;
  if (usable < need) fail("pairs", "has fewer than " + std::to_string(need) + " usable pairs");
  return m;
}

// ---- localisation ----

namespace {

struct CalObs {
  std::size_t pair;
  double y, w;  // ln reading, weight 1/sigma_rel^2
  double wFit;  // the goodness of fit's weight: 1/(sigma_rel^2 + the pair's model error^2)
};

struct CalProblem {
  const CalibratedModel* model;
  std::vector<CalObs> obs;
  bool gainUnknown;
  double logGain;

  double profileCost(const Vec3& p, double* lg) const {
    std::vector<double> d(obs.size());
    double num = 0, den = 0;
    for (std::size_t i = 0; i < obs.size(); ++i) {
      d[i] = obs[i].y - model->logPower(obs[i].pair, p);
      num += obs[i].w * d[i];
      den += obs[i].w;
    }
    const double g = gainUnknown ? num / den : logGain;
    double c = 0;
    for (std::size_t i = 0; i < obs.size(); ++i) c += obs[i].w * (d[i] - g) * (d[i] - g);
    if (lg) *lg = g;
    return c;
  }

  // Residuals sqrt(w) (y - lg - L(p)) and their Jacobian in (p, lg).
  void eval(const Eigen::Vector4d& x, Eigen::VectorXd& res, Eigen::MatrixXd& J) const {
    res.resize(Eigen::Index(obs.size()));
    J.setZero(Eigen::Index(obs.size()), gainUnknown ? 4 : 3);
    const Vec3 p = x.head<3>();
    for (std::size_t i = 0; i < obs.size(); ++i) {
      Vec3 g;
      const double L = model->logPower(obs[i].pair, p, &g);
      const double sw = std::sqrt(obs[i].w);
      const auto ri = Eigen::Index(i);
      res(ri) = sw * (obs[i].y - (gainUnknown ? x(3) : logGain) - L);
      J.block<1, 3>(ri, 0) = -sw * g.transpose();
      if (gainUnknown) J(ri, 3) = -sw;
    }
  }
};

}  // namespace

Estimate locateCalibrated(const CalibratedModel& model, const Array& a, const Measurements& m, const Options& o) {
  const std::size_t n = model.size();
  if (a.size() != n) return Estimate::fail(Status::Insufficient, "the array is not the calibrated model's");
  CalProblem pr;
  pr.model = &model;
  pr.gainUnknown = !o.gain.has_value() && !model.gainKnown;
  pr.logGain = o.gain ? std::log(*o.gain) : 0.0;
  bool sigmaAssumed = false;  // some reading's sigma is the 1 % default (no chi^2 then)
  for (std::size_t e = 0; e < n; ++e)
    for (std::size_t r = 0; r < n; ++r) {
      const std::size_t k = e * n + r;
      if (!model.usable(k) || !m.usable(e, r)) continue;
      const double P = m.power(Eigen::Index(e), Eigen::Index(r));
      const double se = m.stderr_(Eigen::Index(e), Eigen::Index(r));
      double rel = 0.01;
      if (o.noise) rel = o.noise->sigma(P) / P;
      else if (std::isfinite(se) && se > 0) rel = se / P;
      else sigmaAssumed = true;
      const double cal = model.relErrorOf(k);
      const double mod = model.modelErrorOf(k);
      const double s2 = rel * rel + cal * cal;
      pr.obs.push_back({k, std::log(P), 1.0 / std::max(s2, 1e-24), 1.0 / std::max(s2 + mod * mod, 1e-24)});
    }
  const int dim = pr.gainUnknown ? 4 : 3;
  if (int(pr.obs.size()) < dim) return Estimate::fail(Status::Insufficient, "too few usable pairs for the calibrated model");
  // The layout's exact symmetries (identifiability.h) hold for the ideal model a calibrated
  // model corrects: a fitted correction cannot be trusted to break them.
  if (auto why = layoutSymmetry(a, pr.gainUnknown)) return Estimate::fail(Status::Unidentifiable, *why);

  // Starting points: the best nodes of a grid over the box (the table's own nodes, capped).
  std::vector<std::pair<double, Vec3>> cand;
  int g[3];
  for (int ax = 0; ax < 3; ++ax)
    g[ax] = model.hi[ax] > model.lo[ax] ? std::clamp(model.form == CalibratedModel::Form::Table ? model.steps[std::size_t(ax)] : 7, 2, 12) : 1;
  for (int iz = 0; iz < g[2]; ++iz)
    for (int iy = 0; iy < g[1]; ++iy)
      for (int ix = 0; ix < g[0]; ++ix) {
        const int id[3] = {ix, iy, iz};
        Vec3 p;
        for (int ax = 0; ax < 3; ++ax) p[ax] = g[ax] == 1 ? model.lo[ax] : model.lo[ax] + (model.hi[ax] - model.lo[ax]) * id[ax] / (g[ax] - 1);
        cand.push_back({pr.profileCost(p, nullptr), p});
      }
  std::sort(cand.begin(), cand.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  const double scaleLen = std::max((model.hi - model.lo).norm(), 1e-6);

  Eigen::Vector4d best = Eigen::Vector4d::Zero();
  double bestCost = std::numeric_limits<double>::infinity();
  bool bestConverged = false;
  for (std::size_t c = 0; c < std::min<std::size_t>(4, cand.size()); ++c) {
    Eigen::Vector4d x;
    double lg = 0;
    pr.profileCost(cand[c].second, &lg);
    x.head<3>() = cand[c].second;
    x(3) = lg;
    // Stalled (creeping along a face of the box, or a flat valley): relative progress below
    // 1e-9 over 25 iterations counts as converged.
    LmOptions lo;
    lo.maxIterations = 300;
    lo.stepTol = 1e-10 * scaleLen;
    lo.relTol = 1e-14;
    lo.stallWindow = 25;
    lo.stallRelTol = 1e-9;
    lo.box = LmOptions::Box{model.lo, model.hi, 1e-12 * scaleLen};
    const LmResult res = levenbergMarquardt<Eigen::Dynamic>(pr, x, dim, lo);
    if (res.cost < bestCost) best = res.x, bestCost = res.cost, bestConverged = res.converged;
  }
  if (!std::isfinite(bestCost)) return Estimate::fail(Status::Failed, "no finite solution");
  if (!bestConverged) return Estimate::fail(Status::Failed, "Levenberg-Marquardt did not converge in 300 iterations");
  Estimate e;
  e.status = Status::Ok;
  e.position = best.head<3>();
  e.scale = std::exp(pr.gainUnknown ? best(3) : pr.logGain);
  e.residual = std::sqrt(bestCost / double(pr.obs.size()));
  Eigen::VectorXd r;
  Eigen::MatrixXd J;
  pr.eval(best, r, J);
  if (const int dof = int(pr.obs.size()) - dim; dof > 0 && !sigmaAssumed) {
    double chi2 = 0;  // the residuals against every error the model knows of, its own included
    for (std::size_t i = 0; i < pr.obs.size(); ++i) chi2 += r(Eigen::Index(i)) * r(Eigen::Index(i)) * pr.obs[i].wFit / pr.obs[i].w;
    e.fitP = optics::chiSquareSurvival(chi2, dof);
  }
  if (const double rs = relativeSingularValue(J); rs < kRankThreshold)
    return Estimate::fail(Status::Unidentifiable, rankDeficiencyNote("calibrated model", rs));
  Eigen::FullPivLU<Eigen::MatrixXd> lu(J.transpose() * J);
  if (lu.isInvertible()) {
    const Eigen::Matrix3d cov = lu.inverse().topLeftCorner<3, 3>();
    if (cov.allFinite()) e.covariance = cov;
  }
  if (!e.position.allFinite()) return Estimate::fail(Status::Failed, "non-finite estimate");
  return e;
}

}  // namespace glint::localizer
