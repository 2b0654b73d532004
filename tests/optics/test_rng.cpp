// The random stream is a pure function of (seed, position, emitter, batch, sample).
#include <gtest/gtest.h>

#include <set>

#include "glint/optics/rng.h"
#include "test_util.h"

using namespace glint::optics;

TEST(Rng, SameTupleSameNumbers) {
  Rng a(7, 3, 2, 1), b(7, 3, 2, 1);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(a.uniform(), b.uniform());
}

TEST(Rng, StartSampleIsIndependentOfOrder) {
  // Drawing sample 5 directly equals drawing samples 0..4 first.
  Rng seq(1, 2, 3);
  double want[4] = {};
  for (int s = 0; s <= 5; ++s)
    for (int d = 0; d < 4; ++d) {
      const double u = seq.uniform();
      if (s == 5) want[d] = u;
    }
  Rng jump(1, 2, 3);
  jump.startSample(5, 4);
  for (int d = 0; d < 4; ++d) EXPECT_EQ(jump.uniform(), want[d]);
}

TEST(Rng, DistinctTuplesDiffer) {
  std::set<double> firsts;
  for (std::uint64_t p = 0; p < 20; ++p)
    for (std::uint64_t e = 0; e < 20; ++e) firsts.insert(Rng(1, p, e).uniform());
  EXPECT_EQ(firsts.size(), 400u);
}

TEST(Rng, UniformInUnitInterval) {
  Rng r(glint::test::testSeed(), 0, 0);
  double mean = 0;
  const int n = 100000;
  for (int i = 0; i < n; ++i) {
    const double u = r.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    mean += u / n;
  }
  EXPECT_NEAR(mean, 0.5, 5 * std::sqrt(1.0 / 12 / n));
}
