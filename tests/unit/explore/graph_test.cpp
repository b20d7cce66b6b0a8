// Graph storage and Dijkstra's shortest-path tree on small graphs with known answers.
#include "mission/explore/graph.hpp"

#include <array>
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "support/alloc_counter.hpp"

namespace ballast::mission {
namespace {

/// A square 0–1–2–3 with a long diagonal 0–2 and a pendant vertex 4 off vertex 2.
Graph square_graph() {
  Graph g(8, 4);
  g.add_vertex({0, 0, 0});
  g.add_vertex({1, 0, 0});
  g.add_vertex({1, 1, 0});
  g.add_vertex({0, 1, 0});
  g.add_vertex({2, 1, 0});
  EXPECT_TRUE(g.add_edge(0, 1, 1.0));
  EXPECT_TRUE(g.add_edge(1, 2, 1.0));
  EXPECT_TRUE(g.add_edge(2, 3, 1.0));
  EXPECT_TRUE(g.add_edge(3, 0, 1.0));
  EXPECT_TRUE(g.add_edge(0, 2, 2.5));  // longer than going round
  EXPECT_TRUE(g.add_edge(2, 4, 1.0));
  return g;
}

TEST(Graph, RefusesSelfLoopsDuplicatesAndFullRows) {
  Graph g(4, 2);
  for (int i = 0; i < 4; ++i) g.add_vertex({static_cast<double>(i), 0, 0});
  EXPECT_FALSE(g.add_edge(1, 1, 0.0));
  EXPECT_TRUE(g.add_edge(0, 1, 1.0));
  EXPECT_FALSE(g.add_edge(1, 0, 1.0));  // undirected: the same edge
  EXPECT_TRUE(g.add_edge(0, 2, 2.0));
  EXPECT_FALSE(g.add_edge(0, 3, 3.0));  // vertex 0 has no slot left
  EXPECT_EQ(g.edge_count(), 2U);
  EXPECT_EQ(g.add_vertex({9, 9, 9}), kNoVertex);  // full
  EXPECT_TRUE(g.remove_edge(2, 0));
  EXPECT_FALSE(g.has_edge(0, 2));
  EXPECT_EQ(g.edge_count(), 1U);
  EXPECT_TRUE(g.add_edge(0, 3, 3.0));  // the slot is free again
}

TEST(Graph, NearestTakesTheLowestIdAmongEquals) {
  Graph g(4, 1);
  g.add_vertex({1, 0, 0});
  g.add_vertex({-1, 0, 0});
  g.add_vertex({0, 3, 0});
  EXPECT_EQ(g.nearest({0, 0, 0}), 0);
  EXPECT_EQ(g.nearest({-0.9, 0, 0}), 1);
  EXPECT_EQ(g.nearest({0, 2, 0}), 2);
  EXPECT_EQ(Graph(2, 1).nearest({0, 0, 0}), kNoVertex);
}

TEST(Dijkstra, FindsShortestDistancesAndParentsOnASquare) {
  const Graph g = square_graph();
  ShortestPathTree t(8, 4);
  t.run(g, 0);
  EXPECT_DOUBLE_EQ(t.distance_m(0), 0.0);
  EXPECT_DOUBLE_EQ(t.distance_m(1), 1.0);
  EXPECT_DOUBLE_EQ(t.distance_m(2), 2.0);  // round the square, not the 2.5 m diagonal
  EXPECT_DOUBLE_EQ(t.distance_m(3), 1.0);
  EXPECT_DOUBLE_EQ(t.distance_m(4), 3.0);
  // Two shortest paths to 2 (via 1 and via 3): the tie goes to the vertex settled first, the lower id.
  EXPECT_EQ(t.parent(2), 1);
  std::array<VertexId, 8> path{};
  ASSERT_EQ(t.path_to(4, path), 4U);
  EXPECT_EQ(path[0], 0);
  EXPECT_EQ(path[1], 1);
  EXPECT_EQ(path[2], 2);
  EXPECT_EQ(path[3], 4);
}

TEST(Dijkstra, LeavesDisconnectedVerticesUnreached) {
  Graph g = square_graph();
  g.add_vertex({5, 5, 5});
  ShortestPathTree t(8, 4);
  t.run(g, 0);
  EXPECT_FALSE(t.reached(5));
  EXPECT_TRUE(std::isinf(t.distance_m(5)));
  std::array<VertexId, 4> path{};
  EXPECT_EQ(t.path_to(5, path), 0U);
}

TEST(Dijkstra, MultiSourceSeedsStartWithTheirOwnDistance) {
  const Graph g = square_graph();
  ShortestPathTree t(8, 4);
  // A robot between vertices 2 and 4: 0.3 m to 4 and 0.9 m to 2.
  const std::array<DijkstraSeed, 2> seeds{{{4, 0.3}, {2, 0.9}}};
  t.run(g, seeds);
  EXPECT_DOUBLE_EQ(t.distance_m(4), 0.3);
  EXPECT_DOUBLE_EQ(t.distance_m(2), 0.9);  // 0.3 + 1.0 via 4 is longer than its own seed
  EXPECT_DOUBLE_EQ(t.distance_m(0), 0.9 + 2.0);
  EXPECT_EQ(t.parent(4), kNoVertex);
  EXPECT_EQ(t.parent(2), kNoVertex);
}

TEST(Dijkstra, PathLongerThanTheOutputReportsItsLength) {
  const Graph g = square_graph();
  ShortestPathTree t(8, 4);
  t.run(g, 0);
  std::array<VertexId, 2> out{};
  EXPECT_EQ(t.path_to(4, out), 4U);  // the caller sees it did not fit
}

TEST(Dijkstra, RunDoesNotAllocate) {
  const Graph g = square_graph();
  ShortestPathTree t(8, 4);
  t.run(g, 0);
  const test::AllocationWindow window;
  for (int i = 0; i < 100; ++i) t.run(g, static_cast<VertexId>(i % 5));
  EXPECT_EQ(window.allocations(), 0U);
}

}  // namespace
}  // namespace ballast::mission
