// Measurement files (measurement_file.h). The reader works on the whole text at once (a
// memory-mapped file, or a stream read in one go): fields are views into it, numbers go
// through std::from_chars, and only a field that from_chars does not take whole (a leading
// '+', hexadecimal, out of range) goes to strtod, so the accepted syntax is strtod's.
#include "glint/localizer/measurement_file.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <condition_variable>
#include <cstring>
#include <exception>
#include <fstream>
#include <istream>
#include <iterator>
#include <mutex>
#include <string_view>
#include <thread>
#include <unordered_map>

#include "csv_row.h"
#include "glint/optics/error.h"
#include "glint/optics/memory.h"

namespace glint::localizer {

namespace {

// The next line of `text` from `at` (getline's: up to '\n', which is consumed), or false at the end.
bool nextLine(std::string_view text, std::size_t& at, std::string_view& line) {
  if (at >= text.size()) return false;
  const std::size_t nl = text.find('\n', at);
  const std::size_t stop = nl == std::string_view::npos ? text.size() : nl;
  line = text.substr(at, stop - at);
  at = nl == std::string_view::npos ? text.size() : nl + 1;
  return true;
}

using detail::nextRow;
using detail::splitCsv;

// The field without trailing blanks (spaces and tabs): strtod and strtoull skip the leading
// ones, so a number padded on either side reads alike.
std::string withoutTrailingBlanks(std::string_view s) {
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return std::string(s);
}

// Empty, or blanks only: an optional field (stderr, x, y, z) that holds no value.
bool blank(std::string_view s) { return s.find_first_not_of(" \t") == std::string_view::npos; }

// strtod's syntax (nan and inf accepted, so they can be reported and left out) with blanks on
// either side, nothing partial.
bool parseNumber(std::string_view s, double& out) {
  if (s.empty()) return false;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  if (ec == std::errc() && end == s.data() + s.size()) return true;
  const std::string copy = withoutTrailingBlanks(s);  // strtod needs a terminator
  char* stop = nullptr;
  errno = 0;
  out = std::strtod(copy.c_str(), &stop);
  return !copy.empty() && stop == copy.c_str() + copy.size();
}

std::string str(std::string_view v) { return std::string(v); }

// a == b, short fields compared byte by byte in place (no call to memcmp).
inline bool sameText(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  if (a.size() > 24) return a == b;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i] != b[i]) return false;
  return true;
}

}  // namespace

namespace {

// For the wrong-header message: a header name that is `name` with spaces or tabs around it
// (names are matched exactly).
std::string paddedName(const std::vector<std::string_view>& header, const std::string& name) {
  for (std::size_t i = 0; i < header.size(); ++i) {
    std::string_view h = header[i];
    while (!h.empty() && (h.front() == ' ' || h.front() == '\t')) h.remove_prefix(1);
    while (!h.empty() && (h.back() == ' ' || h.back() == '\t')) h.remove_suffix(1);
    if (h == name && h.size() != header[i].size())
      return "; column " + std::to_string(i + 1) + " is \"" + std::string(header[i]) + "\": names are matched exactly, without trimming spaces";
  }
  return "";
}

// A header of one field that holds another delimiter: a file separated by ';' (a spreadsheet
// in a locale with decimal commas) or by tabs.
std::string otherDelimiter(const std::vector<std::string_view>& header) {
  if (header.size() != 1) return "";
  for (const auto& [c, name] : {std::pair<char, const char*>{';', "semicolons"}, {'\t', "tabs"}})
    if (header[0].find(c) != std::string_view::npos)
      return std::string("; the header has no comma but ") + name + ": the file must be comma-separated, with '.' as the decimal point";
  return "";
}

// Where each column is (npos: absent), from the header's names.
struct Columns {
  static constexpr std::size_t kNone = std::size_t(-1);
  std::size_t position = kNone, emitter = kNone, receiver = kNone, value = kNone, stderr_ = kNone;
  std::size_t xyz[3] = {kNone, kNone, kNone};

