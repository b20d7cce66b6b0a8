#include "mission/inspect/inspection_graph.hpp"

#include <algorithm>
#include <cassert>
#include <limits>

namespace ballast::mission {

// ---- InspectionGraph ------------------------------------------------------------------------------------

void InspectionGraph::clear() {
  position_.clear();
  kind_.clear();
  viewpoint_.clear();
  vertex_of_viewpoint_.clear();
  for (auto& list : adjacency_) list.clear();
  edge_count_ = 0;
}

void InspectionGraph::reserve(std::size_t vertices) {
  position_.reserve(vertices);
  kind_.reserve(vertices);
  viewpoint_.reserve(vertices);
  if (adjacency_.size() < vertices) adjacency_.reserve(vertices);
}

VertexId InspectionGraph::add_vertex(const Eigen::Vector3d& position_enu_m, VertexKind kind, std::int32_t viewpoint) {
  const auto id = static_cast<VertexId>(position_.size());
  position_.push_back(position_enu_m);
  kind_.push_back(kind);
  viewpoint_.push_back(kind == VertexKind::kViewpoint ? viewpoint : -1);
  // adjacency_ only grows: lists beyond the vertex count are kept (cleared) for the next plan.
  if (adjacency_.size() < position_.size()) adjacency_.emplace_back();
  return id;
}

void InspectionGraph::set_vertex_of_viewpoint(std::int32_t viewpoint, VertexId v) {
  const auto i = static_cast<std::size_t>(viewpoint);
  if (vertex_of_viewpoint_.size() <= i) vertex_of_viewpoint_.resize(i + 1, kNoVertex);
  vertex_of_viewpoint_[i] = v;
}

void InspectionGraph::add_edge(VertexId a, VertexId b) {
  assert(a != b && a >= 0 && b >= 0 && static_cast<std::size_t>(std::max(a, b)) < position_.size());
  const double length_m = (position(a) - position(b)).norm();
  adjacency_[static_cast<std::size_t>(a)].push_back({b, length_m});
  adjacency_[static_cast<std::size_t>(b)].push_back({a, length_m});
  ++edge_count_;
}

// ---- Components -----------------------------------------------------------------------------------------

void Components::reset(std::size_t n) {
  parent_.resize(n);
  size_.assign(n, 1);
  marked_.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) parent_[i] = static_cast<std::int32_t>(i);
}

std::int32_t Components::add(bool marked) {
  const auto id = static_cast<std::int32_t>(parent_.size());
  parent_.push_back(id);
  size_.push_back(1);
  marked_.push_back(marked ? 1 : 0);
  return id;
}

void Components::mark(std::int32_t v) { ++marked_[static_cast<std::size_t>(find(v))]; }

std::int32_t Components::find(std::int32_t v) {
  auto i = static_cast<std::size_t>(v);
  while (parent_[i] != static_cast<std::int32_t>(i)) {
    parent_[i] = parent_[static_cast<std::size_t>(parent_[i])];  // path halving
    i = static_cast<std::size_t>(parent_[i]);
  }
  return static_cast<std::int32_t>(i);
}

bool Components::unite(std::int32_t a, std::int32_t b) {
  auto ra = static_cast<std::size_t>(find(a));
  auto rb = static_cast<std::size_t>(find(b));
  if (ra == rb) return false;
  if (size_[ra] < size_[rb]) std::swap(ra, rb);
  parent_[rb] = static_cast<std::int32_t>(ra);
  size_[ra] += size_[rb];
  marked_[ra] += marked_[rb];
  return true;
}

// ---- ShortestPaths --------------------------------------------------------------------------------------

void ShortestPaths::run(const InspectionGraph& graph, VertexId source) {
  const std::size_t n = graph.vertex_count();
  source_ = source;
  distance_.assign(n, std::numeric_limits<double>::infinity());
  predecessor_.assign(n, kNoVertex);
  heap_.clear();
  if (source < 0 || static_cast<std::size_t>(source) >= n) return;
  // Min-heap on distance; ties broken by vertex id so the tree does not depend on heap internals.
  const auto later = [](const HeapEntry& a, const HeapEntry& b) {
    return a.distance_m > b.distance_m || (a.distance_m == b.distance_m && a.vertex > b.vertex);
  };
  distance_[static_cast<std::size_t>(source)] = 0.0;
  heap_.push_back({0.0, source});
  while (!heap_.empty()) {
    std::pop_heap(heap_.begin(), heap_.end(), later);
    const HeapEntry top = heap_.back();
    heap_.pop_back();
    if (top.distance_m > distance_[static_cast<std::size_t>(top.vertex)]) continue;  // stale entry
    for (const GraphEdge& e : graph.edges(top.vertex)) {
      const double d = top.distance_m + e.length_m;
      auto& best = distance_[static_cast<std::size_t>(e.to)];
      if (d < best) {
        best = d;
        predecessor_[static_cast<std::size_t>(e.to)] = top.vertex;
        heap_.push_back({d, e.to});
        std::push_heap(heap_.begin(), heap_.end(), later);
      }
    }
  }
}

bool ShortestPaths::append_path(VertexId target, std::vector<VertexId>& out) const {
  if (target < 0 || static_cast<std::size_t>(target) >= distance_.size()) return false;
  if (distance_[static_cast<std::size_t>(target)] == std::numeric_limits<double>::infinity()) return false;
  const std::size_t first = out.size();
  for (VertexId v = target; v != kNoVertex; v = predecessor_[static_cast<std::size_t>(v)]) out.push_back(v);
  std::reverse(out.begin() + static_cast<std::ptrdiff_t>(first), out.end());
  return true;
}

}  // namespace ballast::mission
