// libFuzzer harness: the journal reader (studies/journal.h) on arbitrary bytes after a valid
// head. It must never crash; the records it trusts are a prefix it can extend: after one more
// append, a reader finds exactly those records and the new one.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "glint/optics/error.h"
#include "glint/studies/journal.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path =
      (std::filesystem::temp_directory_path() / ("glint_fuzz_journal_" + std::to_string(::getpid()))).string();
  const std::string head = "glint-journal 2\nfuzz run\n";
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << head;
    out.write(reinterpret_cast<const char*>(data), std::streamsize(size));
  }
  try {
    std::size_t kept = 0;
    {
      glint::studies::Journal j(path, "fuzz run", true);
      kept = j.payloads().size();
      if (kept > size) std::abort();  // every record costs bytes
      j.append("next");
    }
    glint::studies::Journal again(path, "fuzz run", true);
    if (again.payloads().size() != kept + 1 || again.payloads().back() != "next") std::abort();
  } catch (const glint::InputError&) {
    std::abort();  // the head is this run's: never "another run"
  }
  return 0;
}