  static Columns of(const std::vector<std::string_view>& header, const std::string& path, const std::string& column) {
    Columns c;
    const std::string where = path + ":1: ";
    for (std::size_t i = 0; i < header.size(); ++i)
      for (std::size_t j = 0; j < i; ++j)
        if (header[i] == header[j] && !header[i].empty()) throw InputError(where + "the header names column \"" + std::string(header[i]) + "\" twice");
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
                         "; optional: x, y, z, stderr)" + paddedName(header, name) + otherDelimiter(header));
    const int truth = (c.xyz[0] != kNone) + (c.xyz[1] != kNone) + (c.xyz[2] != kNone);
    if (truth != 0 && truth != 3) throw InputError(where + "the truth needs all three columns x, y, z (or none)");
    return c;
  }
  bool hasTruth() const { return xyz[0] != kNone; }
};

}  // namespace

namespace {

// One pass over the rows of a measurement file.
class RowReader {
public:
  // rowByRow: every line through row(), the reference the windows are tested against.
  RowReader(const std::string& path, const Array& array, const std::string& column, const Readout* readout,
            const std::vector<std::string_view>& header, bool rowByRow)
      : m_path(path), m_array(array), m_column(column), m_readout(readout), m_header(header.size()),
        m_col(Columns::of(header, path, column)), m_n(array.size()), m_rowByRow(rowByRow) {
    for (std::size_t i = 0; i < m_n; ++i) {
      m_names.emplace_back(array.names[i]);
      m_index.emplace(m_names.back(), int(i));
    }
    m_out.hasTruth = m_col.hasTruth();
    m_xyzAdjacent = m_col.hasTruth() && m_col.xyz[1] == m_col.xyz[0] + 1 && m_col.xyz[2] == m_col.xyz[0] + 2;
  }
  // A window of lines read without touching the reader's state (safe on several threads):
  // every line either a Entry::clean row, fully parsed and with nothing to report, or one
  // left for row() to read (Entry::clean false), which gives its message or note.
  struct Entry {
    std::size_t at;              // the line's offset in the text
    std::size_t pos;             // clean: the position index
    std::uint32_t line;          // the line's index in its window
    std::uint16_t e, r;          // clean: the pair
    bool clean, hasTruth;
    double value, se;            // clean: after the readout
    double truth[3];             // clean and hasTruth
  };
  struct Window {
    std::vector<Entry> entries;  // one per non-blank line, in order
    std::size_t lines = 0;       // every line of the window, blank ones included
  };
  void scan(std::string_view text, std::size_t begin, std::size_t end, Window& w) const;
  // Applies a window's entries in order, the first line being row `row`; the state and every
  // message are those of reading its lines with row().
  void apply(std::string_view text, const Window& w, std::size_t row);
  // The sequential reader of one row: every check, in the order of the file format's contract.
  void row(const std::vector<std::string_view>& fields, std::size_t row);
  MeasurementSet finish();

private:
  std::string where(std::size_t row) const { return m_path + ":" + std::to_string(row) + ": "; }
  // The first kNamedNotes rows left out are named; the rest are counted.
  void leftOut(std::string note) {
    if (m_out.notes.size() < MeasurementSet::kNamedNotes) m_out.notes.push_back(std::move(note));
    else ++m_out.unnamed;
  }
  int indexOf(std::string_view name) const {
    if (m_n <= kLinear) {  // a few names: compared in turn, no hashing
      for (std::size_t i = 0; i < m_n; ++i)
        if (sameText(m_names[i], name)) return int(i);
      return -1;
    }
    const auto it = m_index.find(name);
    return it == m_index.end() ? -1 : it->second;
  }
  std::size_t slotOf(std::size_t pos);
  void reserveLike(std::size_t bytes, std::size_t span);
  bool m_reserved = false;
  std::size_t position(std::string_view fp, std::size_t row) const;
  bool scanRow(const std::vector<std::string_view>& f, Entry& x, const Entry* previous, std::string_view (&lastXyz)[3]) const;

