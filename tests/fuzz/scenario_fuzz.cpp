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
  // The keys no built-in uses: fixed blueprint errors (one valid, one with an unknown compartment).
  const std::string off =
      "name: off\ncompartments:\n  list:\n    - {id: A, centre_m: [2, 1.5, 1.5], size_m: [4, 3, 3]}\n"
      "    - {id: B, centre_m: [6.02, 1.5, 1.5], size_m: [4, 3, 3]}\n"
      "openings:\n  - {between: [A, B], type: manhole, width_m: 0.6, height_m: 0.8}\n"
      "mission:\n  start_position_m: [2, 1.5, 1.5]\n  delta_max_m: 1.25\n  blueprint_errors:\n"
      "    - {compartment: B, centre_offset_m: [0.3, 0, 0], size_scale: [0.9, 1.1, 1]}\n"
      "    - {compartment: C, size_scale: [1, 1, 1]}\n";
  out.emplace_back(off.begin(), off.end());
  return out;
}
