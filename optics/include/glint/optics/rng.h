#pragma once
// Randomness as a pure function (../shared/STYLE.md, "Randomness is a pure function").
//
// A stream is identified by (seed, position, emitter, batch); within it, sample i starts at
// a fixed offset, so the value drawn for (seed, position, emitter, batch, sample, dimension)
// never depends on which thread drew it or in which order. PCG32 from pcg-cpp provides the
// generator; the float conversions are our own (never std::*_distribution, whose streams
// differ between standard libraries).
#include <cstdint>
#include <pcg_random.hpp>

namespace glint::optics {

// SplitMix64 finaliser: a bijective 64-bit mixer (Steele et al. 2014).
constexpr std::uint64_t mix64(std::uint64_t z) {
  z += 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

class Rng {
public:
  // Stream for (seed, position, emitter, batch). Distinct tuples give distinct PCG
  // sequences (the stream selector) and distinct starting states.
  Rng(std::uint64_t seed, std::uint64_t position, std::uint64_t emitter, std::uint64_t batch = 0)
      : m_gen(mix64(seed ^ mix64(position ^ mix64(emitter ^ mix64(batch)))),
              mix64(seed + 0x632BE59BD9B4E019ull * (position + 1) + 0x8CB92BA72F3D8DD7ull * (emitter + 1) + batch)) {}

  // Jump to the start of sample `index` of this stream; each sample owns `dims` draws.
  void startSample(std::uint64_t index, std::uint64_t dims) {
    m_gen.advance(index * dims * 2);  // two 32-bit draws per double
  }

  std::uint32_t nextU32() { return m_gen(); }
  // Uniform double in [0, 1) with 53 random bits.
  double uniform() {
    const std::uint64_t hi = m_gen();
    const std::uint64_t lo = m_gen();
    return static_cast<double>(((hi << 32) | lo) >> 11) * 0x1.0p-53;
  }

private:
  pcg32 m_gen;
};

}  // namespace glint::optics
