#include "mission/explore/volumetric_explorer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

#include "mission/explore/path_ops.hpp"
#include "mission/explore/sampler.hpp"

namespace ballast::mission {
namespace {

Error bad(const char* field, const std::string& rule, double got) {
  return Error{std::string("explore.") + field + " must be " + rule + ", got " + std::to_string(got)};
}

constexpr double kBoxEpsilon_m = 1e-6;

}  // namespace

const char* to_string(VeStatus status) {
  switch (status) {
    case VeStatus::kPath:
      return "path";
    case VeStatus::kExplored:
      return "explored";
    case VeStatus::kNoFeasibleSample:
      return "no feasible sample";
    case VeStatus::kStartInCollision:
      return "start in collision";
    case VeStatus::kStartOutsideMap:
      return "start outside map";
    case VeStatus::kInvalidRequest:
      return "invalid request";
  }
  return "?";
}

Status validate(const VeConfig& c) {
  auto count = [](std::size_t v) { return static_cast<double>(v); };
  if (c.max_vertices < 2 || c.max_vertices > 10000) return bad("max_vertices", "in [2, 10000]", count(c.max_vertices));
  if (c.max_neighbours < 1 || c.max_neighbours > 64) {
    return bad("max_neighbours", "in [1, 64]", count(c.max_neighbours));
  }
  if (c.max_connections >= c.max_neighbours) {
    return bad("max_connections", "< max_neighbours", count(c.max_connections));
  }
  if (c.max_samples < 1) return bad("max_samples", ">= 1", count(c.max_samples));
  if (!(c.max_edge_length_m > 0.0) || !std::isfinite(c.max_edge_length_m)) {
    return bad("max_edge_length_m", "> 0 and finite", c.max_edge_length_m);
  }
  if (!(c.min_edge_length_m >= 0.0) || !(c.min_edge_length_m < c.max_edge_length_m)) {
    return bad("min_edge_length_m", "in [0, max_edge_length_m)", c.min_edge_length_m);
  }
  if (!(c.connection_radius_m > 0.0) || !std::isfinite(c.connection_radius_m)) {
    return bad("connection_radius_m", "> 0 and finite", c.connection_radius_m);
  }
  if (!(c.sampling_margin_m >= 0.0) || !std::isfinite(c.sampling_margin_m)) {
    return bad("sampling_margin_m", ">= 0 and finite", c.sampling_margin_m);
  }
  if (!(c.gain_margin_m >= 0.0) || !std::isfinite(c.gain_margin_m)) {
    return bad("gain_margin_m", ">= 0 and finite", c.gain_margin_m);
  }
  if (!(c.gain_cluster_radius_m >= 0.0) || !std::isfinite(c.gain_cluster_radius_m)) {
    return bad("gain_cluster_radius_m", ">= 0 and finite", c.gain_cluster_radius_m);
  }
  if (!(c.min_gain_m3 >= 0.0) || !std::isfinite(c.min_gain_m3)) return bad("min_gain_m3", ">= 0", c.min_gain_m3);
  if (c.max_gain_voxels < 1) return bad("max_gain_voxels", ">= 1", count(c.max_gain_voxels));
  if (!(c.zeta >= 0.0) || !std::isfinite(c.zeta)) return bad("zeta", ">= 0 and finite", c.zeta);
  if (!(c.mu_per_m >= 0.0) || !std::isfinite(c.mu_per_m)) return bad("mu_per_m", ">= 0 and finite", c.mu_per_m);
  if (!(c.dtw_step_m > 0.0) || !std::isfinite(c.dtw_step_m)) return bad("dtw_step_m", "> 0 and finite", c.dtw_step_m);
  if (c.max_dtw_samples < 2) return bad("max_dtw_samples", ">= 2", count(c.max_dtw_samples));
  if (!(c.max_path_length_m > 0.0) || !std::isfinite(c.max_path_length_m)) {
    return bad("max_path_length_m", "> 0 and finite", c.max_path_length_m);
  }
  if (!(c.smoothing_cut_fraction >= 0.0 && c.smoothing_cut_fraction <= 0.5)) {
    return bad("smoothing_cut_fraction", "in [0, 0.5]", c.smoothing_cut_fraction);
  }
  if (c.max_path_vertices < 2) return bad("max_path_vertices", ">= 2", count(c.max_path_vertices));
  if (c.time_budget_ns < 0) return bad("time_budget_ns", ">= 0", static_cast<double>(c.time_budget_ns));
  return {};
}

std::size_t clear_unknown_robot_box(map::VoxelMap& map, const Eigen::Vector3d& center_world_m,
                                    const map::RobotBox& robot) {
  const map::GridGeometry& grid = map.grid();
  // Shrunk by a hair so that a box face lying on a voxel face does not take the neighbour (box_collision's rule).
  const Eigen::Vector3d h = robot.half_extents_m() - Eigen::Vector3d::Constant(kBoxEpsilon_m);
  const map::IndexBox box = grid.index_box_of({center_world_m - h, center_world_m + h});
  if (box.empty()) return 0;
  const std::span<const std::uint8_t> state = map.state_bytes();
  const float free_log_odds = map.miss_log_odds();  // one miss: what a ray through the robot's space would give
  std::size_t changed = 0;
  for (std::int32_t z = box.min.z; z < box.max_exclusive.z; ++z) {
    for (std::int32_t y = box.min.y; y < box.max_exclusive.y; ++y) {
      for (std::int32_t x = box.min.x; x < box.max_exclusive.x; ++x) {
        const map::VoxelIndex v = grid.linear({x, y, z});
        if ((state[v] & map::VoxelMap::kStateKnown) == 0) {
          map.set_log_odds(v, free_log_odds);
          ++changed;
        }
      }
    }
  }
  return changed;
}

Result<VolumetricExplorer> VolumetricExplorer::create(const VeConfig& config, const map::VoxelMap& map,
                                                      const map::RobotBox& robot, const map::LidarRays& gain_rays,
                                                      const Pose& body_to_lidar) {
  if (Status s = validate(config); !s.ok()) return s.error();
  if (gain_rays.directions_sensor().empty() || !(gain_rays.range_m() > 0.0)) {
    return Error{"explore: the gain LiDAR model has no rays or no range"};
  }
  VolumetricExplorer e;
  e.config_ = config;
  e.robot_ = robot;
  e.bare_robot_ = robot;
  e.bare_robot_.margin_m = 0.0;
  e.gain_rays_ = &gain_rays;
  e.body_to_lidar_ = body_to_lidar;
  const double r = map.grid().resolution_m();
  e.voxel_volume_m3_ = r * r * r;
  const std::size_t n = config.max_vertices;
  e.graph_ = Graph(n, config.max_neighbours);
  e.tree_ = ShortestPathTree(n, config.max_neighbours);
  const map::Index3 dims = map.grid().dims();
  const std::size_t lattice_entries = static_cast<std::size_t>(dims.x + 1) * static_cast<std::size_t>(dims.y + 1) *
                                      static_cast<std::size_t>(dims.z + 1);
  e.table_ = NotFreeTable(std::min(config.max_table_entries, lattice_entries));
  e.gain_set_ = map::VoxelSet(map.voxel_count(), config.max_gain_voxels);
  e.gains_.assign(n, 0.0);
  e.scores_.assign(n, 0.0);
  e.cluster_reps_.reserve(n);
  e.near_.reserve(n);
  e.path_ids_.assign(config.max_path_vertices, kNoVertex);
  // Truncation adds at most one point; smoothing at most doubles.
  e.poly_a_.assign(2 * (config.max_path_vertices + 1), Eigen::Vector3d::Zero());
  e.poly_b_.assign(2 * (config.max_path_vertices + 1), Eigen::Vector3d::Zero());
  e.dtw_points_.assign(2 * config.max_dtw_samples, Eigen::Vector3d::Zero());
  e.dtw_scratch_.assign(2 * (config.max_dtw_samples + 1), 0.0);
  e.path_gains_.assign(config.max_path_vertices, 0.0);
  e.path_dist_.assign(config.max_path_vertices, 0.0);
  e.path_.reserve(2 * (config.max_path_vertices + 1));
  return e;
}

bool VolumetricExplorer::over_budget(TimeNs start_ns) const {
  if (config_.time_budget_ns <= 0) return false;
  const TimeNs now =
      config_.now_ns
          ? config_.now_ns()
          : std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
                .count();
  return now - start_ns > config_.time_budget_ns;
}

VeStatus VolumetricExplorer::iterate(map::VoxelMap& map, const VeRequest& request) {
  stats_ = VeStats{};
  path_.clear();
  graph_.clear();
  table_.clear();  // built from this iteration's map in build_graph()
  const Eigen::Vector3d start = request.robot_pose_world.position;
  if (!start.allFinite() || !request.compartment_world.valid() || std::isnan(request.max_height_m) ||
      !std::isfinite(request.min_gain_m3)) {
    return VeStatus::kInvalidRequest;
  }
  map::CollisionStatus at_start = map::box_collision(map, start, robot_);
  if (at_start == map::CollisionStatus::kUnknown) {
    stats_.start_cleared = clear_unknown_robot_box(map, start, robot_) > 0;
    at_start = map::box_collision(map, start, robot_);
  }
  if (at_start == map::CollisionStatus::kOccupied) {
    // Tracking error can leave the robot closer to a surface than its margin. If the bare box is free, leave
    // along edges checked with the bare box (every other vertex and edge keeps the full margin).
    at_start = map::box_collision(map, start, bare_robot_);
    if (at_start == map::CollisionStatus::kUnknown) {
      stats_.start_cleared = clear_unknown_robot_box(map, start, bare_robot_) > 0;
      at_start = map::box_collision(map, start, bare_robot_);
    }
    if (at_start == map::CollisionStatus::kOccupied) return VeStatus::kStartInCollision;
    stats_.start_within_margin = at_start == map::CollisionStatus::kFree;
  }
  if (at_start != map::CollisionStatus::kFree) return VeStatus::kStartOutsideMap;

  const VeStatus built = build_graph(map, request);
  if (built != VeStatus::kPath) return built;
  tree_.run(graph_, 0);
  compute_gains(map);
  const double min_gain_m3 = request.min_gain_m3 < 0.0 ? config_.min_gain_m3 : request.min_gain_m3;
  const double min_gain_voxels = min_gain_m3 / voxel_volume_m3_;
  if (!(stats_.max_vertex_gain_voxels > min_gain_voxels)) return VeStatus::kExplored;
  score_paths(request);
  if (stats_.best_vertex == kNoVertex) {
    // Gain only at the start vertex (no other vertex sees anything): nothing to fly to.
    return VeStatus::kNoFeasibleSample;
  }
  make_path(map, stats_.best_vertex);
  return VeStatus::kPath;
}

VeStatus VolumetricExplorer::build_graph(const map::VoxelMap& map, const VeRequest& request) {
  const TimeNs start_ns = config_.time_budget_ns > 0
                              ? (config_.now_ns ? config_.now_ns()
                                                : std::chrono::duration_cast<std::chrono::nanoseconds>(
                                                      std::chrono::steady_clock::now().time_since_epoch())
                                                      .count())
                              : 0;
  const Eigen::Vector3d start = request.robot_pose_world.position;
  const Eigen::Vector3d h = robot_.half_extents_m();
  // Sampling box: the prior inflated, within the map (the robot box must fit inside the lattice) and under the
  // height cap; always containing the start so that a prior that is off still gives samples around the robot.
  const map::Aabb lattice = map.grid().bounds();
  const map::Aabb inside{lattice.min_m + h, lattice.max_m - h};
  map::Aabb box = request.compartment_world.inflated(config_.sampling_margin_m);
  box.max_m.z() = std::min(box.max_m.z(), request.max_height_m);
  box = box.merged({start, start});
  box.min_m = box.min_m.cwiseMax(inside.min_m);
  box.max_m = box.max_m.cwiseMin(inside.max_m);
  sampling_box_ = box;
  gain_region_ = map.grid().index_box_of(request.compartment_world.inflated(config_.gain_margin_m));

  graph_.add_vertex(start);
  stats_.vertices = 1;
  if (!box.valid()) return VeStatus::kNoFeasibleSample;
  // Every vertex lies in the box and every edge joins two of them, so each robot box and sweep checked below lies
  // in the box inflated by the half extents (one voxel more for rounding): the table's region.
  const double r = map.grid().resolution_m();
  stats_.table_built = table_.build(map, map.grid().index_box_of(box.inflated(h.maxCoeff() + r)));
  // Draw only where a free robot box can be: its centre lies in the box of free voxels shrunk by the half extents
  // (not_free_table.hpp). Uniform over the same feasible set, with far fewer draws wasted on walls and unknown space.
  auto finish = [&] {
    stats_.vertices = graph_.size();
    stats_.edges = graph_.edge_count();
    return graph_.size() < 2 ? VeStatus::kNoFeasibleSample : VeStatus::kPath;
  };
  const map::IndexBox free_voxels = table_.free_bounds();
  if (free_voxels.empty()) return finish();
  const map::Aabb free_box{map.grid().center_of(free_voxels.min) - Eigen::Vector3d::Constant(0.5 * r) + h,
                           map.grid().center_of(free_voxels.max_exclusive) - Eigen::Vector3d::Constant(0.5 * r) - h};
  const map::Aabb draw_box{box.min_m.cwiseMax(free_box.min_m), box.max_m.cwiseMin(free_box.max_m)};
  if (!draw_box.valid()) return finish();
  stats_.draw_volume_m3 = draw_box.size_m().prod();
  SampleStream rng(config_.seed, request.iteration);
  const Eigen::Vector3d extent = draw_box.size_m();
  const double min_sq = config_.min_edge_length_m * config_.min_edge_length_m;
  const double radius_sq = config_.connection_radius_m * config_.connection_radius_m;

  for (std::size_t s = 0; s < config_.max_samples && !graph_.full(); ++s) {
    if ((s & 31U) == 31U && over_budget(start_ns)) {
      stats_.budget_hit = true;
      break;
    }
    ++stats_.samples;
    Eigen::Vector3d p = draw_box.min_m + Eigen::Vector3d(rng.uniform01() * extent.x(), rng.uniform01() * extent.y(),
                                                         rng.uniform01() * extent.z());
    // Uniform over the free part of the box: a sample whose own robot box is not free is dropped first. With the
    // table that is O(1), so the large share of samples that land in structure, in unknown space or beyond the
    // compartment's walls (the box is the prior plus a margin) costs next to nothing.
    if (!table_.box_free(map, p, robot_)) {
      ++stats_.rejected_sample_box;
      continue;
    }
    const VertexId nearest = graph_.nearest(p);
    const Eigen::Vector3d& q = graph_.position(nearest);
    const double d_sq = (p - q).squaredNorm();
    if (d_sq < min_sq) {
      ++stats_.rejected_near;
      continue;
    }
    bool steered = false;
    if (d_sq > config_.max_edge_length_m * config_.max_edge_length_m) {
      p = q + (p - q) * (config_.max_edge_length_m / std::sqrt(d_sq));
      steered = true;
    }
    if (!graph_.has_free_slot(nearest)) {
      ++stats_.rejected_full;
      continue;
    }
    // Steer, backing off towards the nearest vertex when the step is blocked (halving, extension_attempts times,
    // never below min_edge_length_m): in cluttered, partly known space most full steps hit something.
    bool free = false;
    for (std::size_t attempt = 0;; ++attempt) {
      const bool box_known_free = attempt == 0 && !steered;  // checked above
      free = (box_known_free || table_.box_free(map, p, robot_)) && table_.segment_free(map, q, p, edge_robot(nearest));
      if (free || attempt == config_.extension_attempts) break;
      const Eigen::Vector3d half = q + 0.5 * (p - q);
      if ((half - q).squaredNorm() < min_sq) break;
      p = half;
    }
    if (!free) {
      ++stats_.rejected_collision;
      continue;
    }
    const VertexId v = graph_.add_vertex(p);
    graph_.add_edge(nearest, v, (p - q).norm());
    // RRG: join the new vertex to its neighbours within the radius, nearest first, while slots remain.
    near_.clear();
    for (std::size_t k = 0; k + 1 < graph_.size(); ++k) {
      const auto w = static_cast<VertexId>(k);
      if (w == nearest) continue;
      const double dw_sq = (graph_.position(w) - p).squaredNorm();
      if (dw_sq <= radius_sq) near_.push_back({dw_sq, w});
    }
    std::sort(near_.begin(), near_.end(), [](const Near& a, const Near& b) {
      return a.distance_sq < b.distance_sq || (a.distance_sq == b.distance_sq && a.vertex < b.vertex);
    });
    std::size_t links = 0;
    for (const Near& n : near_) {
      if (links == config_.max_connections || !graph_.has_free_slot(v)) break;
      if (!graph_.has_free_slot(n.vertex)) continue;
      if (table_.segment_free(map, graph_.position(n.vertex), p, edge_robot(n.vertex))) {
        links += graph_.add_edge(n.vertex, v, std::sqrt(n.distance_sq)) ? 1U : 0U;
      }
    }
  }
  return finish();
}

std::size_t VolumetricExplorer::vertex_gain(const map::VoxelMap& map, const Eigen::Vector3d& vertex_world_m,
                                            const map::IndexBox& region) {
  // The LiDAR is a 360° sensor: the gain does not depend on the yaw, so the body is taken level at yaw 0.
  const Pose sensor = Pose{vertex_world_m, Eigen::Quaterniond::Identity()}.compose(body_to_lidar_);
  const std::size_t n = map::volume_gain(map, *gain_rays_, sensor, gain_set_, &region);
  if (gain_set_.overflowed()) ++stats_.gain_overflows;
  return n;
}

void VolumetricExplorer::compute_gains(const map::VoxelMap& map) {
  cluster_reps_.clear();
  const double cluster_sq = config_.gain_cluster_radius_m * config_.gain_cluster_radius_m;
  const bool clustering = config_.gain_cluster_radius_m > 0.0;
  for (std::size_t i = 0; i < graph_.size(); ++i) {
    const auto v = static_cast<VertexId>(i);
    const Eigen::Vector3d& p = graph_.position(v);
    VertexId rep = kNoVertex;
    if (clustering) {
      for (const VertexId r : cluster_reps_) {
        if ((graph_.position(r) - p).squaredNorm() <= cluster_sq) {
          rep = r;
          break;
        }
      }
    }
    if (rep != kNoVertex) {
      gains_[i] = gains_[static_cast<std::size_t>(rep)];
      continue;
    }
    gains_[i] = static_cast<double>(vertex_gain(map, p, gain_region_));
    ++stats_.gain_queries;
    cluster_reps_.push_back(v);
    stats_.max_vertex_gain_voxels = std::max(stats_.max_vertex_gain_voxels, gains_[i]);
  }
}

void VolumetricExplorer::score_paths(const VeRequest& request) {
  stats_.best_vertex = kNoVertex;
  stats_.best_exploration_gain = 0.0;
  scores_[0] = 0.0;
  const std::span<VertexId> ids(path_ids_);
  for (std::size_t i = 1; i < graph_.size(); ++i) {
    const auto v = static_cast<VertexId>(i);
    scores_[i] = 0.0;
    const std::size_t n = tree_.path_to(v, ids);
    if (n < 2 || n > ids.size()) continue;
    for (std::size_t j = 0; j < n; ++j) {
      poly_a_[j] = graph_.position(ids[j]);
      path_gains_[j] = gains_[static_cast<std::size_t>(ids[j])];
      // Sub-paths of shortest paths are shortest: the tree distance is the distance along this path.
      path_dist_[j] = tree_.distance_m(ids[j]);
    }
    const double z = config_.zeta > 0.0 ? direction_similarity({poly_a_.data(), n}, request.exploration_direction_world,
                                                               config_.dtw_step_m, dtw_points_, dtw_scratch_)
                                        : 0.0;
    scores_[i] = exploration_gain({path_gains_.data(), n}, {path_dist_.data(), n}, z, config_.zeta, config_.mu_per_m);
    if (scores_[i] > stats_.best_exploration_gain) {
      stats_.best_exploration_gain = scores_[i];
      stats_.best_vertex = v;
    }
  }
}

void VolumetricExplorer::make_path(const map::VoxelMap& map, VertexId best) {
  const std::size_t n = tree_.path_to(best, path_ids_);
  for (std::size_t j = 0; j < n; ++j) poly_a_[j] = graph_.position(path_ids_[j]);
  std::size_t m = truncate_polyline({poly_a_.data(), n}, config_.max_path_length_m, poly_b_);
  m = shortcut_polyline(map, robot_, {poly_b_.data(), m}, poly_a_);
  const Eigen::Vector3d* points = poly_a_.data();
  if (config_.smoothing_cut_fraction > 0.0) {
    m = smooth_corners(map, robot_, {poly_a_.data(), m}, config_.smoothing_cut_fraction, poly_b_);
    points = poly_b_.data();
  }
  path_.clear();
  for (std::size_t j = 0; j < m; ++j) {
    Waypoint w;
    w.position_enu_m = points[j];
    w.yaw_mode = YawMode::kAlongPath;
    if (j + 1 < m) {
      const Eigen::Vector3d d = points[j + 1] - points[j];
      w.yaw_rad = std::atan2(d.y(), d.x());
    } else if (j > 0) {
      w.yaw_rad = path_[j - 1].yaw_rad;
    }
    w.stop = j + 1 == m;
    path_.push_back(w);
  }
}

}  // namespace ballast::mission