  const std::string& m_path;
  const Array& m_array;
  const std::string& m_column;
  const Readout* m_readout;
  std::size_t m_header;
  Columns m_col;
  std::size_t m_n;
  bool m_rowByRow;
  bool m_xyzAdjacent = false;  // columns x, y, z side by side: the text "x,y,z" is one span of a row
  static constexpr std::size_t kLinear = 16;
  std::vector<std::string_view> m_names;              // the sensors' names, by index
  std::unordered_map<std::string_view, int> m_index;  // sensor name -> index
  std::unordered_map<std::size_t, std::size_t> m_slot;  // position -> index into m_pos
  std::size_t m_lastPos = std::size_t(-1), m_lastSlot = 0;
  std::vector<std::size_t> m_pos;
  std::vector<Measurements> m_data;
  std::vector<unsigned char> m_seen;  // per slot, n x n: the (emitter, receiver) rows read
  MeasurementSet m_out;
};

std::size_t RowReader::slotOf(std::size_t pos) {
  if (pos == m_lastPos) return m_lastSlot;
  const auto [it, fresh] = m_slot.try_emplace(pos, m_pos.size());
  if (fresh) {
    m_pos.push_back(pos);
    m_data.emplace_back(m_n);
    m_seen.resize(m_seen.size() + m_n * m_n, 0);
  }
  m_lastPos = pos, m_lastSlot = it->second;
  return it->second;
}

std::size_t RowReader::position(std::string_view fp, std::size_t row) const {
  unsigned long long pos = 0;
  const auto [stop, ec] = std::from_chars(fp.data(), fp.data() + fp.size(), pos);
  if (ec != std::errc() || stop != fp.data() + fp.size()) {  // strtoull's syntax (blanks on either side) and its messages
    const std::string copy = withoutTrailingBlanks(fp);
    const std::size_t first = copy.find_first_not_of(" \t");
    char* end = nullptr;
    errno = 0;
    pos = std::strtoull(copy.c_str(), &end, 10);
    if (first == std::string::npos || end != copy.c_str() + copy.size() || copy[first] == '-' || copy[first] == '+')
      throw InputError(where(row) + "position \"" + str(fp) + "\" is not a non-negative integer");
    if (errno == ERANGE) pos = ~0ull;
  }
  // Indices are exact in the double of the Python side and far below any sweep glint makes.
  if (pos >= (1ull << 53)) throw InputError(where(row) + "position " + str(fp) + " is out of range (position indices are below 2^53)");
  return std::size_t(pos);
}

void RowReader::row(const std::vector<std::string_view>& f, std::size_t row) {
  if (f.size() < m_header)
    throw InputError(where(row) + "short row (" + std::to_string(f.size()) + " fields, the header has " + std::to_string(m_header) + ")");
  if (f.size() > m_header) throw InputError(where(row) + "long row (" + std::to_string(f.size()) + " fields)");
  const std::string_view fp = f[m_col.position];
  const std::size_t pos = position(fp, row);
  const std::string_view fe = f[m_col.emitter], fr = f[m_col.receiver];
  const int e = indexOf(fe), r = indexOf(fr);
  if (e < 0) throw InputError(where(row) + "emitter \"" + str(fe) + "\" is not a sensor of the scene");
  if (r < 0) throw InputError(where(row) + "receiver \"" + str(fr) + "\" is not a sensor of the scene");
  if (!m_array.emits(std::size_t(e))) throw InputError(where(row) + "emitter \"" + str(fe) + "\" is a receiver of the scene, not an emitter");
  if (!m_array.receives(std::size_t(r))) throw InputError(where(row) + "receiver \"" + str(fr) + "\" is an emitter of the scene, not a receiver");
  const std::size_t slot = slotOf(pos);
  unsigned char& seen = m_seen[slot * m_n * m_n + std::size_t(e) * m_n + std::size_t(r)];
  if (seen) throw InputError(where(row) + "duplicate row for position " + str(fp) + ", " + str(fe) + " -> " + str(fr));
  seen = 1;
  std::optional<Vec3> truth;
  if (m_col.hasTruth() && !(blank(f[m_col.xyz[0]]) && blank(f[m_col.xyz[1]]) && blank(f[m_col.xyz[2]]))) {
    Vec3 t;
    for (int k = 0; k < 3; ++k) {
      const std::string_view fx = f[m_col.xyz[k]];
      if (!parseNumber(fx, t[k]) || !std::isfinite(t[k]))
        throw InputError(where(row) + std::string("xyz").substr(std::size_t(k), 1) + " \"" + str(fx) + "\" is not a finite number");
    }
    truth = t;
  }
  double value = 0, se = 0;
  const std::string_view fv = f[m_col.value];
  if (!parseNumber(fv, value)) throw InputError(where(row) + m_column + " \"" + str(fv) + "\" is not a number");
  if (m_col.stderr_ != Columns::kNone) {
    const std::string_view fs = f[m_col.stderr_];
    if (!blank(fs) && (!parseNumber(fs, se) || !(se >= 0) || !std::isfinite(se)))
      throw InputError(where(row) + "stderr \"" + str(fs) + "\" is not a non-negative number");
  }
  Measurements& m = m_data[slot];
  if (truth) {
    if (m.truth && (*m.truth - *truth).norm() > 1e-12 * std::max(1.0, truth->norm()))
      throw InputError(where(row) + "x, y, z differ from earlier rows of position " + str(fp));
    m.truth = truth;
  }
  if (m_readout) {
    if (value >= m_readout->saturation) {
      ++m_out.saturated;
      char sat[32];
      std::snprintf(sat, sizeof sat, "%.15g", m_readout->saturation);
      leftOut(where(row) + "left out: " + m_column + " = " + str(fv) + " counts (saturated: the readout saturates at " + sat + ")");
      return;
    }
    value = (value - m_readout->offset) * m_readout->wattsPerCount;
    se *= m_readout->wattsPerCount;
  }
  if (!std::isfinite(value) || value <= 0) {
    leftOut(where(row) + "left out: " + m_column + " = " + str(fv) + (m_readout ? " counts" : "") + " (not a positive finite " +
            (m_readout ? "power after the readout)" : "number)"));
    return;
  }
  m.power(e, r) = value;
  m.stderr_(e, r) = se;
}

// A clean row or false (the row is left to row()). `previous`: the window's entry before,
// whose truth text, when it is the same, is not parsed again.
bool RowReader::scanRow(const std::vector<std::string_view>& f, Entry& x, const Entry* previous,
                        std::string_view (&lastXyz)[3]) const {
  if (f.size() != m_header) return false;
  const std::string_view fp = f[m_col.position];
  unsigned long long pos = 0;
  const auto [stop, ec] = std::from_chars(fp.data(), fp.data() + fp.size(), pos);
  if (fp.empty() || ec != std::errc() || stop != fp.data() + fp.size() || pos >= (1ull << 53)) return false;
  x.pos = std::size_t(pos);
  const int e = indexOf(f[m_col.emitter]), r = indexOf(f[m_col.receiver]);
  if (e < 0 || r < 0 || e > 0xffff || r > 0xffff || !m_array.emits(std::size_t(e)) || !m_array.receives(std::size_t(r))) return false;
  x.e = std::uint16_t(e), x.r = std::uint16_t(r);
  if (m_col.hasTruth() && !(blank(f[m_col.xyz[0]]) && blank(f[m_col.xyz[1]]) && blank(f[m_col.xyz[2]]))) {
    x.hasTruth = true;
    const std::string_view* before = previous && previous->hasTruth && previous->pos == x.pos ? lastXyz : nullptr;
    // x, y, z side by side in the row: one comparison of the text "x,y,z" with the row before.
    const std::string_view& fx0 = f[m_col.xyz[0]];
    const std::string_view& fz = f[m_col.xyz[2]];
    if (before && m_xyzAdjacent &&
        std::string_view(fx0.data(), std::size_t(fz.data() + fz.size() - fx0.data())) ==
            std::string_view(before[0].data(), std::size_t(before[2].data() + before[2].size() - before[0].data()))) {
      for (int k = 0; k < 3; ++k) x.truth[k] = previous->truth[k];  // the same text parses to the same numbers
    } else {
      for (int k = 0; k < 3; ++k) {
        const std::string_view fx = f[m_col.xyz[k]];
        if (before && sameText(fx, before[k])) {
          x.truth[k] = previous->truth[k];  // the same text parses to the same number
        } else if (!parseNumber(fx, x.truth[k]) || !std::isfinite(x.truth[k])) {
          return false;
        }
      }
    }
    for (int k = 0; k < 3; ++k) lastXyz[k] = f[m_col.xyz[k]];
  }
  if (!parseNumber(f[m_col.value], x.value)) return false;
  if (m_col.stderr_ != Columns::kNone) {
    const std::string_view fs = f[m_col.stderr_];
    if (!blank(fs) && (!parseNumber(fs, x.se) || !(x.se >= 0) || !std::isfinite(x.se))) return false;
  }
  if (m_readout) {
    if (x.value >= m_readout->saturation) return false;
    x.value = (x.value - m_readout->offset) * m_readout->wattsPerCount;
    x.se *= m_readout->wattsPerCount;
  }
  return std::isfinite(x.value) && x.value > 0;
}

void RowReader::scan(std::string_view text, std::size_t begin, std::size_t end, Window& w) const {
  const std::string_view part = text.substr(0, end);
  std::vector<std::string_view> fields;
  std::string scratch;
  std::string_view lastXyz[3];
  bool blank = false;
  std::size_t at = begin;
  w.entries.reserve((end - begin) / 48 + 16);  // rows are rarely shorter
  for (std::size_t line = 0;; ++line) {
    const std::size_t start = at;
    if (!nextRow(part, at, fields, scratch, blank)) break;
    ++w.lines;
    if (blank) continue;
    Entry x{};
    x.at = start, x.line = std::uint32_t(line);
    const Entry* previous = w.entries.empty() || !w.entries.back().clean ? nullptr : &w.entries.back();
    x.clean = !m_rowByRow && scratch.empty() && scanRow(fields, x, previous, lastXyz);
    if (!x.clean) x.hasTruth = false;
    w.entries.push_back(x);
    scratch.clear();
  }
}

void RowReader::apply(std::string_view text, const Window& w, std::size_t row) {
  std::vector<std::string_view> fields;
  std::string scratch;
  bool blank = false;
  auto readAgain = [&](const Entry& x) {
    std::size_t at = x.at;
    nextRow(text, at, fields, scratch, blank);
    this->row(fields, row + x.line);
  };
  for (const Entry& x : w.entries) {
    if (!x.clean) {
      readAgain(x);
      continue;
    }
    const std::size_t slot = slotOf(x.pos);
    unsigned char& seen = m_seen[slot * m_n * m_n + std::size_t(x.e) * m_n + std::size_t(x.r)];
    Measurements& m = m_data[slot];
    const Vec3 truth(x.truth[0], x.truth[1], x.truth[2]);
    const bool differs = x.hasTruth && m.truth && *m.truth != truth && (*m.truth - truth).norm() > 1e-12 * std::max(1.0, truth.norm());
    if (seen || differs) {
      readAgain(x);  // throws the duplicate or the differing truth, with its row
      continue;
    }
    seen = 1;
    if (x.hasTruth) m.truth = truth;
    m.power(x.e, x.r) = x.value;
    m.stderr_(x.e, x.r) = x.se;
  }
  if (!m_reserved && !w.entries.empty()) reserveLike(text.size(), w.entries.back().at - w.entries.front().at + 1);
}

// Room for the positions of a file of `bytes` bytes with as many per byte as the `span` bytes
// read so far, so that the arrays do not grow (and copy) as the rows come; never more than
// the file can hold (a row takes at least 8 bytes), nor a table of pairs seen larger than
// the file. Only a hint: the arrays still grow when the file has more.
void RowReader::reserveLike(std::size_t bytes, std::size_t span) {
  m_reserved = true;
  const double perByte = double(m_pos.size()) / double(std::max<std::size_t>(1, span));
  const std::size_t expected = std::size_t(std::min(perByte * double(bytes) * 1.05, double(bytes) / 8.0)) + 16;
  m_pos.reserve(expected);
  m_data.reserve(expected);
  m_slot.reserve(expected);
  if (double(expected) * double(m_n) * double(m_n) <= 4.0 * double(bytes)) m_seen.reserve(expected * m_n * m_n);
  adviseHugePages(m_pos);
  adviseHugePages(m_data);
  adviseHugePages(m_seen);
}

MeasurementSet RowReader::finish() {
  if (std::is_sorted(m_pos.begin(), m_pos.end())) {  // in file order: the arrays as they are
    m_out.positions = std::move(m_pos);
    m_out.data = std::move(m_data);
    return std::move(m_out);
  }
  std::vector<std::size_t> order(m_pos.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return m_pos[a] < m_pos[b]; });
  m_out.positions.reserve(order.size());
  m_out.data.reserve(order.size());
  for (const std::size_t k : order) {
    m_out.positions.push_back(m_pos[k]);
    m_out.data.push_back(std::move(m_data[k]));
  }
  return std::move(m_out);
}

