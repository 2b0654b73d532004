#pragma once
// Every random-stream domain of glint, in one place. A stream is optics::Rng(seed, position,
// emitter, batch) (rng.h); two uses never share a tuple, so no estimate correlates with
// another by accident, and every number is a pure function of these indices.
//
// position index domains (the `position` argument):
//   [0, 2^32)            the scene's sweeps: simulate's [positions] and the gap study's sweep
//                        (gap position i uses simulate's streams for index i)
//   [2^32, 2 * 2^32)     calibration sweeps (glint calibrate)
//   [3 * 2^32, 4 * 2^32) intensity-map slices of the plots and the report
// batch domains (the `batch` argument) within a (seed, position, emitter) stream:
//   1 .. 2^40 - 1        the transport's Monte Carlo batches (batch b of the sampler is b + 1)
//   2^40 + r             the [noise] reading of receiver r (raytrace::noisyReading)
//   2^41 + b             batch b of the bidirectional estimator's receiver-side paths (the
//                        `emitter` argument is then the receiver's sensor index)
//   0xFFFF0001           the light paths drawn for pictures (raytrace/paths.h; below 2^40 but
//                        far beyond any batch count the budget allows)
// other uses (not tied to a sweep position):
//   (seed, start, 0, 0x1a70)    the layout optimiser's random starts
//   (seed, 0, 0, 0)             000 Fig. 8's normal draws (glint paper fig8)
//   (seed, 10 k, 0, 0)          001 Section 4's trials at noise level k (glint paper hanebeck)
//   (seed, 0, emitter, 1)       glint bench trace's bare Embree rays
#include <cstdint>

namespace glint::optics::streams {

inline constexpr std::uint64_t kCalibrationPositions = 1ull << 32;
inline constexpr std::uint64_t kIntensityMapPositions = 3ull << 32;

// The first batch of the transport's sampler: batch b draws from stream batch b + 1.
inline constexpr std::uint64_t kTransportBatchBase = 1;
inline constexpr std::uint64_t kNoiseBatchBase = 1ull << 40;
inline constexpr std::uint64_t kReceiverBatchBase = 1ull << 41;
inline constexpr std::uint64_t kPathsBatch = 0xFFFF0001ull;

inline constexpr std::uint64_t kLayoutStartBatch = 0x1a70u;
inline constexpr std::uint64_t kBenchBatch = 1;  // glint bench trace's bare rays, position 0
inline constexpr std::uint64_t kHanebeckTrialStride = 10;  // position = 10 k for noise level k

}  // namespace glint::optics::streams
