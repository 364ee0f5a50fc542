#include <gtest/gtest.h>

#include <set>

#include "core/rng.h"

namespace metarl {

TEST(Rng, SameSeedSameSequence) {
  Rng a(7, "train", 3), b(7, "train", 3);
  for (int i = 0; i < 100; ++i) ASSERT_EQ(a.next_u64(), b.next_u64());
}

TEST(Rng, NeighbouringRunSeedsShareNoStream) {
  // With seed + index seeding, run seed 1 env 1 would equal run seed 2 env 0. The hash must
  // make every (seed, tag, index) stream distinct: no first outputs collide.
  std::set<uint64_t> firsts;
  int streams = 0;
  for (uint64_t seed = 0; seed < 20; ++seed)
    for (const char* tag : {"train", "eval", "sms_train", "sms_test"})
      for (uint64_t index = 0; index < 50; ++index) {
        Rng r(seed, tag, index);
        firsts.insert(r.next_u64());
        ++streams;
      }
  EXPECT_EQ(static_cast<int>(firsts.size()), streams);
  EXPECT_NE(stream_seed(1, "train", 1), stream_seed(2, "train", 0));
  EXPECT_NE(stream_seed(1, "train", 0), stream_seed(1, "eval", 0));
}

TEST(Rng, UniformMomentsAndBounds) {
  Rng r(1, "test", 0);
  double sum = 0, sumsq = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double u = r.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum += u;
    sumsq += u * u;
  }
  EXPECT_NEAR(sum / n, 0.5, 0.005);
  EXPECT_NEAR(sumsq / n - 0.25, 1.0 / 12, 0.003);
}

TEST(Rng, CategoricalFrequencies) {
  Rng r(3, "test", 0);
  const float w[3] = {0.2F, 0.5F, 0.3F};
  int counts[3] = {0, 0, 0};
  const int n = 100000;
  for (int i = 0; i < n; ++i) counts[r.categorical(w, 3)]++;
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(counts[k] / static_cast<double>(n), w[k], 0.01);
}

TEST(Rng, StateRoundTrip) {
  Rng a(5, "x", 0);
  a.next_u64();
  Rng b;
  b.set_state(a.state());
  EXPECT_EQ(a.next_u64(), b.next_u64());
}

}  // namespace metarl
