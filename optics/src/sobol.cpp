#include "glint/optics/sobol.h"

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace glint::optics::detail {

void fillPairsScalar(std::uint32_t r, const std::uint32_t* s0, const std::uint32_t* s1, const std::uint32_t* s2, double* out) {
  for (int k = 0; k < kBlockPairs; ++k) {
    const std::uint32_t i = reverseBits32(laineKarrasPermutation(r, s0[k]));
    out[2 * k] = double(reverseBits32(laineKarrasPermutation(i, s1[k]))) * 0x1.0p-32;
    out[2 * k + 1] = double(reverseBits32(laineKarrasPermutation(reversedSobolDim1(i), s2[k]))) * 0x1.0p-32;
  }
}

#if defined(__x86_64__)
namespace {
// laineKarrasPermutation and reverseBits32 on eight lanes (32-bit products keep their low
// bits, as the scalar multiplication modulo 2^32 does).
[[gnu::target("avx2")]] inline __m256i laineKarras8(__m256i x, __m256i seed) {
  x = _mm256_add_epi32(x, seed);
  x = _mm256_xor_si256(x, _mm256_mullo_epi32(x, _mm256_set1_epi32(int(0x6c50b47cu))));
  x = _mm256_xor_si256(x, _mm256_mullo_epi32(x, _mm256_set1_epi32(int(0xb82f1e52u))));
  x = _mm256_xor_si256(x, _mm256_mullo_epi32(x, _mm256_set1_epi32(int(0xc7afe638u))));
  return _mm256_xor_si256(x, _mm256_mullo_epi32(x, _mm256_set1_epi32(int(0x8d22f6e6u))));
}
[[gnu::target("avx2")]] inline __m256i reverse8(__m256i x) {
  // The bytes of each lane reversed, then the bits of each byte by a 16-entry nibble table.
  x = _mm256_shuffle_epi8(x, _mm256_setr_epi8(3, 2, 1, 0, 7, 6, 5, 4, 11, 10, 9, 8, 15, 14, 13, 12, 3, 2, 1, 0, 7, 6, 5, 4, 11,
                                              10, 9, 8, 15, 14, 13, 12));
  const __m256i nib = _mm256_setr_epi8(0, 8, 4, 12, 2, 10, 6, 14, 1, 9, 5, 13, 3, 11, 7, 15, 0, 8, 4, 12, 2, 10, 6, 14, 1, 9,
                                       5, 13, 3, 11, 7, 15);
  const __m256i low = _mm256_set1_epi8(0x0f);
  const __m256i lo = _mm256_shuffle_epi8(nib, _mm256_and_si256(x, low));
  const __m256i hi = _mm256_shuffle_epi8(nib, _mm256_and_si256(_mm256_srli_epi16(x, 4), low));
  return _mm256_or_si256(_mm256_slli_epi16(lo, 4), hi);  // lo < 16: no bit crosses into the next byte
}
// double(v) * 2^-32 of the eight unsigned lanes (exact: the top bit flipped, converted as
// signed, 2^31 added back).
[[gnu::target("avx2")]] inline void toUnit8(__m256i v, double* out) {
  const __m256i f = _mm256_xor_si256(v, _mm256_set1_epi32(int(0x80000000u)));
  const __m256d half = _mm256_set1_pd(2147483648.0), scale = _mm256_set1_pd(0x1.0p-32);
  _mm256_store_pd(out, _mm256_mul_pd(_mm256_add_pd(_mm256_cvtepi32_pd(_mm256_castsi256_si128(f)), half), scale));
  _mm256_store_pd(out + 4, _mm256_mul_pd(_mm256_add_pd(_mm256_cvtepi32_pd(_mm256_extracti128_si256(f, 1)), half), scale));
}
[[gnu::target("avx2")]] inline __m256i load8(const std::uint32_t* p) { return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p)); }
[[gnu::target("avx2")]] void fillPairs8(std::uint32_t r, const std::uint32_t* s0, const std::uint32_t* s1, const std::uint32_t* s2,
                                         double* out) {
  const __m256i i = reverse8(laineKarras8(_mm256_set1_epi32(int(r)), load8(s0)));
  const __m256i byte = _mm256_set1_epi32(255);
  const int* t = reinterpret_cast<const int*>(&kRevDim1.t[0][0]);
  __m256i d1 = _mm256_i32gather_epi32(t, _mm256_and_si256(i, byte), 4);
  d1 = _mm256_xor_si256(d1, _mm256_i32gather_epi32(t + 256, _mm256_and_si256(_mm256_srli_epi32(i, 8), byte), 4));
  d1 = _mm256_xor_si256(d1, _mm256_i32gather_epi32(t + 512, _mm256_and_si256(_mm256_srli_epi32(i, 16), byte), 4));
  d1 = _mm256_xor_si256(d1, _mm256_i32gather_epi32(t + 768, _mm256_srli_epi32(i, 24), 4));
  alignas(32) double x[kBlockPairs], y[kBlockPairs];
  toUnit8(reverse8(laineKarras8(i, load8(s1))), x);
  toUnit8(reverse8(laineKarras8(d1, load8(s2))), y);
  const __m256d x0 = _mm256_load_pd(x), x1 = _mm256_load_pd(x + 4), y0 = _mm256_load_pd(y), y1 = _mm256_load_pd(y + 4);
  // Interleave: (x0 y0 x1 y1 ...).
  const __m256d a = _mm256_unpacklo_pd(x0, y0), b = _mm256_unpackhi_pd(x0, y0);
  const __m256d c = _mm256_unpacklo_pd(x1, y1), e = _mm256_unpackhi_pd(x1, y1);
  _mm256_storeu_pd(out, _mm256_permute2f128_pd(a, b, 0x20));
  _mm256_storeu_pd(out + 4, _mm256_permute2f128_pd(a, b, 0x31));
  _mm256_storeu_pd(out + 8, _mm256_permute2f128_pd(c, e, 0x20));
  _mm256_storeu_pd(out + 12, _mm256_permute2f128_pd(c, e, 0x31));
}
const bool kHaveAvx2 = [] {
  __builtin_cpu_init();  // this initialiser may run before libgcc's own
  return __builtin_cpu_supports("avx2") != 0;
}();
}  // namespace
#endif

bool fillPairsAvx2(std::uint32_t r, const std::uint32_t* s0, const std::uint32_t* s1, const std::uint32_t* s2, double* out) {
#if defined(__x86_64__)
  if (!kHaveAvx2) return false;
  fillPairs8(r, s0, s1, s2, out);
  return true;
#else
  (void)r, (void)s0, (void)s1, (void)s2, (void)out;
  return false;
#endif
}

void fillPairs(std::uint32_t r, const std::uint32_t* s0, const std::uint32_t* s1, const std::uint32_t* s2, double* out) {
  if (!fillPairsAvx2(r, s0, s1, s2, out)) fillPairsScalar(r, s0, s1, s2, out);
}

}  // namespace glint::optics::detail
