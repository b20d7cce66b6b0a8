#pragma once
// A dense travelling-salesman cost matrix: cost(from, to) for n nodes, row = from, column = to
// (the TSPLIB FULL_MATRIX convention). Symmetric instances are simply matrices with
// cost(i, j) == cost(j, i); the solver detects that and uses the cheaper symmetric moves.
// The diagonal is never read by the solver (TSPLIB files put a large sentinel there).
#include <cassert>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace ballast::mission::tsp {

/// Node index in a cost matrix, 0-based.
using Node = std::int32_t;

template <class Cost>
class CostMatrix {
 public:
  CostMatrix() = default;
  /// An n × n matrix with every entry `fill`.
  explicit CostMatrix(std::size_t n, Cost fill = Cost{}) : n_(n), data_(n * n, fill) {}

  [[nodiscard]] std::size_t size() const { return n_; }
  [[nodiscard]] bool empty() const { return n_ == 0; }

  [[nodiscard]] Cost operator()(std::size_t from, std::size_t to) const {
    assert(from < n_ && to < n_);
    return data_[from * n_ + to];
  }
  Cost& operator()(std::size_t from, std::size_t to) {
    assert(from < n_ && to < n_);
    return data_[from * n_ + to];
  }
  /// Row `from`: row(from)[to] == (*this)(from, to).
  [[nodiscard]] const Cost* row(std::size_t from) const {
    assert(from < n_);
    return data_.data() + from * n_;
  }

  /// True when cost(i, j) == cost(j, i) for every i != j (the diagonal is ignored).
  [[nodiscard]] bool is_symmetric() const {
    for (std::size_t i = 0; i < n_; ++i) {
      for (std::size_t j = i + 1; j < n_; ++j) {
        if (data_[i * n_ + j] != data_[j * n_ + i]) return false;
      }
    }
    return true;
  }

 private:
  std::size_t n_ = 0;
  std::vector<Cost> data_;
};

/// Integer costs: TSPLIB's convention (EUC_2D rounded with nint, explicit integer matrices).
using IntCostMatrix = CostMatrix<std::int64_t>;
/// Real costs, e.g. shortest-path lengths in metres between inspection viewpoints.
using RealCostMatrix = CostMatrix<double>;

/// Cost of the closed tour order[0] → order[1] → … → order[n-1] → order[0]; 0 for fewer than 2 nodes.
template <class Cost>
Cost closed_tour_cost(const CostMatrix<Cost>& costs, const std::vector<Node>& order) {
  Cost total{};
  if (order.size() < 2) return total;
  for (std::size_t i = 0; i + 1 < order.size(); ++i) {
    total += costs(static_cast<std::size_t>(order[i]), static_cast<std::size_t>(order[i + 1]));
  }
  total += costs(static_cast<std::size_t>(order.back()), static_cast<std::size_t>(order.front()));
  return total;
}

/// Cost of the open path order[0] → … → order[n-1] (no return edge); 0 for fewer than 2 nodes.
template <class Cost>
Cost open_path_cost(const CostMatrix<Cost>& costs, const std::vector<Node>& order) {
  Cost total{};
  for (std::size_t i = 0; i + 1 < order.size(); ++i) {
    total += costs(static_cast<std::size_t>(order[i]), static_cast<std::size_t>(order[i + 1]));
  }
  return total;
}

}  // namespace ballast::mission::tsp
