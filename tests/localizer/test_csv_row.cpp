// The measurement reader's line splitter (localizer/src/csv_row.h) against a reference
// written here: getline's lines, '\r's removed, split at every comma (a blank line, empty
// or "\r", is only marked blank).
#include <gtest/gtest.h>

#include <random>
#include <string>
#include <vector>

#include "csv_row.h"  // the module's own header (localizer/src)

namespace {

struct Line {
  std::vector<std::string> fields;
  bool blank;
};

std::vector<Line> reference(const std::string& text) {
  std::vector<Line> lines;
  std::size_t at = 0;
  while (at < text.size()) {
    const std::size_t nl = text.find('\n', at);
    const std::string raw = text.substr(at, nl == std::string::npos ? std::string::npos : nl - at);
    at = nl == std::string::npos ? text.size() : nl + 1;
    Line l{{}, raw.empty() || raw == "\r"};
    std::string clean;
    for (const char c : raw)
      if (c != '\r') clean += c;
    std::string f;
    for (const char c : clean) {
      if (c == ',') l.fields.push_back(f), f.clear();
      else f += c;
    }
    l.fields.push_back(f);
    lines.push_back(l);
  }
  return lines;
}

}  // namespace

TEST(CsvRow, SplitsEveryLineAsTheReference) {
  // Random texts of commas, '\r', '\n' and other bytes, of every length up to 200 (so the
  // 16-byte blocks end at every offset of a line and of the text).
  std::mt19937 gen(12345);
  const std::string alphabet = "ab1.,,,\r\n\n";
  std::vector<std::string_view> out;
  std::string scratch;
  for (int trial = 0; trial < 4000; ++trial) {
    const std::size_t n = std::size_t(trial % 201);
    std::string text;
    for (std::size_t i = 0; i < n; ++i) text += alphabet[gen() % alphabet.size()];
    if (trial % 7 == 0) text = std::string(std::size_t(gen() % 40), 'x') + "," + text;  // long fields
    const std::vector<Line> want = reference(text);
    std::size_t at = 0, k = 0;
    bool blank = false;
    const std::string_view view(text);
    while (glint::localizer::detail::nextRow(view, at, out, scratch, blank)) {
      ASSERT_LT(k, want.size()) << trial;
      EXPECT_EQ(blank, want[k].blank) << trial << " line " << k;
      if (blank) {  // skipped by the reader, whatever its fields
        ++k;
        continue;
      }
      ASSERT_EQ(out.size(), want[k].fields.size()) << trial << " line " << k;
      for (std::size_t i = 0; i < out.size(); ++i) EXPECT_EQ(std::string(out[i]), want[k].fields[i]) << trial << " line " << k;
      ++k;
      scratch.clear();
    }
    EXPECT_EQ(k, want.size()) << trial;
    EXPECT_EQ(at, text.size());
  }
}
