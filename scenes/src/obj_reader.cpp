// The streaming OBJ reader (obj_reader.h).
#include "obj_reader.h"

#include <assimp/DefaultIOSystem.h>
#include <assimp/Importer.hpp>
#include <assimp/MemoryIOWrapper.h>
#include <assimp/fast_atof.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <string_view>
#include <vector>

namespace glint::scenes::assimp_io {

namespace {

// The file's lines, read 1 MiB at a time: '\n' and '\r' both end a line (as in assimp's
// stream buffer), so a CRLF file has an empty line after each (number() does not count it).
class Lines {
 public:
  explicit Lines(std::FILE* f) : f_(f), buf_(std::size_t(1) << 20) {}
  // The next line, without its end; false at the end of the file, or when a line does not fit
  // the buffer or the file cannot be read (failed() tells which).
  bool next(std::string_view& line) {
    for (;;) {
      const char* s = buf_.data() + at_;
      const char* e = buf_.data() + end_;
      const char* p = s;
      while (p != e && *p != '\n' && *p != '\r') ++p;
      if (p != e) {
        line = std::string_view(s, std::size_t(p - s));
        at_ = std::size_t(p - buf_.data()) + 1;
        if (!(p == s && *p == '\n' && lastEnd_ == '\r')) ++number_;  // CRLF ends one line
        lastEnd_ = *p;
        return true;
      }
      if (eof_) {
        if (s == e) return false;
        line = std::string_view(s, std::size_t(e - s));
        at_ = end_;
        ++number_, lastEnd_ = '\0';
        return true;
      }
      std::memmove(buf_.data(), s, std::size_t(e - s));
      end_ = std::size_t(e - s), at_ = 0;
      if (end_ == buf_.size()) return failed_ = true, false;
      const std::size_t n = std::fread(buf_.data() + end_, 1, buf_.size() - end_, f_);
      if (n == 0) eof_ = true, failed_ = std::ferror(f_) != 0;
      end_ += n;
    }
  }
  bool failed() const { return failed_; }
  // The 1-based number of the line last returned, as an editor numbers it (the empty line
  // between a CR and its LF is not counted).
  std::size_t number() const { return number_; }

 private:
  std::FILE* f_;
  std::vector<char> buf_;
  std::size_t at_ = 0, end_ = 0, number_ = 0;
  char lastEnd_ = '\0';
  bool eof_ = false, failed_ = false;
};

bool isDigit(char c) { return c >= '0' && c <= '9'; }

// What fast_atof would throw on a malformed number (never, on the strict form below); assimp's
// own exception type is not exported by its library.
struct NumberError {
  template <class... A>
  explicit NumberError(A&&...) {}
};

bool equalsNoCase(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) { return (x | 0x20) == y; });
}

// A decimal number of the strict form [+-]d+[.d*][(e|E)[+-]d+] (at most 18 integer and 3
// exponent digits: assimp's integer reader cannot overflow on it), or one of fast_atof's
// words [+-]nan, [+-]inf, [+-]infinity (any case), parsed by assimp's fast_atof as its OBJ
// parser parses it.
bool parseNumber(std::string_view t, float& out) {
  if (t.empty() || t.size() > 64) return false;
  std::size_t i = (t[0] == '+' || t[0] == '-') ? 1 : 0;
  const std::string_view word = t.substr(i);
  if (equalsNoCase(word, "nan")) return out = std::numeric_limits<float>::quiet_NaN(), true;
  if (equalsNoCase(word, "inf") || equalsNoCase(word, "infinity"))
    return out = (t[0] == '-' ? -1.0f : 1.0f) * std::numeric_limits<float>::infinity(), true;
  const std::size_t i0 = i;
  while (i < t.size() && isDigit(t[i])) ++i;
  if (i == i0 || i - i0 > 18) return false;
  if (i < t.size() && t[i] == '.')
    for (++i; i < t.size() && isDigit(t[i]);) ++i;
  if (i < t.size() && (t[i] == 'e' || t[i] == 'E')) {
    if (++i < t.size() && (t[i] == '+' || t[i] == '-')) ++i;
    const std::size_t e0 = i;
    while (i < t.size() && isDigit(t[i])) ++i;
    if (i == e0 || i - e0 > 3) return false;
  }
  if (i != t.size()) return false;
  char buf[65];
  std::memcpy(buf, t.data(), t.size());
  buf[t.size()] = '\0';
  out = Assimp::fast_atof<NumberError>(buf);
  return true;
}

// A 1-based index: 1 to 9 digits, no leading zero (assimp's face parser steps over an index
// by its value's digit count).
bool parseIndex(std::string_view t, std::uint32_t& out) {
  if (t.empty() || t.size() > 9 || t[0] < '1' || t[0] > '9') return false;
  std::uint32_t v = 0;
  for (const char c : t) {
    if (!isDigit(c)) return false;
    v = 10 * v + std::uint32_t(c - '0');
  }
  out = v - 1;
  return true;
}

