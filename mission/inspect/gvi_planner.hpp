#pragma once
// General visual inspection (GVI): the paper's Algorithm 1 (Dharmadhikari et al., ICAR 2023 — DESIGN §1, mode 2),
// one function per line so each can be tested on its own, and GviPlanner, which runs them in order:
//
//   1  generate_viewpoints  uniform 3-D grid in Bⁱ; robot box collision-free; ESDF distance in [δ_min, δ_max];
//                           yaw = ESDF gradient projected on xy, pointing to the nearest surface
//   2  build_graph          the robot's vertex and the viewpoints, joined within ρ by collision-free straight edges
//   3  extend_graph         uniform random samples in Bⁱ until one component holds every viewpoint (bounded);
//                           viewpoints left outside the robot's component are dropped and counted
//   4  compute_visual_gains per viewpoint, the unseen occupied V_C voxels of Bⁱ the camera sees within δ_max
//                           (map::visual_gain: frustum, occlusion-aware)
//   5–10 greedy_cover       lazy greedy set cover until every remaining gain < Γ_v,min (set_cover.hpp)
//   11                      the robot's vertex joins the selection
//   12 order_vertices       all-pairs Dijkstra among the selected; open-path TSP from the robot (mission/tsp,
//                           return cost 0, iteration budget so the order is reproducible)
//   13 compute_gvi_path     the shortest paths concatenated; viewpoints are stops with their yaw; optional
//                           shortcutting that keeps the edges' clearance and never skips a viewpoint
//
// Pure computation on a const map: no I/O, no threads, no clock (the TSP stops on its iteration budget; its
// time budget is only a safety net). Deterministic: same map, inputs and GviConfig::seed → the same plan,
// bit for bit. docs/planning.md "General visual inspection (GVI)" documents every parameter.
#include <array>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "core/geometry.hpp"
#include "core/result.hpp"
#include "core/time.hpp"
#include "mission/guidance/path.hpp"
#include "mission/guidance/path_follower.hpp"
#include "mission/inspect/inspection_graph.hpp"
#include "mission/inspect/set_cover.hpp"
#include "mission/inspect/tour_flight.hpp"
#include "mission/map/esdf.hpp"
#include "mission/map/grid.hpp"
#include "mission/map/queries.hpp"
#include "mission/map/sensor_models.hpp"
#include "mission/map/task_runner.hpp"
#include "mission/map/voxel_map.hpp"
#include "mission/tsp/cost_matrix.hpp"

