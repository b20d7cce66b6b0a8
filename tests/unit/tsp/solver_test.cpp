#include "mission/tsp/solver.hpp"

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numeric>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "mission/tsp/tsplib.hpp"
#include "support/paths.hpp"

namespace ballast::mission::tsp {
namespace {

// Budgets that never bind on time, so every result here is a function of (instance, seed, iterations).
Budget iterations(std::int64_t count) {
  Budget budget;
  budget.time_ns = 600 * kNsPerS;
  budget.max_iterations = count;
  return budget;
}

template <class Cost>
CostMatrix<Cost> random_matrix(std::size_t n, bool symmetric, std::uint32_t seed) {
  std::mt19937 rng(seed);
  CostMatrix<Cost> m(n);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n; ++j) {
      if (i == j) {
        m(i, j) = Cost{999999};  // TSPLIB-style sentinel: must never be used
      } else if (!symmetric || i < j) {
        Cost v{};
        if constexpr (std::is_integral_v<Cost>) {
          v = static_cast<Cost>(1 + rng() % 100);
        } else {
          v = static_cast<Cost>(std::uniform_real_distribution<double>(0.5, 50.0)(rng));
        }
        m(i, j) = v;
        if (symmetric) m(j, i) = v;
      }
    }
  }
  return m;
}

/// Euclidean points in a square, costs in "metres" (double), as GVI will pass.
RealCostMatrix random_points(std::size_t n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> coordinate_m(0.0, 20.0);
  std::vector<double> x(n), y(n);
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = coordinate_m(rng);
    y[i] = coordinate_m(rng);
  }
  RealCostMatrix m(n);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n; ++j) m(i, j) = std::hypot(x[i] - x[j], y[i] - y[j]);
  }
  return m;
}

/// Exhaustive optimum: closed tour with node 0 fixed first, or open path from `start`.
template <class Cost>
Cost brute_force(const CostMatrix<Cost>& m, int start, bool open) {
  std::vector<Node> rest;
  for (Node v = 0; v < static_cast<Node>(m.size()); ++v) {
    if (v != start) rest.push_back(v);
  }
  Cost best = std::numeric_limits<Cost>::max();
  std::vector<Node> order(m.size());
  do {
    order[0] = start;
    std::copy(rest.begin(), rest.end(), order.begin() + 1);
    best = std::min(best, open ? open_path_cost(m, order) : closed_tour_cost(m, order));
  } while (std::next_permutation(rest.begin(), rest.end()));
  return best;
}

bool is_permutation_of_nodes(const std::vector<Node>& order, std::size_t n) {
  if (order.size() != n) return false;
  std::vector<Node> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  for (std::size_t i = 0; i < n; ++i) {
    if (sorted[i] != static_cast<Node>(i)) return false;
  }
  return true;
}

TEST(TspSolver, TinyAsymmetricInstancesMatchBruteForce) {
  for (std::size_t n = 4; n <= 9; ++n) {
    for (std::uint32_t trial = 0; trial < (n < 9 ? 12U : 4U); ++trial) {
      const auto m = random_matrix<std::int64_t>(n, false, static_cast<std::uint32_t>(100 * n + trial));
      const auto tour = solve(m, iterations(300));
      ASSERT_TRUE(is_permutation_of_nodes(tour.order, n));
      EXPECT_EQ(tour.order[0], 0);
      EXPECT_EQ(tour.cost, closed_tour_cost(m, tour.order));
      EXPECT_EQ(tour.cost, brute_force(m, 0, false)) << "n=" << n << " trial=" << trial;
    }
  }
}

TEST(TspSolver, TinySymmetricInstancesMatchBruteForce) {
  for (std::size_t n = 4; n <= 9; ++n) {
    for (std::uint32_t trial = 0; trial < (n < 9 ? 12U : 4U); ++trial) {
      const auto m = random_matrix<std::int64_t>(n, true, static_cast<std::uint32_t>(7000 + 100 * n + trial));
      ASSERT_TRUE(m.is_symmetric());
      const auto tour = solve(m, iterations(300));
      EXPECT_EQ(tour.cost, brute_force(m, 0, false)) << "n=" << n << " trial=" << trial;
    }
  }
}

TEST(TspSolver, TinyRealCostInstancesMatchBruteForce) {
  for (std::size_t n = 4; n <= 9; ++n) {
    for (std::uint32_t trial = 0; trial < 8; ++trial) {
      const auto m = random_matrix<double>(n, trial % 2 == 0, static_cast<std::uint32_t>(9000 + 100 * n + trial));
      const auto tour = solve(m, iterations(300));
      EXPECT_NEAR(tour.cost, brute_force(m, 0, false), 1e-9) << "n=" << n << " trial=" << trial;
    }
  }
}

