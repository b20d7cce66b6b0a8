// Fuzz target: the rt core-class parsers (/proc/cpuinfo text, a sysfs MIDR value, a configured CPU list).
// Start-up input from the kernel or a configuration file: malformed text must be an error, never a crash.
#include <string_view>

#include "fuzz_target.hpp"
#include "rt/core_class.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  (void)ballast::rt::parse_cpuinfo(text);
  (void)ballast::rt::parse_midr(text, 0);
  auto list = ballast::rt::parse_cpu_list(text);
  if (list.ok()) {
    for (const int cpu : list.value()) {
      if (cpu < 0) __builtin_trap();  // a list the parser accepted never names a negative CPU
    }
  }
  return 0;
}

std::vector<std::vector<std::uint8_t>> ballast::fuzz::seeds() {
  const std::string_view a311d2 =
      "processor\t: 0\nBogoMIPS\t: 48.00\nCPU implementer\t: 0x41\nCPU architecture: 8\nCPU variant\t: 0x0\n"
      "CPU part\t: 0xd03\nCPU revision\t: 4\n\nprocessor\t: 4\nCPU implementer\t: 0x41\nCPU part\t: 0xd09\n"
      "CPU revision\t: 2\n\n";
  const std::string_view midr = "0x00000000410fd092\n";
  const std::string_view list = "0-3,5,7-7";
  auto bytes = [](std::string_view s) { return std::vector<std::uint8_t>(s.begin(), s.end()); };
  return {bytes(a311d2), bytes(midr), bytes(list)};
}