namespace ballast::mission {

/// widen_corner_arcs on the corners that are viewpoints (the camera's position there is what the plan counted on).
enum class VisitArcs : std::uint8_t {
  kWiden,    ///< like every other corner: the arc passes up to the tolerance inside the viewpoint
  kThrough,  ///< the corner moved out along its bisector so the wider arc's middle is the viewpoint
  kKeep,     ///< guidance's own arc (within its tolerance of the viewpoint); only the corners between widened
  /// widened where the camera at the wider arc's middle (with the viewpoint's heading) still sees at least
  /// GviConfig::corner_arc_visit_share of what only that viewpoint sees (its own share of the cover), else kept
  kChecked,
};

struct GviConfig {
  // ── the box Bⁱ ──
  double box_margin_m = 0.3;  ///< ≥ 0: the compartment prior is enlarged by this on every side
  /// Cap on the robot centre's z (world, m): Bⁱ's top is clipped to it (DESIGN §1: 3 m in several trials).
  double max_height_m = std::numeric_limits<double>::infinity();
  // ── line 1: viewpoints ──
  double grid_spacing_m = 0.35;  ///< > 0: spacing of the uniform viewpoint grid
  double delta_min_m = 0.5;      ///< ≥ 0: nearest occupied voxel (ESDF) at least this far from a viewpoint
  double delta_max_m = 1.25;     ///< > δ_min: ... and at most this far; also the inspection distance δ_max
  /// [0, 1]: when the ESDF gradient's horizontal part is shorter than this (the nearest surface is the floor
  /// or the ceiling), the yaw points away from Bⁱ's centre instead (towards the nearer walls).
  double min_horizontal_gradient = 0.2;
  /// ≥ 1: headings per grid point: the ESDF one and yaws_per_point − 1 more evenly around it (1 = the paper).
  /// More headings see structure that does not face the nearest surface (webs, brackets, corners).
  std::int32_t yaws_per_point = 1;
  /// Adds, per xy column of the grid, a viewpoint at the highest and at the lowest height where line 1's
  /// rules hold (searched in `boundary_layer_step_m` steps), unless a grid point of that column is already
  /// within half a spacing of it. Why: with the camera's ±32° vertical field (Blackfly S, pitch 0) a ceiling
  /// plate is visible within δ_max only from less than δ_max·sin 32° ≈ 0.66 m below it, and the centred grid
  /// puts its top layer anywhere in the last spacing under the highest free height (same for the upper faces
  /// of floor structure).
  bool boundary_layers = false;
  double boundary_layer_step_m = 0.05;  ///< ≥ 0.001: search step of the boundary layers
  /// 0 or ≥ 0.0001: > 0 adds to the ceiling layer's walk the heights where the robot box's verdict on the map or
  /// δ_min changes (its top on a voxel face; δ_min under a voxel centre), and a ceiling-layer point found after a
  /// refused height is moved towards it by bisection until the two are this close: the highest point line 1 keeps,
  /// also in a window narrower than the step, not the step's lattice under it, which lies at an arbitrary offset
  /// from the ceiling (Bⁱ's top, from the prior). The floor layer keeps the step's points (its lowest point is not
  /// its best view: measured). 0 = the step's points only.
  double boundary_layer_refine_m = 0.0;
  /// With boundary_layers: also a ceiling layer on the columns half a spacing off the grid in x and y (the grid
  /// cells' centres), each point no lower than the highest point of the four columns around it.
  bool boundary_layer_staggered = false;
  /// ≥ 0: > 0 adds, when Bⁱ's top is the height cap (max_height_m clips it), a ring of viewpoints under the cap facing
  /// each wall of the prior square on: on lines parallel to the wall this far apart (from δ_min to δ_max from the
  /// prior's wall) and this far apart along it, each at the highest height within `cap_ring_depth_m` of Bⁱ's top that
  /// line 1 keeps (the ceiling layer's walk and refinement). Why: the top of a wall — a band above the cap, or the
  /// junction with a ceiling at the cap — is in view within δ_max only from just under the cap at about δ_max·cos 32°
  /// from it (a 10 cm window in distance for a band 0.6 m above the camera), and the grid's columns and their ESDF
  /// headings rarely land there square on. 0 = off.
  double cap_ring_spacing_m = 0.0;
  double cap_ring_depth_m = 0.5;  ///< > 0: how far under Bⁱ's top the ring's walk goes
  map::RobotBox robot;            ///< the robot's box plus margin, for vertices, edges and shortcuts
  Pose body_to_camera;            ///< camera mount in the body frame (FLU); holds the camera's fixed pitch
  // ── lines 2–3: graph ──
  double edge_range_m = 1.0;                  ///< > 0: ρ, longest straight edge
  std::int32_t max_extension_samples = 1500;  ///< ≥ 0: random samples extendGraph may draw
  std::uint64_t seed = 1;                     ///< extendGraph's samples and the TSP
  // ── line 4: gains ──
  /// [0, δ_max): gains count (and "already seen" means) within δ_max − this. The map judges distance at the
  /// voxel centre, the inspection at the surface itself: a voxel seen at δ_max from its centre holds surface
  /// up to half a voxel diagonal farther away. 0 = the paper.
  double gain_distance_margin_m = 0.0;
  /// true: an element of the gains is a face of a V_C voxel (map::visual_gain_faces), not the voxel: a web or
  /// a flange 10 mm thick lies inside one voxel and shows one face to each side, and seen from one side the
  /// voxel is not inspected on the other. Pair it with the coverage camera's side_range_m = δ_max − the margin
  /// above (what the map marks as seen per face). false = the paper (per voxel).
  bool gains_by_face = false;
  /// With gains per voxel: what "already seen" means (map::SeenRule). kSurface counts a voxel as seen when the
  /// camera saw the freed voxel in front of it looking towards it, as λ_C does: a later pass then plans for the
  /// surfaces still unseen, not for the back layer of a plate whose front the LiDAR cleared. kOwnMark = the paper.
  map::SeenRule gain_seen_rule = map::SeenRule::kOwnMark;
  // ── lines 5–10: greedy cover ──
  std::uint32_t min_gain_voxels = 4;  ///< Γ_v,min: stop when every remaining viewpoint adds fewer voxels
  // ── line 12: ordering ──
  /// ≥ 0: yaw rate the plan counts on (rad/s). > 0: the TSP orders by flight time, the cost of a pair being
  /// max(d / nominal_speed, |Δyaw| / yaw_rate) (the vehicle turns while it flies), and each leg's speed is
  /// capped so the turn to the next viewpoint's yaw ends before it is reached. Keep it below guidance's
  /// max_yaw_rate_radps (0.8): the vehicle's yaw lags its setpoint (PX4 MC_YAW_P 2.8 → ≈ 0.36 s).
  /// 0 = order by distance (the paper).
  double yaw_rate_radps = 0.0;
  double nominal_speed_mps = 1.0;  ///< > 0: guidance's cruise speed, for the flight-time cost
  /// ≥ 0, with yaw_rate_radps > 0: adds this × d / nominal_speed to each pair's flight-time cost. The max()
  /// alone is indifferent between a short leg with a large turn and a long leg with none; the real flight is
  /// not (corner slow-downs, braking before a capped leg), and a long detour costs battery.
  double order_distance_weight = 0.0;
  /// ≥ 0, with yaw_rate_radps > 0: guidance's along-path acceleration (m/s²). > 0: a leg's flying time is
  /// that of a rest-to-rest trapezoid (accelerate to nominal_speed, cruise, brake; a triangle when the leg is
  /// too short), not d / nominal_speed: viewpoints scattered in 3-D make a corner at nearly every one, and
  /// guidance brakes for corners, so short legs are flown stop-and-go (measured: ≈ 2× the d / v estimate).
  double order_accel_mps2 = 0.0;
  /// ≥ 0: sweeps of relocate_viewpoints after line 12 (0 = off): along the tour, each selected viewpoint is swapped
  /// for the candidate that sees every element only it sees with the shortest detour between its neighbours in the
  /// tour, or dropped when the others see all of it; then line 12 orders the result again. The greedy picks by gain
  /// alone; among the many grid points and headings that see a viewpoint's own share, it takes one anywhere.
  std::int32_t relocate_passes = 0;
  std::int64_t tsp_iterations = 2000;  ///< ≥ 0: perturbation rounds (binding: reproducible order)
  TimeNs tsp_time_ns = 5 * kNsPerS;    ///< > 0: safety limit on the solver's wall time
  /// ≥ 0, with yaw_rate_radps > 0 and viewpoints flown through: sweeps of refine_tour after the TSP, which
  /// reorders the viewpoints by the time `order_guidance` takes to fly the tour (corner speeds by the angle at
  /// each viewpoint, acceleration and braking; mission/inspect/tour_flight.hpp). 0 = the TSP's order as is.
  std::int32_t refine_order_passes = 0;
  std::int32_t refine_order_neighbours = 10;  ///< > 0: each node's nearest others tried by the refinement's moves
  /// The guidance that will fly the path (its speed, accelerations and corner arcs), for the refinement's model.
  GuidanceConfig order_guidance;
  // ── line 13: path ──
  bool shortcut = true;  ///< straighten each leg between viewpoints where the swept box stays free
  /// true: every viewpoint is a stop (reach position and yaw, dwell) — the paper. false: viewpoints are flown
  /// through at speed with their yaw already reached (yaw_rate_radps caps the leg's speed for that; guidance
  /// slows for corners): at 1 m/s and 10 camera frames/s a frame is taken within 5 cm of every viewpoint, and
  /// a stop costs ≈ 1 s of braking and accelerating. The first and the last viewpoint are always stops.
  bool stop_at_viewpoints = true;
  double viewpoint_dwell_s = 0.3;  ///< ≥ 0: hold at each stop (≥ one camera period, so a frame is taken there)
  /// ≥ 0: corner rounding of the flown-through path (round_gvi_corners): each corner that is not a stop is cut
  /// this far (at most a quarter of either segment) back along both of its segments, where the chord is free for
  /// `robot`, `corner_passes` times (Chaikin). Guidance brakes for a corner by its turn angle (cos^k), and a tour
  /// of viewpoints scattered in 3-D turns sharply at nearly every one; a cut corner is two turns of half the
  /// angle. The camera then passes within cut · cos(θ/2) of the viewpoint instead of through it. 0 = off.
  double corner_cut_m = 0.0;
  std::int32_t corner_passes = 2;  ///< [0, 4]: Chaikin passes of corner_cut_m, each on the previous result
  /// ≥ 0: widen_corner_arcs — each fly-through corner whose guidance arc (order_guidance's corner_blend_m) at this
  /// tolerance keeps `robot` free gets it as its Waypoint::blend_tolerance_m (else half of it, else the guidance's
  /// own). The planning box's margin holds the arc at guidance's 0.04 m, not a wider one: the arc bulges into the
  /// inside of the corner, where no leg was checked. A wider arc has a larger radius and is flown faster (√(a·R):
  /// at 0.04 m a right-angle corner of 0.3 m arcs is flown at 0.44 m/s at 2 m/s², at 0.15 m at 0.77 m/s). 0 = off.
  double corner_arc_tolerance_m = 0.0;
  /// With corner_arc_tolerance_m: what the viewpoints' own corners get (widen_corner_arcs' `visit_arcs`).
  VisitArcs corner_arc_visits = VisitArcs::kWiden;
  /// [0, 1], with kChecked: the share of a viewpoint's own elements the camera must still see from its wider arc.
  double corner_arc_visit_share = 0.95;
  /// ≥ 0: a corner is rounded only where `robot` is free this far beyond it, straight on and along the turn's
  /// bisector: the vehicle overshoots a corner it takes at speed (0.17 m measured in exp2); 0 = no check.
  double corner_overshoot_m = 0.2;
  // ── after line 12: what the flight between viewpoints sees ──
  /// true: the camera frames taken on the legs between viewpoints count too. The planned path is sampled every
  /// `path_sample_spacing_m` (the heading turning evenly from one viewpoint's to the next's along each leg, as
  /// the legs' yaw caps make it), and, weakest first (the greedy's last picks), a viewpoint is dropped when fewer
  /// than Γ_v,min of its elements are left that no other viewpoint and no leg but its own two sees; the new leg
  /// that joins its neighbours is counted as seeing nothing. The rest are ordered again (line 12).
  bool prune_seen_from_path = false;
  double path_sample_spacing_m = 0.25;  ///< > 0: spacing of the camera poses sampled along the legs
  /// ≥ 1: a leg sees an element when this many of its samples do (the vehicle flies near the planned path, not on
  /// it, and its heading lags: an element seen from one sample only is a weak promise).
  std::int32_t path_sample_min_hits = 1;
};

/// The settings the mission flies GVI with (docs/planning.md, GVI "Parameters"; measured with
/// `ballast-bench gvi_flight`), applied to `c`, whose scenario and vehicle fields (δ_max, max_height_m, robot,
/// body_to_camera, nominal_speed_mps) the caller has set: the robot box grown to hold the body at any heading
/// (map::any_heading: the camera turns to each viewpoint's yaw on the way) with half the margin, δ_min just above
/// its half height (a ceiling plate is visible only from within δ_max·sin 32° ≈ 0.66 m below it), boundary
/// layers, 4 headings per point on a 0.35 m grid, a gain distance margin of half a voxel diagonal of
/// `map_resolution_m`, Γ_v,min = 0.05 m² of surface in voxels, flight-time ordering at 0.7 rad/s, viewpoints
/// flown through, corners not rounded (corner_cut_m 0: rounded flights ran off their path, docs/planning.md).
/// The camera
/// rays passed to plan() may be coarser than the coverage model's: one ray per 12 px of the 720 × 540 model
/// (1.4°, ≈ 3 cm apart at δ_max) still resolves 0.05 m voxels, at under half the gain cost of 8 px.
GviConfig with_mission_settings(GviConfig c, double map_resolution_m);

/// Ok, or the first bad field with its value and the rule ("gvi.grid_spacing_m must be > 0, got 0").
Status validate(const GviConfig& config);

struct Viewpoint {
  Eigen::Vector3d position_enu_m = Eigen::Vector3d::Zero();  ///< robot body centre
  double yaw_rad = 0.0;           ///< body heading (ENU, about z); the camera looks along it (plus its pitch)
  double clearance_m = 0.0;       ///< ESDF distance to the nearest occupied voxel, in [δ_min, δ_max]
  bool yaw_from_gradient = true;  ///< false: the fallback heading (see min_horizontal_gradient)
};

/// Bⁱ: `prior` enlarged by box_margin_m on every side, its top clipped to max_height_m.
map::Aabb inspection_box(const map::Aabb& prior, const GviConfig& config);

/// The box whose V_C voxels count in the gains: `prior` enlarged by box_margin_m, *not* clipped to the height
/// cap — surfaces above the cap that the camera reaches from under it are still to be inspected.
map::Aabb gain_box(const map::Aabb& prior, const GviConfig& config);

/// The ESDF region GVI needs: Bⁱ grown by δ_max (so obstacles just outside Bⁱ count) and clipped to the map.
map::Aabb esdf_region(const map::Aabb& box, const GviConfig& config);

struct ViewpointStats {
  std::uint32_t grid_points = 0;
  std::uint32_t rejected_distance = 0;        ///< ESDF distance outside [δ_min, δ_max] (or outside the ESDF box)
  std::uint32_t rejected_collision = 0;       ///< robot box not free (occupied, unknown or outside the map)
  std::uint32_t fallback_yaw = 0;             ///< kept, heading from the fallback rule
  std::uint32_t boundary_points_tried = 0;    ///< boundary-layer heights tested
  std::uint32_t boundary_points = 0;          ///< boundary-layer points kept (each with yaws_per_point headings)
  std::uint32_t boundary_points_refined = 0;  ///< ... moved by boundary_layer_refine_m's bisection
  std::uint32_t cap_ring_points = 0;          ///< cap-ring viewpoints kept (cap_ring_spacing_m; one heading each)
};

/// Line 1. Appends to `out` (cleared first) the grid points of `box` — centred, `grid_spacing_m` apart, x fastest
/// then y then z — whose ESDF distance is in [δ_min, δ_max] and whose robot box is free (unknown is not free),
/// then, with boundary_layers, the ceiling-layer and floor-layer points, then with cap_ring_spacing_m the cap ring's
/// (same rules; see GviConfig).
/// Precondition: `esdf` was computed on `map` over a region holding `box` (esdf_region()).
ViewpointStats generate_viewpoints(const map::VoxelMap& map, const map::Esdf& esdf, const map::Aabb& box,
                                   const GviConfig& config, std::vector<Viewpoint>& out);

/// Line 2. Rebuilds `graph`: vertex 0 is the robot at `robot_position_enu_m`, then one vertex per viewpoint
/// position (consecutive viewpoints at the same position — the headings of one grid point — share it; see
/// InspectionGraph::vertex_of_viewpoint); every pair within ρ whose swept robot box is free is joined. When no
/// edge leaves the robot's vertex that way (it stands within its margin of a surface), its edges are checked
/// with the bare box instead. Returns the robot's vertex (0).
VertexId build_graph(const map::VoxelMap& map, std::span<const Viewpoint> viewpoints,
                     const Eigen::Vector3d& robot_position_enu_m, const GviConfig& config, InspectionGraph& graph);

struct ExtensionStats {
  std::int32_t samples_drawn = 0;           ///< tries, ≤ max_extension_samples
  std::int32_t samples_added = 0;           ///< samples that joined the graph (free, with at least one edge)
  std::int32_t viewpoints_unreachable = 0;  ///< viewpoints outside the robot's component at the end (dropped)
  bool connected = false;                   ///< the robot's component holds every viewpoint
};

/// Line 3. Draws uniform samples in `box` (seeded) until the robot's component holds every viewpoint vertex or
/// max_extension_samples are drawn. A free sample is joined to the nearest vertex of each component within ρ
/// whose edge is free (one edge per component is what connectivity needs; it keeps the collision checks few),
/// and kept if it got an edge. `reachable` (resized to the viewpoint count) says which viewpoints the robot
/// can reach at the end.
ExtensionStats extend_graph(const map::VoxelMap& map, const map::Aabb& box, const GviConfig& config,
                            VertexId robot_vertex, InspectionGraph& graph, std::vector<std::uint8_t>& reachable);

/// Scratch for compute_visual_gains, sized once per map and box capacity.
class GainScratch {
 public:
  GainScratch() = default;
  /// For maps of `voxel_count` voxels, cameras of `camera_rays` rays and boxes of up to `max_box_voxels` voxels.
  GainScratch(std::size_t voxel_count, std::size_t camera_rays, std::size_t max_box_voxels);

