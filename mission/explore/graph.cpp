#include "mission/explore/graph.hpp"

#include <algorithm>
#include <cassert>

namespace ballast::mission {

Graph::Graph(std::size_t max_vertices, std::size_t max_neighbours)
    : positions_(max_vertices, Eigen::Vector3d::Zero()),
      edges_(max_vertices * max_neighbours),
      degree_(max_vertices, 0),
      max_neighbours_(max_neighbours) {}

void Graph::clear() {
  std::fill(degree_.begin(), degree_.begin() + static_cast<std::ptrdiff_t>(size_), 0U);
  size_ = 0;
  edge_count_ = 0;
}

VertexId Graph::add_vertex(const Eigen::Vector3d& position_world_m) {
  if (full()) return kNoVertex;
  positions_[size_] = position_world_m;
  degree_[size_] = 0;
  return static_cast<VertexId>(size_++);
}

bool Graph::has_edge(VertexId a, VertexId b) const {
  for (const GraphEdge& e : edges(a)) {
    if (e.to == b) return true;
  }
  return false;
}

bool Graph::add_edge(VertexId a, VertexId b, double length_m) {
  assert(a >= 0 && b >= 0 && static_cast<std::size_t>(a) < size_ && static_cast<std::size_t>(b) < size_);
  if (a == b || !has_free_slot(a) || !has_free_slot(b) || has_edge(a, b)) return false;
  const auto ia = static_cast<std::size_t>(a);
  const auto ib = static_cast<std::size_t>(b);
  edges_[ia * max_neighbours_ + degree_[ia]++] = {b, length_m};
  edges_[ib * max_neighbours_ + degree_[ib]++] = {a, length_m};
  ++edge_count_;
  return true;
}

bool Graph::remove_edge(VertexId a, VertexId b) {
  auto remove_one = [this](VertexId from, VertexId to) {
    const auto i = static_cast<std::size_t>(from);
    GraphEdge* row = edges_.data() + i * max_neighbours_;
    for (std::uint32_t k = 0; k < degree_[i]; ++k) {
      if (row[k].to == to) {
        // Keep the row in insertion order (determinism of later searches does not depend on it, but a stable
        // order keeps tie-breaking readable).
        std::copy(row + k + 1, row + degree_[i], row + k);
        --degree_[i];
        return true;
      }
    }
    return false;
  };
  const bool removed = remove_one(a, b);
  if (removed) {
    remove_one(b, a);
    --edge_count_;
  }
  return removed;
}

VertexId Graph::nearest(const Eigen::Vector3d& p_world_m) const {
  VertexId best = kNoVertex;
  double best_sq = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < size_; ++i) {
    const double d_sq = (positions_[i] - p_world_m).squaredNorm();
    if (d_sq < best_sq) {
      best_sq = d_sq;
      best = static_cast<VertexId>(i);
    }
  }
  return best;
}

ShortestPathTree::ShortestPathTree(std::size_t max_vertices, std::size_t max_neighbours)
    : distance_(max_vertices, kUnreached), parent_(max_vertices, kNoVertex), settled_(max_vertices, 0) {
  heap_.reserve(max_vertices * (max_neighbours + 1) + 1);
}

void ShortestPathTree::run(const Graph& graph, std::span<const DijkstraSeed> seeds) {
  assert(graph.size() <= distance_.size());
  size_ = graph.size();
  std::fill_n(distance_.begin(), size_, kUnreached);
  std::fill_n(parent_.begin(), size_, kNoVertex);
  std::fill_n(settled_.begin(), size_, std::uint8_t{0});
  heap_.clear();
  // Min-heap on (distance, vertex): the vertex id breaks ties, so the settle order is deterministic.
  const auto later = [](const HeapEntry& x, const HeapEntry& y) {
    return x.distance_m > y.distance_m || (x.distance_m == y.distance_m && x.vertex > y.vertex);
  };
  auto push = [&](double d, VertexId v) {
    if (heap_.size() == heap_.capacity()) return;  // cannot happen with the reserved bound; never reallocate
    heap_.push_back({d, v});
    std::push_heap(heap_.begin(), heap_.end(), later);
  };
  for (const DijkstraSeed& s : seeds) {
    const auto i = static_cast<std::size_t>(s.vertex);
    if (s.vertex < 0 || i >= size_ || !(s.distance_m < distance_[i])) continue;
    distance_[i] = s.distance_m;
    push(s.distance_m, s.vertex);
  }
  while (!heap_.empty()) {
    std::pop_heap(heap_.begin(), heap_.end(), later);
    const HeapEntry top = heap_.back();
    heap_.pop_back();
    const auto u = static_cast<std::size_t>(top.vertex);
    if (settled_[u] != 0 || top.distance_m > distance_[u]) continue;
    settled_[u] = 1;
    for (const GraphEdge& e : graph.edges(top.vertex)) {
      const auto w = static_cast<std::size_t>(e.to);
      const double d = top.distance_m + e.length_m;
      if (settled_[w] == 0 && d < distance_[w]) {
        distance_[w] = d;
        parent_[w] = top.vertex;
        push(d, e.to);
      }
    }
  }
}

std::size_t ShortestPathTree::path_to(VertexId v, std::span<VertexId> out) const {
  if (v < 0 || static_cast<std::size_t>(v) >= size_ || !reached(v)) return 0;
  std::size_t n = 0;
  for (VertexId w = v; w != kNoVertex; w = parent_[static_cast<std::size_t>(w)]) ++n;
  std::size_t k = n;
  for (VertexId w = v; w != kNoVertex; w = parent_[static_cast<std::size_t>(w)]) {
    --k;
    if (k < out.size()) out[k] = w;
  }
  return n;
}

}  // namespace ballast::mission
