#pragma once
// ballast-bench suites. Each tests/bench/<suite>.cpp registers itself:
//   BALLAST_BENCH_SUITE(rt, "SPSC ring vs mutex queue, scheduler jitter", run_rt_bench);
// and prints one JSON object per line on stdout (DESIGN §7: a speed claim is a ratio against a named
// baseline measured in the same run). Human progress goes to stderr.
#include <functional>
#include <string>
#include <vector>

namespace ballast::bench {

struct Suite {
  std::string name;
  std::string summary;
  /// Receives the arguments after the suite name; returns the process exit code.
  std::function<int(const std::vector<std::string>&)> run;
};

std::vector<Suite>& suites();

struct Registrar {
  Registrar(std::string name, std::string summary, std::function<int(const std::vector<std::string>&)> run) {
    suites().push_back({std::move(name), std::move(summary), std::move(run)});
  }
};

}  // namespace ballast::bench

#define BALLAST_BENCH_SUITE(name, summary, fn) \
  static const ::ballast::bench::Registrar ballast_bench_registrar_##name(#name, summary, fn)