// Ids of (position index, normal index) pairs, numbered by first occurrence: an open-addressed
// table of 12 bytes per slot, at most half full.
class PairIds {
 public:
  std::uint32_t id(std::uint32_t a, std::uint32_t b) {
    if (2 * (std::size_t(count_) + 1) > ids_.size()) grow();
    const std::uint64_t key = (std::uint64_t(b) << 32) | a;
    for (std::size_t i = slot(key);; i = (i + 1) & (ids_.size() - 1)) {
      if (ids_[i] == kEmpty) {
        keys_[i] = key, ids_[i] = count_;
        return count_++;
      }
      if (keys_[i] == key) return ids_[i];
    }
  }
  // The pairs in id order, as (a, b); the table is freed.
  std::vector<std::uint64_t> release() {
    std::vector<std::uint64_t> pairs(count_);
    for (std::size_t i = 0; i < ids_.size(); ++i)
      if (ids_[i] != kEmpty) pairs[ids_[i]] = keys_[i];
    keys_ = {}, ids_ = {};
    return pairs;
  }

 private:
  static constexpr std::uint32_t kEmpty = 0xffffffffu;
  std::size_t slot(std::uint64_t key) const { return std::size_t((key * 0x9E3779B97F4A7C15ull) >> (64 - bits_)); }
  void grow() {
    std::vector<std::uint64_t> keys = std::move(keys_);
    std::vector<std::uint32_t> ids = std::move(ids_);
    bits_ = ids.empty() ? 12 : bits_ + 1;
    keys_.assign(std::size_t(1) << bits_, 0), ids_.assign(std::size_t(1) << bits_, kEmpty);
    for (std::size_t j = 0; j < ids.size(); ++j) {
      if (ids[j] == kEmpty) continue;
      std::size_t i = slot(keys[j]);
      while (ids_[i] != kEmpty) i = (i + 1) & (ids_.size() - 1);
      keys_[i] = keys[j], ids_[i] = ids[j];
    }
  }
  std::vector<std::uint64_t> keys_;
  std::vector<std::uint32_t> ids_;
  std::uint32_t count_ = 0;
  int bits_ = 0;
};

// The lines of the file as the reader accepts them (obj_reader.h), and what they build.
struct Parse {
  std::vector<float> v, vn;
  std::size_t vt = 0;
  int form = -1;  // the corners' form: bit 0 a texture index, bit 1 a normal index
  PairIds pairs;
  std::vector<std::uint32_t> faces;   // the corners' pair ids, face after face
  std::vector<std::size_t> quadAt;    // where in `faces` each quadrilateral starts
  std::string naming;                // the o, g, usemtl and mtllib lines, in order
  std::size_t lineNo = 0;            // the 1-based number of the line being read (Lines::number)
  // The `v` lines with a NaN or an infinity (vertex index, line, text), and the first of them
  // that a face uses (assimp imports only the vertices faces use).
  struct Bad {
    std::uint32_t vertex;
    std::size_t line;
    std::string text;
  };
  std::vector<Bad> bad;
  std::size_t firstUsedBad = kNone;  // an index into bad
  static constexpr std::size_t kNone = ~std::size_t(0);

