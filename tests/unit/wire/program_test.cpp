// build/bin/ballast-wire as a person runs it: every command answers --help, `mavlink encode` → `mavlink
// decode` round-trips every supported message, `ouster decode` writes its files and summary for both real
// captures, and bad input exits 1 with one clear line.
#include <cstdio>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>
#include <sys/wait.h>

#include <gtest/gtest.h>

#include "support/paths.hpp"
#include "wire/mavlink_json.hpp"
#include "wire_test_support.hpp"

namespace ballast::wire {
namespace {

using namespace test_support;
using nlohmann::json;

struct ProgramRun {
  int status = -1;
  std::string out;
  std::string err;
};

/// Runs ballast-wire with `args` (shell words), capturing stdout and stderr.
std::string read_text(const std::filesystem::path& path) {
  const auto bytes = read_bytes(path);
  return {bytes.begin(), bytes.end()};
}

ProgramRun run(const std::string& args, const ballast::test::TempDir& dir) {
  const auto program = ballast::test::binary_dir() / "bin" / "ballast-wire";
  const auto err_file = dir.path() / "stderr.txt";
  const std::string command = program.string() + " " + args + " 2>" + err_file.string();
  ProgramRun r;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return r;
  char buffer[4096];
  std::size_t n = 0;
  while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) r.out.append(buffer, n);
  const int status = pclose(pipe);
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.err = read_text(err_file);
  return r;
}

std::string quoted(const std::string& s) {
  std::string out = "'";
  for (const char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

TEST(BallastWireProgram, EveryCommandAnswersHelp) {
  ballast::test::TempDir dir("wire-prog");
  for (const char* command : {"--help", "ouster --help", "ouster decode --help", "ouster record --help",
                              "ouster replay --help", "ouster map --help", "mavlink decode --help",
                              "mavlink encode --help", "dronecan decode --help", "vn100 decode --help"}) {
    const ProgramRun r = run(command, dir);
    EXPECT_EQ(r.status, 0) << command << ": " << r.err;
    EXPECT_FALSE(r.out.empty()) << command;
  }
  for (const char* bad : {"--no-such-option", "ouster", "ouster decode --bogus x.pcap", "lidar decode", "ouster fly"}) {
    const ProgramRun r = run(bad, dir);
    EXPECT_EQ(r.status, 2) << bad;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << bad << ": " << r.err;
  }
}

TEST(BallastWireProgram, MavlinkEncodeThenDecodeRoundTripsEverySupportedMessage) {
  ballast::test::TempDir dir("wire-prog");
  std::vector<std::uint8_t> stream;
  std::vector<json> sent;
  int k = 0;
  for (const auto& c : mavlink_codecs()) {
    // A few non-default values per message (the library test sets every field).
    const std::vector<std::uint8_t> zero(c.length, 0);
    json fields = json::object();
    const nlohmann::ordered_json defaults = c.to_json(zero.data());
    for (const auto& [name, value] : defaults.items()) {
      if (value.is_number_integer()) fields[name] = ++k % 100 + 1;
      if (value.is_number_float()) fields[name] = 0.5 * ++k;
    }
    const ProgramRun enc = run("mavlink encode " + std::string(c.name) + " --sysid 7 --seq " + std::to_string(k % 256) +
                                   " --json " + quoted(fields.dump()),
                               dir);
    ASSERT_EQ(enc.status, 0) << c.name << ": " << enc.err;
    std::string hex = enc.out;
    while (!hex.empty() && hex.back() == '\n') hex.pop_back();
    ASSERT_EQ(hex.size() % 2, 0U);
    ASSERT_EQ(hex.substr(0, 2), "fd") << c.name;
    for (std::size_t i = 0; i < hex.size(); i += 2)
      stream.push_back(static_cast<std::uint8_t>(std::stoi(hex.substr(i, 2), nullptr, 16)));
    sent.push_back(fields);
  }
  write_bytes(dir.path() / "stream.bin", stream);
  const ProgramRun dec = run("mavlink decode " + (dir.path() / "stream.bin").string(), dir);
  ASSERT_EQ(dec.status, 0) << dec.err;
  std::istringstream lines(dec.out);
  std::size_t i = 0;
  for (std::string line; std::getline(lines, line); ++i) {
    ASSERT_LT(i, sent.size());
    const json j = json::parse(line);
    EXPECT_EQ(j["name"], mavlink_codecs()[i].name);
    EXPECT_EQ(j["sysid"], 7);
    for (const auto& [name, value] : sent[i].items()) EXPECT_EQ(j["fields"][name], value) << j["name"] << "." << name;
  }
  EXPECT_EQ(i, mavlink_codecs().size());
  const json summary = json::parse(dec.err);
  EXPECT_EQ(summary["messages"], mavlink_codecs().size());
  EXPECT_EQ(summary["bad_crc"], 0);
}

TEST(BallastWireProgram, OusterDecodeWritesFilesAndSummaryForBothCaptures) {
  for (const auto& [stem, frame] : {std::pair<const char*, int>{kLegacy32, 638}, {kRng19128, 0x04EB}}) {
    ballast::test::TempDir dir("wire-prog");
    const ProgramRun r = run("ouster decode " + capture(stem).string() + " --meta " + metadata(stem).string() +
                                 " --out " + (dir.path() / "out").string(),
                             dir);
    ASSERT_EQ(r.status, 0) << r.err;
    const json s = json::parse(r.out);
    EXPECT_EQ(s["packets"]["lidar"], 64);
    EXPECT_EQ(s["frames"]["complete"], 1);
    EXPECT_EQ(s["frames"]["incomplete"], 0);
    EXPECT_GT(s["valid_returns"].get<int>(), 10'000);
    const std::string base = (dir.path() / "out" / ("frame_" + std::to_string(frame))).string();
    for (const char* suffix : {".ply", "_range.png", "_nearir.png"}) {
      EXPECT_TRUE(std::filesystem::exists(base + suffix)) << base + suffix;
    }
    EXPECT_EQ(std::filesystem::exists(dir.path() / "out" / "imu.csv"), std::string(stem) == kRng19128);
  }
}

TEST(BallastWireProgram, BadInputExitsOneWithOneClearLine) {
  ballast::test::TempDir dir("wire-prog");
  const auto text = dir.write("not.pcap", "hello\n");
  const ProgramRun not_pcap = run("ouster decode " + text.string() + " --meta " + metadata(kLegacy32).string() +
                                      " --out " + (dir.path() / "o").string(),
                                  dir);
  EXPECT_EQ(not_pcap.status, 1);
  EXPECT_NE(not_pcap.err.find("not.pcap: not a readable pcap capture"), std::string::npos) << not_pcap.err;
  const ProgramRun wrong_meta = run("ouster decode " + capture(kRng19128).string() + " --meta " +
                                        metadata(kLegacy32).string() + " --out " + (dir.path() / "o").string(),
                                    dir);
  EXPECT_EQ(wrong_meta.status, 1) << "no frame decodes";
  EXPECT_NE(wrong_meta.err.find("are not lidar packets of this metadata"), std::string::npos) << wrong_meta.err;
  const ProgramRun unknown = run("mavlink encode NO_SUCH_MESSAGE", dir);
  EXPECT_EQ(unknown.status, 1);
  EXPECT_NE(unknown.err.find("unknown message 'NO_SUCH_MESSAGE'"), std::string::npos);
}

}  // namespace
}  // namespace ballast::wire
