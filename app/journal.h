#pragma once
// The append-only journal behind --resume (issue 8, docs/robustness.md): a header line that
// fingerprints the run, then one line per completed unit of work, each flushed as written.
// A line cut by a kill has no newline and is ignored on reading. Shared by simulate's sweep
// (app/sweep_driver.cpp: block, file offset, energy budget) and the traced sweeps of gap and
// calibrate (app/study.cpp: block and its powers); each parses its own lines.
#include <cstdio>
#include <string>
#include <vector>

namespace glint::app {

class Journal {
public:
  // Opens `path` for appending. With resume and an existing file, its header must equal
  // `header` (else InputError: "written by another run") and its complete lines are kept in
  // lines(); otherwise the file is (re)started with the header. Newlines in `header` become
  // spaces. InputError when it cannot be written.
  Journal(const std::string& path, std::string header, bool resume);
  ~Journal();
  Journal(const Journal&) = delete;
  Journal& operator=(const Journal&) = delete;

  bool resumed() const { return m_resumed; }
  const std::vector<std::string>& lines() const { return m_lines; }
  // Starts the file afresh with the header (a resume that found nothing usable).
  void restart();
  // Appends one line (without its newline) and flushes it to the file.
  void append(const std::string& line);
  // Closes and deletes the file (the run's outputs are complete).
  void finish();

private:
  std::string m_path;
  std::FILE* m_file = nullptr;
  bool m_resumed = false;
  std::string m_header;
  std::vector<std::string> m_lines;
};

}  // namespace glint::app
