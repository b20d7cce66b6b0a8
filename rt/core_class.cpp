#include "rt/core_class.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <filesystem>
#include <sstream>
#include <tuple>

#include <fcntl.h>
#include <unistd.h>

namespace ballast::rt {
namespace {

constexpr std::uint32_t kImplementerArm = 0x41;  // MIDR_EL1.Implementer, Arm ARM D17.2.100
constexpr int kMaxCpus = 4096;                   // CONFIG_NR_CPUS upper bound on arm64

std::string_view trim(std::string_view text) {
  const auto is_space = [](char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; };
  while (!text.empty() && is_space(text.front())) text.remove_prefix(1);
  while (!text.empty() && is_space(text.back())) text.remove_suffix(1);
  return text;
}

template <class Int>
bool parse_int(std::string_view text, int base, Int& out) {
  if (base == 16 && text.size() > 2 && text[0] == '0' && (text[1] == 'x' || text[1] == 'X')) text.remove_prefix(2);
  if (text.empty()) return false;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, out, base);
  return ec == std::errc() && ptr == end;
}

std::string hex(std::uint32_t value) {
  std::ostringstream out;
  out << "0x" << std::hex << value;
  return out.str();
}

std::string join_cpus(const std::vector<int>& cpus) {
  if (cpus.empty()) return "none";
  std::string out;
  for (std::size_t i = 0; i < cpus.size();) {
    std::size_t j = i;
    while (j + 1 < cpus.size() && cpus[j + 1] == cpus[j] + 1) ++j;
    if (!out.empty()) out += ',';
    out += std::to_string(cpus[i]);
    if (j > i) out += '-' + std::to_string(cpus[j]);
    i = j + 1;
  }
  return out;
}

// Small kernel text files (/proc, /sys report a size of 0 or 4096, so read until end of file).
std::optional<std::string> read_file(const std::filesystem::path& path) {
  const int fd = open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return std::nullopt;
  std::string text;
  char buffer[4096];
  for (;;) {
    const ssize_t n = read(fd, buffer, sizeof(buffer));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    text.append(buffer, static_cast<std::size_t>(n));
  }
  close(fd);
  return text;
}

const char* const kConfigureHint =
    "set the CPU lists in the configuration (CoreClassConfig big_cpus / little_cpus, Linux list syntax, "
    "e.g. big_cpus \"1\", little_cpus \"0\")";

}  // namespace

std::optional<CoreClass> classify_arm_core(std::uint32_t implementer, std::uint32_t part) noexcept {
  if (implementer != kImplementerArm) return std::nullopt;
  switch (part) {
    case 0xd03:  // Cortex-A53
    case 0xd04:  // Cortex-A35
    case 0xd05:  // Cortex-A55
    case 0xd46:  // Cortex-A510
      return CoreClass::little;
    case 0xd07:  // Cortex-A57
    case 0xd08:  // Cortex-A72
    case 0xd09:  // Cortex-A73
    case 0xd0a:  // Cortex-A75
    case 0xd0b:  // Cortex-A76
    case 0xd0d:  // Cortex-A77
    case 0xd41:  // Cortex-A78
    case 0xd44:  // Cortex-X1
    case 0xd47:  // Cortex-A710
      return CoreClass::big;
    default:
      return std::nullopt;
  }
}

