#include "config/config.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "support/paths.hpp"

namespace ballast::config {
namespace {

using ::testing::HasSubstr;

// A small configuration in the shape of the flight program's.
struct MapParams {
  double resolution_m = 0;
  int threads = 0;
  bool unknown_is_occupied = false;
  std::string mode;
  Eigen::Vector3d margin_m = Eigen::Vector3d::Zero();
};

MapParams read_map(Reader& r) {
  MapParams p;
  Section map = r.root().section("map");
  p.resolution_m = map.required<double>("resolution_m", Range{0.01, 1.0});
  p.threads = map.optional<int>("threads", 1, Range{1, 8});
  p.unknown_is_occupied = map.optional<bool>("unknown_is_occupied", true);
  p.mode = map.optional_choice("mode", "dense", {"dense", "blocks"});
  p.margin_m = map.optional_vec3("margin_m", Eigen::Vector3d::Constant(0.5), Range{0.0, 5.0});
  r.root().reject_unknown_keys();
  return p;
}

class ConfigFile : public ::testing::Test {
 protected:
  test::TempDir dir{"config"};
};

TEST_F(ConfigFile, ReadsAGoodFile) {
  const auto path = dir.write("good.yaml",
                              "map:\n  resolution_m: 0.05\n  threads: 4\n  unknown_is_occupied: false\n"
                              "  mode: blocks\n  margin_m: [0.5, 0.5, 0.25]\n");
  auto doc = Document::load(path.string());
  ASSERT_TRUE(doc.ok()) << doc.error().message;
  Reader r(*doc);
  const MapParams p = read_map(r);
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_DOUBLE_EQ(p.resolution_m, 0.05);
  EXPECT_EQ(p.threads, 4);
  EXPECT_FALSE(p.unknown_is_occupied);
  EXPECT_EQ(p.mode, "blocks");
  EXPECT_DOUBLE_EQ(p.margin_m.z(), 0.25);
}

TEST_F(ConfigFile, DefaultsApplyWhenOptionalKeysAreAbsent) {
  auto doc = Document::load(dir.write("min.yaml", "map:\n  resolution_m: 0.1\n").string());
  ASSERT_TRUE(doc.ok());
  Reader r(*doc);
  const MapParams p = read_map(r);
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(p.threads, 1);
  EXPECT_TRUE(p.unknown_is_occupied);
  EXPECT_EQ(p.mode, "dense");
  EXPECT_DOUBLE_EQ(p.margin_m.x(), 0.5);
}

TEST_F(ConfigFile, MissingFileNamesTheFile) {
  const std::string path = (dir.path() / "nope.yaml").string();
  auto doc = Document::load(path);
  ASSERT_FALSE(doc.ok());
  EXPECT_THAT(doc.error().message, HasSubstr(path));
  EXPECT_THAT(doc.error().message, HasSubstr("cannot open"));
}

TEST_F(ConfigFile, YamlSyntaxErrorNamesFileAndLine) {
  const auto path = dir.write("syntax.yaml", "map:\n  resolution_m: 0.05\n  threads: [1, 2\n");
  auto doc = Document::load(path.string());
  ASSERT_FALSE(doc.ok());
  EXPECT_THAT(doc.error().message, HasSubstr(path.string() + ":"));
  EXPECT_THAT(doc.error().message, HasSubstr("YAML syntax error"));
}

TEST_F(ConfigFile, MissingKeyNamesFileAndKeyPath) {
  const auto path = dir.write("missing.yaml", "map:\n  threads: 2\n");
  auto doc = Document::load(path.string());
  ASSERT_TRUE(doc.ok());
  Reader r(*doc);
  read_map(r);
  ASSERT_EQ(r.issues().size(), 1U) << r.message();
  EXPECT_EQ(r.issues()[0].key_path, "map.resolution_m");
  EXPECT_THAT(r.message(), HasSubstr(path.string()));
  EXPECT_THAT(r.message(), HasSubstr("map.resolution_m: missing required key"));
}

TEST_F(ConfigFile, WrongTypeNamesFileLineAndKey) {
  const auto path =
      dir.write("type.yaml", "map:\n  resolution_m: fine\n  threads: 2.5\n  unknown_is_occupied: maybe\n");
  auto doc = Document::load(path.string());
  ASSERT_TRUE(doc.ok());
  Reader r(*doc);
  read_map(r);
  ASSERT_EQ(r.issues().size(), 3U) << r.message();
  EXPECT_THAT(r.message(), HasSubstr(path.string() + ":2:17: map.resolution_m: expected a number, got 'fine'"));
  EXPECT_THAT(r.message(), HasSubstr(path.string() + ":3:12: map.threads: expected an integer, got '2.5'"));
  EXPECT_THAT(r.message(), HasSubstr("map.unknown_is_occupied: expected true or false, got 'maybe'"));
}

TEST_F(ConfigFile, OutOfRangeValueNamesFileKeyAndRange) {
  const auto path = dir.write("range.yaml", "map:\n  resolution_m: 0\n  threads: 64\n  margin_m: [1, -1, 1]\n");
  auto doc = Document::load(path.string());
  ASSERT_TRUE(doc.ok());
  Reader r(*doc);
  const MapParams p = read_map(r);
  ASSERT_EQ(r.issues().size(), 3U) << r.message();
  EXPECT_THAT(r.message(), HasSubstr(path.string() + ":2:17: map.resolution_m: must be in [0.01, 1] (got 0)"));
  EXPECT_THAT(r.message(), HasSubstr("map.threads: must be in [1, 8] (got 64)"));
  EXPECT_THAT(r.message(), HasSubstr("map.margin_m[1]: must be in [0, 5] (got -1)"));
  EXPECT_EQ(p.threads, 1);  // a bad value never leaks through: the default stands
}

TEST_F(ConfigFile, NonFiniteNumbersAreRefused) {
  auto doc = Document::parse("map:\n  resolution_m: .nan\n", "nan.yaml");
  ASSERT_TRUE(doc.ok());
  Reader r(*doc);
  read_map(r);
  EXPECT_THAT(r.message(), HasSubstr("nan.yaml:2:17: map.resolution_m: must be a finite number"));
}

TEST_F(ConfigFile, UnknownKeysAreErrorsWithTheirPath) {
  auto doc = Document::parse("map:\n  resolution_m: 0.05\n  resolutoin_m: 0.1\nmapp: {}\n", "typo.yaml");
  ASSERT_TRUE(doc.ok());
  Reader r(*doc);
  read_map(r);
  ASSERT_EQ(r.issues().size(), 2U) << r.message();
  EXPECT_THAT(r.message(), HasSubstr("typo.yaml:3:3: map.resolutoin_m: unknown key"));
  EXPECT_THAT(r.message(), HasSubstr("typo.yaml:4:1: mapp: unknown key"));
}

TEST_F(ConfigFile, ChoiceOutsideItsSetIsRefused) {
  auto doc = Document::parse("map:\n  resolution_m: 0.05\n  mode: sparse\n", "choice.yaml");
  ASSERT_TRUE(doc.ok());
  Reader r(*doc);
  read_map(r);
  EXPECT_THAT(r.message(), HasSubstr("map.mode: must be one of dense, blocks (got 'sparse')"));
}

TEST_F(ConfigFile, SequencesOfSectionsCarryTheirIndexInPaths) {
  auto doc = Document::parse("items:\n  - {size: 1}\n  - {size: -2}\n  - 7\n", "seq.yaml");
  ASSERT_TRUE(doc.ok());
  Reader r(*doc);
  for (Section& item : r.root().sequence("items")) item.required<double>("size", Range{0, 10});
  ASSERT_EQ(r.issues().size(), 2U) << r.message();
  EXPECT_THAT(r.message(), HasSubstr("items[1].size: must be in [0, 10] (got -2)"));
  EXPECT_THAT(r.message(), HasSubstr("items[2]: expected a mapping of keys, got '7'"));
}

TEST_F(ConfigFile, ReadsListsOfStringsAndNamesABadItem) {
  auto doc = Document::parse("labels: [plate, anode]\nbad: [plate, {x: 1}]\nscalar: plate\n", "labels.yaml");
  ASSERT_TRUE(doc.ok());
  Reader r(*doc);
  const auto labels = r.root().required<std::vector<std::string>>("labels");
  const auto fallback = r.root().optional<std::vector<std::string>>("bad", {"kept"});
  r.root().optional<std::vector<std::string>>("scalar", {});
  const auto absent = r.root().optional<std::vector<std::string>>("absent", {"default"});
  ASSERT_EQ(labels.size(), 2U);
  EXPECT_EQ(labels[1], "anode");
  ASSERT_EQ(fallback.size(), 1U);
  EXPECT_EQ(fallback[0], "kept");
  ASSERT_EQ(absent.size(), 1U);
  ASSERT_EQ(r.issues().size(), 2U) << r.message();
  EXPECT_THAT(r.message(), HasSubstr("labels.yaml:2:14: bad[1]: expected a string, got a mapping"));
  EXPECT_THAT(r.message(), HasSubstr("scalar: expected a sequence of strings, got 'plate'"));
}

TEST_F(ConfigFile, MissingRequiredSectionIsReportedNotThrown) {
  auto doc = Document::parse("other: 1\n", "nosection.yaml");
  ASSERT_TRUE(doc.ok());
  Reader r(*doc);
  Section map = r.root().section("map");
  EXPECT_FALSE(map.has("resolution_m"));
  EXPECT_DOUBLE_EQ(map.optional<double>("resolution_m", 0.5), 0.5);
  r.root().optional<int>("other", 0);
  r.root().reject_unknown_keys();
  ASSERT_EQ(r.issues().size(), 1U) << r.message();
  EXPECT_THAT(r.message(), HasSubstr("nosection.yaml:1:1: map: missing required section"));
}

TEST_F(ConfigFile, DuplicateKeysAreErrors) {
  auto doc = Document::parse("map: {resolution_m: 0.05, threads: 2, threads: 4}\n", "dup.yaml");
  ASSERT_TRUE(doc.ok());
  Reader r(*doc);
  read_map(r);
  ASSERT_EQ(r.issues().size(), 1U) << r.message();
  EXPECT_THAT(r.message(), HasSubstr("dup.yaml:1:39: map.threads: duplicate key"));
}

TEST_F(ConfigFile, TopLevelMustBeAMapping) {
  auto doc = Document::parse("- 1\n- 2\n", "list.yaml");
  ASSERT_FALSE(doc.ok());
  EXPECT_THAT(doc.error().message, HasSubstr("list.yaml: the top level must be a mapping"));
}

}  // namespace
}  // namespace ballast::config
