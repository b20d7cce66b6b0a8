#pragma once
// The global graph G_G (DESIGN §1 modes 3–4; GBPlanner's global planner, Dang et al. JFR 2020 §5): built as the
// mission goes from the robot's poses (sub-sampled every pose_spacing_m) and the local paths it flew; every edge
// is a straight segment that was free for the robot box (unknown = not free) when it was added, and the edges of
// a route are checked again against the current map before the route is returned (an edge that is no longer free
// is removed and the route searched again). Queries: shortest route from the robot to a point, to a compartment
// (its centre, or the free point nearest to it that the graph reaches), and home (the first vertex: the start of
// the first compartment).
//
// Battery-aware homing (homing_check): at each planning cycle, the time to fly home along G_G at the nominal
// speed against the remaining endurance minus a margin.
//
// Sized once by create(); adding vertices and planning routes never allocate (the route is written into storage
// reserved for max_route_vertices).
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "core/result.hpp"
#include "mission/explore/graph.hpp"
#include "mission/guidance/path.hpp"
#include "mission/map/queries.hpp"
#include "mission/map/voxel_map.hpp"

namespace ballast::mission {

struct GlobalGraphConfig {
  std::size_t max_vertices = 4096;           ///< [1, 100000]: vertex bound (0.5 m spacing: ≈ 2 km of flight)
  std::size_t max_neighbours = 16;           ///< [1, 64]: edge slots per vertex
  double pose_spacing_m = 0.5;               ///< > 0: a pose or path point becomes a vertex this far from the last one
  double connection_radius_m = 1.5;          ///< > 0: a new vertex is joined to the vertices this close (free edges)
  double endpoint_radius_m = 4.0;            ///< > 0: the robot and a target are joined to vertices this close
  std::size_t max_endpoint_links = 24;       ///< ≥ 1: nearest vertices tried when joining an endpoint
  double target_search_step_m = 0.25;        ///< > 0: lattice step of the free-point search in a compartment box
  std::size_t max_target_candidates = 4096;  ///< ≥ 1: lattice points considered (the step grows to fit)
  std::size_t max_free_targets_tried = 64;   ///< ≥ 1: free lattice points tried for a link before giving up
  std::size_t max_route_vertices = 2048;     ///< ≥ 2: longest route (vertices)
  std::size_t max_revalidations = 8;         ///< ≥ 0: edge removals and re-searches per query
  /// ≥ 0: the robot's links that are free only for the bare box (no margin) join a search this much longer (m).
  double bare_link_penalty_m = 8.0;
  /// m, ≥ 0: a link out of the robot free only for the bare box must be free for the box with its margin beyond
  /// this far from the robot (the way out of a tight spot). Only when no route is found so: with half the margin
  /// beyond (half_margin_routes), and then, the last resort, free for the bare box all along (whole_bare_routes).
  /// An exp3 run's way home took a 2 m bare link across a web frame's opening and passed its edge at 0.023 m
  /// (session 21). 0 = any bare link at once, as before session 21 (a measure).
  double bare_link_reach_m = 0.3;
};

Status validate(const GlobalGraphConfig& config);

enum class RouteStatus : std::uint8_t {
  kOk,               ///< route() holds the route
  kEmptyGraph,       ///< nothing added yet
  kStartNotLinked,   ///< no free straight segment from the robot to a vertex within endpoint_radius_m
  kTargetNotLinked,  ///< no free straight segment from the target to a vertex the robot reaches
  kNoFreeTarget,     ///< plan_to_box: no point of the box is free for the robot box
  kTooLong,          ///< the route has more than max_route_vertices vertices
  kEdgesStale,       ///< each of max_revalidations + 1 routes found crossed edges today's map blocks
};
const char* to_string(RouteStatus status);

class GlobalGraph {
 public:
  static Result<GlobalGraph> create(const GlobalGraphConfig& config, const map::RobotBox& robot);

  /// Adds `position` as a vertex when it is at least pose_spacing_m from the last vertex added (the first call
  /// always adds it: that vertex is home), joined to the previous vertex and to every vertex within
  /// connection_radius_m by free straight segments. Returns the new vertex, or kNoVertex when nothing was added
  /// (too close, graph full, or the robot box there is not free).
  VertexId add_position(const map::VoxelMap& map, const Eigen::Vector3d& position_world_m);
  /// Adds a flown path: its waypoints and points every pose_spacing_m along its segments (add_position each).
  /// Returns the number of vertices added.
  std::size_t add_path(const map::VoxelMap& map, std::span<const Waypoint> path);

  /// Shortest route from `from` to `target` over G_G (both joined to it by free straight segments; a free
  /// direct segment within endpoint_radius_m is a route too). Segments out of `from` free only for the bare box join
  /// the search at bare_link_penalty_m more (the robot stands within its margin of a surface after a tracking
  /// error) when they keep the margin beyond bare_link_reach_m; only when no route exists so, segments free for
  /// the bare box all along; everything else keeps the margin. On kOk, route() starts at `from` and ends at
  /// `target`, shortcut where straight segments are free.
  RouteStatus plan_to_point(const map::VoxelMap& map, const Eigen::Vector3d& from_world_m,
                            const Eigen::Vector3d& target_world_m);
  /// Route home (the first vertex).
  RouteStatus plan_home(const map::VoxelMap& map, const Eigen::Vector3d& from_world_m);
  /// Route into a box (e.g. a compartment's blueprint prior): to its centre when that is free and linked, else
  /// to the free lattice point of the box nearest to the centre that links to G_G (the box is clipped to the
  /// height cap `max_height_m`).
  RouteStatus plan_to_box(const map::VoxelMap& map, const Eigen::Vector3d& from_world_m, const map::Aabb& box_world,
                          double max_height_m = std::numeric_limits<double>::infinity());
  /// Length of the shortest route home (m); +inf when there is none.
  double distance_home_m(const map::VoxelMap& map, const Eigen::Vector3d& from_world_m);

