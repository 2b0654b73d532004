#pragma once
// Output files of the studies. Every file is written whole to a temporary beside its target
// (".NAME.tmp.PID.RANDOM", created with O_EXCL | O_NOFOLLOW: never an existing file, never
// through a link), each write checked, the file fsynced, renamed into place and the folder
// fsynced; any failure (a full disk, no permission, no such folder) throws std::runtime_error
// naming the path and the OS error and leaves nothing under the final name. Temporaries left
// by a killed run are removed by the next write of the same file.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <set>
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
  // A file already written and synced (a sweep's partial output), renamed to `target` by
  // commit() after the files before it; it is never removed by the set.
  void adopt(const std::string& ready, const std::string& target);
  // A file written in pieces (a study's rows as they come): begin() creates its temporary,
  // append() adds checked bytes, end() syncs and closes it; commit() renames it with the rest.
  std::size_t begin(const std::string& path);
  void append(std::size_t file, std::string_view bytes);
  void end(std::size_t file);
  void commit();

private:
  struct Pending {
    std::string tmp, target;
    bool adopted = false;
    int fd = -1;  // open while a streamed file is written
  };
  std::vector<Pending> m_pending;
};

// The header of a .npy file of float64 ("<f8") or int64 ("<i8") data of `shape`.
std::string npyHeader(const std::vector<std::size_t>& shape, const char* descr);
// NumPy .npy bytes (format 1.0, little-endian, C order) of float64 or int64 data.
std::string npyBytes(const std::vector<std::size_t>& shape, const double* data);
std::string npyBytes(const std::vector<std::size_t>& shape, const std::int64_t* data);

// Creates `dir` and its parents; std::runtime_error "FLAG DIR: cannot create folder (...)".
void createFolder(const std::string& dir, const std::string& flag);
// The parent folder of a file path, created when it is missing (see createFolder).
void createParentFolder(const std::string& file, const std::string& flag);
// std::runtime_error when `path` is a symbolic link (partials and journals are glint's own).
void refuseLink(const std::string& path);

// One writer per output: an exclusive lock (flock) on a lock file, held until destruction,
// whose text is the holder's pid; the destructor removes the lock file (while still holding
// it) unless it is no longer the file locked. A second run (another process) gets
// std::runtime_error "WHAT: another glint run (pid N) is writing there". Nested locks of one
// file in one process are shared. Only MPI rank 0 writes, so only rank 0 takes the lock.
class OutputLock {
public:
  OutputLock(const std::string& lockFile, const std::string& what);
  ~OutputLock();
  OutputLock(OutputLock&& o) noexcept : m_key(std::move(o.m_key)) { o.m_key.clear(); }
  OutputLock(const OutputLock&) = delete;
  OutputLock& operator=(const OutputLock&) = delete;
  static OutputLock folder(const std::string& dir);
  static OutputLock file(const std::string& path);  // DIR/.NAME.glint.lock for DIR/NAME and its journal
  // Releases the lock as the destructor does, but removes the lock file only when this
  // process created it (a failed run leaves the folder as it found it).
  void discard();

private:
  void release(bool onlyCreated);
  std::string m_key;
};

// The output folder of one run: created with its parents when missing (see createFolder)
// and locked when `lock` is set (MPI rank 0 writes, the others do not lock): the folder
// (OutputLock::folder), or with Kind::File one file of it, `path` naming the file
// (OutputLock::file; its parent is the folder). When a locking run leaves by an exception,
// what it created and left empty goes again: the lock file, the empty folders that appeared
// in a Kind::Folder output folder during the run, then the folders it created, deepest first, as long
// as they are empty (a rank that does not lock removes nothing). So a
// run refused before it wrote (too little disk, too much memory, a bad value found late)
// leaves nothing behind; a failed run's journal keeps its folder for --resume.
class OutputFolder {
public:
  enum class Kind { Folder, File };
  OutputFolder(const std::string& path, const std::string& flag, bool lock = true, Kind kind = Kind::Folder);
  ~OutputFolder();
  OutputFolder(const OutputFolder&) = delete;
  OutputFolder& operator=(const OutputFolder&) = delete;

private:
  void removeCreated(bool appeared) noexcept;  // appeared: also the folders made in the output folder
  int m_exceptions;
  std::vector<std::filesystem::path> m_created;  // deepest first
  std::filesystem::path m_dir;                    // the output folder (Kind::Folder; else empty)
  std::set<std::string> m_before;                 // the names in it when the run began
  std::optional<OutputLock> m_lock;
};

std::string sha256Hex(std::string_view bytes);
std::string sha256File(const std::string& path);  // InputError when it cannot be read
std::string utcNowIso8601();
std::string glintVersion();

// "%.15g" of a finite number, "" otherwise (the CSV writers' number format).
std::string num(double v);
// The same, appended to `out` (no temporary string).
void appendNum(std::string& out, double v);
// A CSV field (RFC 4180): as it is, or in double quotes (quotes doubled) when it holds a
// comma, a quote or a line break.
std::string csvField(std::string_view text);

// Resources, estimated before a run starts. The memory limit is maxMemory when given, else
// GLINT_MAX_MEMORY (bytes, or with a K, M or G suffix), else 80 % of the machine's physical
// memory. checkResources throws InputError ("WHAT needs about 12.3 GB of memory, more than
// the limit of 8 GB: ...") when memoryBytes exceeds the limit or diskBytes the free space of
// `folder` (not checked when folder is empty).
double memoryLimitBytes(std::optional<double> maxMemory);
void checkResources(const std::string& what, double memoryBytes, double diskBytes, const std::string& folder,
                    std::optional<double> maxMemory);
// "123 MB", "12.3 GB"; and the inverse of the suffixes above (InputError naming `flag`).
std::string formatBytes(double bytes);
double parseBytes(const std::string& flag, const std::string& text);

// The whole of `text` as a finite double in strtod's syntax (leading blanks allowed, nothing
// after the number), subnormal values included; nullopt for anything else (empty, trailing
// text, NaN, an infinity, a value beyond the range of a double).
std::optional<double> finiteNumber(const std::string& text);

}  // namespace glint::studies
