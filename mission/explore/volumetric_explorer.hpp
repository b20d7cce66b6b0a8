#pragma once
// VE — volumetric exploration of one compartment (DESIGN §1 mode 1; the local stage of GBPlanner: Dang et al.,
// "Graph-based subterranean exploration path planning using aerial and legged robots", JFR 2020, §4).
// docs/planning.md "Volumetric exploration (VE)" explains the algorithm, every parameter and what changed from
// GBPlanner.
//
// One iteration = one call to iterate(), bounded by vertex/sample counts (and an optional time budget):
//   1. the robot box at the start must be free; if it only touches unknown voxels they are set free (the robot
//      is there, so that space is free — GBPlanner clears the robot's box the same way); if only its margin
//      touches an occupied voxel (tracking error), the edges out of the start are checked with the bare box;
//   2. a random geometric graph G_L (RRG) in the sampling box: the compartment prior inflated by a margin,
//      clipped to the map (robot box inside it) and the flight-height cap; every vertex and edge is
//      collision-free for the robot box with unknown = not free. The checks run on a NotFreeTable built over the
//      sampling box (not_free_table.hpp: O(1), the map's answers), and samples are drawn only where a free robot
//      box can be centred (inside the box of free voxels shrunk by the half extents);
//   3. Dijkstra from the robot's vertex;
//   4. VolumeGain Γ_VE per vertex: the unique unknown voxels inside the (inflated) compartment box that the gain
//      LiDAR model would see from it (the map's query, map::volume_gain); vertices closer than
//      gain_cluster_radius_m to an evaluated vertex share its gain;
//   5. Λ_VE for the shortest path to every vertex (path_ops.hpp: exploration_gain, direction_similarity);
//   6. the best path, truncated to max_path_length_m, shortcut and corner-smoothed (free segments only), with yaw
//      along the path.
// "Explored" when no vertex has Γ_VE > min_gain_m3 (in voxels: min_gain_m3 / r³).
//
// Deterministic: the samples come from a counter-based generator seeded with (seed, iteration index), so the
// same map, request and iteration index give the same path, bit for bit. The optional time budget only cuts the
// sampling short (reported in the statistics); when it is not hit the result does not depend on it.
// Allocation-free after construction (proved in tests/unit/explore with AllocationWindow).
#include <cstdint>
#include <functional>
#include <limits>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "core/geometry.hpp"
#include "core/result.hpp"
#include "core/time.hpp"
#include "mission/explore/graph.hpp"
#include "mission/explore/not_free_table.hpp"
#include "mission/guidance/path.hpp"
#include "mission/map/queries.hpp"
#include "mission/map/sensor_models.hpp"
#include "mission/map/voxel_map.hpp"

