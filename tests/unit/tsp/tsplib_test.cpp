#include "mission/tsp/tsplib.hpp"

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "support/paths.hpp"

namespace ballast::mission::tsp {
namespace {

std::string read_shared(const std::string& name) {
  std::ifstream in(test::shared_data_dir() / "tsplib" / name, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

constexpr const char* kEuc2d =
    "NAME : square\n"
    "COMMENT : nint rounding cases\n"
    "TYPE : TSP\n"
    "DIMENSION: 4\n"
    "EDGE_WEIGHT_TYPE : EUC_2D\n"
    "NODE_COORD_SECTION\n"
    "1 0 0\n"
    "3 1 1\n"  // ids may come in any order
    "2 3 4\n"
    "4 2.0 3.0e0\n"
    "EOF\n";

TEST(Tsplib, ParsesEuc2dWithNintRounding) {
  const auto parsed = parse_tsplib(kEuc2d);
  ASSERT_TRUE(parsed.ok()) << parsed.error().message;
  EXPECT_EQ(parsed->name, "square");
  EXPECT_EQ(parsed->comment, "nint rounding cases");
  EXPECT_EQ(parsed->type, ProblemType::kSymmetric);
  const auto& c = parsed->costs;
  ASSERT_EQ(c.size(), 4U);
  EXPECT_EQ(c(0, 1), 5);  // (0,0)-(3,4): exactly 5
  EXPECT_EQ(c(0, 2), 1);  // (0,0)-(1,1): 1.414 -> 1
  EXPECT_EQ(c(0, 3), 4);  // (0,0)-(2,3): 3.606 -> 4
  EXPECT_EQ(c(2, 3), 2);  // (1,1)-(2,3): 2.236 -> 2
  EXPECT_EQ(c(1, 3), 1);  // (3,4)-(2,3): 1.414 -> 1
  EXPECT_TRUE(c.is_symmetric());
  EXPECT_EQ(euc_2d_distance(0.0, 0.0, 0.5, 0.0), 1);  // half rounds up, as TSPLIB's nint
}

TEST(Tsplib, ParsesAtspFullMatrixAsRowFromColumnToInAnyLineLayout) {
  const auto parsed = parse_tsplib(
      "NAME: tiny\r\nTYPE: ATSP\r\nDIMENSION: 3\r\nEDGE_WEIGHT_TYPE: EXPLICIT\r\n"
      "EDGE_WEIGHT_FORMAT: FULL_MATRIX \r\nEDGE_WEIGHT_SECTION\r\n"
      " 9999 1 2 3\r\n9999\r\n  4 5 6\r\n9999\r\nEOF\r\n");
  ASSERT_TRUE(parsed.ok()) << parsed.error().message;
  EXPECT_EQ(parsed->type, ProblemType::kAsymmetric);
  const auto& c = parsed->costs;
  EXPECT_EQ(c(0, 1), 1);
  EXPECT_EQ(c(0, 2), 2);
  EXPECT_EQ(c(1, 0), 3);
  EXPECT_EQ(c(1, 2), 4);
  EXPECT_EQ(c(2, 0), 5);
  EXPECT_EQ(c(2, 1), 6);
  EXPECT_EQ(c(1, 1), 9999);  // the diagonal sentinel is kept as written
}

TEST(Tsplib, ParsesEverySharedInstance) {
  std::size_t files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(test::shared_data_dir() / "tsplib")) {
    const auto ext = entry.path().extension();
    if (ext != ".tsp" && ext != ".atsp") continue;
    ++files;
    const auto parsed = parse_tsplib(read_shared(entry.path().filename().string()));
    ASSERT_TRUE(parsed.ok()) << entry.path() << ": " << parsed.error().message;
    EXPECT_EQ(parsed->name, entry.path().stem().string());
    EXPECT_EQ(parsed->type, ext == ".tsp" ? ProblemType::kSymmetric : ProblemType::kAsymmetric);
    if (ext == ".tsp") {
      EXPECT_TRUE(parsed->costs.is_symmetric()) << entry.path();
    }
  }
  EXPECT_EQ(files, 27U);
  const auto a280 = parse_tsplib(read_shared("a280.tsp"));
  ASSERT_TRUE(a280.ok());
  EXPECT_EQ(a280->costs.size(), 280U);
  EXPECT_EQ(a280->costs(0, 1), 20);  // nodes 1 (288,149) and 2 (288,129)
  const auto ftv170 = parse_tsplib(read_shared("ftv170.atsp"));
  ASSERT_TRUE(ftv170.ok());
  EXPECT_EQ(ftv170->costs.size(), 171U);
  EXPECT_EQ(ftv170->costs(0, 0), 100000000);
  EXPECT_EQ(ftv170->costs(0, 1), 9);
  EXPECT_FALSE(ftv170->costs.is_symmetric());
}

struct BadFile {
  const char* what;
  std::string text;
  int line;
  const char* reason;  ///< a substring of the message
};

const std::string kAtspHead =
    "NAME: bad\nTYPE: ATSP\nDIMENSION: 2\nEDGE_WEIGHT_TYPE: EXPLICIT\nEDGE_WEIGHT_FORMAT: FULL_MATRIX\n";
const std::string kTspHead = "NAME: bad\nTYPE: TSP\nDIMENSION: 3\nEDGE_WEIGHT_TYPE: EUC_2D\n";

std::vector<BadFile> bad_files() {
  return {
      {"empty file", "", 1, "end of file without TYPE"},
      {"unknown keyword", "NAME: x\nFOO: 3\n", 2, "unknown keyword 'FOO'"},
      {"line without a colon", "NAME: x\nTYPE TSP\n", 2, "expected 'KEYWORD : value'"},
      {"unsupported TYPE", "TYPE: CVRP\n", 1, "unsupported TYPE 'CVRP'"},
      {"unsupported EDGE_WEIGHT_TYPE", "TYPE: TSP\nEDGE_WEIGHT_TYPE: GEO\n", 2, "unsupported EDGE_WEIGHT_TYPE 'GEO'"},
      {"unsupported EDGE_WEIGHT_FORMAT", "TYPE: ATSP\nEDGE_WEIGHT_FORMAT: UPPER_ROW\n", 2,
       "unsupported EDGE_WEIGHT_FORMAT 'UPPER_ROW'"},
      {"DIMENSION not a number", "TYPE: TSP\nDIMENSION: ten\n", 2, "DIMENSION must be an integer"},
      {"DIMENSION zero", "TYPE: TSP\nDIMENSION: 0\n", 2, "DIMENSION must be an integer"},
      {"DIMENSION too large", "TYPE: TSP\nDIMENSION: 100000\n", 2, "DIMENSION must be an integer in 1..5000"},
      {"repeated keyword", "TYPE: TSP\nDIMENSION: 3\nDIMENSION: 4\n", 3, "DIMENSION given twice"},
      {"section before DIMENSION", "TYPE: TSP\nEDGE_WEIGHT_TYPE: EUC_2D\nNODE_COORD_SECTION\n1 0 0\n", 3,
       "NODE_COORD_SECTION before DIMENSION"},
      {"section before TYPE", "DIMENSION: 3\nNODE_COORD_SECTION\n", 2, "NODE_COORD_SECTION before TYPE"},
      {"coordinates for explicit weights", kAtspHead + "NODE_COORD_SECTION\n", 6,
       "does not go with EDGE_WEIGHT_TYPE EXPLICIT"},
      {"weights for EUC_2D", kTspHead + "EDGE_WEIGHT_SECTION\n", 5, "does not go with EDGE_WEIGHT_TYPE EUC_2D"},
      {"EUC_2D for ATSP", "TYPE: ATSP\nDIMENSION: 2\nEDGE_WEIGHT_TYPE: EUC_2D\nNODE_COORD_SECTION\n", 4,
       "TYPE TSP only"},
      {"explicit weights for TSP",
       "TYPE: TSP\nDIMENSION: 2\nEDGE_WEIGHT_TYPE: EXPLICIT\nEDGE_WEIGHT_FORMAT: FULL_MATRIX\nEDGE_WEIGHT_SECTION\n", 5,
       "TYPE ATSP only"},
      {"weights without a format", "TYPE: ATSP\nDIMENSION: 2\nEDGE_WEIGHT_TYPE: EXPLICIT\nEDGE_WEIGHT_SECTION\n", 4,
       "before EDGE_WEIGHT_FORMAT"},
      {"node id out of range", kTspHead + "NODE_COORD_SECTION\n1 0 0\n4 1 1\n", 7,
       "node id '4' is not an integer in 1..3"},
      {"node id not a number", kTspHead + "NODE_COORD_SECTION\nA 0 0\n", 6, "node id 'A'"},
      {"node given twice", kTspHead + "NODE_COORD_SECTION\n1 0 0\n2 1 1\n1 2 2\n", 8,
       "node 1 given twice (first on line 6)"},
      {"missing coordinate", kTspHead + "NODE_COORD_SECTION\n1 0 0\n2 1\n", 7, "expected 'id x y', got 2 fields"},
      {"extra field", kTspHead + "NODE_COORD_SECTION\n1 0 0 0\n", 6, "expected 'id x y', got 4 fields"},
      {"coordinate not a number", kTspHead + "NODE_COORD_SECTION\n1 0 0\n2 1 y1\n", 7, "coordinate y 'y1'"},
      {"coordinate not finite", kTspHead + "NODE_COORD_SECTION\n1 nan 0\n", 6, "coordinate x 'nan'"},
      {"coordinate too large", kTspHead + "NODE_COORD_SECTION\n1 1e12 0\n", 6, "magnitude <= 1e9"},
      {"too few nodes", kTspHead + "NODE_COORD_SECTION\n1 0 0\n2 1 1\nEOF\n", 8,
       "NODE_COORD_SECTION ends after 2 of 3 nodes"},
      {"too many nodes", kTspHead + "NODE_COORD_SECTION\n1 0 0\n2 1 1\n3 2 2\n4 3 3\n", 9, "unexpected data '4 3 3'"},
      {"weight not an integer", kAtspHead + "EDGE_WEIGHT_SECTION\n0 1\n2.5 0\n", 8,
       "weight (row 2, column 1) '2.5' is not an integer"},
      {"weight out of range", kAtspHead + "EDGE_WEIGHT_SECTION\n0 10000000000000\n", 7, "out of range"},
      {"too few weights", kAtspHead + "EDGE_WEIGHT_SECTION\n0 1\n2\nEOF\n", 9, "ends after 3 of 4 weights"},
      {"too many weights on a line", kAtspHead + "EDGE_WEIGHT_SECTION\n0 1\n2 0 7\n", 8,
       "more than 4 weights (DIMENSION² for FULL_MATRIX); extra '7'"},
      {"too many weight lines", kAtspHead + "EDGE_WEIGHT_SECTION\n0 1\n2 0\n7\n", 9, "unexpected data '7'"},
      {"second data section", kAtspHead + "EDGE_WEIGHT_SECTION\n0 1 2 0\nEDGE_WEIGHT_SECTION\n", 8, "given twice"},
      {"missing data section", kTspHead + "EOF\n", 5, "end of file without NODE_COORD_SECTION"},
      {"missing EDGE_WEIGHT_TYPE", "TYPE: TSP\nDIMENSION: 3\n", 2, "end of file without EDGE_WEIGHT_TYPE"},
  };
}

TEST(Tsplib, RefusesEachMalformedFileWithItsLineAndReason) {
  for (const BadFile& bad : bad_files()) {
    const auto parsed = parse_tsplib(bad.text);
    ASSERT_FALSE(parsed.ok()) << bad.what << ": accepted";
    const std::string& message = parsed.error().message;
    EXPECT_EQ(message.rfind("line " + std::to_string(bad.line) + ": ", 0), 0U) << bad.what << ": " << message;
    EXPECT_NE(message.find(bad.reason), std::string::npos) << bad.what << ": " << message;
  }
}

TEST(Tsplib, MutatedFilesAreParsedOrRefusedNeverCrash) {
  // A cheap deterministic stand-in for fuzzing (the sanitizer build runs it too): random byte edits,
  // line deletions and truncations of real files. Each result is a valid instance or a located error.
  std::mt19937 rng(2024);
  for (const char* file : {"br17.atsp", "eil51.tsp"}) {
    const std::string original = read_shared(file);
    for (int trial = 0; trial < 300; ++trial) {
      std::string text = original;
      const int edits = 1 + static_cast<int>(rng() % 4);
      for (int e = 0; e < edits && !text.empty(); ++e) {
        const std::size_t at = rng() % text.size();
        switch (rng() % 4) {
          case 0:
            text[at] = static_cast<char>(rng() % 256);
            break;
          case 1:
            text.erase(at, 1 + rng() % 20);
            break;
          case 2:
            text.insert(at, std::string(1 + rng() % 3, "0123456789-.:\n e"[rng() % 16]));
            break;
          default:
            text.resize(at);
            break;
        }
      }
      const auto parsed = parse_tsplib(text);
      if (parsed.ok()) {
        EXPECT_GE(parsed->costs.size(), 1U);
      } else {
        EXPECT_EQ(parsed.error().message.rfind("line ", 0), 0U) << parsed.error().message;
      }
    }
  }
}

}  // namespace
}  // namespace ballast::mission::tsp
