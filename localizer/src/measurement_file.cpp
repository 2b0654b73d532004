#include "glint/localizer/measurement_file.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "glint/optics/error.h"

namespace glint::localizer {

namespace {

std::vector<std::string> splitCsv(const std::string& line) {
  std::vector<std::string> f;
  std::string cur;
  for (char ch : line) {
    if (ch == ',') {
      f.push_back(cur);
      cur.clear();
    } else if (ch != '\r') {
      cur += ch;
    }
  }
  f.push_back(cur);
  return f;
}

// strtod that accepts nan/inf (so they can be reported and left out) but nothing partial.
bool parseNumber(const std::string& s, double& out) {
  if (s.empty()) return false;
  char* end = nullptr;
  errno = 0;
  out = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size();
}

}  // namespace

MeasurementSet readMeasurementFile(const std::string& path, const Array& array, const std::string& column, const Readout* readout) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open measurement file");
  return readMeasurementStream(in, path, array, column, readout);
}

MeasurementSet readMeasurementText(const std::string& text, const std::string& path, const Array& array,
                                   const std::string& column, const Readout* readout) {
  std::istringstream in(text);
  return readMeasurementStream(in, path, array, column, readout);
}

namespace {

// Where each column is (npos: absent), from the header's names.
struct Columns {
  static constexpr std::size_t kNone = std::size_t(-1);
  std::size_t position = kNone, emitter = kNone, receiver = kNone, value = kNone, stderr_ = kNone;
  std::size_t xyz[3] = {kNone, kNone, kNone};

  static Columns of(const std::vector<std::string>& header, const std::string& path, const std::string& column) {
    Columns c;
    const std::string where = path + ":1: ";
    for (std::size_t i = 0; i < header.size(); ++i)
      for (std::size_t j = 0; j < i; ++j)
        if (header[i] == header[j] && !header[i].empty()) throw InputError(where + "the header names column \"" + header[i] + "\" twice");
    auto find = [&](const std::string& name) {
      for (std::size_t i = 0; i < header.size(); ++i)
        if (header[i] == name) return i;
      return kNone;
    };
    c.position = find("position"), c.emitter = find("emitter"), c.receiver = find("receiver"), c.value = find(column);
    c.stderr_ = find("stderr");
    for (int k = 0; k < 3; ++k) c.xyz[k] = find(std::string(1, "xyz"[k]));
    for (const auto& [name, at] : {std::pair<std::string, std::size_t>{"position", c.position}, {"emitter", c.emitter},
                                   {"receiver", c.receiver}, {column, c.value}})
      if (at == kNone)
        throw InputError(where + "wrong header: no column \"" + name + "\" (required: position, emitter, receiver, " + column +
                         "; optional: x, y, z, stderr)");
    const int truth = (c.xyz[0] != kNone) + (c.xyz[1] != kNone) + (c.xyz[2] != kNone);
    if (truth != 0 && truth != 3) throw InputError(where + "the truth needs all three columns x, y, z (or none)");
    return c;
  }
  bool hasTruth() const { return xyz[0] != kNone; }
};

}  // namespace