namespace ballast::mission {

/// Parameters of one VE iteration. Defaults: GBPlanner's aerial configuration where it has one (ζ, μ, edge
/// lengths, vertex bound), else chosen for a 4 × 3.5 × 3 m compartment (docs/planning.md has the reasons).
struct VeConfig {
  // ── local graph G_L ──
  std::size_t max_vertices = 400;      ///< [2, 10000]: vertex bound of G_L (GBPlanner: ≤ 700)
  std::size_t max_neighbours = 24;     ///< [1, 64]: edge slots per vertex (a vertex with none left takes no new edge)
  std::size_t max_connections = 6;     ///< [0, max_neighbours): RRG links of a new vertex besides its steering edge
  std::size_t max_samples = 15000;     ///< ≥ 1: random samples drawn per iteration (accepted or not)
  double min_edge_length_m = 0.2;      ///< [0, max_edge_length_m): samples closer to the graph are dropped
  double max_edge_length_m = 1.5;      ///< > 0: samples farther are pulled to this distance (RRT steering)
  std::size_t extension_attempts = 2;  ///< ≥ 0: a blocked step is halved this often before the sample is dropped
  double connection_radius_m = 1.5;    ///< > 0: a new vertex is joined to every vertex this close (RRG)
  double sampling_margin_m = 0.5;      ///< ≥ 0: sampling box = compartment prior inflated by this
  /// ≥ 0: counts of the not-free table (not_free_table.hpp) built over the sampling box each iteration for O(1)
  /// robot-box checks (4 B each; a 6 × 5 × 4.5 m box at 0.05 m needs ≈ 1.1 M). 0, or a box too large for it: the
  /// map's own checks, with the same answers.
  std::size_t max_table_entries = 4'000'000;
  // ── volume gain ──
  double gain_margin_m = 0.3;            ///< ≥ 0: gain counts unknown voxels in the prior inflated by this
  double gain_cluster_radius_m = 0.5;    ///< ≥ 0: vertices this close to an evaluated vertex share its gain
  double min_gain_m3 = 0.05;             ///< ≥ 0: Γ_VE,min as a volume; "explored" when no vertex has more
  std::size_t max_gain_voxels = 200000;  ///< > 0: capacity of the unique-voxel set of one gain query
  // ── exploration gain Λ_VE ──
  double zeta = 0.1;         ///< ≥ 0: weight of the direction similarity Z (GBPlanner aerial: 0.1)
  double mu_per_m = 0.04;    ///< ≥ 0: decay of a vertex's gain with its distance along the path (GBPlanner 0.04)
  double dtw_step_m = 0.25;  ///< > 0: resampling step of σ and σ_e for DTW
  std::size_t max_dtw_samples = 64;  ///< ≥ 2: longest resampled path (longer paths are resampled coarser)
  // ── the path handed to guidance ──
  double max_path_length_m = 3.0;        ///< > 0: the chosen path is cut at this length (replanned after)
  double smoothing_cut_fraction = 0.25;  ///< [0, 0.5]: corner cutting of the smoothing pass; 0 = no smoothing
  std::size_t max_path_vertices = 128;   ///< ≥ 2: longest shortest path considered (vertices)
  // ── run ──
  std::uint64_t seed = 1;     ///< sampling seed (combined with the iteration index)
  TimeNs time_budget_ns = 0;  ///< > 0: stop sampling when exceeded (0 = none); see the header comment
  /// Clock for the time budget (ns); empty = std::chrono::steady_clock. Inject a virtual clock for lockstep runs.
  std::function<TimeNs()> now_ns;
};

/// "explore.<field> must be …, got …" for the first bad field; ok otherwise.
Status validate(const VeConfig& config);

/// What the planner is told each iteration.
struct VeRequest {
  Pose robot_pose_world;        ///< body pose (ENU); the start of G_L is its position
  map::Aabb compartment_world;  ///< the blueprint prior of the compartment being explored
  double max_height_m = std::numeric_limits<double>::infinity();  ///< flight-height cap on the robot centre z
  /// Current exploration direction (e.g. the direction of the last path flown); zero = none (Z = 0).
  Eigen::Vector3d exploration_direction_world = Eigen::Vector3d::Zero();
  std::uint64_t iteration = 0;  ///< seeds the sampler together with VeConfig::seed
  /// Γ_VE,min of this request as a volume (m³): < 0 (the default) takes VeConfig::min_gain_m3. The mission
  /// lowers it for its first look inside a compartment its neighbours' scans have mostly mapped already.
  double min_gain_m3 = -1.0;
};

enum class VeStatus : std::uint8_t {
  kPath,              ///< path() holds the best path
  kExplored,          ///< no vertex has Γ_VE > Γ_VE,min: the compartment is explored
  kNoFeasibleSample,  ///< no collision-free vertex could be added to the start: nothing to plan on
  kStartInCollision,  ///< the robot box at the start overlaps an occupied voxel
  kStartOutsideMap,   ///< the robot box at the start is not inside the map
  kInvalidRequest,    ///< non-finite pose or an invalid compartment box
};
const char* to_string(VeStatus status);

struct VeStats {
  std::size_t vertices = 0;
  std::size_t edges = 0;
  std::size_t samples = 0;              ///< drawn
  std::size_t rejected_sample_box = 0;  ///< the sample's own robot box not free (checked first, before steering)
  std::size_t rejected_near = 0;        ///< closer than min_edge_length_m to the graph
  std::size_t rejected_collision = 0;   ///< steered vertex box or steering edge not free
  std::size_t rejected_full = 0;        ///< the nearest vertex had no free edge slot
  std::size_t gain_queries = 0;         ///< volume-gain queries (≤ vertices; fewer with clustering)
  std::size_t gain_overflows = 0;       ///< queries whose voxel set overflowed max_gain_voxels (gain is a lower bound)
  double max_vertex_gain_voxels = 0.0;  ///< largest Γ_VE of the iteration
  double best_exploration_gain = 0.0;   ///< Λ_VE of the chosen path
  VertexId best_vertex = kNoVertex;
  bool start_cleared = false;  ///< the start box held unknown voxels and was set free
  /// The robot stood closer than its margin to a surface: edges out of the start were checked with the bare box.
  bool start_within_margin = false;
  bool budget_hit = false;   ///< the time budget cut sampling short
  bool table_built = false;  ///< the not-free table covered the sampling box (else the map's checks were used)
  /// Volume samples were drawn from: the sampling box ∩ where a free robot box can be centred (m³).
  double draw_volume_m3 = 0.0;
};

class VolumetricExplorer {
 public:
  /// Sizes every buffer for `map`'s lattice. Fails on a bad configuration.
  static Result<VolumetricExplorer> create(const VeConfig& config, const map::VoxelMap& map, const map::RobotBox& robot,
                                           const map::LidarRays& gain_rays, const Pose& body_to_lidar);

