#pragma once
// Travelling-salesman solver for symmetric and asymmetric cost matrices: iterated local search
// (Lourenço, Martin & Stützle, "Iterated Local Search", 2003) around an asymmetric-aware local
// search with neighbour lists and a don't-look queue (Bentley, "Fast algorithms for geometric TSP",
// 1992). The moves are 2-opt (segment reversal; the reversed segment's cost is priced exactly from
// prefix sums when the matrix is asymmetric), Or-opt (moving a segment of 1–3 nodes, either way
// round) and the reversal-free 3-opt segment exchange ("or-3opt"), which is the move that matters for
// ATSP because it keeps every edge's direction. The perturbation is a local double bridge
// (Martin, Otto & Felten 1991), a perturbed tour replaces the incumbent when it is no worse, and a
// long run without improvement restarts the search from a new nearest-neighbour tour.
// docs/performance.md "TSP solver" holds the measured quality on TSPLIB and why this design was
// chosen over the Jonker–Volgenant 2n-node transformation.
//
// Guarantees:
//   * the returned order is a permutation of 0..n-1 and `cost` is its exact closed-tour cost
//     (open-path cost for solve_open_path), recomputed from the matrix;
//   * anytime: when the budget runs out (even inside the first descent) the best tour found so far is
//     returned;
//   * deterministic: the search is a function of (costs, seed, number of iterations); with
//     `max_iterations` set and a time budget that does not bind (or an injected clock) the result is
//     bit-identical across runs;
//   * no exceptions are thrown other than std::bad_alloc; everything is allocated at the start of a call.
// Preconditions (asserted in debug builds): finite costs, and sums of n costs representable in Cost.
#include <cstdint>
#include <functional>
#include <initializer_list>
#include <vector>

#include "core/time.hpp"
#include "mission/tsp/cost_matrix.hpp"

namespace ballast::mission::tsp {

/// When to stop. The search stops at whichever limit is reached first.
struct Budget {
  TimeNs time_ns = kNsPerS;          ///< elapsed time from the start of the call (see SolverOptions::now_ns)
  std::int64_t max_iterations = -1;  ///< perturbation rounds after the first descent; < 0 = no limit
  double stop_at_cost = -1.0e300;    ///< stop as soon as a tour this cheap is found (e.g. a known optimum)
};

struct SolverOptions {
  std::uint64_t seed = 1;
  /// Candidate neighbours per node (nearest by outgoing and by incoming cost). 8–12 is the usual range
  /// (Johnson & McGeoch 1997); more is slower per move and rarely better.
  int neighbours = 10;
  /// Longest segment (nodes) a double-bridge perturbation moves. Small segments keep a perturbation
  /// local, so the repair is cheap (the "segment" double bridge of Applegate et al. 2003).
  int perturbation_segment_max = 50;
  /// Rounds without a strict improvement of the incumbent before the search restarts from a
  /// nearest-neighbour tour at a random node; ≤ 0 = max(1000, 20 n).
  std::int64_t restart_after = 0;
  /// The clock for the time budget, in nanoseconds; empty = std::chrono::steady_clock. Inject a
  /// virtual clock to make time-bounded runs reproducible (lockstep simulation, tests).
  std::function<TimeNs()> now_ns;
  /// Called each time a better tour is found, with its cost and the elapsed time (anytime progress).
  std::function<void(double cost, TimeNs elapsed_ns)> on_improvement;
};

enum class StopReason : std::uint8_t {
  kCompleted,       ///< trivial instance (n ≤ 3), solved exactly
  kTimeBudget,      ///< Budget::time_ns ran out
  kIterationLimit,  ///< Budget::max_iterations reached
  kReachedTarget,   ///< a tour costing ≤ Budget::stop_at_cost was found
};

template <class Cost>
struct Tour {
  std::vector<Node> order;      ///< visiting order; closed tours start at node 0, open paths at `start`
  Cost cost{};                  ///< closed-tour cost, or open-path cost for solve_open_path
  std::int64_t iterations = 0;  ///< perturbation rounds done
  TimeNs elapsed_ns = 0;        ///< time spent in the call, by the budget's clock
  TimeNs best_found_ns = 0;     ///< when the returned tour was found, by the budget's clock
  StopReason stop = StopReason::kCompleted;
};

/// Best closed tour found within the budget. Works for any n ≥ 0 (n ≤ 3 is solved exactly).
template <class Cost>
Tour<Cost> solve(const CostMatrix<Cost>& costs, const Budget& budget, const SolverOptions& options = {});

/// Best open path that starts at `start` and ends anywhere: the tour on a copy of the matrix whose
/// cost of entering `start` is 0 (DESIGN §1, GVI step 6), rotated to begin at `start`. The returned
/// cost is the path cost (n − 1 edges). Precondition: 0 ≤ start < n.
template <class Cost>
Tour<Cost> solve_open_path(const CostMatrix<Cost>& costs, Node start, const Budget& budget,
                           const SolverOptions& options = {});

/// Shorthand for solve_open_path with default options and the given seed.
template <class Cost>
Tour<Cost> solve_open_path(const CostMatrix<Cost>& costs, Node start, const Budget& budget, std::uint64_t seed) {
  SolverOptions options;
  options.seed = seed;
  return solve_open_path(costs, start, budget, options);
}

extern template Tour<std::int64_t> solve(const CostMatrix<std::int64_t>&, const Budget&, const SolverOptions&);
extern template Tour<double> solve(const CostMatrix<double>&, const Budget&, const SolverOptions&);
extern template Tour<std::int64_t> solve_open_path(const CostMatrix<std::int64_t>&, Node, const Budget&,
                                                   const SolverOptions&);
extern template Tour<double> solve_open_path(const CostMatrix<double>&, Node, const Budget&, const SolverOptions&);

}  // namespace ballast::mission::tsp