MeasurementSet readMeasurementStream(std::istream& in, const std::string& path, const Array& array, const std::string& column,
                                     const Readout* readout) {
  std::string line;
  if (!std::getline(in, line)) throw InputError(path + ":1: empty file (expected the header)");
  if (line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);  // a UTF-8 byte-order mark (spreadsheets write one)
  if (!line.empty() && line.back() == '\r') line.pop_back();
  const auto header = splitCsv(line);
  const Columns col = Columns::of(header, path, column);
  const std::size_t n = array.size();
  std::map<std::size_t, Measurements> byPos;
  std::map<std::size_t, std::set<std::pair<int, int>>> seen;
  MeasurementSet out;
  out.hasTruth = col.hasTruth();
  std::size_t row = 1;
  while (std::getline(in, line)) {
    ++row;
    if (line.empty() || line == "\r") continue;
    const std::string where = path + ":" + std::to_string(row) + ": ";
    const auto f = splitCsv(line);
    if (f.size() < header.size()) {
      throw InputError(where + "short row (" + std::to_string(f.size()) + " fields, the header has " +
                       std::to_string(header.size()) + ")");
    }
    if (f.size() > header.size()) throw InputError(where + "long row (" + std::to_string(f.size()) + " fields)");
    char* end = nullptr;
    errno = 0;
    const std::string& fp = f[col.position];
    const unsigned long long pos = std::strtoull(fp.c_str(), &end, 10);
    if (fp.empty() || end != fp.c_str() + fp.size() || fp[0] == '-' || fp[0] == '+') {
      throw InputError(where + "position \"" + fp + "\" is not a non-negative integer");
    }
    // Indices are exact in the double of the Python side and far below any sweep glint makes.
    if (errno == ERANGE || pos >= (1ull << 53))
      throw InputError(where + "position " + fp + " is out of range (position indices are below 2^53)");
    const std::string &fe = f[col.emitter], &fr = f[col.receiver];
    const int e = array.indexOf(fe), r = array.indexOf(fr);
    if (e < 0) throw InputError(where + "emitter \"" + fe + "\" is not a sensor of the scene");
    if (r < 0) throw InputError(where + "receiver \"" + fr + "\" is not a sensor of the scene");
    if (!array.emits(std::size_t(e))) throw InputError(where + "emitter \"" + fe + "\" is a receiver of the scene, not an emitter");
    if (!array.receives(std::size_t(r))) throw InputError(where + "receiver \"" + fr + "\" is an emitter of the scene, not a receiver");
    if (!seen[pos].insert({e, r}).second) {
      throw InputError(where + "duplicate row for position " + fp + ", " + fe + " -> " + fr);
    }
    std::optional<Vec3> truth;
    if (col.hasTruth() && !(f[col.xyz[0]].empty() && f[col.xyz[1]].empty() && f[col.xyz[2]].empty())) {
      Vec3 t;
      for (int k = 0; k < 3; ++k) {
        const std::string& fx = f[col.xyz[k]];
        if (!parseNumber(fx, t[k]) || !std::isfinite(t[k]))
          throw InputError(where + std::string("xyz").substr(std::size_t(k), 1) + " \"" + fx + "\" is not a finite number");
      }
      truth = t;
    }
    double value = 0, se = 0;
    const std::string& fv = f[col.value];
    if (!parseNumber(fv, value)) throw InputError(where + column + " \"" + fv + "\" is not a number");
    if (col.stderr_ != Columns::kNone) {
      const std::string& fs = f[col.stderr_];
      if (!fs.empty() && (!parseNumber(fs, se) || !(se >= 0) || !std::isfinite(se)))
        throw InputError(where + "stderr \"" + fs + "\" is not a non-negative number");
    }
    auto [it, inserted] = byPos.try_emplace(std::size_t(pos), n);
    Measurements& m = it->second;
    if (truth) {
      if (m.truth && (*m.truth - *truth).norm() > 1e-12 * std::max(1.0, truth->norm())) {
        throw InputError(where + "x, y, z differ from earlier rows of position " + fp);
      }
      m.truth = truth;
    }
    if (readout) {
      if (value >= readout->saturation) {
        ++out.saturated;
        char sat[32];
        std::snprintf(sat, sizeof sat, "%.15g", readout->saturation);
        out.notes.push_back(where + "left out: " + column + " = " + fv + " counts (saturated: the readout saturates at " + sat + ")");
        continue;
      }
      value = (value - readout->offset) * readout->wattsPerCount;
      se *= readout->wattsPerCount;
    }
    if (!std::isfinite(value) || value <= 0) {
      out.notes.push_back(where + "left out: " + column + " = " + fv + (readout ? " counts" : "") + " (not a positive finite " +
                          (readout ? "power after the readout)" : "number)"));
      continue;
    }
    m.power(e, r) = value;
    m.stderr_(e, r) = se;
  }
  for (auto& [p, m] : byPos) {
    out.positions.push_back(p);
    out.data.push_back(std::move(m));
  }
  return out;
}

}  // namespace glint::localizer
