#include "common.h"

#include <algorithm>

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>

#include "glint/studies/array.h"
#include "glint/studies/parallel.h"

namespace glint::app {

void printWarnings(const std::vector<std::string>& warnings) {
  for (const auto& w : warnings) std::cerr << "warning: " << w << "\n";
}

void printSceneWarnings(const scenes::SceneDesc& d) {
  // sceneWarnings starts with d.warnings, which SceneArgs::load printed already.
  const std::vector<std::string> all = studies::sceneWarnings(d);
  printWarnings(std::vector<std::string>(all.begin() + long(std::min(all.size(), d.warnings.size())), all.end()));
}

void printIdentifiability(const scenes::SceneDesc& d) {
  if (!studies::isRoot()) return;
  const localizer::LayoutIdentifiability li = studies::identifiabilityOf(d).unknownGain;
  if (!li.identifiable)
    std::cerr << "warning: " << d.path << ": with the gain unknown, positions are NOT identifiable (" << li.reason
              << "): estimates will say unidentifiable; --gain known tells the localisers the gain\n";
}

studies::ProgressFn progressBar(bool quiet) {
  if (quiet || !studies::isRoot() || !::isatty(STDERR_FILENO)) return {};
  const auto start = std::make_shared<std::chrono::steady_clock::time_point>(std::chrono::steady_clock::now());
  const auto last = std::make_shared<double>(-1.0);
  return [start, last](std::size_t done, std::size_t total) {
    const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - *start).count();
    if (t < 2.0 || (t - *last < 0.2 && done < total)) return;
    *last = t;
    const double rate = double(done) / t, eta = rate > 0 ? double(total - done) / rate : 0.0;
    const int width = 30, filled = int(width * double(done) / double(total));
    std::fprintf(stderr, "\r[%s%s] %zu/%zu positions, %.3g positions/s, ETA %.0f s   ", std::string(std::size_t(filled), '#').c_str(),
                 std::string(std::size_t(width - filled), '.').c_str(), done, total, rate, eta);
    if (done == total) std::fprintf(stderr, "\n");
    std::fflush(stderr);
  };
}

studies::NoticeFn noticePrinter() {
  return [](const std::string& s) { std::cerr << s << "\n"; };
}

}  // namespace glint::app
