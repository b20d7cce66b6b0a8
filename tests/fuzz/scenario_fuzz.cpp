// Fuzz target: scenario files (YAML through the config reader). A malformed scenario must stop with a
// message naming the file, the key and the reason — never crash, hang or load silently.
#include <fstream>
#include <sstream>
#include <string>

#include "fuzz_target.hpp"
#include "sim/scenario.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  auto scenario = ballast::sim::parse_scenario(text, "fuzz.yaml");
  if (!scenario.ok() && scenario.error().message.find("fuzz.yaml") == std::string::npos) {
    __builtin_trap();  // every refusal names the file
  }
  return 0;
}

std::vector<std::vector<std::uint8_t>> ballast::fuzz::seeds() {
  std::vector<std::vector<std::uint8_t>> out;
  for (const std::string& name : ballast::sim::builtin_scenario_names()) {
    std::ifstream in(ballast::sim::resolve_scenario(name), std::ios::binary);
    std::stringstream text;
    text << in.rdbuf();
    const std::string s = text.str();
    out.emplace_back(s.begin(), s.end());
  }
  return out;
}
