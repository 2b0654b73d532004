#include "sweep_driver.h"

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

#include "journal.h"
#include "parallel.h"
#include "glint/optics/error.h"

namespace glint::app {

namespace {

std::string packBlock(const BlockRows& r) {
  std::string s(4 * sizeof(double) + 1, '\0');
  const double v[4] = {r.budget.emitted, r.budget.absorbed, r.budget.escaped, r.budget.detected};
  std::memcpy(s.data(), v, sizeof v);
  s[sizeof v] = r.budget.valid ? 1 : 0;
  return s + r.text;
}

BlockRows unpackBlock(const std::string& s) {
  BlockRows r;
  double v[4];
  std::memcpy(v, s.data(), sizeof v);
  r.budget.emitted = v[0], r.budget.absorbed = v[1], r.budget.escaped = v[2], r.budget.detected = v[3];
  r.budget.valid = s[sizeof v] != 0;
  r.text = s.substr(sizeof v + 1);
  return r;
}

std::string budgetText(const raytrace::EnergyBudget& b) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "%d %.17g %.17g %.17g %.17g", b.valid ? 1 : 0, b.emitted, b.absorbed, b.escaped, b.detected);
  return buf;
}

}  // namespace

raytrace::EnergyBudget runSweepToFile(const SweepFile& f, std::size_t total, std::size_t block,
                                      const std::function<BlockRows(std::size_t, std::size_t)>& work,
                                      const ProgressFn& progress) {
  namespace fs = std::filesystem;
  const std::size_t blocks = (total + block - 1) / block;
  const std::string partial = f.path + ".partial", journalPath = f.path + ".journal";
  std::size_t startBlock = 0;
  raytrace::EnergyBudget budget;
  std::FILE* out = nullptr;
  std::unique_ptr<Journal> jn;
  constexpr std::uint64_t kFailed = ~std::uint64_t(0);
  std::uint64_t start = 0;
  if (isRoot()) try {
    std::uint64_t offset = 0;
    bool resumed = false;
    const bool canResume = f.resume && fs::exists(journalPath) && fs::exists(partial);
    if (f.resume && !canResume) std::cerr << "resume: no journal for " << f.path << ": starting from the beginning\n";
    jn = std::make_unique<Journal>(journalPath, "glint-journal 1 " + f.fingerprint, canResume);
    // The last complete line wins: block count, partial file offset, energy budget so far.
    for (const auto& text : jn->lines()) {
      std::istringstream line(text);
      std::size_t nb = 0;
      std::uint64_t off = 0;
      int valid = 0;
      raytrace::EnergyBudget b;
      if (line >> nb >> off >> valid >> b.emitted >> b.absorbed >> b.escaped >> b.detected) {
        b.valid = valid != 0;
        startBlock = nb, offset = off, budget = b;
      }
    }
    if (jn->resumed() && startBlock > 0 && fs::file_size(partial) >= offset) {
      fs::resize_file(partial, offset);
      resumed = true;
      std::cerr << "resume: " << f.path << " from position " << std::min(total, startBlock * block) << " of " << total << "\n";
    } else {
      startBlock = 0, budget = {};
      if (jn->resumed()) jn->restart();
    }
    if (resumed) {
      out = std::fopen(partial.c_str(), "ab");
    } else {
      out = std::fopen(partial.c_str(), "wb");
      if (out) std::fprintf(out, "%s\n", f.header.c_str()), std::fflush(out);
    }
    if (!out) throw InputError(f.path + ": cannot write (" + std::string(std::strerror(errno)) + ")");
    start = startBlock;
  } catch (...) {
    // The other ranks wait for the start block: tell them to give up, then report here.
    std::uint64_t failed = kFailed;
    broadcast(failed);
    throw;
  }
  // Every rank must agree on where to start: rank 0 decides (the workers only compute).
  broadcast(start);
  if (start == kFailed) return budget;
  startBlock = std::size_t(start);
  const std::size_t remaining = blocks - startBlock;
  distributeBlocks(
      remaining,
      [&](std::size_t k) {
        const std::size_t b = startBlock + k, first = b * block;
        return packBlock(work(first, std::min(block, total - first)));
      },
      [&](std::size_t k, const std::string& bytes) {
        const BlockRows r = unpackBlock(bytes);
        budget.add(r.budget);
        if (std::fwrite(r.text.data(), 1, r.text.size(), out) != r.text.size() || std::fflush(out) != 0)
          throw std::runtime_error(partial + ": write failed");
        const auto off = std::uint64_t(std::ftell(out));
        jn->append(std::to_string(startBlock + k + 1) + " " + std::to_string(off) + " " + budgetText(budget));
        if (progress) progress(std::min(total, (startBlock + k + 1) * block), total);
      });
  if (isRoot()) {
    std::fclose(out);
    fs::rename(partial, f.path);
    jn->finish();
  }
  return budget;
}

}  // namespace glint::app
