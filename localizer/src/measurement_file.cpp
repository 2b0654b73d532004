#include "glint/localizer/measurement_file.h"

#include <cerrno>
#include <cmath>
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

MeasurementSet readMeasurementFile(const std::string& path, const Array& array, const std::string& column) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open measurement file");
  return readMeasurementStream(in, path, array, column);
}

MeasurementSet readMeasurementText(const std::string& text, const std::string& path, const Array& array,
                                   const std::string& column) {
  std::istringstream in(text);
  return readMeasurementStream(in, path, array, column);
}

MeasurementSet readMeasurementStream(std::istream& in, const std::string& path, const Array& array, const std::string& column) {
  std::string line;
  if (!std::getline(in, line)) throw InputError(path + ":1: empty file (expected the header)");
  if (line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);  // a UTF-8 byte-order mark (spreadsheets write one)
  if (!line.empty() && line.back() == '\r') line.pop_back();
  const auto header = splitCsv(line);
  static const char* kCols[] = {"position", "x", "y", "z", "emitter", "receiver", "power", "stderr"};
  for (std::size_t i = 0; i < 8; ++i) {
    if (i >= header.size() || header[i] != kCols[i]) {
      throw InputError(path + ":1: wrong header: expected it to begin with "
                              "position,x,y,z,emitter,receiver,power,stderr");
    }
  }
  std::size_t valueCol = 6;
  if (column != "power") {
    valueCol = 0;
    for (std::size_t i = 8; i < header.size(); ++i)
      if (header[i] == column) valueCol = i;
    if (valueCol == 0) throw InputError(path + ":1: the file has no column \"" + column + "\"");
  }
  const std::size_t n = array.size();
  std::map<std::size_t, Measurements> byPos;
  std::map<std::size_t, std::set<std::pair<int, int>>> seen;
  MeasurementSet out;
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
    const unsigned long long pos = std::strtoull(f[0].c_str(), &end, 10);
    if (f[0].empty() || end != f[0].c_str() + f[0].size() || f[0][0] == '-' || f[0][0] == '+') {
      throw InputError(where + "position \"" + f[0] + "\" is not a non-negative integer");
    }
    // Indices are exact in the double of the Python side and far below any sweep glint makes.
    if (errno == ERANGE || pos >= (1ull << 53))
      throw InputError(where + "position " + f[0] + " is out of range (position indices are below 2^53)");
    const int e = array.indexOf(f[4]), r = array.indexOf(f[5]);
    if (e < 0) throw InputError(where + "emitter \"" + f[4] + "\" is not a sensor of the scene");
    if (r < 0) throw InputError(where + "receiver \"" + f[5] + "\" is not a sensor of the scene");
    if (!seen[pos].insert({e, r}).second) {
      throw InputError(where + "duplicate row for position " + f[0] + ", " + f[4] + " -> " + f[5]);
    }
    std::optional<Vec3> truth;
    if (!(f[1].empty() && f[2].empty() && f[3].empty())) {
      Vec3 t;
      for (int k = 0; k < 3; ++k) {
        if (!parseNumber(f[std::size_t(1 + k)], t[k]) || !std::isfinite(t[k])) {
          throw InputError(where + std::string("xyz").substr(std::size_t(k), 1) + " \"" + f[std::size_t(1 + k)] +
                           "\" is not a finite number");
        }
      }
      truth = t;
    }
    double value = 0, se = 0;
    if (!parseNumber(f[valueCol], value)) throw InputError(where + column + " \"" + f[valueCol] + "\" is not a number");
    if (!f[7].empty() && (!parseNumber(f[7], se) || !(se >= 0) || !std::isfinite(se))) {
      throw InputError(where + "stderr \"" + f[7] + "\" is not a non-negative number");
    }
    auto [it, inserted] = byPos.try_emplace(std::size_t(pos), n);
    Measurements& m = it->second;
    if (truth) {
      if (m.truth && (*m.truth - *truth).norm() > 1e-12 * std::max(1.0, truth->norm())) {
        throw InputError(where + "x, y, z differ from earlier rows of position " + f[0]);
      }
      m.truth = truth;
    }
    if (!std::isfinite(value) || value <= 0) {
      out.notes.push_back(where + "left out: " + column + " = " + f[valueCol] + " (not a positive finite number)");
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
