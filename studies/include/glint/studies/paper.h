#pragma once
// The papers' own numbers recomputed from their equations (../shared/papers/), with the
// places where the computation disagrees with the print marked (docs/localizers.md,
// docs/layout.md). Each reproduction returns the text `glint paper` prints and the files it
// asks for (path, bytes); the caller writes them.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "glint/render/plot.h"

#include "glint/studies/sweep.h"

namespace glint::studies {

struct PaperOutput {
  std::string text;
  std::vector<std::pair<std::string, std::string>> files;
  std::vector<render::Figure> figures;  // the plots drawn (their bytes are in files)
  void printf(const char* fmt, ...) __attribute__((format(printf, 2, 3)));
};

// 000 Table I: theta, gamma, d1, d2 of the four triangles (Definition 1).
PaperOutput paperTable1();
// 000 Fig. 5: the admissible r-intervals of Lemma 4 and F5'.
PaperOutput paperFig5();
// 000 Fig. 8: admissible counts over a +-8 grid and N(0, 2^2) draws around the printed (or,
// with printedTruth false, the exact) range sums; with outDir the two histograms (NPY) and
// fig8.json; with plotPath the figure with first-order bounds.
PaperOutput paperFig8(const std::string& outDir, std::uint64_t seed, bool printedTruth, const std::string& plotPath);
// 000 Fig. 10: circumcentres, curve angles and the CRLB of three layouts at (4, 3.5, 2) cm.
PaperOutput paperFig10(const std::string& outDir, const std::string& plotPath);
// 000 Fig. 11 redone with the ray tracer: iso-intensity curves of eq. 1 and of a cosine
// emitter and receiver with a disc (lambert, mirror or phong), ny x nz positions.
PaperOutput paperFig11(const std::string& plotPath, int ny, int nz, std::int64_t samples, const std::string& material, int threads,
                       const ProgressFn& progress = {});
// 001 Section 4: unweighted vs weighted RMS error and the fraction inside Omega.
PaperOutput paperHanebeck(int trials, std::uint64_t seed);
// 004 Section III: the optimiser places three receivers to minimise the worst uncertainty area.
PaperOutput paperEbrahimian(std::uint64_t seed, int restarts, int grid);

}  // namespace glint::studies