Expected<std::vector<CpuIdentity>> parse_cpuinfo(std::string_view cpuinfo_text) {
  std::vector<CpuIdentity> cpus;
  struct Block {
    int cpu = -1;
    std::optional<std::uint32_t> implementer;
    std::optional<std::uint32_t> part;
    std::size_t line = 0;
  } block;
  const auto finish = [&](std::size_t line_number) -> Status {
    if (block.cpu < 0) return {};
    if (block.part.has_value() != block.implementer.has_value()) {
      return Error{"cpuinfo line " + std::to_string(line_number) + ": processor " + std::to_string(block.cpu) +
                   " has " +
                   (block.part ? "'CPU part' but no 'CPU implementer'" : "'CPU implementer' but no 'CPU part'")};
    }
    if (block.part) cpus.push_back({block.cpu, *block.implementer, *block.part});
    block = Block{};
    return {};
  };

  std::size_t line_number = 0;
  std::size_t begin = 0;
  while (begin <= cpuinfo_text.size()) {
    std::size_t end = cpuinfo_text.find('\n', begin);
    if (end == std::string_view::npos) end = cpuinfo_text.size();
    const std::string_view line = cpuinfo_text.substr(begin, end - begin);
    begin = end + 1;
    ++line_number;
    const std::size_t colon = line.find(':');
    if (colon == std::string_view::npos) continue;  // blank separators and free text
    const std::string_view key = trim(line.substr(0, colon));
    const std::string_view value = trim(line.substr(colon + 1));
    const auto bad = [&](const char* what) {
      return Error{"cpuinfo line " + std::to_string(line_number) + ": " + what + " '" + std::string(value) +
                   "' is not a valid number"};
    };
    if (key == "processor") {
      if (auto status = finish(line_number); !status) return status.error();
      int cpu = -1;
      if (!parse_int(value, 10, cpu) || cpu < 0 || cpu >= kMaxCpus) return bad("processor");
      if (std::any_of(cpus.begin(), cpus.end(), [&](const CpuIdentity& c) { return c.cpu == cpu; })) {
        return Error{"cpuinfo line " + std::to_string(line_number) + ": processor " + std::to_string(cpu) +
                     " is listed twice"};
      }
      block.cpu = cpu;
      block.line = line_number;
    } else if (key == "CPU implementer" || key == "CPU part") {
      if (block.cpu < 0) {
        return Error{"cpuinfo line " + std::to_string(line_number) + ": '" + std::string(key) +
                     "' before any 'processor' line"};
      }
      std::uint32_t number = 0;
      const bool is_part = key == "CPU part";
      if (!parse_int(value, 16, number) || number > (is_part ? 0xfffU : 0xffU)) {
        return bad(is_part ? "CPU part" : "CPU implementer");
      }
      (is_part ? block.part : block.implementer) = number;
    }
    if (end == cpuinfo_text.size()) break;
  }
  if (auto status = finish(line_number); !status) return status.error();
  std::sort(cpus.begin(), cpus.end(), [](const CpuIdentity& a, const CpuIdentity& b) { return a.cpu < b.cpu; });
  return cpus;
}

Expected<CpuIdentity> parse_midr(std::string_view midr_text, int cpu) {
  const std::string_view value = trim(midr_text);
  std::uint64_t midr = 0;
  if (value.size() > 18 || !parse_int(value, 16, midr)) {
    return Error{"cpu" + std::to_string(cpu) + " midr_el1: '" + std::string(value) +
                 "' is not a hexadecimal register value"};
  }
  return CpuIdentity{cpu, static_cast<std::uint32_t>((midr >> 24U) & 0xffU),
                     static_cast<std::uint32_t>((midr >> 4U) & 0xfffU)};
}

Expected<std::vector<int>> parse_cpu_list(std::string_view cpu_list) {
  const std::string_view text = trim(cpu_list);
  if (text.empty()) return Error{"CPU list is empty"};
  std::vector<int> cpus;
  std::size_t begin = 0;
  while (begin <= text.size()) {
    std::size_t end = text.find(',', begin);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view item = trim(text.substr(begin, end - begin));
    const auto bad = [&](const std::string& why) {
      return Error{"CPU list '" + std::string(text) + "': '" + std::string(item) + "' " + why};
    };
    const std::size_t dash = item.find('-');
    int first = -1;
    int last = -1;
    if (dash == std::string_view::npos) {
      if (!parse_int(item, 10, first)) return bad("is not a CPU number");
      last = first;
    } else if (!parse_int(trim(item.substr(0, dash)), 10, first) || !parse_int(trim(item.substr(dash + 1)), 10, last)) {
      return bad("is not a range like 0-3");
    }
    if (first < 0 || last >= kMaxCpus) return bad("is out of range 0.." + std::to_string(kMaxCpus - 1));
    if (first > last) return bad("is a descending range");
    for (int cpu = first; cpu <= last; ++cpu) cpus.push_back(cpu);
    if (end == text.size()) break;
    begin = end + 1;
  }
  std::sort(cpus.begin(), cpus.end());
  cpus.erase(std::unique(cpus.begin(), cpus.end()), cpus.end());
  return cpus;
}

