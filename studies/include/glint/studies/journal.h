#pragma once
// The journal behind --resume (docs/robustness.md): one format for every sweep. The file is
//   glint-journal 2\n
//   FINGERPRINT\n                       one line: everything the run's output depends on
//   then one record per completed block, in block order:
//   B INDEX LENGTH SHA256\n PAYLOAD \n  (PAYLOAD: LENGTH bytes, SHA256 its digest in hex)
// Each record goes to the file with one write() and is fsynced before the next block is
// consumed. Reading keeps the records that verify (index in sequence, length, digest, the
// closing newline) up to the first that does not (a cut or a corrupted record ends the
// readable part), and truncates the file after the last verified one, so an append never
// joins a cut record.
#include <string>
#include <vector>

namespace glint::studies {

class Journal {
public:
  // Opens `path`. With `resume` and an existing file, its fingerprint must equal
  // `fingerprint` (else InputError: "written by another run") and its verified records are
  // in payloads(); otherwise the file is (re)started, as it is when it holds no more than a
  // prefix of the head (a run stopped while writing it). Newlines in the fingerprint become
  // spaces. OsError when it cannot be written; a head that cannot be written removes the file.
  Journal(const std::string& path, std::string fingerprint, bool resume);
  ~Journal();
  Journal(const Journal&) = delete;
  Journal& operator=(const Journal&) = delete;

  bool resumed() const { return m_resumed; }
  const std::string& path() const { return m_path; }
  // The payloads of records 0 .. k-1 (empty unless resumed).
  const std::vector<std::string>& payloads() const { return m_payloads; }
  // Keeps the first `count` records and drops the rest (the sink trusted no more).
  void keep(std::size_t count);
  // Starts the file afresh (a resume that found nothing usable).
  void restart();
  // Appends the next record; std::runtime_error naming the path when the write fails.
  void append(const std::string& payload);
  // Closes and deletes the file (the run's outputs are complete).
  void finish();

private:
  void openForAppend(long offset);
  void writeSynced(const std::string& bytes);
  std::string m_path, m_head;
  std::size_t m_next = 0;  // index of the next record
  int m_fd = -1;
  bool m_resumed = false;
  std::vector<std::string> m_payloads;
  std::vector<long> m_ends;  // file offset after each verified record
};

}  // namespace glint::studies
