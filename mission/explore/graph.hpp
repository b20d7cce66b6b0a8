#pragma once
// The planners' graphs (VE local graph G_L, global graph G_G): a fixed-capacity undirected graph of points in
// the world frame (ENU, m) with weighted edges, and Dijkstra's shortest-path tree over it.
//
// Storage is sized once by the constructor: `max_vertices` positions and `max_neighbours` edge slots per
// vertex (a dense row per vertex, so adding an edge or walking a vertex's edges touches one row and never
// allocates). Edges are undirected: add_edge writes both rows. Vertex ids are dense, 0 … size()-1, in
// insertion order, which makes every result a function of the insertion order only (deterministic).
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "mission/common/graph_ids.hpp"

namespace ballast::mission {

class Graph {
 public:
  Graph() = default;
  Graph(std::size_t max_vertices, std::size_t max_neighbours);

  /// Removes every vertex and edge; keeps the memory.
  void clear();
  /// Appends a vertex; kNoVertex when the graph is full.
  VertexId add_vertex(const Eigen::Vector3d& position_world_m);
  /// Adds the undirected edge a–b with its length; false (and no change) when a == b, the edge exists, or either
  /// vertex has no free edge slot. Preconditions: a, b < size().
  bool add_edge(VertexId a, VertexId b, double length_m);
  /// Removes the edge a–b if present (both directions); true if it was there.
  bool remove_edge(VertexId a, VertexId b);
  [[nodiscard]] bool has_edge(VertexId a, VertexId b) const;

  [[nodiscard]] std::size_t size() const { return size_; }
  [[nodiscard]] bool empty() const { return size_ == 0; }
  [[nodiscard]] bool full() const { return size_ == positions_.size(); }
  [[nodiscard]] std::size_t capacity() const { return positions_.size(); }
  [[nodiscard]] std::size_t max_neighbours() const { return max_neighbours_; }
  /// Undirected edges.
  [[nodiscard]] std::size_t edge_count() const { return edge_count_; }
  [[nodiscard]] const Eigen::Vector3d& position(VertexId v) const { return positions_[static_cast<std::size_t>(v)]; }
  [[nodiscard]] std::span<const GraphEdge> edges(VertexId v) const {
    const auto i = static_cast<std::size_t>(v);
    return {edges_.data() + i * max_neighbours_, degree_[i]};
  }
  [[nodiscard]] std::size_t degree(VertexId v) const { return degree_[static_cast<std::size_t>(v)]; }
  [[nodiscard]] bool has_free_slot(VertexId v) const { return degree_[static_cast<std::size_t>(v)] < max_neighbours_; }
  /// The vertex nearest to `p` (lowest id among equals); kNoVertex when empty. Linear scan: the graphs hold at
  /// most a few thousand vertices and a scan has no build cost when vertices are added one by one.
  [[nodiscard]] VertexId nearest(const Eigen::Vector3d& p_world_m) const;

 private:
  std::vector<Eigen::Vector3d> positions_;
  std::vector<GraphEdge> edges_;  // max_vertices × max_neighbours rows
  std::vector<std::uint32_t> degree_;
  std::size_t max_neighbours_ = 0;
  std::size_t size_ = 0;
  std::size_t edge_count_ = 0;
};

/// A start of the search: a vertex and the distance already travelled to reach it (multi-source Dijkstra, e.g.
/// the robot connected to several graph vertices by straight edges).
struct DijkstraSeed {
  VertexId vertex = kNoVertex;
  double distance_m = 0.0;
};

/// Dijkstra's shortest-path tree (Dijkstra 1959) with a binary heap and lazy deletion. Sized once for a graph's
/// capacity; run() never allocates. Ties between equal distances are broken by vertex id, so the tree is a
/// function of the graph and the seeds only.
class ShortestPathTree {
 public:
  ShortestPathTree() = default;
  /// For graphs of up to `max_vertices` vertices with `max_neighbours` edge slots each.
  ShortestPathTree(std::size_t max_vertices, std::size_t max_neighbours);

  /// Shortest paths from `seeds` over `graph`. Precondition: graph.capacity() <= max_vertices, seeds valid.
  void run(const Graph& graph, std::span<const DijkstraSeed> seeds);
  void run(const Graph& graph, VertexId source) {
    const DijkstraSeed seed{source, 0.0};
    run(graph, {&seed, 1});
  }

  [[nodiscard]] bool reached(VertexId v) const { return distance_[static_cast<std::size_t>(v)] < kUnreached; }
  /// Path length from the nearest seed (m); +inf when unreached.
  [[nodiscard]] double distance_m(VertexId v) const { return distance_[static_cast<std::size_t>(v)]; }
  /// Previous vertex on the shortest path; kNoVertex for a seed or an unreached vertex.
  [[nodiscard]] VertexId parent(VertexId v) const { return parent_[static_cast<std::size_t>(v)]; }
  /// Vertices on the path from its seed to v (seed first) written to `out` (up to out.size()); returns the
  /// number of vertices on the path (0 when unreached), which may exceed out.size().
  std::size_t path_to(VertexId v, std::span<VertexId> out) const;
  /// Number of vertices of the last run's graph (the valid range of the accessors).
  [[nodiscard]] std::size_t size() const { return size_; }

 private:
  static constexpr double kUnreached = std::numeric_limits<double>::infinity();
  struct HeapEntry {
    double distance_m;
    VertexId vertex;
  };
  std::vector<double> distance_;
  std::vector<VertexId> parent_;
  std::vector<std::uint8_t> settled_;
  std::vector<HeapEntry> heap_;  // capacity: every relaxation can push once
  std::size_t size_ = 0;
};

}  // namespace ballast::mission
