#pragma once
// Randomised quasi-Monte Carlo: padded, shuffled, Owen-scrambled Sobol' points.
//
// Every pair of draws (2p, 2p + 1) of a sample, p < SampleStream::kPairs, is a point of the
// first two dimensions of Sobol's sequence (a (0, 2)-sequence in base 2: the radical inverse
// and the generator of the primitive polynomial x + 1), with
//  - an index shuffle per pair: sample i of a batch uses point nestedUniformScramble(i, s_p),
//    which maps the indices 0 .. 2^m - 1 onto an aligned block of 2^m consecutive points, so
//    the first 2^m samples of a batch are a (0, m, 2)-net in every pair, and decorrelates the
//    pairs from each other (padding, Kollig and Keller 2002);
//  - a nested uniform (Owen) scramble of each coordinate: Burley, "Practical Hash-based Owen
//    Scrambling", JCGT 9(4), 2020, the hash-based Laine-Karras permutation of the reversed
//    bits, in which bit k flips by a hash of the higher bits and the seed.
// Each coordinate is then uniform on [0, 1) (resolution 2^-32) for any seed, and the
// scrambles of distinct batches are independent, so batch means are independent, unbiased
// replicates whose spread is an honest standard error. Draws past the padded pairs come from
// the batch's PCG stream.
#include <array>
#include <cstdint>

#include "glint/optics/rng.h"

