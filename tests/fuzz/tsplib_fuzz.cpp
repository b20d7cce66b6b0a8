// Fuzz target: the TSPLIB parser (ballast-tsp reads user files: every malformed one must be refused with
// its line number, never crash or hang).
#include <string_view>

#include "fuzz_target.hpp"
#include "mission/tsp/tsplib.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto instance = ballast::mission::tsp::parse_tsplib(text);
  if (!instance.ok() && instance.error().message.rfind("line ", 0) != 0 &&
      instance.error().message.find("line") == std::string::npos) {
    __builtin_trap();  // every refusal names where
  }
  return 0;
}

std::vector<std::vector<std::uint8_t>> ballast::fuzz::seeds() {
  const std::string_view euc =
      "NAME : tiny5\nTYPE : TSP\nDIMENSION : 5\nEDGE_WEIGHT_TYPE : EUC_2D\nNODE_COORD_SECTION\n"
      "1 0 0\n2 3 0\n3 3 4\n4 0 4\n5 1.5 2\nEOF\n";
  const std::string_view atsp =
      "NAME: tiny3\nTYPE: ATSP\nDIMENSION: 3\nEDGE_WEIGHT_TYPE: EXPLICIT\nEDGE_WEIGHT_FORMAT: FULL_MATRIX\n"
      "EDGE_WEIGHT_SECTION\n9999 1 2\n3 9999 4\n5 6 9999\nEOF\n";
  auto bytes = [](std::string_view s) { return std::vector<std::uint8_t>(s.begin(), s.end()); };
  return {bytes(euc), bytes(atsp)};
}
