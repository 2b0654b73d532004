// The padded, shuffled, Owen-scrambled Sobol' points of optics/sobol.h: every pair of draws is
// a (0, m, 2)-net for 2^m samples, every single point is uniform over the randomisations
// (chi-square against the uniform pdf), the pairs are uncorrelated, and the stream is a pure
// function of its batch's PCG stream.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdio>
#include <set>
#include <vector>

#include "glint/optics/sobol.h"
#include "test_util.h"

using namespace glint::optics;

namespace {

// The draws of `samples` samples of one batch, `dims` each.
std::vector<std::vector<double>> batchDraws(Rng rng, std::uint32_t samples, int dims) {
  SampleStream s(rng, SampleStream::Kind::Sobol);
  std::vector<std::vector<double>> out(samples, std::vector<double>(std::size_t(dims)));
  for (std::uint32_t i = 0; i < samples; ++i) {
    s.startSample(i);
    for (int d = 0; d < dims; ++d) out[i][std::size_t(d)] = s.uniform();
  }
  return out;
}

}  // namespace

TEST(Sobol, UnscrambledPointsAreSobolsFirstTwoDimensions) {
  // Dimension 0 is the radical inverse; dimension 1, in the natural order (x_i the xor of the
  // v_k of i's set bits, v = 1/2, 3/4, 5/8), starts 0, 1/2, 3/4, 1/4, 5/8, 1/8, 3/8, 7/8: the
  // points of Joe and Kuo's Gray-code listing (0, 1/2, 3/4, 1/4, 3/8, 7/8, 5/8, 1/8) in each
  // block of 2^k.
  const double d1[8] = {0, 0.5, 0.75, 0.25, 0.625, 0.125, 0.375, 0.875};
  const double d0[8] = {0, 0.5, 0.25, 0.75, 0.125, 0.625, 0.375, 0.875};
  for (std::uint32_t i = 0; i < 8; ++i) {
    EXPECT_EQ(sobolDim0(i) * 0x1.0p-32, d0[i]) << i;
    EXPECT_EQ(sobolDim1(i) * 0x1.0p-32, d1[i]) << i;
  }
}

TEST(Sobol, OwenScrambleFlipsBitsByTheHigherBitsOnly) {
  // Two values sharing their k highest bits keep sharing them after the scramble.
  Rng rng(glint::test::testSeed(), 0, 0);
  for (int t = 0; t < 2000; ++t) {
    const std::uint32_t seed = rng.nextU32(), a = rng.nextU32(), k = rng.nextU32() % 32;
    const std::uint32_t keep = k == 0 ? 0u : ~0u << (32 - k);
    const std::uint32_t b = (a & keep) | (rng.nextU32() & ~keep);
    EXPECT_EQ(nestedUniformScramble(a, seed) & keep, nestedUniformScramble(b, seed) & keep);
  }
  // And it is a bijection (on a sample of 2^16 consecutive values, with their low bits).
  std::set<std::uint32_t> seen;
  for (std::uint32_t x = 0; x < 65536; ++x) seen.insert(nestedUniformScramble(x << 16, 0x9e3779b9u));
  EXPECT_EQ(seen.size(), 65536u);
}

TEST(Sobol, EveryPairIsAZeroMTwoNet) {
  // 2^10 samples: every elementary interval of area 2^-10 (2^a x 2^(10-a) boxes) of every
  // padded pair holds exactly one point.
  const int m = 10, n = 1 << m, dims = 2 * SampleStream::kPairs;
  const auto x = batchDraws(Rng(glint::test::testSeed(), 3, 1, 7), n, dims);
  for (int p = 0; p < SampleStream::kPairs; ++p)
    for (int a = 0; a <= m; ++a) {
      std::vector<int> count(n, 0);
      for (const auto& s : x) {
        const int i = int(s[std::size_t(2 * p)] * (1 << a)), j = int(s[std::size_t(2 * p + 1)] * (1 << (m - a)));
        ++count[std::size_t(i * (1 << (m - a)) + j)];
      }
      for (const int c : count) ASSERT_EQ(c, 1) << "pair " << p << " boxes 2^" << a << " x 2^" << (m - a);
    }
}

TEST(Sobol, EachPointIsUniformOverTheRandomisations) {
  // Sample 37 of 20000 independent batches, pair 0 and pair 5 on 10 x 10 cells: chi-square
  // against the uniform pdf (unbiasedness of every sample, whatever its index).
  for (const int p : {0, 5}) {
    std::vector<double> obs(100, 0.0), expct(100, 200.0);
    for (std::uint64_t b = 0; b < 20000; ++b) {
      const auto x = batchDraws(Rng(glint::test::testSeed(), 1, 2, b), 38, 12);
      const auto& s = x[37];
      obs[std::size_t(int(s[std::size_t(2 * p)] * 10) * 10 + int(s[std::size_t(2 * p + 1)] * 10))] += 1;
    }
    const auto r = glint::test::chi2Test(obs, expct, 20000);
    EXPECT_GT(r.pValue, 1e-4) << "pair " << p << ": " << r.summary();
  }
}

TEST(Sobol, BatchPointsAreUniformAndThePairsUncorrelated) {
  // 3000 samples (not a power of two) of one batch: each coordinate's histogram against the
  // uniform pdf, and the correlation between coordinates of different pairs ~ 1/sqrt(n).
  const int n = 3000;
  const auto x = batchDraws(Rng(glint::test::testSeed(), 0, 0, 1), n, 8);
  for (int d = 0; d < 8; ++d) {
    std::vector<double> obs(30, 0.0), expct(30, n / 30.0);
    for (const auto& s : x) obs[std::size_t(s[std::size_t(d)] * 30)] += 1;
    EXPECT_GT(glint::test::chi2Test(obs, expct, n).pValue, 1e-4) << "draw " << d;
  }
  for (int d = 0; d < 8; ++d)
    for (int e = (d | 1) + 1; e < 8; ++e) {
      double c = 0;
      for (const auto& s : x) c += (s[std::size_t(d)] - 0.5) * (s[std::size_t(e)] - 0.5);
      EXPECT_LT(std::abs(c / n * 12.0), 5.0 / std::sqrt(double(n))) << d << " " << e;
    }
}

