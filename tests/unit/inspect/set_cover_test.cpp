// Greedy set cover (Algorithm 1 lines 5–10): the lazy version takes exactly plain greedy's sequence.
#include "mission/inspect/set_cover.hpp"

#include <cstdint>
#include <random>
#include <set>
#include <vector>

#include <gtest/gtest.h>

namespace ballast::mission {
namespace {

/// `count` random sets over `elements` elements, sizes 0..max_size (many overlaps and equal sizes: ties).
CoverSets random_sets(std::uint32_t seed, std::size_t count, std::uint32_t elements, std::uint32_t max_size) {
  std::mt19937 engine(seed);
  auto rng = [&engine] { return static_cast<std::uint32_t>(engine()); };
  CoverSets sets;
  sets.element_count = elements;
  std::vector<std::uint32_t> members;
  for (std::size_t s = 0; s < count; ++s) {
    std::set<std::uint32_t> unique;
    const std::uint32_t size = rng() % (max_size + 1);
    // Sets cluster around a centre, as a camera's view does on a surface.
    const std::uint32_t centre = rng() % elements;
    while (unique.size() < size) unique.insert((centre + rng() % (4 * max_size)) % elements);
    members.assign(unique.begin(), unique.end());
    sets.add_set(members);
  }
  return sets;
}

std::uint32_t marginal(const CoverSets& sets, std::size_t s, const std::vector<std::uint8_t>& covered) {
  std::uint32_t g = 0;
  for (const std::uint32_t e : sets.set(s)) g += covered[e] == 0 ? 1U : 0U;
  return g;
}

TEST(SetCover, LazyGreedyTakesTheSameSequenceAsPlainGreedy) {
  for (std::uint32_t seed = 1; seed <= 20; ++seed) {
    const CoverSets sets = random_sets(seed, 300, 3000, 60);
    for (const std::uint32_t min_gain : {1U, 5U, 20U}) {
      const CoverResult lazy = greedy_cover(sets, min_gain);
      const CoverResult plain = greedy_cover_plain(sets, min_gain);
      ASSERT_FALSE(plain.selected.empty());
      EXPECT_EQ(lazy.selected, plain.selected) << "seed " << seed << " min_gain " << min_gain;
      EXPECT_EQ(lazy.gains, plain.gains);
      EXPECT_EQ(lazy.covered, plain.covered);
      EXPECT_EQ(lazy.coverable, plain.coverable);
      EXPECT_LT(lazy.evaluations, plain.evaluations);  // the point of being lazy
    }
  }
}

TEST(SetCover, TiesGoToTheLowestIndex) {
  CoverSets sets;
  sets.element_count = 6;
  sets.add_set(std::vector<std::uint32_t>{0, 1});
  sets.add_set(std::vector<std::uint32_t>{2, 3, 4});
  sets.add_set(std::vector<std::uint32_t>{3, 4, 5});  // same size as set 1
  sets.add_set(std::vector<std::uint32_t>{0, 1, 2});  // same size; after set 1 its gain is 2, set 0's is 2 too
  const CoverResult lazy = greedy_cover(sets, 1);
  EXPECT_EQ(lazy.selected, (std::vector<std::int32_t>{1, 0, 2}));
  EXPECT_EQ(lazy.gains, (std::vector<std::uint32_t>{3, 2, 1}));
  EXPECT_EQ(greedy_cover_plain(sets, 1).selected, lazy.selected);
}

TEST(SetCover, GreedyCoverStopsBelowMinGain) {
  const CoverSets sets = random_sets(7, 200, 2000, 50);
  const std::uint32_t min_gain = 10;
  const CoverResult r = greedy_cover(sets, min_gain);
  std::vector<std::uint8_t> covered(sets.element_count, 0);
  for (const std::int32_t s : r.selected) {
    for (const std::uint32_t e : sets.set(static_cast<std::size_t>(s))) covered[e] = 1;
  }
  for (const std::uint32_t g : r.gains) EXPECT_GE(g, min_gain);
  for (std::size_t s = 0; s < sets.set_count(); ++s) EXPECT_LT(marginal(sets, s, covered), min_gain) << "set " << s;
  std::uint32_t covered_count = 0;
  for (const std::uint8_t c : covered) covered_count += c;
  EXPECT_EQ(covered_count, r.covered);
  EXPECT_LT(r.covered, r.coverable);  // a threshold of 10 leaves some stragglers in this instance
}

TEST(SetCover, MinGainOneCoversEveryCoverableElement) {
  const CoverSets sets = random_sets(3, 150, 1500, 40);
  const CoverResult r = greedy_cover(sets, 0);  // 0 behaves as 1
  EXPECT_EQ(r.covered, r.coverable);
  EXPECT_GT(r.coverable, 0U);
}

TEST(SetCover, EmptyInputSelectsNothing) {
  CoverSets sets;
  sets.element_count = 10;
  sets.add_set(std::vector<std::uint32_t>{});
  EXPECT_TRUE(greedy_cover(sets, 1).selected.empty());
  EXPECT_TRUE(greedy_cover_plain(sets, 1).selected.empty());
  EXPECT_TRUE(greedy_cover(CoverSets{}, 1).selected.empty());
}

}  // namespace
}  // namespace ballast::mission
