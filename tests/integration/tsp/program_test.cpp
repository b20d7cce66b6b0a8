// build/bin/ballast-tsp end to end: the real program on real files (a host test: flight-only cross builds
// leave it out, since an emulated test cannot spawn another emulated program).
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>
#include <sys/wait.h>

#include <gtest/gtest.h>

#include "support/paths.hpp"

namespace ballast::mission::tsp {
namespace {

struct ProgramRun {
  int exit_code = -1;
  std::string out, err;
};

std::string slurp(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

ProgramRun run_program(const std::string& arguments) {
  const test::TempDir dir("ballast-tsp");
  const auto program = test::binary_dir() / "bin" / "ballast-tsp";
  EXPECT_TRUE(std::filesystem::exists(program)) << program << " is missing: build the ballast-tsp target";
  const std::string command =
      program.string() + " " + arguments + " >" + (dir.path() / "out").string() + " 2>" + (dir.path() / "err").string();
  const int status = std::system(command.c_str());
  ProgramRun run;
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  run.out = slurp(dir.path() / "out");
  run.err = slurp(dir.path() / "err");
  return run;
}

std::string shared(const std::string& name) { return (test::shared_data_dir() / "tsplib" / name).string(); }

TEST(TspProgram, PrintsNameSizeCostAndTimeInTsplibConvention) {
  const ProgramRun run = run_program(shared("berlin52.tsp") + " --max-iterations 500 --time-ms 20000 --seed 3");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const auto json = nlohmann::json::parse(run.out);
  EXPECT_EQ(json.at("name"), "berlin52");
  EXPECT_EQ(json.at("n"), 52);
  const auto cost = json.at("cost").get<std::int64_t>();
  EXPECT_GE(cost, 7542);  // the published optimum
  EXPECT_LE(cost, 7542 * 101 / 100);
  EXPECT_GE(json.at("time_ms").get<double>(), 0.0);
}

TEST(TspProgram, OpenPathFromANodeCostsLessThanTheClosedTour) {
  const ProgramRun closed = run_program(shared("ftv33.atsp") + " --max-iterations 300 --time-ms 20000 --tour");
  const ProgramRun open =
      run_program(shared("ftv33.atsp") + " --max-iterations 300 --time-ms 20000 --open-from 5 --tour");
  ASSERT_EQ(closed.exit_code, 0) << closed.err;
  ASSERT_EQ(open.exit_code, 0) << open.err;
  const auto closed_json = nlohmann::json::parse(closed.out);
  const auto open_json = nlohmann::json::parse(open.out);
  EXPECT_EQ(closed_json.at("cost"), 1286);
  EXPECT_LT(open_json.at("cost").get<std::int64_t>(), 1286);
  EXPECT_EQ(open_json.at("open_from"), 5);
  EXPECT_EQ(open_json.at("tour").at(0), 5);
  EXPECT_EQ(open_json.at("tour").size(), 34U);
}

TEST(TspProgram, SameSeedAndIterationsPrintTheSameTour) {
  const std::string args = shared("ch130.tsp") + " --max-iterations 300 --time-ms 20000 --seed 9 --tour";
  const ProgramRun a = run_program(args);
  const ProgramRun b = run_program(args);
  ASSERT_EQ(a.exit_code, 0) << a.err;
  ASSERT_EQ(b.exit_code, 0) << b.err;
  const auto ja = nlohmann::json::parse(a.out);
  const auto jb = nlohmann::json::parse(b.out);
  EXPECT_EQ(ja.at("tour"), jb.at("tour"));
  EXPECT_EQ(ja.at("cost"), jb.at("cost"));
  EXPECT_EQ(ja.at("tour").size(), 130U);
}

TEST(TspProgram, RefusesAMalformedFileWithItsLineNumberAndReason) {
  const test::TempDir dir("ballast-tsp-bad");
  const auto bad = dir.write("bad.tsp",
                             "NAME: bad\nTYPE: TSP\nDIMENSION: 3\nEDGE_WEIGHT_TYPE: EUC_2D\nNODE_COORD_SECTION\n"
                             "1 0 0\n2 1 one\n3 2 2\nEOF\n");
  const ProgramRun run = run_program(bad.string());
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_TRUE(run.out.empty()) << run.out;
  EXPECT_NE(run.err.find("bad.tsp: line 7: NODE_COORD_SECTION: node 2 coordinate y 'one'"), std::string::npos)
      << run.err;
}

TEST(TspProgram, RefusesAMissingFileAndAnOutOfRangeStartNode) {
  const ProgramRun missing = run_program("/nonexistent/x.tsp");
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find("cannot open"), std::string::npos) << missing.err;
  const ProgramRun bad_start = run_program(shared("br17.atsp") + " --open-from 18");
  EXPECT_EQ(bad_start.exit_code, 2);
  EXPECT_NE(bad_start.err.find("--open-from must be a node number in 1..17"), std::string::npos) << bad_start.err;
}

}  // namespace
}  // namespace ballast::mission::tsp