// A file mapped read-only (an empty file maps nothing).
class MappedFile {
public:
  explicit MappedFile(const std::string& path) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) throw InputError(path + ": cannot open measurement file");
    struct stat st {};
    if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
      // Not a regular file (a pipe, /dev/stdin): read it through a stream.
      ::close(fd);
      return;
    }
    m_size = std::size_t(st.st_size);
    if (m_size > 0) {
      // MAP_POPULATE: the pages are mapped in one call, not one fault at a time.
      void* p = ::mmap(nullptr, m_size, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
      if (p == MAP_FAILED) {
        ::close(fd);
        throw std::runtime_error(path + ": cannot map the measurement file (" + std::strerror(errno) + ")");
      }
      ::madvise(p, m_size, MADV_SEQUENTIAL);
      m_data = static_cast<const char*>(p);
    }
    ::close(fd);
    m_regular = true;
  }
  ~MappedFile() {
    if (m_data) ::munmap(const_cast<char*>(m_data), m_size);
  }
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;
  bool regular() const { return m_regular; }
  std::string_view text() const { return {m_data ? m_data : "", m_size}; }

private:
  const char* m_data = nullptr;
  std::size_t m_size = 0;
  bool m_regular = false;
};

// The windows [bounds[k], bounds[k+1]) scanned by `threads` helper threads into a ring of
// 2 `threads` windows while the calling thread applies them in file order as each is ready (the
// first line of the file's rows being row 2): the result and the first message are those of
// reading the rows one by one, for any thread count and window size.
void scanAndApply(RowReader& reader, std::string_view text, const std::vector<std::size_t>& bounds, std::size_t threads) {
  const std::size_t count = bounds.size() - 1, ring = 2 * threads;
  std::vector<RowReader::Window> windows(ring);
  std::vector<std::exception_ptr> failed(ring);
  std::vector<char> ready(ring, 0);
  std::mutex mu;
  std::condition_variable cv;
  std::size_t next = 0, applied = 0;  // the next window to scan; the windows applied
  bool stop = false;
  auto helper = [&] {
    for (;;) {
      std::size_t k = 0;
      {
        std::unique_lock lock(mu);
        cv.wait(lock, [&] { return stop || next >= count || next < applied + ring; });
        if (stop || next >= count) return;
        k = next++;
      }
      RowReader::Window& w = windows[k % ring];
      w.entries.clear(), w.lines = 0;  // the memory is kept
      std::exception_ptr e;
      try {
        reader.scan(text, bounds[k], bounds[k + 1], w);
      } catch (...) {
        e = std::current_exception();  // std::bad_alloc: rethrown by the caller
      }
      {
        const std::lock_guard lock(mu);
        failed[k % ring] = e, ready[k % ring] = 1;
      }
      cv.notify_all();
    }
  };
  std::vector<std::thread> pool;
  struct Joiner {  // on every way out: the helpers told to stop and joined
    std::vector<std::thread>& pool;
    std::mutex& mu;
    std::condition_variable& cv;
    bool& stop;
    ~Joiner() {
      {
        const std::lock_guard lock(mu);
        stop = true;
      }
      cv.notify_all();
      for (auto& h : pool) h.join();
    }
  } joiner{pool, mu, cv, stop};
  for (std::size_t i = 0; i < threads; ++i) pool.emplace_back(helper);
  std::size_t row = 2;
  for (std::size_t k = 0; k < count; ++k) {
    const std::size_t slot = k % ring;
    {
      std::unique_lock lock(mu);
      cv.wait(lock, [&] { return ready[slot] != 0; });
    }
    if (failed[slot]) std::rethrow_exception(failed[slot]);
    reader.apply(text, windows[slot], row);
    row += windows[slot].lines;
    {
      const std::lock_guard lock(mu);
      ready[slot] = 0, ++applied;
    }
    cv.notify_all();
  }
}