TEST(Sobol, APureFunctionOfTheBatchStreamWithPcgPastThePairs) {
  const int dims = 2 * SampleStream::kPairs + 8;
  const auto a = batchDraws(Rng(5, 6, 7, 8), 50, dims), b = batchDraws(Rng(5, 6, 7, 8), 50, dims);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, batchDraws(Rng(5, 6, 7, 9), 50, dims));
  // Draws past the padded pairs continue the batch's PCG stream after the seeds.
  Rng rng(5, 6, 7, 8);
  for (int i = 0; i < 3 * SampleStream::kPairs; ++i) rng.nextU32();
  for (int d = 2 * SampleStream::kPairs; d < dims; ++d) EXPECT_EQ(a[0][std::size_t(d)], rng.uniform());
  // Independent draws are the PCG stream itself.
  Rng r1(5, 6, 7, 8), r2(5, 6, 7, 8);
  SampleStream ind(r1, SampleStream::Kind::Independent);
  ind.startSample(3);
  for (int d = 0; d < 10; ++d) EXPECT_EQ(ind.uniform(), r2.uniform());
}

TEST(Sobol, TheStreamIsTheScrambledPointsOfItsDefinition) {
  // SampleStream's folded arithmetic against the definition: pair p of sample i is
  // (scramble(sobolDim0(i'), s1), scramble(sobolDim1(i'), s2)) with i' = scramble(i, s0), the
  // seeds being the batch stream's first 3 kPairs draws.
  Rng rng(11, 12, 13, 14), seeds(11, 12, 13, 14);
  SampleStream s(rng, SampleStream::Kind::Sobol);
  std::uint32_t sd[SampleStream::kPairs][3];
  for (auto& p : sd)
    for (auto& v : p) v = seeds.nextU32();
  // Before any startSample: sample 0.
  {
    Rng r2(11, 12, 13, 14);
    SampleStream fresh(r2, SampleStream::Kind::Sobol);
    const std::uint32_t j = nestedUniformScramble(0u, sd[0][0]);
    EXPECT_EQ(fresh.uniform(), nestedUniformScramble(sobolDim0(j), sd[0][1]) * 0x1.0p-32);
    EXPECT_EQ(fresh.uniform(), nestedUniformScramble(sobolDim1(j), sd[0][2]) * 0x1.0p-32);
  }
  // In order, by jumps, repeated, backwards and across the wrap of the next index.
  for (std::uint32_t i : {0u, 1u, 2u, 77u, 4095u, 123456u, 0xfffffffu, 0xffffffffu, 0u, 5u, 5u, 4u, 5u}) {
    s.startSample(i);
    for (int p = 0; p < SampleStream::kPairs; ++p) {
      const std::uint32_t j = nestedUniformScramble(i, sd[p][0]);
      EXPECT_EQ(s.uniform(), nestedUniformScramble(sobolDim0(j), sd[p][1]) * 0x1.0p-32) << i << " " << p;
      EXPECT_EQ(s.uniform(), nestedUniformScramble(sobolDim1(j), sd[p][2]) * 0x1.0p-32) << i << " " << p;
    }
  }
}

TEST(Sobol, EightPairsAtOnceAreTheDefinitionOnEveryPath) {
  // detail::fillPairsScalar against the definition, and the AVX2 version (where the processor
  // has it) against the scalar one bit for bit, over random indices and seeds.
  Rng rng(21, 22, 23, 24);
  int avx2 = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    const std::uint32_t i = trial < 64 ? std::uint32_t(trial) : rng.nextU32();
    std::uint32_t s0[detail::kBlockPairs], s1[detail::kBlockPairs], s2[detail::kBlockPairs];
    for (int k = 0; k < detail::kBlockPairs; ++k) {
      s0[k] = trial == 1 ? 0xffffffffu : rng.nextU32();
      s1[k] = trial == 2 ? 0u : rng.nextU32();
      s2[k] = rng.nextU32();
    }
    double a[2 * detail::kBlockPairs], b[2 * detail::kBlockPairs];
    detail::fillPairsScalar(reverseBits32(i), s0, s1, s2, a);
    for (int k = 0; k < detail::kBlockPairs; ++k) {
      const std::uint32_t j = nestedUniformScramble(i, s0[k]);
      ASSERT_EQ(a[2 * k], nestedUniformScramble(sobolDim0(j), s1[k]) * 0x1.0p-32) << i << " " << k;
      ASSERT_EQ(a[2 * k + 1], nestedUniformScramble(sobolDim1(j), s2[k]) * 0x1.0p-32) << i << " " << k;
    }
    if (!detail::fillPairsAvx2(reverseBits32(i), s0, s1, s2, b)) continue;
    ++avx2;
    for (int d = 0; d < 2 * detail::kBlockPairs; ++d) ASSERT_EQ(std::bit_cast<std::uint64_t>(a[d]), std::bit_cast<std::uint64_t>(b[d])) << i << " " << d;
  }
  RecordProperty("avx2_blocks_compared", avx2);
  std::printf("AVX2 blocks compared with the scalar ones: %d\n", avx2);
}