  /// The route of the last kOk query: waypoints with yaw along the path and a stop at the end.
  [[nodiscard]] const Path& route() const { return route_; }
  [[nodiscard]] double route_length_m() const { return route_length_m_; }
  [[nodiscard]] const Graph& graph() const { return graph_; }
  [[nodiscard]] bool has_home() const { return !graph_.empty(); }
  [[nodiscard]] const Eigen::Vector3d& home() const { return graph_.position(0); }
  /// Queries (plan_to_point, plan_to_box, plan_home, distance_home_m: routes planned, flown or not) answered only
  /// with links that keep half the margin beyond bare_link_reach_m, and only with links free for the bare box all
  /// along (the last resort).
  [[nodiscard]] std::size_t half_margin_routes() const { return half_margin_routes_; }
  [[nodiscard]] std::size_t whole_bare_routes() const { return whole_bare_routes_; }
  /// Edges removed because they were no longer free when a route used them.
  [[nodiscard]] std::size_t edges_invalidated() const { return edges_invalidated_; }
  [[nodiscard]] const GlobalGraphConfig& config() const { return config_; }

 private:
  GlobalGraph() = default;
  struct Link {
    double distance_m;
    VertexId vertex;
  };
  /// Free straight links from `p` to the nearest vertices (within endpoint_radius_m, up to max_endpoint_links),
  /// written to links_; returns their number. With `reached_only`, only vertices the last search reached.
  std::size_t link(const map::VoxelMap& map, const Eigen::Vector3d& p, bool reached_only);
  /// Runs the search from `from` (linking it); false when it links to nothing.
  bool search_from(const map::VoxelMap& map, const Eigen::Vector3d& from);
  /// The best vertex to finish at towards `target` (after search_from); kNoVertex if none links.
  VertexId best_exit(const map::VoxelMap& map, const Eigen::Vector3d& target, double* total_m);
  RouteStatus finish(const map::VoxelMap& map, const Eigen::Vector3d& from, const Eigen::Vector3d& target);
  /// `search` (point_route or box_route), again at bare_stage_ 1 and 2 while it fails (fallback_may_help) and
  /// link() held a bare link back.
  template <class Search>
  RouteStatus with_bare_fallbacks(Search&& search);
  /// plan_to_point's and plan_to_box's search at the current bare_stage_.
  RouteStatus point_route(const map::VoxelMap& map, const Eigen::Vector3d& from, const Eigen::Vector3d& target);
  RouteStatus box_route(const map::VoxelMap& map, const Eigen::Vector3d& from, const map::Aabb& box_world,
                        double max_height_m);
  /// The statuses after which the bare links' fallbacks are tried.
  static bool fallback_may_help(RouteStatus status);
  RouteStatus build_route(const map::VoxelMap& map, const Eigen::Vector3d& from, VertexId exit,
                          const Eigen::Vector3d& target);

  GlobalGraphConfig config_;
  map::RobotBox robot_;
  map::RobotBox bare_robot_;  // robot_ without its margin: links out of a start within the margin
  map::RobotBox half_margin_robot_;
  Graph graph_;
  ShortestPathTree tree_;
  VertexId last_added_ = kNoVertex;
  std::vector<Link> links_;
  std::vector<DijkstraSeed> seeds_;
  std::vector<Link> near_;
  std::vector<VertexId> ids_;
  std::vector<Eigen::Vector3d> poly_a_, poly_b_;
  std::vector<Link> candidates_;  // free-point search: (distance to the centre, lattice index)
  Path route_;
  double route_length_m_ = 0.0;
  std::size_t edges_invalidated_ = 0;
  std::size_t half_margin_routes_ = 0;
  std::size_t whole_bare_routes_ = 0;
  // link()'s bare links beyond bare_link_reach_m: 0 the margin, 1 half of it, 2 the bare box.
  int bare_stage_ = 0;
  bool bare_link_held_back_ = false;  // link() refused a bare link for want of this stage's margin beyond the reach
};

/// The return-home decision of one planning cycle.
struct HomingDecision {
  double time_home_s = 0.0;       ///< distance home / nominal speed (+inf without a route)
  double time_available_s = 0.0;  ///< remaining endurance − margin
  bool return_now = false;        ///< time_available_s < time_home_s
};

/// Battery-aware homing (DESIGN §1 mode 4): raise "return home now" when the remaining endurance minus
/// `margin_s` no longer covers the flight home at `nominal_speed_mps`. A missing route (+inf) raises it too.
/// Preconditions: nominal_speed_mps > 0.
HomingDecision homing_check(double distance_home_m, double nominal_speed_mps, double remaining_endurance_s,
                            double margin_s);

}  // namespace ballast::mission
