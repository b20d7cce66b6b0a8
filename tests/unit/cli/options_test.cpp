#include "cli/options.hpp"

#include <gtest/gtest.h>

namespace ballast::cli {
namespace {

Options make() {
  Options o("ballast-demo", "demo program", "[options] FILE");
  o.value("seed", "N", "random seed", "1").flag("verbose", "say more").positional("FILE", "input file");
  return o;
}

TEST(Options, ParsesValuesFlagsAndPositionals) {
  Options o = make();
  const char* argv[] = {"x", "--seed=7", "--verbose", "tank.yaml"};
  ASSERT_EQ(o.parse(4, argv), Options::Outcome::kRun);
  EXPECT_EQ(o.get_int("seed").value(), 7);
  EXPECT_TRUE(o.has("verbose"));
  ASSERT_EQ(o.positionals().size(), 1U);
  EXPECT_EQ(o.positionals()[0], "tank.yaml");
}

TEST(Options, DefaultIsUsedWhenAbsent) {
  Options o = make();
  const char* argv[] = {"x", "f"};
  ASSERT_EQ(o.parse(2, argv), Options::Outcome::kRun);
  EXPECT_EQ(o.get("seed"), "1");
  EXPECT_FALSE(o.has("verbose"));
}

TEST(Options, HelpExitsOkAndListsOptions) {
  Options o = make();
  const char* argv[] = {"x", "--help"};
  testing::internal::CaptureStdout();
  EXPECT_EQ(o.parse(2, argv), Options::Outcome::kExitOk);
  const std::string out = testing::internal::GetCapturedStdout();
  EXPECT_NE(out.find("--seed N"), std::string::npos);
  EXPECT_NE(out.find("(default: 1)"), std::string::npos);
}

TEST(Options, UnknownOptionMissingValueAndMissingArgumentAreErrors) {
  {
    Options o = make();
    const char* argv[] = {"x", "--bogus", "f"};
    testing::internal::CaptureStderr();
    EXPECT_EQ(o.parse(3, argv), Options::Outcome::kExitError);
    EXPECT_NE(testing::internal::GetCapturedStderr().find("unknown option '--bogus'"), std::string::npos);
  }
  {
    Options o = make();
    const char* argv[] = {"x", "f", "--seed"};
    testing::internal::CaptureStderr();
    EXPECT_EQ(o.parse(3, argv), Options::Outcome::kExitError);
    EXPECT_NE(testing::internal::GetCapturedStderr().find("needs a value"), std::string::npos);
  }
  {
    Options o = make();
    const char* argv[] = {"x"};
    testing::internal::CaptureStderr();
    EXPECT_EQ(o.parse(1, argv), Options::Outcome::kExitError);
    EXPECT_NE(testing::internal::GetCapturedStderr().find("missing argument FILE"), std::string::npos);
  }
}

TEST(Options, MalformedNumberIsReported) {
  Options o = make();
  const char* argv[] = {"x", "--seed", "12abc", "f"};
  ASSERT_EQ(o.parse(4, argv), Options::Outcome::kRun);
  testing::internal::CaptureStderr();
  EXPECT_FALSE(o.get_int("seed").has_value());
  EXPECT_NE(testing::internal::GetCapturedStderr().find("expects an integer"), std::string::npos);
}

}  // namespace
}  // namespace ballast::cli