namespace glint::optics {

[[gnu::always_inline]] constexpr std::uint32_t reverseBits32(std::uint32_t x) {
  x = __builtin_bswap32(x);
  x = ((x >> 4) & 0x0F0F0F0Fu) | ((x & 0x0F0F0F0Fu) << 4);
  x = ((x >> 2) & 0x33333333u) | ((x & 0x33333333u) << 2);
  return ((x >> 1) & 0x55555555u) | ((x & 0x55555555u) << 1);
}

// Burley 2020, listing 3: bit k of the result is bit k of x flipped by a function of the bits
// below k and the seed (the multipliers are even).
[[gnu::always_inline]] constexpr std::uint32_t laineKarrasPermutation(std::uint32_t x, std::uint32_t seed) {
  x += seed;
  x ^= x * 0x6c50b47cu;
  x ^= x * 0xb82f1e52u;
  x ^= x * 0xc7afe638u;
  x ^= x * 0x8d22f6e6u;
  return x;
}

// Owen's nested uniform scramble of a 32-bit fixed-point coordinate (Burley 2020, listing 4).
constexpr std::uint32_t nestedUniformScramble(std::uint32_t x, std::uint32_t seed) {
  return reverseBits32(laineKarrasPermutation(reverseBits32(x), seed));
}

// Point i of Sobol's dimension 0 (the radical inverse in base 2) and dimension 1 (direction
// numbers v_1 = 2^31, v_k = v_(k-1) xor v_(k-1) / 2), as 32-bit fixed point.
constexpr std::uint32_t sobolDim0(std::uint32_t i) { return reverseBits32(i); }
constexpr std::uint32_t sobolDim1(std::uint32_t i) {
  std::uint32_t x = 0, v = 0x80000000u;
  for (; i; i >>= 1, v ^= v >> 1)
    if (i & 1u) x ^= v;
  return x;
}

namespace detail {
// reverseBits32(sobolDim1(i)) by bytes of i: the map is linear over GF(2), so it is the xor
// of kRevDim1[b][byte b of i].
struct RevDim1Table {
  std::uint32_t t[4][256];
  constexpr RevDim1Table() : t{} {
    for (int b = 0; b < 4; ++b)
      for (std::uint32_t v = 0; v < 256; ++v) t[b][v] = reverseBits32(sobolDim1(v << (8 * b)));
  }
};
inline constexpr RevDim1Table kRevDim1{};
constexpr std::uint32_t reversedSobolDim1(std::uint32_t i) {
  return kRevDim1.t[0][i & 255u] ^ kRevDim1.t[1][(i >> 8) & 255u] ^ kRevDim1.t[2][(i >> 16) & 255u] ^ kRevDim1.t[3][i >> 24];
}

// Eight consecutive pairs of one sample at once: with r = reverseBits32(i) for sample i and
// the pairs' seeds s0[k], s1[k], s2[k] (k < 8), out[2k] and out[2k + 1] are pair k's two
// coordinates (SampleStream::uniform's formula). fillPairs uses the AVX2 version where the
// processor has AVX2 and the scalar one otherwise: integer arithmetic and exact conversions,
// so both give the same bits.
constexpr int kBlockPairs = 8;
void fillPairs(std::uint32_t r, const std::uint32_t* s0, const std::uint32_t* s1, const std::uint32_t* s2, double* out);
void fillPairsScalar(std::uint32_t r, const std::uint32_t* s0, const std::uint32_t* s1, const std::uint32_t* s2, double* out);
// False (and out untouched) where the processor has no AVX2.
bool fillPairsAvx2(std::uint32_t r, const std::uint32_t* s0, const std::uint32_t* s1, const std::uint32_t* s2, double* out);
}  // namespace detail

// The draws of Monte Carlo samples: independent PCG draws (Independent), or the padded
// scrambled Sobol' points above (Sobol). One stream serves one batch; startSample(i) begins
// sample i of it.
class SampleStream {
public:
  static constexpr int kPairs = 64;  // padded pairs: the first 128 draws of a sample (12 bounces of 4 receivers)
  enum class Kind { Independent, Sobol };
  // Sobol: the scramble seeds are the first 3 kPairs 32-bit draws of `rng`. The stream
  // starts at sample 0.
  SampleStream(Rng& rng, Kind kind) : m_rng(rng), m_qmc(kind == Kind::Sobol) {
    if (!m_qmc) return;
    for (std::size_t p = 0; p < kPairs; ++p) m_s0[p] = rng.nextU32(), m_s1[p] = rng.nextU32(), m_s2[p] = rng.nextU32();
    startSample(0);
  }
  // The next sample's first eight pairs are computed here too (samples usually follow in
  // order), so that their latency passes while this sample is traced.
  void startSample(std::uint32_t index) {
    m_reversedIndex = reverseBits32(index), m_dim = 0;
    if (!m_qmc) return;
    if (m_ahead && m_aheadIndex == index) m_cur = 1 - m_cur;
    else detail::fillPairs(m_reversedIndex, &m_s0[0], &m_s1[0], &m_s2[0], m_block[std::size_t(m_cur)].data());
    m_ahead = true, m_aheadIndex = index + 1;
    detail::fillPairs(reverseBits32(m_aheadIndex), &m_s0[0], &m_s1[0], &m_s2[0], m_block[std::size_t(1 - m_cur)].data());
  }
  // Pair p of sample i: i' = nestedUniformScramble(i, s0), the point
  // (nestedUniformScramble(sobolDim0(i'), s1), nestedUniformScramble(sobolDim1(i'), s2)),
  // written with sobolDim0 = reverseBits32 folded into the scrambles' reversals; computed
  // eight pairs at a time (detail::fillPairs) as the draws reach them.
  [[gnu::always_inline]] double uniform() {
    if (!m_qmc || m_dim >= 2 * kPairs) return m_rng.uniform();
    const int d = m_dim++;
    constexpr int kBlock = 2 * detail::kBlockPairs;
    auto& block = m_block[std::size_t(m_cur)];
    if (d % kBlock == 0 && d > 0) {  // the first eight pairs are startSample's
      const std::size_t p = std::size_t(d / 2);
      detail::fillPairs(m_reversedIndex, &m_s0[p], &m_s1[p], &m_s2[p], block.data());
    }
    return block[std::size_t(d % kBlock)];
  }

private:
  static_assert(kPairs % detail::kBlockPairs == 0);
  Rng& m_rng;
  bool m_qmc;
  std::array<std::uint32_t, kPairs> m_s0{}, m_s1{}, m_s2{};  // pair p's seeds: the 3p-th to (3p + 2)-th draws
  std::uint32_t m_reversedIndex = 0;
  int m_dim = 0;
  // The current sample's current eight pairs (m_block[m_cur]) and the next sample's first
  // eight (the other, when m_ahead: sample m_aheadIndex's).
  alignas(32) std::array<std::array<double, 2 * detail::kBlockPairs>, 2> m_block{};
  int m_cur = 0;
  bool m_ahead = false;
  std::uint32_t m_aheadIndex = 0;
};

}  // namespace glint::optics