TEST(TspSolver, NeverReadsTheDiagonal) {
  // A diagonal that would look like the best edge of every node if it were ever read.
  for (std::size_t n = 4; n <= 8; ++n) {
    auto m = random_matrix<std::int64_t>(n, false, static_cast<std::uint32_t>(300 + n));
    for (std::size_t i = 0; i < n; ++i) m(i, i) = -1'000'000;
    EXPECT_EQ(solve(m, iterations(200)).cost, brute_force(m, 0, false)) << "n=" << n;
  }
}

TEST(TspSolver, EqualCostsStillGiveAValidTour) {
  const IntCostMatrix flat(60, 7);  // every tour costs 60 * 7; no move ever gains
  const auto tour = solve(flat, iterations(100));
  ASSERT_TRUE(is_permutation_of_nodes(tour.order, 60));
  EXPECT_EQ(tour.cost, 60 * 7);
  const RealCostMatrix zero(30, 0.0);
  const auto path = solve_open_path(zero, 29, iterations(100), std::uint64_t{1});
  ASSERT_TRUE(is_permutation_of_nodes(path.order, 30));
  EXPECT_EQ(path.order.front(), 29);
  EXPECT_EQ(path.cost, 0.0);
}

TEST(TspSolver, TrivialSizesAreSolvedExactly) {
  EXPECT_TRUE(solve(IntCostMatrix(0), iterations(1)).order.empty());
  const auto one = solve(IntCostMatrix(1, 5), iterations(1));
  EXPECT_EQ(one.order, std::vector<Node>{0});
  EXPECT_EQ(one.cost, 0);
  IntCostMatrix two(2, 0);
  two(0, 1) = 3;
  two(1, 0) = 4;
  EXPECT_EQ(solve(two, iterations(1)).cost, 7);
  const auto three = random_matrix<std::int64_t>(3, false, 3);
  EXPECT_EQ(solve(three, iterations(1)).cost, brute_force(three, 0, false));
}

TEST(TspSolver, OpenPathFromStartMatchesBruteForce) {
  for (std::size_t n = 2; n <= 8; ++n) {
    for (std::uint32_t trial = 0; trial < 10; ++trial) {
      const auto m = random_matrix<std::int64_t>(n, trial % 2 == 0, static_cast<std::uint32_t>(500 * n + trial));
      const auto start = static_cast<Node>(trial % n);
      const auto path = solve_open_path(m, start, iterations(300), std::uint64_t{trial + 1});
      ASSERT_TRUE(is_permutation_of_nodes(path.order, n));
      EXPECT_EQ(path.order.front(), start);
      EXPECT_EQ(path.cost, brute_force(m, start, true)) << "n=" << n << " trial=" << trial;
    }
  }
}

TEST(TspSolver, OpenPathCostIsTheCostOfTheReturnedPathAndNoMoreThanTheClosedTour) {
  const auto m = random_points(100, 11);
  const auto path = solve_open_path(m, 42, iterations(1000), std::uint64_t{5});
  ASSERT_TRUE(is_permutation_of_nodes(path.order, 100));
  EXPECT_EQ(path.order.front(), 42);
  EXPECT_DOUBLE_EQ(path.cost, open_path_cost(m, path.order));
  // Dropping the closing edge of the best closed tour gives an open path from any of its nodes, so
  // the best open path is strictly cheaper than the closed tour on points in general position.
  const auto closed = solve(m, iterations(1000));
  EXPECT_LT(path.cost, closed.cost);
}

TEST(TspSolver, SameSeedAndIterationsGiveTheSameTour) {
  const auto m = random_points(150, 3);
  SolverOptions options;
  options.seed = 77;
  const auto a = solve(m, iterations(1000), options);
  const auto b = solve(m, iterations(1000), options);
  EXPECT_EQ(a.order, b.order);
  EXPECT_EQ(a.cost, b.cost);
  EXPECT_EQ(a.iterations, 1000);
  EXPECT_EQ(a.stop, StopReason::kIterationLimit);
  const auto asym = random_matrix<std::int64_t>(100, false, 8);
  EXPECT_EQ(solve(asym, iterations(500), options).order, solve(asym, iterations(500), options).order);
}

TEST(TspSolver, MoreIterationsNeverGiveAWorseTour) {
  // The search only accepts tours no worse than the incumbent, so with one seed the best cost is
  // non-increasing in the number of iterations.
  const auto m = random_matrix<std::int64_t>(100, false, 21);
  std::int64_t previous = std::numeric_limits<std::int64_t>::max();
  for (const std::int64_t count : {0, 10, 100, 1000, 2000}) {
    const auto tour = solve(m, iterations(count));
    EXPECT_LE(tour.cost, previous) << count << " iterations";
    previous = tour.cost;
  }
}

TEST(TspSolver, RestartsKeepTheBestTourAndStayDeterministic) {
  const auto m = random_matrix<std::int64_t>(80, false, 12);
  SolverOptions options;
  options.restart_after = 3;  // restart from a new nearest-neighbour tour every few stale rounds
  const auto a = solve(m, iterations(400), options);
  const auto b = solve(m, iterations(400), options);
  ASSERT_TRUE(is_permutation_of_nodes(a.order, 80));
  EXPECT_EQ(a.cost, closed_tour_cost(m, a.order));
  EXPECT_EQ(a.order, b.order);
  EXPECT_LE(a.cost, solve(m, iterations(0)).cost);
  for (std::size_t n = 5; n <= 8; ++n) {
    const auto tiny = random_matrix<std::int64_t>(n, false, static_cast<std::uint32_t>(40 + n));
    EXPECT_EQ(solve(tiny, iterations(200), options).cost, brute_force(tiny, 0, false)) << "n=" << n;
  }
}

