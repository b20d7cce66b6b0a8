#pragma once
// The GVI graph G_C (the paper's Algorithm 1, lines 2–3): an undirected graph of collision-free straight
// edges between the robot's vertex, the viewpoint vertices and the random samples that connect them, with
// the two queries GVI needs — connected components (union–find) and shortest paths (Dijkstra).
//
// Vertices are dense 0-based ids in insertion order; edges carry their Euclidean length (m). Everything is
// kept in vectors that clear() empties without releasing, so a planner that re-plans reuses its memory.
#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "mission/common/graph_ids.hpp"

namespace ballast::mission {

enum class VertexKind : std::uint8_t {
  kRobot,      ///< the robot's current position ξ_curr
  kViewpoint,  ///< a viewpoint of 𝒱_v (generateViewpoints)
  kSample,     ///< a uniform random sample added by extendGraph to join components
};

class InspectionGraph {
 public:
  /// Empties the graph, keeping its memory.
  void clear();
  /// Reserves room for `vertices` vertices (adjacency lists grow on demand).
  void reserve(std::size_t vertices);

  /// Adds a vertex; `viewpoint` is its (first) index in the viewpoint list (kViewpoint only, else -1).
  VertexId add_vertex(const Eigen::Vector3d& position_enu_m, VertexKind kind, std::int32_t viewpoint = -1);
  /// Adds the undirected edge a–b with length |a − b|. Preconditions: a != b, both exist, not yet joined.
  void add_edge(VertexId a, VertexId b);

  [[nodiscard]] std::size_t vertex_count() const { return position_.size(); }
  [[nodiscard]] std::size_t edge_count() const { return edge_count_; }
  [[nodiscard]] const Eigen::Vector3d& position(VertexId v) const { return position_[static_cast<std::size_t>(v)]; }
  [[nodiscard]] VertexKind kind(VertexId v) const { return kind_[static_cast<std::size_t>(v)]; }
  /// The first viewpoint index of a viewpoint vertex, -1 for the others.
  [[nodiscard]] std::int32_t viewpoint(VertexId v) const { return viewpoint_[static_cast<std::size_t>(v)]; }
  [[nodiscard]] std::span<const GraphEdge> edges(VertexId v) const { return adjacency_[static_cast<std::size_t>(v)]; }
  /// Viewpoints sharing one position (several headings) share one vertex: viewpoint i's vertex.
  void set_vertex_of_viewpoint(std::int32_t viewpoint, VertexId v);
  [[nodiscard]] VertexId vertex_of_viewpoint(std::int32_t viewpoint) const {
    return vertex_of_viewpoint_[static_cast<std::size_t>(viewpoint)];
  }
  [[nodiscard]] std::size_t viewpoint_count() const { return vertex_of_viewpoint_.size(); }

 private:
  std::vector<Eigen::Vector3d> position_;
  std::vector<VertexKind> kind_;
  std::vector<std::int32_t> viewpoint_;
  std::vector<VertexId> vertex_of_viewpoint_;
  std::vector<std::vector<GraphEdge>> adjacency_;  // never shrunk: inner vectors keep their capacity
  std::size_t edge_count_ = 0;
};

/// Union–find with path halving and union by size (Tarjan 1975), plus a per-component count of "marked"
/// members (GVI marks the viewpoints, so "one component holds every viewpoint" is one comparison).
class Components {
 public:
  /// n singletons, none marked.
  void reset(std::size_t n);
  /// Appends a singleton; returns its id (== previous size()).
  std::int32_t add(bool marked);
  void mark(std::int32_t v);
  [[nodiscard]] std::int32_t find(std::int32_t v);
  /// Joins the components of a and b; true if they were different.
  bool unite(std::int32_t a, std::int32_t b);
  /// Marked members in v's component.
  [[nodiscard]] std::int32_t marked_in(std::int32_t v) { return marked_[static_cast<std::size_t>(find(v))]; }
  [[nodiscard]] std::size_t size() const { return parent_.size(); }

 private:
  std::vector<std::int32_t> parent_;
  std::vector<std::int32_t> size_;
  std::vector<std::int32_t> marked_;
};

/// Single-source Dijkstra on an InspectionGraph with a binary heap (its storage is kept between calls).
class ShortestPaths {
 public:
  /// Distances (m) and predecessors from `source` to every vertex; unreachable vertices get +inf and
  /// kNoVertex. O((V + E) log V).
  void run(const InspectionGraph& graph, VertexId source);

  [[nodiscard]] VertexId source() const { return source_; }
  [[nodiscard]] double distance_m(VertexId v) const { return distance_[static_cast<std::size_t>(v)]; }
  [[nodiscard]] VertexId predecessor(VertexId v) const { return predecessor_[static_cast<std::size_t>(v)]; }
  [[nodiscard]] std::span<const double> distances_m() const { return distance_; }
  [[nodiscard]] std::span<const VertexId> predecessors() const { return predecessor_; }
  /// Appends the vertices of the shortest path source → target (both included) to `out`; nothing when
  /// `target` is unreachable. Returns false then.
  bool append_path(VertexId target, std::vector<VertexId>& out) const;

 private:
  struct HeapEntry {
    double distance_m;
    VertexId vertex;
  };
  VertexId source_ = kNoVertex;
  std::vector<double> distance_;
  std::vector<VertexId> predecessor_;
  std::vector<HeapEntry> heap_;
};

}  // namespace ballast::mission