const std::vector<int>& CoreMap::cpus(CoreClass core_class) const noexcept {
  static const std::vector<int> kNone;
  switch (core_class) {
    case CoreClass::big:
      return big;
    case CoreClass::little:
      return little;
    case CoreClass::any:
      break;
  }
  return kNone;
}

std::string CoreMap::describe() const {
  return "big=" + join_cpus(big) + " little=" + join_cpus(little) + " (" +
         (source.empty() ? "no core map given" : source) + ")";
}

Expected<CoreMap> build_core_map(std::span<const CpuIdentity> detected, const CoreClassConfig& config,
                                 std::span<const int> online_cpus, std::string_view detected_source) {
  CoreMap map;
  if (!trim(config.big_cpus).empty() || !trim(config.little_cpus).empty()) {
    map.source = "configuration";
    for (auto [text, out, name] : {std::tuple{&config.big_cpus, &map.big, "big_cpus"},
                                   std::tuple{&config.little_cpus, &map.little, "little_cpus"}}) {
      if (trim(*text).empty()) continue;
      auto cpus = parse_cpu_list(*text);
      if (!cpus) return Error{std::string("core classes: ") + name + ": " + cpus.error().message};
      for (int cpu : *cpus) {
        if (!online_cpus.empty() && std::find(online_cpus.begin(), online_cpus.end(), cpu) == online_cpus.end()) {
          return Error{std::string("core classes: ") + name + " lists CPU " + std::to_string(cpu) +
                       " but this machine's online CPUs are " + join_cpus({online_cpus.begin(), online_cpus.end()})};
        }
      }
      *out = std::move(cpus).value();
    }
    for (int cpu : map.big) {
      if (std::find(map.little.begin(), map.little.end(), cpu) != map.little.end()) {
        return Error{"core classes: CPU " + std::to_string(cpu) + " is in both big_cpus and little_cpus"};
      }
    }
    return map;
  }
  if (detected.empty()) {
    return Error{std::string("core classes: this machine reports no core type (no midr_el1 in sysfs, no 'CPU part' in "
                             "/proc/cpuinfo, as on x86): ") +
                 kConfigureHint};
  }
  map.source = std::string(detected_source);
  for (const CpuIdentity& id : detected) {
    const auto core_class = classify_arm_core(id.implementer, id.part);
    if (!core_class) {
      return Error{"core classes: cpu" + std::to_string(id.cpu) + " has an unknown core (implementer " +
                   hex(id.implementer) + ", part " + hex(id.part) + "): " + kConfigureHint};
    }
    (*core_class == CoreClass::big ? map.big : map.little).push_back(id.cpu);
  }
  std::sort(map.big.begin(), map.big.end());
  std::sort(map.little.begin(), map.little.end());
  return map;
}

Expected<CoreMap> detect_core_map(const CoreClassConfig& config, const std::string& sysfs_cpu_dir,
                                  const std::string& cpuinfo_path) {
  namespace fs = std::filesystem;
  std::vector<int> online;
  if (auto text = read_file(fs::path(sysfs_cpu_dir) / "online")) {
    auto cpus = parse_cpu_list(*text);
    if (!cpus) return Error{sysfs_cpu_dir + "/online: " + cpus.error().message};
    online = std::move(cpus).value();
  }
  std::vector<CpuIdentity> detected;
  std::string source = "midr_el1 (sysfs)";
  for (int cpu : online) {
    const fs::path midr_path = fs::path(sysfs_cpu_dir) / ("cpu" + std::to_string(cpu)) / "regs/identification/midr_el1";
    auto text = read_file(midr_path);
    if (!text) continue;
    auto id = parse_midr(*text, cpu);
    if (!id) return Error{midr_path.string() + ": " + id.error().message};
    detected.push_back(*id);
  }
  if (detected.empty()) {
    source = cpuinfo_path;
    if (auto text = read_file(cpuinfo_path)) {
      auto ids = parse_cpuinfo(*text);
      if (!ids) return Error{cpuinfo_path + ": " + ids.error().message};
      detected = std::move(ids).value();
    }
  }
  return build_core_map(detected, config, online, source);
}

}  // namespace ballast::rt
