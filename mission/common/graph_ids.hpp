#pragma once
// Vertex ids and edges shared by the planners' graphs (VE's local and global graphs, GVI's inspection
// graph), so that both can be used in one program.
#include <cstdint>

namespace ballast::mission {

using VertexId = std::int32_t;
inline constexpr VertexId kNoVertex = -1;

struct GraphEdge {
  VertexId to = kNoVertex;
  double length_m = 0.0;
};

}  // namespace ballast::mission
