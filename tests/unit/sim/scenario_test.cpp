#include "sim/scenario.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "sim_test_support.hpp"

namespace ballast::sim {
namespace {

using test::empty_box_yaml;
using test::two_rooms_yaml;
using ::testing::HasSubstr;

std::string error_of(const std::string& text) {
  auto s = parse_scenario(text, "bad.yaml");
  if (s.ok()) return "(loaded without error)";
  return s.error().message;
}

TEST(Scenario, LoadsAGoodFileWithDerivedWallsAndOpenings) {
  const Scenario s = test::parse_or_die(two_rooms_yaml());
  ASSERT_EQ(s.compartments.size(), 2U);
  EXPECT_EQ(s.compartments[1].id, "K2");
  EXPECT_DOUBLE_EQ(s.compartments[1].interior.min.x(), 3.02);  // one plate thickness after K1
  ASSERT_EQ(s.openings.size(), 1U);
  const Opening& o = s.openings[0];
  EXPECT_EQ(o.axis, 0);
  EXPECT_DOUBLE_EQ(o.wall_min_m, 3.0);
  EXPECT_DOUBLE_EQ(o.wall_max_m, 3.02);
  EXPECT_NEAR(o.centre_m.y(), 1.5, 1e-12);
  EXPECT_NEAR(o.centre_m.z(), 0.9, 1e-12);  // sill 0.6 + half of 0.6
  EXPECT_DOUBLE_EQ(s.mission.delta_max_m, 1.25);
  EXPECT_EQ(s.mission.inspect_labels.size(), kLabelCount);
  EXPECT_FALSE(s.mission.inspect_floor);
}

TEST(Scenario, BuiltInsLoadAndMatchThePaperDimensions) {
  struct Expect {
    const char* name;
    std::size_t compartments;
    std::vector<Eigen::Vector3d> sizes;  // per compartment, or one for all
    std::size_t manholes, large;
    double opening_w, opening_h, delta_max;
  };
  const std::vector<Expect> cases = {
      {"sim18", 18, {{4.0, 3.5, 3.0}}, 27, 0, 0.6, 0.8, 1.25},  // paper: height × width = 0.8 × 0.6
      {"exp1", 3, {{5.5, 4.2, 5.0}}, 0, 2, -1, -1, 1.25},
      {"exp2", 6, {{4.8, 4.16, 3.0}}, 0, 7, -1, -1, 1.5},
      {"exp3", 3, {{4.8, 4.2, 5.0}, {4.8, 4.2, 5.0}, {4.8, 2.0, 3.0}}, 2, 0, 0.6, 1.3, 1.25},  // paper: height × width
                                                                                               // = 1.3 × 0.6
  };
  for (const Expect& e : cases) {
    SCOPED_TRACE(e.name);
    auto loaded = load_scenario(resolve_scenario(e.name));
    ASSERT_TRUE(loaded.ok()) << loaded.error().message;
    const Scenario& s = *loaded;
    EXPECT_EQ(s.name, e.name);
    ASSERT_EQ(s.compartments.size(), e.compartments);
    for (std::size_t i = 0; i < s.compartments.size(); ++i) {
      const Eigen::Vector3d want = e.sizes.size() == 1 ? e.sizes[0] : e.sizes[i];
      EXPECT_TRUE(s.compartments[i].interior.size().isApprox(want, 1e-9)) << s.compartments[i].id;
    }
    std::size_t manholes = 0;
    for (const Opening& o : s.openings) {
      if (o.kind == OpeningKind::kManhole) {
        ++manholes;
        EXPECT_DOUBLE_EQ(o.width_m, e.opening_w);
        EXPECT_DOUBLE_EQ(o.height_m, e.opening_h);
      }
    }
    EXPECT_EQ(manholes, e.manholes);
    EXPECT_EQ(s.openings.size() - manholes, e.large);
    EXPECT_DOUBLE_EQ(s.mission.delta_max_m, e.delta_max);
  }
  EXPECT_THAT(builtin_scenario_names(), ::testing::IsSupersetOf({"sim18", "exp1", "exp2", "exp3"}));
}

TEST(Scenario, MissingKeyNamesFileLineAndPath) {
  const std::string text =
      "name: x\ncompartments:\n  list:\n    - {id: A, centre_m: [2, 1.5, 1.5]}\n"
      "mission:\n  start_position_m: [2, 1.5, 1.5]\n  delta_max_m: 1.25\n";
  EXPECT_THAT(error_of(text), HasSubstr("bad.yaml:4:7: compartments.list[0].size_m: missing required key"));
  EXPECT_THAT(error_of("name: x\n"), HasSubstr("bad.yaml:1:1: compartments: missing required section"));
}

TEST(Scenario, UnknownKeyIsAnErrorWithItsPath) {
  const std::string msg = error_of(empty_box_yaml("battery: {capacity_mah: 5000, cels: 4}\n"));
  EXPECT_THAT(msg, HasSubstr("battery.cels: unknown key"));
  EXPECT_THAT(msg, HasSubstr("bad.yaml:"));
}

TEST(Scenario, OverlappingCompartmentsAreRefused) {
  const std::string text =
      "name: x\ncompartments:\n  list:\n    - {id: A, centre_m: [2, 1.5, 1.5], size_m: [4, 3, 3]}\n"
      "    - {id: B, centre_m: [5, 1.5, 1.5], size_m: [4, 3, 3]}\n"
      "mission:\n  start_position_m: [2, 1.5, 1.5]\n  delta_max_m: 1.25\n";
  EXPECT_THAT(error_of(text), HasSubstr("compartments: compartments 'A' and 'B' overlap"));
}

TEST(Scenario, ManholeLargerThanItsWallIsRefused) {
  std::string text = two_rooms_yaml();
  text.replace(text.find("width_m: 0.8"), 12, "width_m: 3.5");
  EXPECT_THAT(error_of(text), HasSubstr("openings[0].width_m: opening 3.5"));
  EXPECT_THAT(error_of(text), HasSubstr("is wider than the wall between 'K1' and 'K2'"));
  std::string tall = two_rooms_yaml();
  tall.replace(tall.find("height_m: 0.6"), 13, "height_m: 2.6");
  EXPECT_THAT(error_of(tall), HasSubstr("openings[0].height_m: sill_m + height_m exceeds the height of the wall"));
}

TEST(Scenario, ManholeOnAWallWithNoNeighbourIsRefused) {
  const std::string text =
      "name: x\ncompartments:\n  grid: {rows: 1, cols: 3, length_m: 3, width_m: 3, height_m: 3}\n"
      "openings:\n  - {between: [K1, K3], type: manhole, width_m: 0.8, height_m: 0.6}\n"
      "mission:\n  start_position_m: [1.5, 1.5, 1.0]\n  delta_max_m: 1.25\n";
  EXPECT_THAT(error_of(text), HasSubstr("bad.yaml:5:"));
  EXPECT_THAT(error_of(text), HasSubstr("openings[0].between: 'K1' and 'K3' are not neighbours"));
  std::string unknown = text;
  unknown.replace(unknown.find("K3]"), 2, "K9");
  EXPECT_THAT(error_of(unknown), HasSubstr("openings[0].between: unknown compartment id 'K9'"));
}

TEST(Scenario, NegativeSizesAreRefused) {
  const std::string text =
      "name: x\ncompartments:\n  list:\n    - {id: A, centre_m: [2, 1.5, 1.5], size_m: [4, -3, 3]}\n"
      "mission:\n  start_position_m: [2, 1.5, 1.5]\n  delta_max_m: 1.25\n";
  EXPECT_THAT(error_of(text), HasSubstr("compartments.list[0].size_m[1]: must be in [0.001, 10000] (got -3)"));
  std::string opening = two_rooms_yaml();
  opening.replace(opening.find("width_m: 0.8"), 12, "width_m: -1");
  EXPECT_THAT(error_of(opening), HasSubstr("openings[0].width_m: must be in"));
}

TEST(Scenario, NanIsRefused) {
  const std::string msg = error_of(empty_box_yaml("battery: {hover_power_w: .nan}\n"));
  EXPECT_THAT(msg, HasSubstr("battery.hover_power_w: must be a finite number (got .nan)"));
}

TEST(Scenario, ReportsEveryProblemAtOnce) {
  const std::string text =
      "name: x\nseed: -1\ncompartments:\n  list:\n    - {id: A, centre_m: [2, 1.5, 1.5], size_m: [4, 3, 3]}\n"
      "mission:\n  start_position_m: [20, 1.5, 1.5]\n  delta_max_m: 0\nbogus: 1\n";
  const std::string msg = error_of(text);
  EXPECT_THAT(msg, HasSubstr("seed: must be in"));
  EXPECT_THAT(msg, HasSubstr("mission.start_position_m: the robot box does not fit inside a compartment"));
  EXPECT_THAT(msg, HasSubstr("mission.delta_max_m: must be in"));
  EXPECT_THAT(msg, HasSubstr("bogus: unknown key"));
}

TEST(Scenario, SensorModesAreChecked) {
  EXPECT_THAT(error_of(empty_box_yaml("", ", columns: 1000")),
              HasSubstr("sensors.lidar.columns: must be 512, 1024 or 2048"));
  EXPECT_THAT(error_of(empty_box_yaml("", ", columns: 2048, rate_hz: 20")), HasSubstr("no 2048x20 mode"));
  std::string missing = empty_box_yaml();
  missing.replace(missing.find(test::metadata_path()), test::metadata_path().size(), "/nonexistent/meta.json");
  EXPECT_THAT(error_of(missing), HasSubstr("LiDAR metadata not found: /nonexistent/meta.json"));
}

TEST(Scenario, BlueprintIsPerturbedOnlyWhenAsked) {
  const Scenario exact = test::parse_or_die(two_rooms_yaml());
  const Blueprint bp = exact.blueprint();
  ASSERT_EQ(bp.compartments.size(), 2U);
  EXPECT_TRUE(bp.compartments[0].centre_m.isApprox(exact.compartments[0].interior.centre()));
  ASSERT_EQ(bp.connections.size(), 1U);
  EXPECT_EQ(bp.connections[0].a, "K1");
  std::string text = two_rooms_yaml();
  text.replace(text.find("delta_max_m: 1.25"), 17, "delta_max_m: 1.25\n  blueprint_centre_error_m: 0.2");
  const Scenario noisy = test::parse_or_die(text);
  const Blueprint a = noisy.blueprint();
  const Blueprint b = noisy.blueprint();
  const double offset = (a.compartments[0].centre_m - exact.compartments[0].interior.centre()).norm();
  EXPECT_GT(offset, 1e-3);
  EXPECT_LT(offset, 2.0);
  EXPECT_TRUE(a.compartments[1].centre_m == b.compartments[1].centre_m);  // seeded: the same every time
}

TEST(Scenario, AFixedBlueprintErrorMovesAndScalesOnlyItsCompartment) {
  const Scenario exact = test::parse_or_die(two_rooms_yaml());
  std::string text = two_rooms_yaml();
  text.replace(text.find("delta_max_m: 1.25"), 17,
               "delta_max_m: 1.25\n  blueprint_errors:\n"
               "    - {compartment: K2, centre_offset_m: [0.3, -0.2, 0], size_scale: [0.9, 1.1, 1]}");
  const Scenario off = test::parse_or_die(text);
  ASSERT_EQ(off.mission.blueprint_errors.size(), 1U);
  const Blueprint bp = off.blueprint();
  EXPECT_TRUE(bp.compartments[0].centre_m.isApprox(exact.compartments[0].interior.centre()));
  EXPECT_TRUE(bp.compartments[0].size_m.isApprox(exact.compartments[0].interior.size()));
  const Eigen::Vector3d moved = bp.compartments[1].centre_m - exact.compartments[1].interior.centre();
  EXPECT_NEAR(moved.x(), 0.3, 1e-12);
  EXPECT_NEAR(moved.y(), -0.2, 1e-12);
  EXPECT_NEAR(moved.z(), 0.0, 1e-12);
  const Eigen::Vector3d size = exact.compartments[1].interior.size();
  EXPECT_NEAR(bp.compartments[1].size_m.x(), 0.9 * size.x(), 1e-12);
  EXPECT_NEAR(bp.compartments[1].size_m.y(), 1.1 * size.y(), 1e-12);
  EXPECT_NEAR(bp.compartments[1].size_m.z(), size.z(), 1e-12);
}

TEST(Scenario, ABlueprintErrorForAnUnknownOrRepeatedCompartmentOrAWildScaleIsRefused) {
  const auto with = [](const std::string& items) {
    std::string text = two_rooms_yaml();
    text.replace(text.find("delta_max_m: 1.25"), 17, "delta_max_m: 1.25\n  blueprint_errors:\n" + items);
    return error_of(text);
  };
  EXPECT_THAT(with("    - {compartment: K9, centre_offset_m: [0.3, 0, 0]}"),
              HasSubstr("mission.blueprint_errors[0].compartment: unknown compartment id 'K9'"));
  EXPECT_THAT(with("    - {compartment: K2}\n    - {compartment: K2, size_scale: [1, 1, 1.1]}"),
              HasSubstr("mission.blueprint_errors[1].compartment: 'K2' already has a blueprint error"));
  EXPECT_THAT(with("    - {compartment: K1, size_scale: [3, 1, 1]}"),
              HasSubstr("mission.blueprint_errors[0].size_scale"));
  EXPECT_THAT(with("    - {centre_offset_m: [0.3, 0, 0]}"),
              HasSubstr("mission.blueprint_errors[0].compartment: missing required key"));
  EXPECT_THAT(with("    - {compartment: K1, offset: [0.3, 0, 0]}"),
              HasSubstr("mission.blueprint_errors[0].offset: unknown key"));
}

}  // namespace
}  // namespace ballast::sim