  // A `v` line (position) or a `vn` line; a non-finite normal leaves the file to assimp.
  bool vector3(const std::array<std::string_view, 5>& tok, std::size_t n, bool position, std::string_view s) {
    float x, y, z;
    if (n != 4 || !parseNumber(tok[1], x) || !parseNumber(tok[2], y) || !parseNumber(tok[3], z)) return false;
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) {
      if (!position) return false;
      bad.push_back({std::uint32_t(v.size() / 3), lineNo, std::string(s.substr(0, 80))});
    }
    (position ? v : vn).insert((position ? v : vn).end(), {x, y, z});
    return true;
  }
  void noteUse(std::uint32_t a) {
    if (bad.empty() || std::isfinite(v[3 * std::size_t(a)] + v[3 * std::size_t(a) + 1] + v[3 * std::size_t(a) + 2])) return;
    const auto it = std::lower_bound(bad.begin(), bad.end(), a, [](const Bad& b, std::uint32_t x) { return b.vertex < x; });
    if (firstUsedBad == kNone || it->line < bad[firstUsedBad].line) firstUsedBad = std::size_t(it - bad.begin());
  }
  bool corner(std::string_view t, std::uint32_t& id) {
    std::array<std::string_view, 3> part{};
    std::size_t n = 0;
    for (std::size_t at = 0;; ++n) {
      const std::size_t slash = t.find('/', at);
      if (n == 3) return false;
      part[n] = t.substr(at, slash == std::string_view::npos ? std::string_view::npos : slash - at);
      if (slash == std::string_view::npos) break;
      at = slash + 1;
    }
    ++n;
    const int f = (n >= 2 && !part[1].empty() ? 1 : 0) | (n == 3 ? 2 : 0);
    if ((n == 2 && part[1].empty()) || (n == 3 && part[2].empty())) return false;
    if (form >= 0 && f != form) return false;
    if ((f & 1) && vt == 0) return false;  // assimp reads a texture index as a normal one then
    form = f;
    std::uint32_t a = 0, t1 = 0, b = 0;
    if (!parseIndex(part[0], a) || ((f & 1) && !parseIndex(part[1], t1)) || ((f & 2) && !parseIndex(part[2], b))) return false;
    // Only lines read so far (assimp resolves an index at the end of the file).
    if (std::size_t(a) >= v.size() / 3 || ((f & 1) && std::size_t(t1) >= vt) || ((f & 2) && std::size_t(b) >= vn.size() / 3)) return false;
    noteUse(a);
    id = pairs.id(a, b);
    return true;
  }
  bool line(std::string_view s) {
    // '\0' and '\f' end a line for assimp, '\\' continues one, '\v' separates corners.
    if (s.find_first_of(std::string_view("\\\0\f\v", 4)) != std::string_view::npos) return false;
    if (s.empty() || s[0] == '#') return true;
    if (s[0] == ' ' || s[0] == '\t') return s.find_first_not_of(" \t") == std::string_view::npos;
    std::array<std::string_view, 5> tok{};
    std::size_t n = 0;
    for (std::size_t at = 0; at < s.size();) {
      const std::size_t b = s.find_first_not_of(" \t", at);
      if (b == std::string_view::npos) break;
      const std::size_t e = std::min(s.find_first_of(" \t", b), s.size());
      if (n < tok.size()) tok[n] = s.substr(b, e - b);
      ++n, at = e;
    }
    const std::string_view key = tok[0];
    if (key == "v") return vector3(tok, n, true, s);
    if (key == "vn") return vector3(tok, n, false, s);
    if (key == "vt") {
      float x;
      for (std::size_t i = 1; i < std::min(n, tok.size()); ++i)
        if (!parseNumber(tok[i], x)) return false;
      return (n == 3 || n == 4) && ++vt;
    }
    if (key == "f") {
      std::uint32_t id[4];
      if (n != 4 && n != 5) return false;
      for (std::size_t c = 0; c + 1 < n; ++c)
        if (!corner(tok[c + 1], id[c])) return false;
      if (n == 5) quadAt.push_back(faces.size());
      faces.insert(faces.end(), id, id + (n - 1));
      return true;
    }
    if (key == "s") return true;
    if (key == "o" || key == "g" || key == "usemtl" || key == "mtllib") {
      if (!faces.empty()) return false;
      naming.append(s).push_back('\n');
      return true;
    }
    return false;
  }
};

// assimp's own file system, except that `path` reads as `text`.
class StandIn : public Assimp::DefaultIOSystem {
 public:
  StandIn(std::string path, std::string text) : path_(std::move(path)), text_(std::move(text)) {}
  Assimp::IOStream* Open(const char* file, const char* mode) override {
    if (file && file == path_) return new Assimp::MemoryIOStream(reinterpret_cast<const std::uint8_t*>(text_.data()), text_.size(), false);
    return Assimp::DefaultIOSystem::Open(file, mode);
  }

 private:
  std::string path_, text_;
};

// The material assimp gives the mesh of the file's naming lines: those lines over a stand-in
// triangle, read by assimp as `path` (so its material library is looked up as for the file)
// and post-processed as read() does; false unless that gives one mesh of one face.
bool meshMaterial(const std::string& path, const std::string& naming, std::string& material) {
  Assimp::Importer importer;
  importer.SetIOHandler(new StandIn(path, naming + "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"));
  const aiScene* scene = importer.ReadFile(path, 0);
  if (!scene || !scene->mRootNode || (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE)) return false;
  scene = importer.ApplyPostProcessing(aiProcess_Triangulate | aiProcess_PreTransformVertices | aiProcess_SortByPType);
  if (!scene || scene->mNumMeshes != 1 || scene->mMeshes[0]->mNumFaces != 1) return false;
  const aiMesh* m = scene->mMeshes[0];
  material = m->mMaterialIndex < scene->mNumMaterials ? scene->mMaterials[m->mMaterialIndex]->GetName().C_Str() : "";
  return true;
}

