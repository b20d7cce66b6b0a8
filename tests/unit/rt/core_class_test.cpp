#include "rt/core_class.hpp"

#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "support/paths.hpp"

namespace ballast::rt {
namespace {

// One arm64 /proc/cpuinfo block as Linux 5.x prints it (arch/arm64/kernel/cpuinfo.c, c_show()).
std::string arm_block(int cpu, const char* part, const char* revision) {
  return "processor\t: " + std::to_string(cpu) +
         "\nBogoMIPS\t: 48.00\nFeatures\t: fp asimd evtstrm aes pmull sha1 sha2 crc32 cpuid\n"
         "CPU implementer\t: 0x41\nCPU architecture: 8\nCPU variant\t: 0x0\nCPU part\t: " +
         part + "\nCPU revision\t: " + revision + "\n\n";
}

// An A311D2 (Amlogic T7: 4x Cortex-A73 + 4x Cortex-A53). The big cores are neither the first nor the
// last four numbers, and the blocks are not in CPU order: detection must read every block.
std::string a311d2_cpuinfo_unsorted() {
  std::string text;
  const std::vector<std::pair<int, const char*>> order = {{5, "0xd09"}, {0, "0xd03"}, {2, "0xd09"}, {7, "0xd03"},
                                                          {1, "0xd09"}, {6, "0xd03"}, {3, "0xd03"}, {4, "0xd09"}};
  for (const auto& [cpu, part] : order) text += arm_block(cpu, part, part == std::string("0xd09") ? "2" : "4");
  return text + "Hardware\t: Amlogic\nSerial\t\t: 290b1000010c1900000437304e424e50\n";
}

// The usual vendor-kernel listing: the little cluster first.
std::string a311d2_cpuinfo_clustered() {
  std::string text;
  for (int cpu = 0; cpu < 4; ++cpu) text += arm_block(cpu, "0xd03", "4");
  for (int cpu = 4; cpu < 8; ++cpu) text += arm_block(cpu, "0xd09", "2");
  return text;
}

const char* const kX86Cpuinfo =
    "processor\t: 0\nvendor_id\t: AuthenticAMD\ncpu family\t: 26\nmodel\t\t: 2\nmodel name\t: AMD EPYC\n"
    "stepping\t: 1\ncpu MHz\t\t: 2096.011\ncache size\t: 1024 KB\nphysical id\t: 0\nsiblings\t: 2\ncore id\t\t: 0\n"
    "cpu cores\t: 2\nflags\t\t: fpu vme de pse tsc msr pae mce cx8 apic sep\nbogomips\t: 4192.02\n\n"
    "processor\t: 1\nvendor_id\t: AuthenticAMD\ncpu family\t: 26\nmodel\t\t: 2\nmodel name\t: AMD EPYC\n"
    "stepping\t: 1\ncpu MHz\t\t: 2096.011\ncache size\t: 1024 KB\nphysical id\t: 0\nsiblings\t: 2\ncore id\t\t: 1\n"
    "cpu cores\t: 2\nflags\t\t: fpu vme de pse tsc msr pae mce cx8 apic sep\nbogomips\t: 4192.02\n\n";

TEST(CoreClass, ClassifiesArmPartsFromTheirMidrPartNumbers) {
  EXPECT_EQ(classify_arm_core(0x41, 0xd09), CoreClass::big);     // Cortex-A73
  EXPECT_EQ(classify_arm_core(0x41, 0xd03), CoreClass::little);  // Cortex-A53
  EXPECT_EQ(classify_arm_core(0x41, 0xd05), CoreClass::little);  // Cortex-A55
  EXPECT_EQ(classify_arm_core(0x41, 0xd0b), CoreClass::big);     // Cortex-A76
  EXPECT_FALSE(classify_arm_core(0x51, 0xd09).has_value());      // not an Arm Ltd. implementation
  EXPECT_FALSE(classify_arm_core(0x41, 0xfff).has_value());
}

TEST(CoreClass, ParsesA311D2CpuinfoListedOutOfOrder) {
  auto ids = parse_cpuinfo(a311d2_cpuinfo_unsorted());
  ASSERT_TRUE(ids.ok()) << ids.error().message;
  ASSERT_EQ(ids->size(), 8U);
  for (std::size_t i = 0; i < 8; ++i) {
    EXPECT_EQ((*ids)[i].cpu, static_cast<int>(i));
    EXPECT_EQ((*ids)[i].implementer, 0x41U);
  }
  EXPECT_EQ((*ids)[5].part, 0xd09U);
  EXPECT_EQ((*ids)[3].part, 0xd03U);
}

TEST(CoreClass, MapsA311D2BigAndLittleWhateverTheNumbering) {
  for (const std::string& text : {a311d2_cpuinfo_unsorted(), a311d2_cpuinfo_clustered()}) {
    auto ids = parse_cpuinfo(text);
    ASSERT_TRUE(ids.ok()) << ids.error().message;
    auto map = build_core_map(*ids, CoreClassConfig{}, {}, "/proc/cpuinfo");
    ASSERT_TRUE(map.ok()) << map.error().message;
    EXPECT_EQ(map->big.size(), 4U);
    EXPECT_EQ(map->little.size(), 4U);
    EXPECT_EQ(map->source, "/proc/cpuinfo");
  }
  auto unsorted = build_core_map(*parse_cpuinfo(a311d2_cpuinfo_unsorted()), CoreClassConfig{}, {}, "/proc/cpuinfo");
  ASSERT_TRUE(unsorted.ok());
  EXPECT_EQ(unsorted->big, (std::vector<int>{1, 2, 4, 5}));
  EXPECT_EQ(unsorted->little, (std::vector<int>{0, 3, 6, 7}));
  EXPECT_EQ(unsorted->describe(), "big=1-2,4-5 little=0,3,6-7 (/proc/cpuinfo)");
  auto clustered = build_core_map(*parse_cpuinfo(a311d2_cpuinfo_clustered()), CoreClassConfig{}, {}, "/proc/cpuinfo");
  ASSERT_TRUE(clustered.ok());
  EXPECT_EQ(clustered->big, (std::vector<int>{4, 5, 6, 7}));
  EXPECT_EQ(clustered->little, (std::vector<int>{0, 1, 2, 3}));
}

TEST(CoreClass, ParsesSysfsMidrValues) {
  auto a53 = parse_midr("0x00000000410fd034\n", 2);
  ASSERT_TRUE(a53.ok()) << a53.error().message;
  EXPECT_EQ(a53->cpu, 2);
  EXPECT_EQ(a53->implementer, 0x41U);
  EXPECT_EQ(a53->part, 0xd03U);
  auto a73 = parse_midr("0x00000000410fd092", 5);
  ASSERT_TRUE(a73.ok());
  EXPECT_EQ(a73->part, 0xd09U);
  auto bad = parse_midr("garbage", 3);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("cpu3"), std::string::npos) << bad.error().message;
}

// A sysfs tree as an arm64 kernel exposes it (arch/arm64/kernel/cpuinfo.c, cpuregs_attr_group).
TEST(CoreClass, DetectsClassesFromSysfsMidrFiles) {
  test::TempDir sysfs("sysfs");
  sysfs.write("online", "0-7\n");
  const char* midr[8] = {"0x00000000410fd034", "0x00000000410fd092", "0x00000000410fd092", "0x00000000410fd034",
                         "0x00000000410fd092", "0x00000000410fd034", "0x00000000410fd034", "0x00000000410fd092"};
  for (int cpu = 0; cpu < 8; ++cpu) {
    const auto dir = sysfs.path() / ("cpu" + std::to_string(cpu)) / "regs" / "identification";
    std::filesystem::create_directories(dir);
    sysfs.write(("cpu" + std::to_string(cpu) + "/regs/identification/midr_el1"), std::string(midr[cpu]) + "\n");
  }
  auto map = detect_core_map(CoreClassConfig{}, sysfs.path().string(), (sysfs.path() / "no-cpuinfo").string());
  ASSERT_TRUE(map.ok()) << map.error().message;
  EXPECT_EQ(map->big, (std::vector<int>{1, 2, 4, 7}));
  EXPECT_EQ(map->little, (std::vector<int>{0, 3, 5, 6}));
  EXPECT_EQ(map->source, "midr_el1 (sysfs)");
}

TEST(CoreClass, FallsBackToCpuinfoWithoutSysfsRegisters) {
  test::TempDir root("cpuinfo");
  root.write("online", "0-7\n");
  const auto cpuinfo = root.write("cpuinfo", a311d2_cpuinfo_clustered());
  auto map = detect_core_map(CoreClassConfig{}, root.path().string(), cpuinfo.string());
  ASSERT_TRUE(map.ok()) << map.error().message;
  EXPECT_EQ(map->big, (std::vector<int>{4, 5, 6, 7}));
  EXPECT_EQ(map->source, cpuinfo.string());
}

TEST(CoreClass, X86HostWithoutConfigurationIsAnErrorSayingWhatToConfigure) {
  auto ids = parse_cpuinfo(kX86Cpuinfo);
  ASSERT_TRUE(ids.ok()) << ids.error().message;
  EXPECT_TRUE(ids->empty());
  auto map = build_core_map(*ids, CoreClassConfig{}, std::vector<int>{0, 1}, "/proc/cpuinfo");
  ASSERT_FALSE(map.ok());
  EXPECT_NE(map.error().message.find("x86"), std::string::npos) << map.error().message;
  EXPECT_NE(map.error().message.find("big_cpus"), std::string::npos) << map.error().message;
  EXPECT_NE(map.error().message.find("little_cpus"), std::string::npos) << map.error().message;
}

TEST(CoreClass, X86HostUsesConfiguredCpuLists) {
  auto ids = parse_cpuinfo(kX86Cpuinfo);
  ASSERT_TRUE(ids.ok());
  auto map = build_core_map(*ids, CoreClassConfig{"1", "0"}, std::vector<int>{0, 1}, "/proc/cpuinfo");
  ASSERT_TRUE(map.ok()) << map.error().message;
  EXPECT_EQ(map->big, (std::vector<int>{1}));
  EXPECT_EQ(map->little, (std::vector<int>{0}));
  EXPECT_EQ(map->source, "configuration");
  EXPECT_EQ(map->cpus(CoreClass::big), (std::vector<int>{1}));
  EXPECT_TRUE(map->cpus(CoreClass::any).empty());
}

TEST(CoreClass, ConfiguredListsOverrideDetection) {
  auto ids = parse_cpuinfo(a311d2_cpuinfo_clustered());
  ASSERT_TRUE(ids.ok());
  auto map = build_core_map(*ids, CoreClassConfig{"6-7", "0-1"}, {}, "/proc/cpuinfo");
  ASSERT_TRUE(map.ok()) << map.error().message;
  EXPECT_EQ(map->big, (std::vector<int>{6, 7}));
  EXPECT_EQ(map->little, (std::vector<int>{0, 1}));
}

TEST(CoreClass, RejectsConfiguredCpuThatIsNotOnline) {
  auto map = build_core_map({}, CoreClassConfig{"2-3", "0"}, std::vector<int>{0, 1}, "");
  ASSERT_FALSE(map.ok());
  EXPECT_NE(map.error().message.find("big_cpus lists CPU 2"), std::string::npos) << map.error().message;
  EXPECT_NE(map.error().message.find("0-1"), std::string::npos) << map.error().message;
}

TEST(CoreClass, RejectsCpuInBothClasses) {
  auto map = build_core_map({}, CoreClassConfig{"0-1", "1"}, {}, "");
  ASSERT_FALSE(map.ok());
  EXPECT_NE(map.error().message.find("CPU 1 is in both"), std::string::npos) << map.error().message;
}

TEST(CoreClass, UnknownCoreIsAnErrorNamingTheCpuAndPart) {
  std::string text = arm_block(0, "0xd03", "4") + arm_block(1, "0xd4f", "0");
  auto ids = parse_cpuinfo(text);
  ASSERT_TRUE(ids.ok());
  auto map = build_core_map(*ids, CoreClassConfig{}, {}, "/proc/cpuinfo");
  ASSERT_FALSE(map.ok());
  EXPECT_NE(map.error().message.find("cpu1"), std::string::npos) << map.error().message;
  EXPECT_NE(map.error().message.find("0xd4f"), std::string::npos) << map.error().message;
}

TEST(CoreClass, RejectsMalformedCpuinfoNamingTheLine) {
  std::string text = arm_block(0, "0xd03", "4") + "processor\t: 1\nCPU implementer\t: 0x41\nCPU part\t: 0xzz\n";
  auto ids = parse_cpuinfo(text);
  ASSERT_FALSE(ids.ok());
  EXPECT_NE(ids.error().message.find("line 12"), std::string::npos) << ids.error().message;
  EXPECT_NE(ids.error().message.find("0xzz"), std::string::npos) << ids.error().message;

  auto orphan = parse_cpuinfo("CPU part\t: 0xd03\n");
  ASSERT_FALSE(orphan.ok());
  EXPECT_NE(orphan.error().message.find("before any 'processor'"), std::string::npos);

  auto half = parse_cpuinfo("processor\t: 0\nCPU part\t: 0xd03\n");
  ASSERT_FALSE(half.ok());
  EXPECT_NE(half.error().message.find("no 'CPU implementer'"), std::string::npos) << half.error().message;

  auto twice = parse_cpuinfo(arm_block(0, "0xd03", "4") + arm_block(0, "0xd09", "2"));
  ASSERT_FALSE(twice.ok());
  EXPECT_NE(twice.error().message.find("listed twice"), std::string::npos) << twice.error().message;
}

TEST(CoreClass, ParsesLinuxCpuLists) {
  EXPECT_EQ(*parse_cpu_list("0-3,6"), (std::vector<int>{0, 1, 2, 3, 6}));
  EXPECT_EQ(*parse_cpu_list(" 2 , 0-1\n"), (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(*parse_cpu_list("5,5,4"), (std::vector<int>{4, 5}));
  for (const char* bad : {"", "3-1", "a", "1,,2", "-1", "0-", "1-2-3", "99999"}) {
    auto list = parse_cpu_list(bad);
    EXPECT_FALSE(list.ok()) << "accepted '" << bad << "'";
    if (!list.ok()) {
      EXPECT_FALSE(list.error().message.empty());
    }
  }
}

// Not a fuzz target (those need the fuzz build), but the same question on every CI run: mutated board
// texts never crash the parser; each gives either identities or an error with a message.
TEST(CoreClass, MutatedCpuinfoNeverCrashesTheParser) {
  const std::string original = a311d2_cpuinfo_unsorted();
  std::mt19937 rng(20231101);
  const std::string alphabet = "0123456789abcdefxX:\t\n -processorCPU part";
  for (int round = 0; round < 2000; ++round) {
    std::string text = original;
    const int edits = 1 + static_cast<int>(rng() % 8);
    for (int e = 0; e < edits; ++e) {
      const std::size_t at = rng() % text.size();
      switch (rng() % 3) {
        case 0:
          text[at] = alphabet[rng() % alphabet.size()];
          break;
        case 1:
          text.erase(at, 1 + rng() % 16);
          break;
        default:
          text.insert(at, 1, alphabet[rng() % alphabet.size()]);
          break;
      }
      if (text.empty()) text = "x";
    }
    auto ids = parse_cpuinfo(text);
    if (ids.ok()) {
      for (const auto& id : *ids) {
        EXPECT_GE(id.cpu, 0);
        EXPECT_LE(id.part, 0xfffU);
      }
    } else {
      EXPECT_FALSE(ids.error().message.empty());
    }
  }
}

}  // namespace
}  // namespace ballast::rt
