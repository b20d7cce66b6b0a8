#pragma once
// Every file tests/fuzz/<name>_fuzz.cpp is one fuzz target: it defines the libFuzzer entry point and a
// seed corpus of real-format inputs built with the drivers' own writers (so no capture is copied into
// the repository). Two builds use them (tests/fuzz/CMakeLists.txt):
//   - clang + -fsanitize=fuzzer,address,undefined: fuzz-<name>, a real libFuzzer binary
//     (toolchain/ballast fuzz [name] [seconds]);
//   - the normal g++ build: fuzz-replay-<name> = the target + replay_main.cpp, which runs the seeds and a
//     fixed number of deterministic mutations of them; ctest runs it as fuzz.<name> on every CI run.
#include <cstddef>
#include <cstdint>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace ballast::fuzz {
/// Real-format inputs the target starts from.
std::vector<std::vector<std::uint8_t>> seeds();
}  // namespace ballast::fuzz