TEST(TspSolver, IteratedSearchImprovesOnTheFirstLocalOptimum) {
  const auto m = random_points(200, 4);
  const auto descent_only = solve(m, iterations(0));
  const auto iterated = solve(m, iterations(3000));
  EXPECT_LT(iterated.cost, descent_only.cost);
}

TEST(TspSolver, ReturnsTheBestTourSoFarWhenTheTimeBudgetRunsOut) {
  // A virtual clock that advances 10 µs per reading: the budget runs out after a bounded number of
  // readings, so the test is deterministic and independent of the machine's load.
  const auto m = random_points(200, 9);
  TimeNs virtual_ns = 0;
  SolverOptions options;
  options.now_ns = [&virtual_ns] { return virtual_ns += 10 * kNsPerUs; };
  std::vector<double> improvements;
  options.on_improvement = [&](double cost, TimeNs) { improvements.push_back(cost); };
  Budget budget;
  budget.time_ns = 20 * kNsPerMs;
  const auto tour = solve(m, budget, options);
  EXPECT_EQ(tour.stop, StopReason::kTimeBudget);
  ASSERT_TRUE(is_permutation_of_nodes(tour.order, 200));
  EXPECT_NEAR(tour.cost, closed_tour_cost(m, tour.order), 1e-9);
  EXPECT_GE(tour.elapsed_ns, budget.time_ns);
  EXPECT_GT(tour.iterations, 0);
  ASSERT_FALSE(improvements.empty());
  EXPECT_TRUE(std::is_sorted(improvements.rbegin(), improvements.rend()));  // strictly better each time
  EXPECT_NEAR(improvements.back(), tour.cost, 1e-6 * tour.cost);
}

TEST(TspSolver, ReturnsAValidTourWhenTheBudgetRunsOutDuringTheFirstDescent) {
  const auto m = random_points(500, 10);
  TimeNs virtual_ns = 0;
  SolverOptions options;
  options.now_ns = [&virtual_ns] { return virtual_ns += kNsPerMs; };
  Budget budget;
  budget.time_ns = 3 * kNsPerMs;  // gone after the first few clock readings
  const auto cut = solve(m, budget, options);
  EXPECT_EQ(cut.stop, StopReason::kTimeBudget);
  EXPECT_EQ(cut.iterations, 0);
  ASSERT_TRUE(is_permutation_of_nodes(cut.order, 500));
  EXPECT_NEAR(cut.cost, closed_tour_cost(m, cut.order), 1e-9);
  EXPECT_GT(cut.cost, solve(m, iterations(0)).cost);  // the descent really was cut short
}

TEST(TspSolver, StopsAsSoonAsTheTargetCostIsReached) {
  const auto m = random_matrix<std::int64_t>(8, false, 99);
  Budget budget = iterations(-1);
  budget.stop_at_cost = static_cast<double>(brute_force(m, 0, false));
  const auto tour = solve(m, budget);
  EXPECT_EQ(tour.stop, StopReason::kReachedTarget);
  EXPECT_EQ(static_cast<double>(tour.cost), budget.stop_at_cost);
}

std::string read_shared(const std::string& name) {
  std::ifstream in(test::shared_data_dir() / "tsplib" / name, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

TEST(TspSolver, SmallTsplibInstancesWithinOnePercentOfTheOptimum) {
  // Optima from ../shared/data/tsplib/OPTIMA.txt. Iteration-bounded, so the result does not depend
  // on the machine's speed; the time-bounded figures are in `ballast-bench tsp`.
  const std::vector<std::pair<std::string, std::int64_t>> cases = {
      {"br17.atsp", 39},  {"ftv33.atsp", 1286},   {"p43.atsp", 5620}, {"ry48p.atsp", 14422},
      {"eil51.tsp", 426}, {"berlin52.tsp", 7542}, {"st70.tsp", 675},  {"kroA100.tsp", 21282}};
  for (const auto& [file, optimum] : cases) {
    const auto instance = parse_tsplib(read_shared(file));
    ASSERT_TRUE(instance.ok()) << file << ": " << instance.error().message;
    Budget budget = iterations(3000);
    budget.stop_at_cost = static_cast<double>(optimum);
    const auto tour = solve(instance->costs, budget);
    EXPECT_GE(tour.cost, optimum) << file;  // a tour below the published optimum would be a cost bug
    EXPECT_LE(static_cast<double>(tour.cost), 1.01 * static_cast<double>(optimum)) << file;
  }
}

}  // namespace
}  // namespace ballast::mission::tsp