 private:
  friend void compute_visual_gains(const map::VoxelMap&, const map::CameraRays&, const map::SurfaceFilter&,
                                   const map::Aabb&, std::span<const Viewpoint>, std::span<const std::uint8_t>,
                                   const GviConfig&, GainScratch&, CoverSets&, std::vector<map::VoxelIndex>*,
                                   map::TaskRunner*);
  map::VoxelSet visible_;
  std::vector<std::int32_t> element_of_local_;  // box-local voxel → element id, -1 = none yet
  std::vector<std::uint32_t> touched_;          // box-local voxels given an id (to reset)
  friend class GviPlanner;
  std::vector<std::uint32_t> members_;
  // With a TaskRunner: one set per concurrent task beyond the first, and each viewpoint's hits until they are
  // numbered in viewpoint order (so the sets do not depend on how the work was split).
  std::vector<map::VoxelSet> worker_visible_;
  std::vector<std::vector<map::VoxelIndex>> hits_;
  std::size_t voxel_count_ = 0;
  std::size_t camera_rays_ = 0;
};

/// Line 4. Set i of `out` = the V_C voxels inside `box` (gain_box()) that viewpoint i's camera (body pose ∘
/// body_to_camera) sees unseen-within-δ_max (map::visual_gain), as dense element ids; viewpoints with active[i] == 0
/// get an empty set. `element_voxels` (optional) receives element id → map voxel. Fails only through the preconditions:
/// the scratch fits the map, the box fits the scratch (asserted in debug builds). With a `runner` of concurrency
/// > 1 the viewpoints' rays are cast in that many tasks (interleaved viewpoints); the result is the same, element
/// for element, as without.
void compute_visual_gains(const map::VoxelMap& map, const map::CameraRays& rays, const map::SurfaceFilter& vc,
                          const map::Aabb& box, std::span<const Viewpoint> viewpoints,
                          std::span<const std::uint8_t> active, const GviConfig& config, GainScratch& scratch,
                          CoverSets& out, std::vector<map::VoxelIndex>* element_voxels = nullptr,
                          map::TaskRunner* runner = nullptr);

/// The tour model line 12's refinement orders by (refine_order_passes): `order_guidance`, the yaw rate, and the
/// fly-through speed below which compute_gvi_path makes a leg end in a stop.
[[nodiscard]] TourFlightModel order_flight_model(const GviConfig& config);

struct VisitOrder {
  std::vector<VertexId> selected;             ///< the TSP's nodes: [0] the robot, then the chosen viewpoints' vertices
  std::vector<std::int32_t> node_viewpoints;  ///< per node, its viewpoint index (-1 for the robot)
  tsp::RealCostMatrix costs_m;                ///< shortest-path lengths between `selected` (symmetric)
  /// The matrix the TSP solved: costs_m, or with yaw_rate_radps > 0 the flight-time cost (s) of each pair.
  tsp::RealCostMatrix tsp_costs;
  std::vector<tsp::Node> order;  ///< visiting order over `selected`, order[0] == 0
  double cost_m = 0.0;           ///< open-path length of `order` over costs_m
  double tsp_cost = 0.0;         ///< open-path cost of `order` over tsp_costs
  std::int64_t tsp_iterations = 0;
  /// With refine_order_passes > 0: the modelled flight (tour_flight_time_s, s) of the TSP's order and of `order`
  /// after the refinement, and the refinement's improving moves. 0 without.
  double tsp_flight_model_s = 0.0;
  double flight_model_s = 0.0;
  std::int32_t refine_moves = 0;
};

struct RelocationStats {
  std::int32_t swapped = 0;      ///< viewpoints replaced by a candidate nearer their tour neighbours
  std::int32_t dropped = 0;      ///< viewpoints whose every element another selected one sees
  double detour_before_m = 0.0;  ///< Σ straight-line detours of the visits before, and after
  double detour_after_m = 0.0;
};

/// GviConfig::relocate_passes. `tour`: viewpoint indices in visiting order (the robot at `start` before the first).
/// An element is "own" to a visit when no other visit's set (`sets`, one per viewpoint) holds it. Per sweep, visit by
/// visit: none own → the visit is dropped; else the active candidate (not already visited) whose set holds every own
/// element and whose straight-line detour |prev c| + |c next| − |prev next| (|prev c| for the last) is the shortest,
/// if shorter than the visit's own, takes its place. Every element the visits saw stays seen by some visit. Returns
/// the new visiting sequence (the same order, swapped in place, dropped removed; an entry that is not a viewpoint
/// index is dropped). `stats` is overwritten. Deterministic (ties: the lower index).
std::vector<std::int32_t> relocate_viewpoints(const CoverSets& sets, std::span<const Viewpoint> viewpoints,
                                              std::span<const std::uint8_t> active, std::span<const std::int32_t> tour,
                                              const Eigen::Vector3d& start, std::int32_t passes,
                                              RelocationStats& stats);

/// The flying time (s) line 12 counts for a leg of distance_m: distance_m / nominal_speed_mps, or with
/// order_accel_mps2 > 0 the rest-to-rest trapezoid (triangle) at that acceleration.
[[nodiscard]] double leg_flying_time_s(double distance_m, const GviConfig& config);

/// Line 12. Runs Dijkstra from each selected vertex (`trees` receives one tree per node of `selected`, in that
/// order), fills the cost matrix and solves the open-path TSP from node 0. `node_viewpoints` gives each node's
/// viewpoint in `viewpoints` (-1 for the robot). Two viewpoints on one vertex cost 0 between them (plus their
/// turn when yaw_rate_radps > 0; the robot's node costs no turn). Fails if a selected vertex cannot be reached
/// from the robot. Precondition: selected[0] is the robot's vertex.
Result<VisitOrder> order_vertices(const InspectionGraph& graph, std::span<const Viewpoint> viewpoints,
                                  std::span<const VertexId> selected, std::span<const std::int32_t> node_viewpoints,
                                  const GviConfig& config, std::vector<ShortestPaths>& trees);

/// Line 13. The path: the robot's position, then for each leg the shortest path's vertices to the next
/// viewpoint (shortcut if enabled). Every waypoint of a leg has YawMode::kFixed with the yaw of the viewpoint
/// the leg ends at, so the turn happens along the whole leg; with yaw_rate_radps > 0 each waypoint of a leg
/// carries max_speed_mps = min(nominal, leg length · yaw_rate / |Δyaw|) so the turn is done on arrival.
/// Viewpoints are stops with viewpoint_dwell_s when stop_at_viewpoints; otherwise they are flown through,
/// except the first (the robot's start heading is not known to the plan), the last, and one whose leg is too
/// short to turn at ≥ 0.25 m/s (without yaw_rate_radps: every one whose yaw differs from the previous). Without
/// shortcutting its length equals order.cost_m (up to rounding). `visit_waypoints` (optional) receives, per leg, the
/// path index of the viewpoint it ends at.
Path compute_gvi_path(const map::VoxelMap& map, const InspectionGraph& graph, std::span<const Viewpoint> viewpoints,
                      const VisitOrder& order, std::span<const ShortestPaths> trees, const GviConfig& config,
                      std::vector<std::size_t>* visit_waypoints = nullptr);

/// Line 13, flown: rounds the corners of a GVI path (GviConfig::corner_cut_m, corner_passes). A waypoint that is
/// a stop, the first and the last stay; another corner p turning by more than 5° (and less than 170°: a reversal
/// stays) becomes two waypoints at
/// min(corner_cut_m, ¼ of each segment) back along its segments — both carrying p's yaw, yaw mode and speed cap,
/// so the heading the leg turns to is reached at the first and held to the second — when the chord between them
/// is free for `robot` (segment_collision, unknown not free) and, with `overshoot_m` > 0, so are the segments
/// from p `overshoot_m` on along its incoming direction and along the turn's bisector; otherwise p stays. The pieces
/// before and after the chord lie on the old segments, so the path stays as free as it was. `visit_waypoints`
/// (optional) is updated to each visit's first waypoint. Returns the new path.
Path round_gvi_corners(const map::VoxelMap& map, const map::RobotBox& robot, std::span<const Waypoint> path,
                       double corner_cut_m, std::int32_t passes, double overshoot_m = 0.0,
                       std::vector<std::size_t>* visit_waypoints = nullptr);

/// Line 13, flown: GviConfig::corner_arc_tolerance_m. For each waypoint of `path` that is not a stop, the first or
/// the last, the arc `guidance` would fly there (corner_blend_half_width, corner_arc) with `tolerance_m` — or, if
/// its sweep is not free, with half of it — is sampled every ≤ 0.05 m and the robot box swept between the samples
/// (segment_collision, unknown not free); the first tolerance that is free and wider than the guidance's own
/// (which the planning box's margin covers) is set as the waypoint's blend_tolerance_m. Corners whose arc is held
/// by half a segment gain nothing and are left. The arcs stay within their segments' halves, so checking each on
/// its own is enough. Returns the number of corners widened.
/// `visits` (the viewpoints' waypoint indices, GviPlan::visit_waypoints) with `visit_arcs`: kWiden treats them as
/// any corner; kThrough moves each out along its corner's bisector by the depth of its wider arc, so the arc's
/// middle passes the viewpoint again (when the moved corner's box, both legs to it and the arc are free, the full
/// tolerance else half, and neither neighbour is moved), and leaves the others guidance's own arc; kKeep leaves
/// them all guidance's own. At the end every widened arc is checked again on the final path (a moved corner turns
/// its neighbours' segments): one no longer free goes back to guidance's own, a moved corner back to its viewpoint.
/// kChecked asks `accept_visit(waypoint index, the wider arc's middle)` for each (kKeep without it).
std::size_t widen_corner_arcs(const map::VoxelMap& map, const map::RobotBox& robot, const GuidanceConfig& guidance,
                              double tolerance_m, Path& path, std::span<const std::size_t> visits = {},
                              VisitArcs visit_arcs = VisitArcs::kWiden,
                              const std::function<bool(std::size_t, const Eigen::Vector3d&)>& accept_visit = {});

/// Stages of GviPlanner::plan, for GviStats::stage_ns.
enum class GviStage : std::uint8_t { kEsdf, kViewpoints, kGraph, kExtend, kGains, kCover, kOrder, kPath, kCount };
const char* to_string(GviStage stage);

struct GviStats {
  ViewpointStats viewpoint;
  ExtensionStats extension;
  std::uint32_t viewpoints = 0;  ///< kept by line 1
  std::uint32_t graph_vertices = 0;
  std::uint32_t graph_edges = 0;
  std::uint32_t coverable_voxels = 0;  ///< V_C voxels some reachable viewpoint would see
  std::uint32_t covered_voxels = 0;    ///< ... that the selection sees
  std::uint32_t selected = 0;          ///< viewpoints chosen (the robot's vertex not counted)
  std::uint64_t gain_evaluations = 0;  ///< lazy-greedy re-pricings
  std::uint32_t pruned_by_path = 0;    ///< selected viewpoints dropped by prune_seen_from_path (not in `selected`)
  std::uint32_t path_samples = 0;      ///< camera poses sampled along the legs for it
  std::uint32_t arcs_widened = 0;      ///< corners given corner_arc_tolerance_m (or half of it)
  RelocationStats relocation;          ///< relocate_passes' swaps and drops
  double path_m = 0.0;                 ///< length of the returned path
  /// Guidance's own time to fly the returned path (s; PathFollower::reference_time_s with order_guidance): the
  /// flight's prediction. The tour model (VisitOrder::flight_model_s) takes each viewpoint as a point its corner
  /// speed is passed at; guidance holds that speed over the corner's whole arc and turns at the path's other
  /// vertices too (sim18 K1: model 110.8 s, this 133.5 s, flown 130.9 s). 0 for an empty path.
  double reference_flight_s = 0.0;
  /// Time per stage by the clock given to GviPlanner::set_clock (all 0 without one).
  std::array<TimeNs, static_cast<std::size_t>(GviStage::kCount)> stage_ns{};
};

struct GviPlan {
  Path path;                                   ///< empty when nothing is left to inspect
  VisitOrder order;                            ///< the TSP instance and its solution
  std::vector<std::int32_t> visit_viewpoints;  ///< viewpoint indices in visiting order
  std::vector<std::size_t> visit_waypoints;    ///< per visit, the index of its waypoint in `path`
  GviStats stats;
};

/// Runs Algorithm 1 on one compartment. Owns the ESDF, the gain scratch and the graph, sized at create();
/// plan() reuses them (its vectors grow only when a plan is bigger than every earlier one).
class GviPlanner {
 public:
  /// For maps of `grid`, cameras of `camera_rays` rays and compartment priors up to `max_prior_size_m`.
  static Result<GviPlanner> create(const map::GridGeometry& grid, const Eigen::Vector3d& max_prior_size_m,
                                   std::size_t camera_rays, const GviConfig& config);

