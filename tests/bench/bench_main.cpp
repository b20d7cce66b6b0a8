// ballast-bench: runs one benchmark suite and prints JSON lines (see bench_registry.hpp).
#include <algorithm>
#include <iostream>
#include <stdexcept>

#include "bench/bench_registry.hpp"

namespace ballast::bench {
std::vector<Suite>& suites() {
  static std::vector<Suite> all;
  return all;
}
}  // namespace ballast::bench

namespace {

void print_help() {
  std::cout << "ballast-bench — Ballast's benchmarks: one JSON object per line, each speed a ratio against a\n"
               "baseline measured in the same run (DESIGN §7).\n\n"
               "Usage: ballast-bench SUITE [suite options]\n"
               "       ballast-bench --list\n\nSuites:\n";
  auto all = ballast::bench::suites();
  std::sort(all.begin(), all.end(), [](const auto& a, const auto& b) { return a.name < b.name; });
  for (const auto& s : all)
    std::cout << "  " << s.name << std::string(s.name.size() < 14 ? 14 - s.name.size() : 1, ' ') << s.summary << "\n";
  if (all.empty()) std::cout << "  (none yet)\n";
  std::cout << "\nOptions:\n  --help     show this help\n  --list     list the suites, one per line\n";
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << "ballast-bench: missing SUITE (try --help)\n";
    return 2;
  }
  const std::string first = argv[1];
  if (first == "--help" || first == "-h") {
    print_help();
    return 0;
  }
  if (first == "--list") {
    for (const auto& s : ballast::bench::suites()) std::cout << s.name << "\n";
    return 0;
  }
  for (const auto& s : ballast::bench::suites()) {
    if (s.name != first) continue;
    try {
      return s.run(std::vector<std::string>(argv + 2, argv + argc));
    } catch (const std::invalid_argument& e) {  // std::stod and friends on an argument that is not a number
      std::cerr << "ballast-bench " << first << ": an argument is not a number (" << e.what() << "; try --help)\n";
    } catch (const std::out_of_range& e) {
      std::cerr << "ballast-bench " << first << ": an argument is out of range (" << e.what() << "; try --help)\n";
    }
    return 2;
  }
  std::cerr << "ballast-bench: unknown suite or option '" << first << "' (try --help)\n";
  return 2;
}
