// Random layouts (sim/random_layout.hpp): every one loads and builds, joins all its compartments, stays within
// its documented ranges, and is the same text for the same seed.
#include "sim/random_layout.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "sim/geometry.hpp"
#include "sim/scenario.hpp"

namespace ballast::sim {
namespace {

constexpr std::uint64_t kSeeds = 400;

TEST(RandomLayout, EverySeedLoadsBuildsAndJoinsAllItsCompartments) {
  std::set<std::pair<std::size_t, std::size_t>> grids;
  std::size_t manholes = 0;
  std::size_t large = 0;
  std::size_t capped = 0;
  std::size_t off_priors = 0;
  for (std::uint64_t seed = 0; seed < kSeeds; ++seed) {
    const std::string yaml = random_layout_yaml(seed);
    auto parsed = parse_scenario(yaml, "random " + std::to_string(seed));
    ASSERT_TRUE(parsed.ok()) << "seed " << seed << ": " << parsed.error().message << "\n" << yaml;
    const Scenario& s = parsed.value();
    auto world = build_world(s);
    ASSERT_TRUE(world.ok()) << "seed " << seed << ": " << world.error().message << "\n" << yaml;
    const std::size_t n = s.compartments.size();
    ASSERT_GE(n, 2U) << seed;
    ASSERT_LE(n, 6U) << seed;
    // Joined: a flood fill from K1 over the openings reaches every compartment.
    std::vector<bool> reached(n, false);
    reached[0] = true;
    for (bool grew = true; grew;) {
      grew = false;
      for (const Opening& o : s.openings) {
        if (reached[o.a] != reached[o.b]) {
          reached[o.a] = reached[o.b] = true;
          grew = true;
        }
      }
    }
    EXPECT_TRUE(std::all_of(reached.begin(), reached.end(), [](bool r) { return r; })) << "seed " << seed << "\n"
                                                                                       << yaml;
    for (const Opening& o : s.openings) {
      if (o.kind == OpeningKind::kManhole) {
        ++manholes;
        EXPECT_GE(o.width_m, 0.5) << seed;  // the 0.38 m robot with its clearance fits every one
        EXPECT_LE(o.width_m, 0.7) << seed;
        EXPECT_GE(o.height_m, 0.7) << seed;
        EXPECT_LE(o.height_m, 1.3) << seed;
      } else {
        ++large;
      }
    }
    capped += s.mission.max_flight_height_m < 100.0 ? 1 : 0;
    off_priors += s.mission.blueprint_errors.empty() ? 0 : 1;
    // Priors off by at most the 0.3 m and 10 %.
    for (const BlueprintError& e : s.mission.blueprint_errors) {
      EXPECT_LE(e.centre_offset_m.cwiseAbs().maxCoeff(), 0.3 + 1e-9) << seed;
      EXPECT_LE((e.size_scale.array() - 1.0).abs().maxCoeff(), 0.1 + 1e-9) << seed;
    }
    std::size_t rows = 0;  // the compartments in K1's column (its x centre): one per row
    for (const Compartment& c : s.compartments)
      rows += std::abs(c.interior.centre().x() - s.compartments[0].interior.centre().x()) < 1e-6 ? 1 : 0;
    grids.insert({rows, n / rows});
  }
  // The seeds cover what the generator promises: several grid shapes, both kinds of opening, capped and uncapped
  // flights, priors off and not.
  EXPECT_GE(grids.size(), 4U);
  EXPECT_GT(manholes, kSeeds);
  EXPECT_GT(large, kSeeds / 10);
  EXPECT_GT(capped, kSeeds / 10);
  EXPECT_LT(capped, kSeeds);
  EXPECT_GT(off_priors, kSeeds / 2);
}

TEST(RandomLayout, TheSameSeedGivesTheSameTextAndOthersDiffer) {
  EXPECT_EQ(random_layout_yaml(17), random_layout_yaml(17));
  EXPECT_NE(random_layout_yaml(17), random_layout_yaml(18));
  EXPECT_NE(random_layout_yaml(17).find("name: random-17\n"), std::string::npos);
  EXPECT_EQ(random_layout_yaml(17).find("-0.00"), std::string::npos) << "no negative zeros in the text";
}

}  // namespace
}  // namespace ballast::sim