// True when every corner c of the quadrilateral q0 q1 q2 q3 (positions by pair id) has an angle
// between its two edges, summed over the two halves the diagonal from c splits it into, at
// least 0.01 rad below pi, and its edges and diagonal are not short beside each other. assimp's
// triangulation looks for a corner whose sum exceeds pi (in float) and, finding none, cuts
// the quadrilateral along q0 q2; a quadrilateral for which its float arithmetic could decide
// otherwise is left to assimp.
bool clearlyConvex(const std::vector<float>& pos, const std::uint32_t* q) {
  double p[4][3];
  for (int i = 0; i < 4; ++i)
    for (int k = 0; k < 3; ++k) p[i][k] = pos[3 * std::size_t(q[i]) + std::size_t(k)];
  for (int i = 0; i < 4; ++i) {
    double u[3][3], len[3];
    for (int e = 0; e < 3; ++e) {
      const int j = (i + 3 - e) % 4;  // the previous corner, the opposite one, the next one
      double n2 = 0;
      for (int k = 0; k < 3; ++k) u[e][k] = p[j][k] - p[i][k], n2 += u[e][k] * u[e][k];
      len[e] = std::sqrt(n2);
      if (!(len[e] > 0)) return false;
      for (double& x : u[e]) x /= len[e];
    }
    if (*std::min_element(len, len + 3) < 1e-3 * *std::max_element(len, len + 3)) return false;
    auto angle = [&](int a, int b) { return std::acos(std::clamp(u[a][0] * u[b][0] + u[a][1] * u[b][1] + u[a][2] * u[b][2], -1.0, 1.0)); };
    if (!(angle(0, 1) + angle(2, 1) < 3.14159265358979323846 - 0.01)) return false;
  }
  return true;
}

// The mesh of a parse: a vertex per pair id, a quadrilateral cut along its first diagonal;
// false for a quadrilateral that is not clearly convex.
bool buildMesh(Parse& p, Mesh& m) {
  const std::vector<std::uint64_t> pairs = p.pairs.release();
  const bool normals = p.form & 2;
  m.positions.reserve(3 * pairs.size());
  if (normals) m.normals.reserve(3 * pairs.size());
  for (const std::uint64_t k : pairs) {
    const std::size_t a = std::size_t(k & 0xffffffffu), b = std::size_t(k >> 32);
    m.positions.insert(m.positions.end(), p.v.begin() + std::ptrdiff_t(3 * a), p.v.begin() + std::ptrdiff_t(3 * a + 3));
    if (normals) m.normals.insert(m.normals.end(), p.vn.begin() + std::ptrdiff_t(3 * b), p.vn.begin() + std::ptrdiff_t(3 * b + 3));
  }
  p.v = {}, p.vn = {};
  if (p.quadAt.empty()) {
    m.indices = std::move(p.faces);
  } else {
    m.indices.reserve(p.faces.size() + 2 * p.quadAt.size());
    std::size_t q = 0;
    for (std::size_t at = 0; at < p.faces.size();) {
      const std::uint32_t* c = p.faces.data() + at;
      if (q < p.quadAt.size() && p.quadAt[q] == at) {
        if (!clearlyConvex(m.positions, c)) return false;
        m.indices.insert(m.indices.end(), {c[0], c[1], c[2], c[0], c[2], c[3]});
        at += 4, ++q;
      } else {
        m.indices.insert(m.indices.end(), c, c + 3);
        at += 3;
      }
    }
  }
  m.faceSizes.assign(m.indices.size() / 3, 3);
  return true;
}

}  // namespace

bool readObjCommon(const std::string& path, ReadResult& out) {
  std::error_code ec;
  if (std::filesystem::file_size(path, ec) < 16 || ec) return false;  // assimp refuses a file of under 16 bytes
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return false;
  Parse p;
  Lines lines(f);
  std::string_view s;
  bool ok = true;
  while (ok && lines.next(s)) p.lineNo = lines.number(), ok = p.line(s);
  ok = ok && !lines.failed();
  std::fclose(f);
  if (!ok || p.faces.empty()) return false;
  if (p.firstUsedBad != Parse::kNone) {
    const Parse::Bad& b = p.bad[p.firstUsedBad];
    out = ReadResult{};
    out.status = ReadResult::NonFinite, out.badVertex = b.vertex, out.badLine = b.line, out.badText = b.text;
    for (int k = 0; k < 3; ++k) out.badAt[k] = p.v[3 * std::size_t(b.vertex) + std::size_t(k)];
    return true;
  }
  Mesh m;
  if (!buildMesh(p, m) || !meshMaterial(path, p.naming, m.material)) return false;
  out = ReadResult{};
  out.streamed = true;
  out.meshes.push_back(std::move(m));
  return true;
}

}  // namespace glint::scenes::assimp_io
