// ballast-bench tsp: tour quality of mission/tsp on every TSPLIB instance in ../shared/data/tsplib
// against the published optimum (OPTIMA.txt). The quality target (issue 7, DESIGN §7): within 1 % of
// the optimum for every instance of ≤ 200 nodes in a 1 s budget, within 3 % on the larger ones
// (a280, pr1002) in a 10 s budget. A run stops early when it finds the optimum; time_to_target_ms is
// when the best tour first came within the target gap. The budgets are wall-clock, so a loaded
// machine shows up as fewer iterations, not as a different clock. The baseline measured in the same run
// is the first local optimum alone (descent_gap_pct: nearest-neighbour start, one descent, no rounds).
//
//   build/bin/ballast-bench tsp [--seed S] [--only NAME] [--budget-scale F]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "bench/bench_registry.hpp"
#include "mission/tsp/solver.hpp"
#include "mission/tsp/tsplib.hpp"
#include "support/paths.hpp"

namespace ballast::bench {
namespace {

namespace tsp = mission::tsp;

struct Case {
  std::string file;
  tsp::TsplibInstance instance;
  std::int64_t optimum = 0;
};

std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::map<std::string, std::int64_t> read_optima(const std::filesystem::path& path) {
  std::map<std::string, std::int64_t> optima;
  std::istringstream in(read_text(path));
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    std::string name;
    std::int64_t value = 0;
    if (fields >> name >> value) optima[name] = value;
  }
  return optima;
}

int run_tsp_bench(const std::vector<std::string>& args) {
  std::uint64_t seed = 1;
  std::string only;
  double budget_scale = 1.0;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const bool has_value = i + 1 < args.size();
    if (args[i] == "--help" || args[i] == "-h") {
      std::cout
          << "ballast-bench tsp [--seed S] [--only NAME] [--budget-scale F]\n"
             "  solves every TSPLIB instance in ../shared/data/tsplib (or one, --only) and prints a tsp JSON line\n"
             "  per instance against its published optimum (OPTIMA.txt)\n";
      return 0;
    }
    if (args[i] == "--seed" && has_value) {
      seed = std::stoull(args[++i]);
    } else if (args[i] == "--only" && has_value) {
      only = args[++i];
    } else if (args[i] == "--budget-scale" && has_value) {
      budget_scale = std::stod(args[++i]);
    } else {
      std::cerr << "ballast-bench tsp: unknown or incomplete option '" << args[i]
                << "' (options: --seed S, --only NAME, --budget-scale F)\n";
      return 2;
    }
  }

  const std::filesystem::path dir = test::shared_data_dir() / "tsplib";
  const auto optima = read_optima(dir / "OPTIMA.txt");
  std::vector<Case> cases;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    const auto ext = entry.path().extension();
    if (ext != ".tsp" && ext != ".atsp") continue;
    auto parsed = tsp::parse_tsplib(read_text(entry.path()));
    if (!parsed) {
      std::cerr << "ballast-bench tsp: " << entry.path().string() << ": " << parsed.error().message << "\n";
      return 1;
    }
    const std::string name = entry.path().stem().string();
    const auto optimum = optima.find(name);
    if (optimum == optima.end()) {
      std::cerr << "ballast-bench tsp: no optimum for " << name << " in OPTIMA.txt\n";
      return 1;
    }
    if (!only.empty() && name != only) continue;
    cases.push_back({name, std::move(parsed.value()), optimum->second});
  }
  // ATSP first, then TSP, each by size: the order of OPTIMA.txt and of the table in docs/performance.md.
  std::sort(cases.begin(), cases.end(), [](const Case& a, const Case& b) {
    if (a.instance.type != b.instance.type) return a.instance.type == tsp::ProblemType::kAsymmetric;
    if (a.instance.costs.size() != b.instance.costs.size()) return a.instance.costs.size() < b.instance.costs.size();
    return a.file < b.file;
  });

  int within = 0;
  int optimal = 0;
  double worst_gap = 0.0;
  std::string worst;
  double total_ms = 0.0;
  for (const Case& c : cases) {
    const std::size_t n = c.instance.costs.size();
    const bool small = n <= 200;
    const double target_pct = small ? 1.0 : 3.0;
    const double budget_ms = (small ? 1000.0 : 10000.0) * budget_scale;
    const double target_cost = static_cast<double>(c.optimum) * (1.0 + target_pct / 100.0);
    std::optional<double> time_to_target_ms;
    tsp::SolverOptions options;
    options.seed = seed;
    options.on_improvement = [&](double cost, TimeNs elapsed_ns) {
      if (!time_to_target_ms && cost <= target_cost) time_to_target_ms = static_cast<double>(elapsed_ns) * 1e-6;
    };
    tsp::Budget budget;
    budget.time_ns = static_cast<TimeNs>(budget_ms * 1e6);
    budget.stop_at_cost = static_cast<double>(c.optimum);
    const auto tour = tsp::solve(c.instance.costs, budget, options);
    // Baseline in the same run: the first local optimum alone (no perturbation rounds).
    const auto descent = tsp::solve(c.instance.costs, tsp::Budget{budget.time_ns, 0, -1.0e300}, tsp::SolverOptions{});
    const double descent_gap_pct =
        100.0 * static_cast<double>(descent.cost - c.optimum) / static_cast<double>(c.optimum);
    const double gap_pct = 100.0 * static_cast<double>(tour.cost - c.optimum) / static_cast<double>(c.optimum);
    const bool ok = gap_pct <= target_pct + 1e-9;
    within += ok ? 1 : 0;
    optimal += tour.cost == c.optimum ? 1 : 0;
    if (gap_pct > worst_gap || worst.empty()) {
      worst_gap = gap_pct;
      worst = c.file;
    }
    const double time_ms = static_cast<double>(tour.elapsed_ns) * 1e-6;
    total_ms += time_ms;
    nlohmann::json line = {{"bench", "tsp"},
                           {"name", c.file},
                           {"type", c.instance.type == tsp::ProblemType::kAsymmetric ? "ATSP" : "TSP"},
                           {"n", n},
                           {"optimum", c.optimum},
                           {"cost", tour.cost},
                           {"gap_pct", std::round(gap_pct * 1000.0) / 1000.0},
                           {"time_ms", std::round(time_ms * 10.0) / 10.0},
                           {"budget_ms", budget_ms},
                           {"target_pct", target_pct},
                           {"time_to_target_ms", nullptr},
                           {"iterations", tour.iterations},
                           {"descent_cost", descent.cost},
                           {"descent_gap_pct", std::round(descent_gap_pct * 1000.0) / 1000.0},
                           {"within_target", ok},
                           {"seed", seed}};
    if (time_to_target_ms) line["time_to_target_ms"] = std::round(*time_to_target_ms * 10.0) / 10.0;
    std::cout << line.dump() << std::endl;
  }
  const nlohmann::json summary = {{"bench", "tsp_summary"},
                                  {"instances", cases.size()},
                                  {"within_target", within},
                                  {"optimal", optimal},
                                  {"worst", worst},
                                  {"worst_gap_pct", std::round(worst_gap * 1000.0) / 1000.0},
                                  {"total_time_ms", std::round(total_ms)},
                                  {"seed", seed}};
  std::cout << summary.dump() << std::endl;
  return within == static_cast<int>(cases.size()) ? 0 : 1;
}

}  // namespace

BALLAST_BENCH_SUITE(tsp, "TSP solver quality on TSPLIB vs published optima (1 % / 1 s, 3 % / 10 s)", run_tsp_bench);

}  // namespace ballast::bench