  /// Plans the inspection of the compartment with prior box `prior` from the robot at `robot_position_enu_m`,
  /// on `map` with the camera `rays` and the surfaces `vc`. Errors: bad inputs (a non-finite position, an
  /// invalid prior, another map lattice), a box larger than the capacity, a robot that cannot be connected, a
  /// tour over unreachable vertices. A compartment with nothing left to see gives an empty path.
  Result<GviPlan> plan(const map::VoxelMap& map, const map::CameraRays& rays, const map::SurfaceFilter& vc,
                       const map::Aabb& prior, const Eigen::Vector3d& robot_position_enu_m);

  [[nodiscard]] const GviConfig& config() const { return config_; }
  /// GviConfig::gain_seen_rule for the next plans (a mission's later passes count seen as λ_C does).
  void set_gain_seen_rule(map::SeenRule rule) { config_.gain_seen_rule = rule; }
  /// A clock (ns) to time the stages with (GviStats::stage_ns); empty = no timing. The plan itself never
  /// depends on it.
  void set_clock(std::function<TimeNs()> now_ns) { now_ns_ = std::move(now_ns); }
  /// Workers for line 4 (the gains: most of a plan's time); nullptr = the calling thread only. The plan is the
  /// same either way. The runner must outlive the planner's plan() calls.
  void set_task_runner(map::TaskRunner* runner) { runner_ = runner; }
  // The last plan's intermediate products (tests, telemetry, the benchmark).
  [[nodiscard]] const std::vector<Viewpoint>& viewpoints() const { return viewpoints_; }
  [[nodiscard]] const std::vector<std::uint8_t>& reachable() const { return reachable_; }
  [[nodiscard]] const InspectionGraph& graph() const { return graph_; }
  [[nodiscard]] const CoverSets& gain_sets() const { return gains_; }
  [[nodiscard]] const std::vector<map::VoxelIndex>& gain_voxels() const { return element_voxels_; }
  [[nodiscard]] const map::Esdf& esdf() const { return esdf_; }

 private:
  GviPlanner() = default;
  /// prune_seen_from_path: the selected nodes of `order` (robot first) that stay, in their visiting order.
  std::vector<std::size_t> prune_by_path(const map::VoxelMap& map, const map::CameraRays& rays,
                                         const map::SurfaceFilter& vc, const map::Aabb& prior, const VisitOrder& order,
                                         std::span<const std::int32_t> greedy_order, GviStats& stats);

  GviConfig config_;
  map::GridGeometry grid_;
  Eigen::Vector3d max_prior_size_m_ = Eigen::Vector3d::Zero();
  map::Esdf esdf_;
  GainScratch gain_scratch_;
  std::vector<Viewpoint> viewpoints_;
  std::vector<std::uint8_t> reachable_;
  InspectionGraph graph_;
  CoverSets gains_;
  std::vector<map::VoxelIndex> element_voxels_;
  std::vector<ShortestPaths> trees_;
  std::optional<PathFollower> reference_;  // order_guidance, for GviStats::reference_flight_s
  std::function<TimeNs()> now_ns_;
  map::TaskRunner* runner_ = nullptr;
};

}  // namespace ballast::mission
