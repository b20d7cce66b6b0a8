// ballast-tsp: solves one TSPLIB instance with the mission TSP solver (mission/tsp) and prints
//   {"name":…,"n":…,"cost":…,"time_ms":…}
// with the cost in TSPLIB's integer convention (closed tour; the open path's cost with --open-from).
// A malformed file is refused with "FILE: line N: reason" on stderr and exit status 1.
#include <cmath>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "cli/options.hpp"
#include "mission/tsp/solver.hpp"
#include "mission/tsp/tsplib.hpp"

namespace {

namespace tsp = ballast::mission::tsp;

int run(const ballast::cli::Options& options) {
  const std::string path = options.positionals().at(0);
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    std::cerr << options.program() << ": " << path << ": cannot open the file\n";
    return 1;
  }
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) {
    std::cerr << options.program() << ": " << path << ": read error\n";
    return 1;
  }
  auto parsed = tsp::parse_tsplib(text.str());
  if (!parsed) {
    std::cerr << options.program() << ": " << path << ": " << parsed.error().message << "\n";
    return 1;
  }
  const tsp::TsplibInstance& instance = parsed.value();
  const auto n = static_cast<long long>(instance.costs.size());

  const auto time_ms = options.get_double("time-ms");
  const auto seed = options.get_int("seed");
  const auto max_iterations = options.get_int("max-iterations");
  if (!time_ms || !seed || !max_iterations) return 2;
  if (!(*time_ms > 0.0) || !std::isfinite(*time_ms)) {
    options.error("--time-ms must be a positive number of milliseconds");
    return 2;
  }
  if (*seed < 0) {
    options.error("--seed must be a non-negative integer");
    return 2;
  }
  tsp::Budget budget;
  budget.time_ns = static_cast<ballast::TimeNs>(*time_ms * 1e6);
  budget.max_iterations = *max_iterations;
  tsp::SolverOptions solver;
  solver.seed = static_cast<std::uint64_t>(*seed);

  tsp::Tour<std::int64_t> tour;
  nlohmann::json out = {{"name", instance.name}, {"n", n}};
  if (options.has("open-from")) {
    const auto from = options.get_int("open-from");
    if (!from) return 2;
    if (*from < 1 || *from > n) {
      options.error("--open-from must be a node number in 1.." + std::to_string(n) + " (TSPLIB numbering)");
      return 2;
    }
    tour = tsp::solve_open_path(instance.costs, static_cast<tsp::Node>(*from - 1), budget, solver);
    out["open_from"] = *from;
  } else {
    tour = tsp::solve(instance.costs, budget, solver);
  }
  out["cost"] = tour.cost;
  out["time_ms"] = std::round(static_cast<double>(tour.elapsed_ns) * 1e-5) / 10.0;
  if (options.has("tour")) {
    nlohmann::json order = nlohmann::json::array();
    for (const tsp::Node v : tour.order) order.push_back(v + 1);
    out["tour"] = order;
  }
  std::cout << out.dump() << std::endl;
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  ballast::cli::Options options("ballast-tsp", "solve a TSPLIB instance (TSP EUC_2D or ATSP FULL_MATRIX)",
                                "[options] FILE");
  options.positional("FILE", "TSPLIB file (.tsp / .atsp)")
      .value("time-ms", "N", "time budget in milliseconds (wall clock)", "1000")
      .value("seed", "S", "random seed; same seed and iteration count give the same tour", "1")
      .value("max-iterations", "N", "stop after N perturbation rounds (-1: only the time budget)", "-1")
      .value("open-from", "K", "open path starting at TSPLIB node K (1-based), ending anywhere")
      .flag("tour", "also print the tour (TSPLIB node numbers)")
      .epilog(
          "Prints {\"name\":…,\"n\":…,\"cost\":…,\"time_ms\":…}; the cost follows TSPLIB's integer convention\n"
          "(EUC_2D: nint of the Euclidean distance). A malformed file is refused with its line number and\n"
          "the reason (exit 1); a bad option exits 2.\n\n"
          "Example: ballast-tsp ../shared/data/tsplib/pr1002.tsp --time-ms 10000 --seed 3");
  switch (options.parse(argc, argv)) {
    case ballast::cli::Options::Outcome::kExitOk:
      return 0;
    case ballast::cli::Options::Outcome::kExitError:
      return 2;
    case ballast::cli::Options::Outcome::kRun:
      break;
  }
  return run(options);
}
