#pragma once
// Splitting the lines of a CSV text at commas, for the measurement-file reader
// (measurement_file.cpp): fields are views into the text.
#include <algorithm>
#include <string>
#include <string_view>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace glint::localizer::detail {

// Splits a line (no '\n'; every '\r' already removed) at commas into `out`.
inline void splitCsv(std::string_view line, std::vector<std::string_view>& out) {
  out.clear();
  for (;;) {
    const auto comma = line.find(',');
    out.push_back(line.substr(0, comma));
    if (comma == std::string_view::npos) return;
    line.remove_prefix(comma + 1);
  }
}

// The next line of `text` from `at` split at commas into `out` in one pass, every '\r' left
// out (a line holding one is split again from a copy in `scratch`); `blank`: the line is
// empty or "\r". `at` moves past the line's '\n' (to the end of the text on its last line).
// False at the end of the text. The same fields as splitCsv of the line with its '\r's
// removed; 16 bytes at a time where SSE2 is there (the commas, the '\n' and the '\r's of a
// block as bit masks), byte by byte in the last 15 bytes of the text.
inline bool nextRow(std::string_view text, std::size_t& at, std::vector<std::string_view>& out, std::string& scratch, bool& blank) {
  if (at >= text.size()) return false;
  out.clear();
  const char* const begin = text.data() + at;
  const char* const end = text.data() + text.size();
  const char* p = begin;
  const char* field = p;
  bool cr = false;
#if defined(__SSE2__)
  const __m128i comma = _mm_set1_epi8(','), newline = _mm_set1_epi8('\n'), ret = _mm_set1_epi8('\r');
  for (; end - p >= 16; p += 16) {
    const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p));
    const unsigned nl = unsigned(_mm_movemask_epi8(_mm_cmpeq_epi8(v, newline)));
    const unsigned before = nl ? (nl & (0u - nl)) - 1u : 0xffffu;  // the bytes before the first '\n'
    unsigned commas = unsigned(_mm_movemask_epi8(_mm_cmpeq_epi8(v, comma))) & before;
    cr = cr || (unsigned(_mm_movemask_epi8(_mm_cmpeq_epi8(v, ret))) & before) != 0;
    for (; commas; commas &= commas - 1) {
      const char* c = p + __builtin_ctz(commas);
      out.emplace_back(field, std::size_t(c - field));
      field = c + 1;
    }
    if (nl) {
      p += __builtin_ctz(nl);  // at the '\n': the loop below stops there
      break;
    }
  }
#endif
  for (; p != end && *p != '\n'; ++p) {
    if (*p == ',') {
      out.emplace_back(field, std::size_t(p - field));
      field = p + 1;
    } else if (*p == '\r') {
      cr = true;
    }
  }
  out.emplace_back(field, std::size_t(p - field));
  const std::string_view line(begin, std::size_t(p - begin));
  at = p == end ? text.size() : std::size_t(p - text.data()) + 1;
  blank = line.empty() || line == "\r";
  if (cr && !blank) {
    scratch.assign(line.begin(), line.end());
    scratch.erase(std::remove(scratch.begin(), scratch.end(), '\r'), scratch.end());
    splitCsv(scratch, out);
  }
  return true;
}

}  // namespace glint::localizer::detail
