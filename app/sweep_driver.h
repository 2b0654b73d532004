#pragma once
// The sweep driver of `glint simulate` (issue 8): blocks of positions computed here or on
// the MPI ranks (parallel.h) and appended in order to FILE.partial beside the final file;
// after every block the data are flushed and a line is appended to FILE.journal (and
// flushed): "NEXT_BLOCK BYTE_OFFSET BUDGET...". `--resume` reads the journal's last complete
// line, truncates the partial file to that offset and goes on from that block: the blocks are
// pure functions of (seed, positions), so a resumed run writes the same bytes as an
// uninterrupted one. At the end the partial file is renamed into place and the journal
// removed: a reader never sees half a file under the final name.
#include <cstddef>
#include <functional>
#include <string>

#include "common.h"
#include "glint/raytrace/transport.h"

namespace glint::app {

struct SweepFile {
  std::string path;         // the final file
  std::string header;       // its first line, without the newline
  std::string fingerprint;  // one line describing the run; a journal of another run is an input error
  bool resume = false;
};

struct BlockRows {
  std::string text;
  raytrace::EnergyBudget budget;
};

// Positions [b * block, min(total, (b + 1) * block)) form block b. Returns the summed budget
// (in block order). Only rank 0 writes; other ranks only compute.
raytrace::EnergyBudget runSweepToFile(const SweepFile& file, std::size_t total, std::size_t block,
                                      const std::function<BlockRows(std::size_t first, std::size_t count)>& work,
                                      const ProgressFn& progress);

}  // namespace glint::app
