#pragma once
// Output files of the studies. Every file is written whole to a temporary name beside its
// target (".NAME.tmp.PID"), each write checked, flushed and fsynced (the file, then its
// folder) before the rename into place; any failure throws std::runtime_error naming the
// path and the OS error and leaves nothing under the final name. A target that cannot be
// opened at all (no such folder, no permission) is an InputError naming it.
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace glint::studies {

void writeFileAtomically(const std::string& path, std::string_view bytes);

// Files published together: write() puts each beside its target under a temporary name,
// commit() renames them all. Without commit() (an exception on the way) the temporaries are
// removed and no target is touched.
class FileSet {
public:
  FileSet() = default;
  FileSet(const FileSet&) = delete;
  FileSet& operator=(const FileSet&) = delete;
  ~FileSet();
  void write(const std::string& path, std::string_view bytes);
  void commit();

private:
  std::vector<std::pair<std::string, std::string>> m_pending;  // (temporary, target)
};

// NumPy .npy bytes (format 1.0, little-endian, C order) of float64 or int64 data.
std::string npyBytes(const std::vector<std::size_t>& shape, const double* data);
std::string npyBytes(const std::vector<std::size_t>& shape, const std::int64_t* data);

// Creates `dir` and its parents; InputError "FLAG DIR: cannot create folder (...)".
void createFolder(const std::string& dir, const std::string& flag);
// The parent folder of a file path, created when it is missing (see createFolder).
void createParentFolder(const std::string& file, const std::string& flag);

std::string sha256Hex(std::string_view bytes);
std::string sha256File(const std::string& path);  // InputError when it cannot be read
std::string utcNowIso8601();
std::string glintVersion();

// "%.15g" of a finite number, "" otherwise (the CSV writers' number format).
std::string num(double v);

}  // namespace glint::studies
