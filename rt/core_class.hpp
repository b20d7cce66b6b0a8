#pragma once
// Which CPUs are big and which are little (DESIGN §3: "read the core type from MIDR — do not assume
// which numbers are big").
//
// Sources, in order:
//  1. configured CPU lists (CoreClassConfig) — required where the CPU has no core-type information (an
//     x86 development host), and an explicit override anywhere;
//  2. the MIDR_EL1 register per CPU, /sys/devices/system/cpu/cpuN/regs/identification/midr_el1
//     (arm64 kernels ≥ 4.7);
//  3. the "CPU implementer" / "CPU part" lines of /proc/cpuinfo.
// The part numbers are MIDR_EL1[15:4] from the Arm Technical Reference Manuals (e.g. Cortex-A73 TRM
// §4.3.1: part 0xD09; Cortex-A53 TRM §4.3.1: part 0xD03); implementer 0x41 is Arm Ltd.
//
// Parsing is separate from reading the files so tests feed recorded texts from real boards. Set-up
// code: these functions allocate and return errors as values.
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "rt/expected.hpp"
#include "rt/task.hpp"

namespace ballast::rt {

/// The identity of one CPU as the hardware reports it.
struct CpuIdentity {
  int cpu = -1;                   ///< logical CPU number (the kernel's "processor" / cpuN)
  std::uint32_t implementer = 0;  ///< MIDR_EL1[31:24]
  std::uint32_t part = 0;         ///< MIDR_EL1[15:4]
};

/// big for out-of-order performance cores (A72/A73/A75/A76/A77/A78/X1/A710), little for in-order
/// efficiency cores (A35/A53/A55/A510); nullopt for a part this table does not know.
[[nodiscard]] std::optional<CoreClass> classify_arm_core(std::uint32_t implementer, std::uint32_t part) noexcept;

/// Every "processor" block of a /proc/cpuinfo text that carries "CPU implementer" and "CPU part"
/// (arm64). An x86 text has neither and gives an empty list. A malformed value is an error naming the
/// line number and the text.
[[nodiscard]] Expected<std::vector<CpuIdentity>> parse_cpuinfo(std::string_view cpuinfo_text);

/// A midr_el1 sysfs value ("0x00000000410fd034\n") for CPU `cpu`.
[[nodiscard]] Expected<CpuIdentity> parse_midr(std::string_view midr_text, int cpu);

/// A Linux CPU list ("0-3,6", as in /sys/devices/system/cpu/online and taskset -c): sorted, unique.
[[nodiscard]] Expected<std::vector<int>> parse_cpu_list(std::string_view cpu_list);

/// Configured CPU lists per class; empty strings mean "detect from the hardware".
struct CoreClassConfig {
  std::string big_cpus;     ///< e.g. "4-7"
  std::string little_cpus;  ///< e.g. "0-3"
};

/// The resolved map: which CPUs each class may run on, and where that came from.
struct CoreMap {
  std::vector<int> big;
  std::vector<int> little;
  std::string source;  ///< "configuration", "midr_el1 (sysfs)", "/proc/cpuinfo"

  /// CPUs a group of this class is pinned to; empty for CoreClass::any (no pinning).
  [[nodiscard]] const std::vector<int>& cpus(CoreClass core_class) const noexcept;
  /// "big=4-7 little=0-3 (midr_el1 (sysfs))", for logs.
  [[nodiscard]] std::string describe() const;
};

/// Resolves the classes. Configured lists win when given (both must then be given, disjoint, and within
/// `online_cpus` when that is non-empty); otherwise `detected` must classify every CPU it lists. With
/// neither — an x86 host without configuration — the error says which configuration to set.
[[nodiscard]] Expected<CoreMap> build_core_map(std::span<const CpuIdentity> detected, const CoreClassConfig& config,
                                               std::span<const int> online_cpus, std::string_view detected_source);

/// Reads this machine: `sysfs_cpu_dir` (/sys/devices/system/cpu: online + cpu*/regs/identification/
/// midr_el1), falling back to `cpuinfo_path`, then build_core_map(). Paths are parameters for tests.
[[nodiscard]] Expected<CoreMap> detect_core_map(const CoreClassConfig& config,
                                                const std::string& sysfs_cpu_dir = "/sys/devices/system/cpu",
                                                const std::string& cpuinfo_path = "/proc/cpuinfo");

}  // namespace ballast::rt