  /// One VE iteration (see the header comment). `map` is written only to clear unknown voxels under the robot
  /// box at the start (stats().start_cleared). Precondition: `map` has the lattice given to create().
  VeStatus iterate(map::VoxelMap& map, const VeRequest& request);

  /// The path of the last kPath iteration (robot position first, then the waypoints; yaw along the path, a stop at
  /// the end); empty after any other outcome.
  [[nodiscard]] const Path& path() const { return path_; }
  [[nodiscard]] const VeStats& stats() const { return stats_; }
  /// G_L of the last iteration, its shortest-path tree and the per-vertex gains Γ_VE (voxels).
  [[nodiscard]] const Graph& graph() const { return graph_; }
  [[nodiscard]] const ShortestPathTree& tree() const { return tree_; }
  [[nodiscard]] std::span<const double> vertex_gains() const { return {gains_.data(), graph_.size()}; }
  /// Λ_VE of the path to each vertex of the last iteration (0 for the root and unreached vertices).
  [[nodiscard]] std::span<const double> exploration_gains() const { return {scores_.data(), graph_.size()}; }
  /// The boxes of the last iteration: where vertices were sampled and where unknown voxels counted as gain.
  [[nodiscard]] const map::Aabb& sampling_box() const { return sampling_box_; }
  [[nodiscard]] const map::IndexBox& gain_region() const { return gain_region_; }
  [[nodiscard]] const VeConfig& config() const { return config_; }
  [[nodiscard]] const map::RobotBox& robot() const { return robot_; }

  /// Γ_VE of one vertex position (voxels), as iterate() computes it (exposed for tests and the benchmark).
  std::size_t vertex_gain(const map::VoxelMap& map, const Eigen::Vector3d& vertex_world_m, const map::IndexBox& region);

 private:
  VolumetricExplorer() = default;
  VeStatus build_graph(const map::VoxelMap& map, const VeRequest& request);
  void compute_gains(const map::VoxelMap& map);
  void score_paths(const VeRequest& request);
  void make_path(const map::VoxelMap& map, VertexId best);
  bool over_budget(TimeNs start_ns) const;
  /// The box an edge from vertex `from` is checked with: the bare box out of a start within the margin.
  [[nodiscard]] const map::RobotBox& edge_robot(VertexId from) const {
    return from == 0 && stats_.start_within_margin ? bare_robot_ : robot_;
  }

  VeConfig config_;
  map::RobotBox robot_;
  map::RobotBox bare_robot_;  // robot_ without its margin
  const map::LidarRays* gain_rays_ = nullptr;
  Pose body_to_lidar_;
  double voxel_volume_m3_ = 0.0;

  Graph graph_;
  ShortestPathTree tree_;
  NotFreeTable table_;
  map::VoxelSet gain_set_;
  std::vector<double> gains_;
  std::vector<double> scores_;
  std::vector<VertexId> cluster_reps_;  // vertices whose gain was computed, in order
  struct Near {
    double distance_sq;
    VertexId vertex;
  };
  std::vector<Near> near_;  // RRG neighbour candidates of a new vertex
  std::vector<VertexId> path_ids_;
  std::vector<Eigen::Vector3d> poly_a_, poly_b_;
  std::vector<Eigen::Vector3d> dtw_points_;
  std::vector<double> dtw_scratch_;
  std::vector<double> path_gains_, path_dist_;
  Path path_;
  VeStats stats_;
  map::Aabb sampling_box_;
  map::IndexBox gain_region_;
};

/// Sets free every unknown voxel the robot box at `center_world_m` overlaps (known voxels are left alone).
/// Returns the number of voxels changed. GBPlanner's way out of "the start is in unknown space".
std::size_t clear_unknown_robot_box(map::VoxelMap& map, const Eigen::Vector3d& center_world_m,
                                    const map::RobotBox& robot);

}  // namespace ballast::mission