MeasurementSet parseMeasurements(std::string_view text, const std::string& path, const Array& array, const std::string& column,
                                 const Readout* readout, int threads, std::size_t window = std::size_t(4) << 20) {
  std::size_t at = 0;
  std::string_view line;
  if (!nextLine(text, at, line)) throw InputError(path + ":1: empty file (expected the header)");
  if (line.substr(0, 3) == "\xEF\xBB\xBF") line.remove_prefix(3);  // a UTF-8 byte-order mark (spreadsheets write one)
  std::string headerText(line);
  headerText.erase(std::remove(headerText.begin(), headerText.end(), '\r'), headerText.end());
  std::vector<std::string_view> fields;
  splitCsv(headerText, fields);
  RowReader reader(path, array, column, readout, fields, window == 0);
  // Windows of about `window` bytes, each starting after a '\n'.
  const std::size_t windowBytes = window == 0 ? text.size() + 1 : window;
  std::vector<std::size_t> bounds{at};
  while (bounds.back() < text.size()) {
    std::size_t next = std::min(text.size(), bounds.back() + windowBytes);
    if (next < text.size()) {
      const std::size_t nl = text.find('\n', next - 1);
      next = nl == std::string_view::npos ? text.size() : nl + 1;
    }
    bounds.push_back(next);
  }
  const std::size_t t = std::max<std::size_t>(1, threads > 0 ? std::size_t(threads) : std::thread::hardware_concurrency());
  if (t == 1 || bounds.size() <= 2) {
    RowReader::Window w;
    std::size_t row = 2;
    for (std::size_t k = 0; k + 1 < bounds.size(); ++k) {
      w.entries.clear(), w.lines = 0;  // the memory is kept
      reader.scan(text, bounds[k], bounds[k + 1], w);
      reader.apply(text, w, row);
      row += w.lines;
    }
  } else {
    scanAndApply(reader, text, bounds, t);
  }
  return reader.finish();
}

}  // namespace

MeasurementSet readMeasurementStream(std::istream& in, const std::string& path, const Array& array, const std::string& column,
                                     const Readout* readout, int threads) {
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return parseMeasurements(text, path, array, column, readout, threads);
}

}  // namespace glint::localizer

namespace glint::localizer {

MeasurementSet readMeasurementFile(const std::string& path, const Array& array, const std::string& column, const Readout* readout,
                                   int threads) {
  refuseFolderAsInput(path, "measurement file");
  const MappedFile file(path);
  if (file.regular()) return parseMeasurements(file.text(), path, array, column, readout, threads);
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open measurement file");
  return readMeasurementStream(in, path, array, column, readout, threads);
}

MeasurementSet readMeasurementText(const std::string& text, const std::string& path, const Array& array,
                                   const std::string& column, const Readout* readout, int threads) {
  return parseMeasurements(text, path, array, column, readout, threads);
}

namespace detail {
MeasurementSet readMeasurementWindows(const std::string& text, const std::string& path, const Array& array, const std::string& column,
                                      const Readout* readout, int threads, std::size_t windowBytes) {
  return parseMeasurements(text, path, array, column, readout, threads, windowBytes);
}
}  // namespace detail

}  // namespace glint::localizer
